"""Where this reproduction departs from the paper: one paragraph each, with the heading
of ``docs/huang.md`` that explains it in full (shown on the report page)."""

DOC = "docs/huang.md"

#: ``(title, paragraph, anchor of the heading in DOC)``
DEPARTURES = (
    ("Endpoint human model and task-frame stiffness observer",
     "forcelab models the human as a task-space spring–damper at the hand, where the paper's "
     "force sensor is, and runs the stiffness observer (7)–(12) in the task frame on `y = x "
     "− x_d` with a scalar `σ̂`, the endpoint stiffness along the direction of motion, "
     "directly comparable with the subject's `K_h`. The OCR lost one derivative order in "
     "(9)–(10), and (11) is read as driven by the derivative error `f̃̇`, signed so that "
     "`σ̃̇ = −α‖ẏ‖σ̃`. The observer uses the measured joint velocity for `ẏ` instead of "
     "differentiating positions, because a backward difference at 25 Hz lags half a sample "
     "and leaks damping into the stiffness (in development, at a 4 Hz dither, estimates were "
     "30–50 % low).",
     "our-reading-of-the-ambiguous-equations"),
    ("Critically damped split of K_D",
     "The paper's `K_D = √2 √K_P` (ζ ≈ 0.71) has complex roots, so no real `Γ, Λ` satisfy "
     "`K_D = Γ + Λ`, `K_P = ΓΛ` as Eq. (17) requires. forcelab keeps `K_P = diag(Jᵀ σ̂ J)` "
     "from the stiffness observer and splits it critically, `Γ = Λ = √K_P` (`K_D = 2√K_P`), "
     "neglecting `Λ̇` between ticks. The paper's `K_D` is still logged (`diag/K_D1,2`).",
     "our-reading-of-the-ambiguous-equations"),
    ("Disturbance observer (28) reread as a working observer",
     "Taken literally, Eq. (28) is not an observer under either sign of Eq. (32): one sign "
     "gives dynamics that do not estimate `f_dis`, the other converges to `−f_dis`, which "
     "`+f̂` in (27) would double rather than cancel. forcelab reads it as `f̂ = ẑ − K_d x2`, "
     "`ẑ̇ = −K_d ẑ + K_d(Y_d Ŵ_d + K_d x2)`, treating the dot on `f̂` as spurious and "
     "flipping both signs of `K_d x2` together, so that `f̂ → f_dis` (unit-tested on a "
     "unit-inertia plant). This matches the paper's proof (Eq. 67), which has `f̂ → f_dis` "
     "once `Ŵ_d` is right, and law (30) takes the gradient sign that cancels the `e_fᵀ K_d "
     "Y_d W̃_d` cross term.",
     "our-reading-of-the-ambiguous-equations"),
    ("Joint-space reference adaptation with a chosen L",
     "The reference adaptation (13)–(18) runs in joint space, since the paper's `x` is the "
     "exoskeleton joint position and `x_r` enters `z1 = x1 − x_r*` with `x1 = q`, and `Δt` "
     "is the control period. The paper gives no `L`; forcelab chooses `L = 0.02 s`, because "
     "`L = 0.03` diverged within 0.3 s in a development configuration with a faster motion "
     "and `L = 0.01` complies less (Subject 1 improved: 14.1 vs 10.9 N over the last 5 s). "
     "The Bézier fit (21)–(22) does not say how the four control points arise, so each "
     "sampling interval is one cubic segment with the control points of the uniform cubic "
     "B-spline, giving C² joins and a causal fit at the knots.",
     "our-reading-of-the-ambiguous-equations"),
    ("Realistic link inertia for the 25 Hz loop",
     "The paper's gains at its 25 Hz loop diverge within 0.2 s on the foundation's light "
     "default arm (thin rods), so forcelab gives the exoskeleton links an inertia of 0.3/0.2 "
     "kg m² about the CoM (`M11 = 0.92`, `M22 = 0.25` kg m² at the task centre), plausible "
     "for links with motors, gearboxes and the subject's arm. A sweep shows that lighter "
     "links diverge (0.2/0.12 kg m² at 5–9 s) and that `K2 T_s/M_ii` well below 2 is "
     "necessary but not sufficient. The scenario builder refuses `K2 T_s/M_ii ≥ 1` and `ω_n "
     "T_s ≥ 0.75`, the measured boundary.",
     "the-sampled-loop-at-25-hz"),
    ("Identifiable stiffness observer with a dither (improved variant)",
     "The published observer sees only motion that the human's own force produced, so force "
     "and motion are related by the robot's admittance rather than the human's stiffness, "
     "and `σ̂` drifts to 43–62 N/m against 250–400 N/m (75–89 % error). The improved variant "
     "adds a small known excitation the human does not cause, a ±0.015 rad joint dither at "
     "2.3/2.9 Hz (≈ 5 mm at the hand), and applies the same 2nd-order 1 Hz high-pass to `y` "
     "and `f`, leaving law (11) unchanged. `σ̂` then lies within 2–5 % of `K_h` over the "
     "last 5 s and follows the subject's bracing up and back down; the published observer is "
     "kept alongside.",
     "results-measured-seed-0-all-errors-from-true-signals"),
    ("DOB estimate routed into τ for convergent tracking (improved)",
     "As published, the tracking error is bounded but not convergent: its RMS is 0.04 rad "
     "over 10–20 s and rises to 0.055–0.06 rad over the last 10 s, because law (30) moves `C "
     "x2 + G` from `f̂`, which (27) uses, into `Y Ŵ_d`, which it does not, while law (29) "
     "learns almost nothing in a run. The improved variant also puts the DOB's learnt `Y(x1, "
     "x2, x2, 0) Ŵ_d` into `τ` and starts `Ŵ_d` at, and leaks it toward, the nominal model's "
     "base parameters, which brings the error to 0.008–0.009 rad over the last 10 s, 6–7× "
     "below the published variant. Starting `Ŵ` of law (29) at the nominal model instead is "
     "not an option at 25 Hz: it adds a per-sample velocity gain `K1 T_s = 0.98` and the "
     "loop diverges within 0.3 s.",
     "departures-from-the-paper-and-why"),
)
