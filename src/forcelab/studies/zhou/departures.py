"""Where this reproduction departs from the paper: one paragraph each, with the heading
of ``docs/zhou.md`` that explains it in full (shown on the report page)."""

DOC = "docs/zhou.md"

#: ``(title, paragraph, anchor of the heading in DOC)``
DEPARTURES = (
    ("Harmonic-drive parameters and torsional damping chosen",
     "§2 models the harmonic drive (Eqs. 7–14) but gives no numbers, so forcelab chooses `δ "
     "= 100`, `J_m = 1e-5 kg m²`, `b_m = 1e-4 N m s/rad`, `L_fo = 1e4 N m/rad`, `a_f = 0.02 "
     "/N m`, `L_go = 5 N m/rad`, `a_g = 10 /N m` and a torsional damping `d_f = 20 N m "
     "s/rad`. The damping is set by a finding: with a lighter `d_f = 5 N m s/rad` (ζ ≈ 0.08) "
     "the non-collocated closed loop destabilises the ≈ 75 Hz joint mode, with the force "
     "oscillating ±400 N within 1 s, while `d_f = 20` (ζ ≈ 0.3) keeps it stable. The paper's "
     "design is for rigid subsystems and says nothing about this.",
     "1-harmonic-drive-2"),
    ("Configuration a constraint and force sign conventions",
     "Eq. (71) only makes sense with `q2` the absolute angle of link 2, so in forcelab's "
     "relative coordinates the configuration-a constraint is `φ = l1 cos q1 + l2 cos(q1 + "
     "q2) − 1 = x_ee − 1`, the end effector on the vertical plane `x = 1`. `f_contact = λ` "
     "is the force the robot exerts on the constraint, so the paper's `f` in `τ_c = J_φᵀ f` "
     "is `−λ`, and the desired 10 N and 6 N are read as `λ_d`, pressing on the surface. The "
     "printed `q(0) = [1, 1]` is off both constraints, so `q1(0) = 1` is kept and `q2(0)` is "
     "put on the constraint.",
     "3-constraints-and-configurations"),
    ("Leaky augmented plant and a feed-through-free H∞ channel",
     "Eq. (21) as printed is not stabilisable: its second integral is of `q̇_d − q̇`, which "
     "leaves an uncontrollable mode at 0 (controllability rank 3 of 4), so no controller can "
     "make that loop asymptotically stable or give it a finite H∞ norm. forcelab works in "
     "tracking-error coordinates `ξ = [σ1, σ2, e, ė]` with the second integrator made leaky "
     "(`σ̇2 = −leak·σ2 − ė`, `leak = 1 /s`) and `C = I`, so the controller is still 4th "
     "order and the §5 perturbation data fit as printed. In Eq. (63) the reference reaches "
     "`ė_t` directly, so `‖T‖∞ ≥ 1` for any controller and the paper's `γ = 1.0` cannot hold "
     "as a strict LMI; our channel is a matched disturbance `w` to `z = [e, ė]`, without "
     "that feed-through.",
     "4-subsystem-model-and-the-augmented-plant-eqs-1921"),
    ("Our derivation replacing the garbled Eq. (49) LMI",
     "After the change-of-variables congruence the non-fragile perturbation terms become "
     "products of the unknown `M, N`, fixed only through `MNᵀ = I − XY`, so the printed Eq. "
     "(49) cannot be linear in the LMI variables. forcelab solves a nominal "
     "change-of-variables LMI (bounded-real lemma plus disk region), then alternates a "
     "convex robust-analysis LMI with the gains fixed and a robust-synthesis LMI with `P` "
     "fixed, all with cvxpy and Clarabel; `verify_dof` checks the result independently on "
     "the nominal loop, the 16 vertices and 1,000 random perturbations. For the disk `D(−12, "
     "10)` the certified γ is 0.0741, whereas the printed gains give an unstable closed loop "
     "on both readings of Eq. (21) and diverge at t = 0.02 s in simulation.",
     "5-the-non-fragile-h-dof-lmi-our-derivation-of-the-garbled-eq-49"),
    ("Reading of the garbled control law, Eq. (39)",
     "forcelab reads Eq. (39) as `u_i = (q̈_id + v_i − f̂_i − ĥ_i − ω̂_i)/ĝ_i + τ_di` with "
     "`τ_d = J_φ(q)ᵀλ_d`, so that `e_τ = τ_c − τ_d` (Eq. 42) enters through `B` as in Eq. "
     "(43). The paper's bracket shows a constraint torque, which we read as the desired one, "
     "since the printed `−τ_c` cancellation would leave `f_d` nowhere in the loop. The paper "
     "divides by `ĝ` but gives it no offset, so `ĝ = g0 + Ŵ_gᵀΦ(q_i)`, bounded below by "
     "`g_min`, with a chosen `g0 = (0.5, 2.0)` per joint module.",
     "6-controller-eqs-2239"),
    ("Adaptation gains rescaled to our certificate (improved variant)",
     "§5's `η_h = 500` is relative to the paper's unprinted `Y, N`; with forcelab's "
     "certificate `s` is O(1), `ĥ` moves by about 500 rad/s² per second and configuration a "
     "diverges at 5.1 s. The `zhou/config-*-improved` scenarios therefore rescale `η_f = "
     "0.2`, `η_g = 2e-4`, `η_h = 0.05` and `λ = 0.2`, the same for both configurations, with "
     "everything else equal. A follow-up check found the divergence is due to `η_h` alone: "
     "`zhou/config-a` with only `controller.eta_h = 0.05` runs 8 s without diverging.",
     "6-controller-eqs-2239"),
    ("Force feedback and a hybrid split added (ours)",
     "The paper's loop has no force feedback (`e_τ` is only a disturbance to attenuate), and "
     "it does not meet the paper's < 0.01 N force claim: the error is bounded by 2.83 N in "
     "configuration b and reaches 58 N in configuration a. The `-force-improved` variants "
     "add an integral loop `ζ̇ = k_F(λ_d − f_est)`, `k_F = 100 /s`, on the torsion-based "
     "estimate with a recorded free-space `τ_fo` (0.051 N in b, 6.1 N in a). The `-hybrid` "
     "variants split the command with the known rigid constraint so that the joint loop only "
     "moves the arm along the surface, estimate λ from Eq. (14) plus the torsional damping "
     "and the constrained dynamics, and run at 2 kHz, reaching 0.0088 N (a) and 0.00008 N "
     "(b) with the same gains and synthesis for both.",
     "6-controller-eqs-2239"),
)
