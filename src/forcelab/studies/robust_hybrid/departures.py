"""Where this reproduction departs from the paper: one paragraph each, with the heading
of ``docs/robust-hybrid.md`` that explains it in full (shown on the report page)."""

DOC = "docs/robust-hybrid.md"

#: ``(title, paragraph, anchor of the heading in DOC)``
DEPARTURES = (
    ("OCR-garbled motion loop read as a target-dynamics residual",
     "The OCR lost most Greek letters and the printed labels of Eqs. (4.4)/(4.5) are swapped "
     "or garbled; forcelab uses the consistent reading of a velocity reference `v_mc = ẋ_cd "
     "+ z_m` whose filtered error `η_mc` is the target-dynamics residual. The printed signs "
     "of Remark 1's filter form (4.8) are inconsistent; we kept the one for which `η` is the "
     "filtered target-dynamics residual, which is what the proof of Proposition 1 c), d) "
     "needs. The filters are integrated exactly under a zero-order hold and their state "
     "derivatives are known analytically, so `v̇_mc` needs no acceleration.",
     "1-our-reading-of-iiiiv-eqs-31421"),
    ("Estimated stiffness in Remark 2 and the computable η̂",
     "Substituting Remark 2 makes every force-loop signal affine in `1/k_e`, and the "
     "controller uses the estimated `K̂_e = θ₀,1/θ₀,2 = 800 N/m` (the true wall is 1000 "
     "N/m), which cancels against the `1/K̂_e` of θ₀. The paper's proof builds `η` with the "
     "true `k_e`, which the controller cannot know; forcelab uses the only computable `η̂ = "
     "ẋ − v(θ₀)`, which differs on the force axes by `(1/k_e − 1/k̂_e)R v_c1`, about 1–2e-4 "
     "m/s here, and says so in the docstring.",
     "1-our-reading-of-iiiiv-eqs-31421"),
    ("Base-frame law keeps the rotating-frame terms",
     "The OCR'd Eq. (4.15) (`R R̈ᵀx − 2ṘṘᵀẋ − R̈Rᵀv`, `R̈ η_c`) is garbled; with `η = Rη_c` "
     "forcelab uses `u = R u_c − R R̈ᵀ x − 2 R Ṙᵀ ẋ − Ṙ η_c`, for which `ẍ − u = η̇ + λη` "
     "holds exactly. These terms matter: on a time-varying compliance frame (a circular "
     "wall), keeping the same `R(t)` but setting `Ṙ = R̈ = 0` grows the motion error from 4 "
     "mm to 0.15 m and contact is lost.",
     "1-our-reading-of-iiiiv-eqs-31421"),
    ("Desired signals come from the base-frame Reference",
     "The paper states `x_cd, F_cd` and their derivatives in the compliance frame. To keep "
     "the project's controller contract, forcelab takes every desired signal from the "
     "simulator's base-frame `Reference` (`x, xd, xdd, f, fd, fdd`), which `HybridTask` "
     "fills by inverting Eq. (3.1), and the controller converts them back with its own "
     "frame's `R, Ṙ, R̈`. The round trip is bit-exact for `R = I` and exact to rounding "
     "otherwise, and a `Reference` missing one of the six fields is a `ValueError`.",
     "1-our-reading-of-iiiiv-eqs-31421"),
    ("Ultimate bounds treated as claims, not recomputed",
     "The ultimate-bound constants `b1, b2, b3` of Eqs. (4.22)–(4.30) are too garbled to "
     "decode reliably, and the paper does not give the ε behind its 0.028 m / 0.56 N. "
     "forcelab therefore treats 0.028 m and 0.56 N as claims to check on the true signals "
     "rather than numbers to recompute. The sat law meets them for the paper's parameters "
     "(5.1 mm and 0.126 N after the transient), but the force residual grows with `θ̃_i/K_i` "
     "and with ε, so a parameter set inside K, (2.0 kg, 0.6 kg, 700 N/m), exceeds the force "
     "bound with 0.641 N.",
     "1-our-reading-of-iiiiv-eqs-31421"),
    ("Robust gain K and boundary layer ε chosen",
     "The paper gives neither the robust gain `K` nor the ε of its sat law; forcelab uses `K "
     "= diag(1.2, 0.001, 1.2, 0.001)` (a 20–300 % margin over the paper's `|θ̃|`) and `ε = "
     "0.05` at 1 kHz. Inside the boundary layer `sat` is a high-gain loop that must stay "
     "below about 2/dt in sampled time: ε = 0.02 and 0.03 chatter on the light parameter "
     "sets (m2 ≤ 0.6 kg), and 0.05 is the smallest tested value that keeps the sat law "
     "chatter-free over all tested sets, at the price of the 0.64 N corner case. With K = "
     "1.5/0.0015 instead, ε = 0.05 already chatters for (2.0, 0.3, 600) at 1 kHz, which is "
     "why K has only a 20 % margin on the masses.",
     "4-choosing-ε-and-the-control-rate-measured-trade-off"),
    ("Sign law at 5 kHz; its residual scales with dt",
     "The paper gives no control rate and claims that the sign law's errors converge to "
     "zero. In sampled time they converge only to a residual roughly proportional to the "
     "control period (3.3 mm / 0.068 N at 1 kHz, 0.7 mm / 0.020 N at 5 kHz), and at 1 kHz "
     "the sign law is not well under the sat law in motion (3.3 vs 5.1 mm). forcelab "
     "therefore runs the sign scenario at 5 kHz (the sat scenarios at 1 kHz) and keeps the 1 "
     "kHz sign row in the reproduce table.",
     "3-results-true-tip-position-and-contact-force-compliance-frame"),
)
