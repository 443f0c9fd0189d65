"""Controller synthesis (LMIs with cvxpy) and independent verification; paper-free (Paper B's
plant, perturbation set and printed gains are in :mod:`forcelab.studies.zhou.problem`)."""

from forcelab.synthesis.hinf_norm import hinf_norm, hinf_norm_below
from forcelab.synthesis.nonfragile_hinf import (DiskRegion, DOFGains, DOFSynthesis,
                                                GainPerturbation, PlantMatrices, SynthesisError,
                                                Verification, closed_loop, nonfragile_hinf_dof,
                                                verify_dof)

__all__ = ["hinf_norm", "hinf_norm_below", "DiskRegion", "DOFGains", "DOFSynthesis",
           "GainPerturbation", "PlantMatrices", "SynthesisError", "Verification", "closed_loop",
           "nonfragile_hinf_dof", "verify_dof"]
