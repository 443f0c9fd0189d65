"""The light index's table (:mod:`forcelab.scenarios.index`), generated from the built catalog by
``python -m forcelab.scenarios.make_index --write``: do not edit (tests/test_catalog_index.py
checks that it is current)."""

INDEX = {
    "scenarios": {
        'baseline/impedance-wall':
            'Hogan impedance with force feed-forward, planar-2dof against a wall',
        'baseline/impedance-wall-realistic':
            'Hogan impedance with force feed-forward, planar-2dof against a wall — realistic '
            'condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, surface_offset '
            '0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, '
            'encoder_noise_std 1e-05, force_noise_std 0.05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'baseline/parallel-force-wall':
            'parallel force/position (PI force + PD position), planar-2dof against a wall',
        'baseline/parallel-force-wall-realistic':
            'parallel force/position (PI force + PD position), planar-2dof against a wall — '
            'realistic condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, '
            'surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction '
            '0.05, encoder_noise_std 1e-05, force_noise_std 0.05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'du-zhu/method1-2dof':
            'Method 1: decentralized hybrid force/position, adaptive-RBF force soft sensor; '
            'planar-2dof vs a compliant wall',
        'du-zhu/method1-2dof-improved':
            'Method 1 with the soft sensor also taught by the momentum residual; planar-2dof '
            'vs a compliant wall',
        'du-zhu/method1-2dof-improved-realistic':
            'Method 1 with the soft sensor also taught by the momentum residual; planar-2dof '
            'vs a compliant wall — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method1-2dof-realistic':
            'Method 1: decentralized hybrid force/position, adaptive-RBF force soft sensor; '
            'planar-2dof vs a compliant wall — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method1-3dof':
            'Method 1: decentralized hybrid force/position, adaptive-RBF force soft sensor; '
            'reconfigurable-3dof on a compliant surface',
        'du-zhu/method1-3dof-improved':
            'Method 1 with the soft sensor also taught by the momentum residual; '
            'reconfigurable-3dof on a compliant surface',
        'du-zhu/method1-3dof-improved-realistic':
            'Method 1 with the soft sensor also taught by the momentum residual; '
            'reconfigurable-3dof on a compliant surface — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method1-3dof-realistic':
            'Method 1: decentralized hybrid force/position, adaptive-RBF force soft sensor; '
            'reconfigurable-3dof on a compliant surface — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method2-2dof':
            'Method 2: impedance inner / fuzzy-prediction force outer loop, fuzzy soft sensor; '
            'planar-2dof vs a compliant wall',
        'du-zhu/method2-2dof-improved':
            'Method 2 with the soft sensor also taught by the momentum residual; planar-2dof '
            'vs a compliant wall',
        'du-zhu/method2-2dof-improved-realistic':
            'Method 2 with the soft sensor also taught by the momentum residual; planar-2dof '
            'vs a compliant wall — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method2-2dof-realistic':
            'Method 2: impedance inner / fuzzy-prediction force outer loop, fuzzy soft sensor; '
            'planar-2dof vs a compliant wall — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method2-3dof':
            'Method 2: impedance inner / fuzzy-prediction force outer loop, fuzzy soft sensor; '
            'reconfigurable-3dof on a compliant surface',
        'du-zhu/method2-3dof-improved':
            'Method 2 with the soft sensor also taught by the momentum residual; '
            'reconfigurable-3dof on a compliant surface',
        'du-zhu/method2-3dof-improved-realistic':
            'Method 2 with the soft sensor also taught by the momentum residual; '
            'reconfigurable-3dof on a compliant surface — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/method2-3dof-realistic':
            'Method 2: impedance inner / fuzzy-prediction force outer loop, fuzzy soft sensor; '
            'reconfigurable-3dof on a compliant surface — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/observer-2dof':
            "baseline [15]: Method 1's structure driven by the joint-torque observer; "
            'planar-2dof vs a compliant wall',
        'du-zhu/observer-2dof-realistic':
            "baseline [15]: Method 1's structure driven by the joint-torque observer; "
            'planar-2dof vs a compliant wall — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/observer-3dof':
            "baseline [15]: Method 1's structure driven by the joint-torque observer; "
            'reconfigurable-3dof on a compliant surface',
        'du-zhu/observer-3dof-realistic':
            "baseline [15]: Method 1's structure driven by the joint-torque observer; "
            'reconfigurable-3dof on a compliant surface — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'du-zhu/transition-2dof':
            'free space to contact: planar-2dof starts 5 cm in front of the wall '
            '(transition.method picks the controller)',
        'du-zhu/transition-2dof-realistic':
            'free space to contact: planar-2dof starts 5 cm in front of the wall '
            '(transition.method picks the controller) — realistic condition (mass_scale '
            '0.9091, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'fr3-press/impedance':
            'Cartesian impedance, full pose + null-space posture, no force sensor: fr3 presses '
            'a table at 10 N while sliding',
        'fr3-press/impedance-realistic':
            'Cartesian impedance, full pose + null-space posture, no force sensor: fr3 presses '
            'a table at 10 N while sliding — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'fr3-press/osc':
            'operational-space control shaped by Λ(q), with the PI force loop: fr3 presses a '
            'table at 10 N while sliding',
        'fr3-press/osc-realistic':
            'operational-space control shaped by Λ(q), with the PI force loop: fr3 presses a '
            'table at 10 N while sliding — realistic condition (mass_scale 0.9091, mass_spread '
            '0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction '
            '0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'fr3-press/parallel':
            'parallel force/position (PI force + full-pose PD): fr3 presses a table at 10 N '
            'while sliding',
        'fr3-press/parallel-realistic':
            'parallel force/position (PI force + full-pose PD): fr3 presses a table at 10 N '
            'while sliding — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/ablation-no-dob':
            'Paper D ablation: disturbance observer off (Subject 1, improved observer)',
        'huang/ablation-no-dob-realistic':
            'Paper D ablation: disturbance observer off (Subject 1, improved observer) — '
            'realistic condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, '
            'force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std '
            '0.0002, force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/ablation-no-nominal-init':
            'Paper D ablation: improved, but W_d(0) = 0 (Subject 1)',
        'huang/ablation-no-nominal-init-realistic':
            'Paper D ablation: improved, but W_d(0) = 0 (Subject 1) — realistic condition '
            '(mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/ablation-plain-tracking':
            'Paper D ablation: no reference adaptation, the exoskeleton tracks x_d (Subject 1, '
            'improved observer)',
        'huang/ablation-plain-tracking-realistic':
            'Paper D ablation: no reference adaptation, the exoskeleton tracks x_d (Subject 1, '
            'improved observer) — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, '
            'encoder_noise_std 0.0002, force_noise_std 0.5, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'huang/ablation-published-tracking':
            'Paper D ablation: improved observer, tracking laws (27)-(30) as published '
            '(Subject 1)',
        'huang/ablation-published-tracking-realistic':
            'Paper D ablation: improved observer, tracking laws (27)-(30) as published '
            '(Subject 1) — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, '
            'encoder_noise_std 0.0002, force_noise_std 0.5, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'huang/constraint':
            'Paper D as published, Subject 1, task driving the shoulder 0.1 rad past k_c (x_d '
            'to -2.1 rad): the constraint acts',
        'huang/constraint-improved':
            'Paper D improved, Subject 1, task driving the shoulder 0.1 rad past k_c',
        'huang/constraint-improved-realistic':
            'Paper D improved, Subject 1, task driving the shoulder 0.1 rad past k_c — '
            'realistic condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, '
            'force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std '
            '0.0002, force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/constraint-realistic':
            'Paper D as published, Subject 1, task driving the shoulder 0.1 rad past k_c (x_d '
            'to -2.1 rad): the constraint acts — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 0.0002, force_noise_std 0.5, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-1':
            'Paper D as published, Subject 1 (24 y, 54.5 kg), 25 Hz loop',
        'huang/subject-1-improved':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 1",
        'huang/subject-1-improved-realistic':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 1 — realistic "
            'condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-1-realistic':
            'Paper D as published, Subject 1 (24 y, 54.5 kg), 25 Hz loop — realistic condition '
            '(mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-2':
            'Paper D as published, Subject 2 (23 y, 56.5 kg), 25 Hz loop',
        'huang/subject-2-improved':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 2",
        'huang/subject-2-improved-realistic':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 2 — realistic "
            'condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-2-realistic':
            'Paper D as published, Subject 2 (23 y, 56.5 kg), 25 Hz loop — realistic condition '
            '(mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-3':
            'Paper D as published, Subject 3 (22 y, 62.1 kg), 25 Hz loop',
        'huang/subject-3-improved':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 3",
        'huang/subject-3-improved-realistic':
            'Paper D improved: identifiable stiffness observer (dither + band selection), '
            "DOB's learnt dynamics kept in tau from a nominal start, Subject 3 — realistic "
            'condition (mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'huang/subject-3-realistic':
            'Paper D as published, Subject 3 (22 y, 62.1 kg), 25 Hz loop — realistic condition '
            '(mass_scale 0.9091, mass_spread 0.05, com_offset 0.005, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 0.0002, '
            'force_noise_std 0.5, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'panda-press/impedance':
            'Cartesian impedance, full pose + null-space posture, no force sensor: panda '
            'presses a table at 10 N while sliding',
        'panda-press/impedance-realistic':
            'Cartesian impedance, full pose + null-space posture, no force sensor: panda '
            'presses a table at 10 N while sliding — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'panda-press/osc':
            'operational-space control shaped by Λ(q), with the PI force loop: panda presses a '
            'table at 10 N while sliding',
        'panda-press/osc-realistic':
            'operational-space control shaped by Λ(q), with the PI force loop: panda presses a '
            'table at 10 N while sliding — realistic condition (mass_scale 0.9091, mass_spread '
            '0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction '
            '0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'panda-press/parallel':
            'parallel force/position (PI force + full-pose PD): panda presses a table at 10 N '
            'while sliding',
        'panda-press/parallel-realistic':
            'parallel force/position (PI force + full-pose PD): panda presses a table at 10 N '
            'while sliding — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'robust-hybrid/rotated-wall':
            'Paper C, sat law on a wall tilted by 30 deg (constant R != I)',
        'robust-hybrid/rotated-wall-realistic':
            'Paper C, sat law on a wall tilted by 30 deg (constant R != I) — realistic '
            'condition (mass_scale 0.9091, stiffness_scale 1.25, mass_spread 0.05, com_offset '
            '0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'robust-hybrid/sat':
            'Paper C §V, Eq. (4.21): robust hybrid control, sat',
        'robust-hybrid/sat-realistic':
            'Paper C §V, Eq. (4.21): robust hybrid control, sat — realistic condition '
            '(mass_scale 0.9091, stiffness_scale 1.25, mass_spread 0.05, com_offset 0.005, '
            'surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction '
            '0.05, encoder_noise_std 1e-05, force_noise_std 0.05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'robust-hybrid/sign':
            'Paper C §V, Eq. (4.13): robust hybrid control, sign',
        'robust-hybrid/sign-realistic':
            'Paper C §V, Eq. (4.13): robust hybrid control, sign — realistic condition '
            '(mass_scale 0.9091, stiffness_scale 1.25, mass_spread 0.05, com_offset 0.005, '
            'surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction '
            '0.05, encoder_noise_std 1e-05, force_noise_std 0.05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'ur5-press/impedance':
            'Cartesian impedance, full pose + null-space posture, no force sensor: ur5 presses '
            'a table at 10 N while sliding',
        'ur5-press/impedance-realistic':
            'Cartesian impedance, full pose + null-space posture, no force sensor: ur5 presses '
            'a table at 10 N while sliding — realistic condition (mass_scale 0.9091, '
            'mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'ur5-press/osc':
            'operational-space control shaped by Λ(q), with the PI force loop: ur5 presses a '
            'table at 10 N while sliding',
        'ur5-press/osc-realistic':
            'operational-space control shaped by Λ(q), with the PI force loop: ur5 presses a '
            'table at 10 N while sliding — realistic condition (mass_scale 0.9091, mass_spread '
            '0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction '
            '0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'ur5-press/parallel':
            'parallel force/position (PI force + full-pose PD): ur5 presses a table at 10 N '
            'while sliding',
        'ur5-press/parallel-realistic':
            'parallel force/position (PI force + full-pose PD): ur5 presses a table at 10 N '
            'while sliding — realistic condition (mass_scale 0.9091, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-a':
            'Paper B §5 configuration a: polishing the plane x = 1, harmonic drives, '
            'non-fragile H∞ DOF + RBF, f_d = 10 N',
        'zhou/config-a-force-improved':
            'config-a-improved plus a force loop on the Eq. (15) estimate with τ_fo recorded '
            'in free space (ours)',
        'zhou/config-a-force-improved-realistic':
            'config-a-improved plus a force loop on the Eq. (15) estimate with τ_fo recorded '
            'in free space (ours) — realistic condition (mass_scale 0.9091, drive_scale '
            '0.9524, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, motor_encoder_noise_std 1e-05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'zhou/config-a-hybrid':
            "config-a-improved's joint loop on the plane's tangent, a force loop along J_φᵀ on "
            'the torsion estimate (ours)',
        'zhou/config-a-hybrid-realistic':
            "config-a-improved's joint loop on the plane's tangent, a force loop along J_φᵀ on "
            'the torsion estimate (ours) — realistic condition (mass_scale 0.9091, drive_scale '
            '0.9524, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, motor_encoder_noise_std 1e-05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
        'zhou/config-a-improved':
            'configuration a, adaptation gains rescaled to our LMI certificate (same '
            'controller and parameters as config-b-improved)',
        'zhou/config-a-improved-realistic':
            'configuration a, adaptation gains rescaled to our LMI certificate (same '
            'controller and parameters as config-b-improved) — realistic condition (mass_scale '
            '0.9091, drive_scale 0.9524, mass_spread 0.05, com_offset 0.005, surface_offset '
            '0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, '
            'encoder_noise_std 1e-05, force_noise_std 0.05, motor_encoder_noise_std 1e-05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-a-printed-gains':
            "configuration a with the paper's printed A_c, B_c, C_c, D_c instead of ours",
        'zhou/config-a-printed-gains-realistic':
            "configuration a with the paper's printed A_c, B_c, C_c, D_c instead of ours — "
            'realistic condition (mass_scale 0.9091, drive_scale 0.9524, mass_spread 0.05, '
            'com_offset 0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'motor_encoder_noise_std 1e-05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-a-realistic':
            'Paper B §5 configuration a: polishing the plane x = 1, harmonic drives, '
            'non-fragile H∞ DOF + RBF, f_d = 10 N — realistic condition (mass_scale 0.9091, '
            'drive_scale 0.9524, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, '
            'force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std '
            '1e-05, force_noise_std 0.05, motor_encoder_noise_std 1e-05, velocity_noise_std '
            '0.014, torque_noise_std 0.02)',
        'zhou/config-b':
            'Paper B §5 configuration b: on a cylinder r = 1.5 m, same controller and '
            'parameters, f_d = 6 N',
        'zhou/config-b-force-improved':
            'config-b-improved plus the same force loop',
        'zhou/config-b-force-improved-realistic':
            'config-b-improved plus the same force loop — realistic condition (mass_scale '
            '0.9091, drive_scale 0.9524, mass_spread 0.05, com_offset 0.005, surface_offset '
            '0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction 0.05, '
            'encoder_noise_std 1e-05, force_noise_std 0.05, motor_encoder_noise_std 1e-05, '
            'velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-b-hybrid':
            'the same hybrid controller and parameters on the cylinder',
        'zhou/config-b-hybrid-realistic':
            'the same hybrid controller and parameters on the cylinder — realistic condition '
            '(mass_scale 0.9091, drive_scale 0.9524, mass_spread 0.05, com_offset 0.005, '
            'surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, coulomb_friction '
            '0.05, encoder_noise_std 1e-05, force_noise_std 0.05, motor_encoder_noise_std '
            '1e-05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-b-improved':
            'configuration b, adaptation gains rescaled to our LMI certificate',
        'zhou/config-b-improved-realistic':
            'configuration b, adaptation gains rescaled to our LMI certificate — realistic '
            'condition (mass_scale 0.9091, drive_scale 0.9524, mass_spread 0.05, com_offset '
            '0.005, surface_offset 0.002, force_bias 0.1, viscous_friction 0.02, '
            'coulomb_friction 0.05, encoder_noise_std 1e-05, force_noise_std 0.05, '
            'motor_encoder_noise_std 1e-05, velocity_noise_std 0.014, torque_noise_std 0.02)',
        'zhou/config-b-realistic':
            'Paper B §5 configuration b: on a cylinder r = 1.5 m, same controller and '
            'parameters, f_d = 6 N — realistic condition (mass_scale 0.9091, drive_scale '
            '0.9524, mass_spread 0.05, com_offset 0.005, surface_offset 0.002, force_bias 0.1, '
            'viscous_friction 0.02, coulomb_friction 0.05, encoder_noise_std 1e-05, '
            'force_noise_std 0.05, motor_encoder_noise_std 1e-05, velocity_noise_std 0.014, '
            'torque_noise_std 0.02)',
    },
    "pairs": [
        'wall-slide-2dof/osc',
        'wall-slide-2dof/robust-hybrid',
        'free-to-contact-2dof/impedance',
        'free-to-contact-2dof/parallel-force',
        'free-to-contact-2dof/osc',
        'free-to-contact-2dof/hybrid-rbf',
        'free-to-contact-2dof/hybrid-rbf-improved',
        'free-to-contact-2dof/hybrid-observer',
        'free-to-contact-2dof/impedance-fuzzy',
        'free-to-contact-2dof/impedance-fuzzy-improved',
        'free-to-contact-2dof/robust-hybrid',
        'surface-circle-3dof/impedance',
        'surface-circle-3dof/parallel-force',
        'surface-circle-3dof/osc',
        'surface-circle-3dof/hybrid-rbf',
        'surface-circle-3dof/hybrid-rbf-improved',
        'surface-circle-3dof/hybrid-observer',
        'surface-circle-3dof/impedance-fuzzy',
        'surface-circle-3dof/impedance-fuzzy-improved',
        'constrained-plane/joint-pd',
        'stiffness-step-2dof/impedance',
        'stiffness-step-2dof/parallel-force',
        'stiffness-step-2dof/osc',
        'stiffness-step-2dof/hybrid-rbf',
        'stiffness-step-2dof/hybrid-rbf-improved',
        'stiffness-step-2dof/hybrid-observer',
        'stiffness-step-2dof/impedance-fuzzy',
        'stiffness-step-2dof/impedance-fuzzy-improved',
        'stiffness-step-2dof/robust-hybrid',
    ],
    "task_controllers": {
        'wall-slide-2dof': [
            'impedance',
            'parallel-force',
            'osc',
            'hybrid-rbf',
            'hybrid-rbf-improved',
            'hybrid-observer',
            'impedance-fuzzy',
            'impedance-fuzzy-improved',
            'robust-hybrid',
        ],
        'free-to-contact-2dof': [
            'impedance',
            'parallel-force',
            'osc',
            'hybrid-rbf',
            'hybrid-rbf-improved',
            'hybrid-observer',
            'impedance-fuzzy',
            'impedance-fuzzy-improved',
            'robust-hybrid',
        ],
        'surface-circle-3dof': [
            'impedance',
            'parallel-force',
            'osc',
            'hybrid-rbf',
            'hybrid-rbf-improved',
            'hybrid-observer',
            'impedance-fuzzy',
            'impedance-fuzzy-improved',
        ],
        'constrained-plane': [
            'joint-pd',
            'hinf',
            'hinf-improved',
            'hinf-hybrid',
        ],
        'panda-press': [
            'impedance',
            'parallel-force',
            'osc',
        ],
        'ur5-press': [
            'impedance',
            'parallel-force',
            'osc',
        ],
        'stiffness-step-2dof': [
            'impedance',
            'parallel-force',
            'osc',
            'hybrid-rbf',
            'hybrid-rbf-improved',
            'hybrid-observer',
            'impedance-fuzzy',
            'impedance-fuzzy-improved',
            'robust-hybrid',
        ],
    },
    "groups": [
        'arms',
        'baseline',
        'du-zhu',
        'huang',
        'robust-hybrid',
        'zhou',
    ],
}
