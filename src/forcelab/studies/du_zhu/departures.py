"""Where this reproduction departs from the paper: one paragraph each, with the heading
of ``docs/du-zhu.md`` that explains it in full (shown on the report page)."""

DOC = "docs/du-zhu.md"

#: ``(title, paragraph, anchor of the heading in DOC)``
DEPARTURES = (
    ("Adaptive laws take the negative-gradient sign",
     "Eqs. (6) and (13) print the adaptive laws with a `+` sign (`Ŵ̇ = η s ξ`), but with `W̃ "
     "= W − Ŵ` the paper's own Lyapunov derivative cancels its cross term only for `Ŵ̇ = −η "
     "s ξ`, and the same holds for the centres, the widths and the fuzzy parameters of Eq. "
     "(13). forcelab implements the `−` sign once in `forcelab.adaptive_laws` and uses it "
     "for every approximator. With the printed `+` sign Method 1 diverges (joint speed above "
     "200 rad/s at t = 1.65 s on the 2-DOF arm, 1.96 s on the 3-DOF arm), and a scalar test "
     "loop learns an unknown 5 N force with `−` but runs away with `+`.",
     "our-reading-of-the-ambiguous-parts"),
    ("Method 2 outer loop: integral law from F_p to x_r",
     "§3.2.1 gives the corrected force prediction `F_p` but does not say how it moves the "
     "inner loop's reference `x_r` beyond a \"fuzzy adjusting scaling factor\". forcelab "
     "integrates the force the prediction misses, `ẋ_r = ρ(|F_d − F̂_c|)·ω·(F_d − F_p)/k_d`, "
     "where `ρ` is a fixed fuzzy system rising from 0.5 near the target to 1.5 far from it; "
     "with `β = 1` this is an integral force loop acting through the reference. The design "
     "follows the prediction model, in which an offset `Δx_r` changes the force by `k_d "
     "Δx_r`; the chosen values are `α = 0.9`, `i = 5`, `β = 1`, `ω = 20 s⁻¹` and "
     "`force_scale = 2 N`.",
     "our-reading-of-the-ambiguous-parts"),
    ("Reference [15] baseline: a standard disturbance observer",
     "The printed Eq. (19) of Appendix III feeds `τ_c` into its own estimate and uses the "
     "opposite sign convention. forcelab implements the standard nonlinear disturbance "
     "observer per joint, made acceleration-free by an auxiliary variable, with `M_i0` the "
     "constant diagonal of the nominal `M(q₀)` and `ĥ_i = 0`, since [15]'s estimate of `h_i` "
     "is not given. [15]'s controller is not given either, so the baseline is Method 1's "
     "control structure driven by this estimate, which makes the comparison isolate the "
     "force estimate.",
     "our-reading-of-the-ambiguous-parts"),
    ("Soft sensors learn from a momentum residual (improved variant)",
     "As printed, Eqs. (6-a, c, d) and (13-e) adapt `F̂_c` from `s` (`σ`) alone, so only its "
     "sum with `ĥ` is determined and the force loop regulates `F̂_c` rather than the contact "
     "force: the faithful methods' RMS estimation error after 1 s is 27.0 N / 20.1 N (Method "
     "1, 2-DOF / 3-DOF) and 55.2 N / 76.7 N (Method 2). The improved variants keep every "
     "term of Eqs. (5)–(6) and (12)–(13) and add a supervised, normalised-gradient law that "
     "pulls the soft sensor towards the generalized-momentum residual of the arm "
     "(`MomentumObserver`, nominal `M, C, G`, `L = 400 s⁻¹`, `η_T = 400 s⁻¹`), so the "
     "network becomes a soft sensor of the contact force, as the paper intends. Their "
     "estimation error after 1 s falls to 0.0035–0.0052 N; the advantage over the [15] "
     "observer comes from the full nominal inertia, not from the approximator.",
     "what-the-faithful-methods-do"),
    ("Chosen arms, surfaces and gains (the paper gives none)",
     "The paper gives no plant or gain values, so forcelab chooses a planar 2-DOF arm (1 m / "
     "1 kg links) pressing on a wall at `x = 1.2 m` and a 3-DOF reconfigurable arm on a "
     "surface at `z = 0`, both with `K_e = 5000 N/m`, a 1 ms control period and 10 s runs. "
     "The 3-DOF circle turns the base 10 rad in 10 s, beyond the foundation's ±π yaw limit, "
     "so the arm gets a new `yaw_limit` keyword (scenario default 12 rad, a continuous base "
     "joint). For Method 2 the desired inertia is `m_d = 2 kg` because `m_d = 1 kg` gave a "
     "0–7 N contact limit cycle on the 3-DOF surface: the `M̂ ẍ_eq` term feeds the force "
     "error back with gain `M̂/m_d`, which must stay ≲ 1 with a lagging estimate, and the "
     "arm's apparent mass along the normal is ≈ 1.2 kg.",
     "chosen-parameters-the-paper-gives-none"),
    ("Observer baseline compared at equal bandwidth",
     "The observer gain of the Reference [15] baseline is not given; forcelab uses `l = 400 "
     "s⁻¹`, the same bandwidth as the momentum-residual teachers of the improved variants, "
     "so that the comparison is between models, not bandwidths. The results are sensitive to "
     "this choice: on the 3-DOF arm `l = 20 s⁻¹` diverged at t = 6.29 s and `l = 50 s⁻¹` "
     "gave a force IAE of 4.62 N s against 0.578 N s at `l = 400 s⁻¹`. At the low gains the "
     "paper's ordering \"soft sensor better than observer\" would hold against the improved "
     "soft sensors, but the equal-bandwidth comparison is reported as the main result.",
     "chosen-parameters-the-paper-gives-none"),
    ("Errors reported as IAE and RMS from true signals",
     "The paper does not state the metric behind Table 1, and its magnitudes (0.9 m·s of "
     "position error on a 0.5 m trajectory) do not match the IAE of a converging controller; "
     "its Table 2 for the 3-DOF arm is empty. forcelab reports both IAE and RMS over 0–10 s, "
     "computed from the plant's true contact force and end-effector position, and grades the "
     "force estimates against the true contact force. The paper's Table 1 ordering (Method 2 "
     "< Method 1 < observer) is not reproduced, and the gains were not tuned to force it.",
     "measured-results-true-signals-iae-over-010-s-rms-over-010-s"),
)
