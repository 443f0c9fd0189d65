"""Controller synthesis (LMIs with cvxpy) and independent verification."""

from forcelab.synthesis.hinf_norm import hinf_norm, hinf_norm_below
from forcelab.synthesis.nonfragile_hinf import (ZHOU_PRINTED_GAINS, DiskRegion, DOFGains,
                                                DOFSynthesis, GainPerturbation, PlantMatrices,
                                                SynthesisError, Verification, closed_loop,
                                                nonfragile_hinf_dof, verify_dof,
                                                zhou_augmented_plant, zhou_paper_plant)

__all__ = ["hinf_norm", "hinf_norm_below", "ZHOU_PRINTED_GAINS", "DiskRegion", "DOFGains",
           "DOFSynthesis", "GainPerturbation", "PlantMatrices", "SynthesisError", "Verification",
           "closed_loop", "nonfragile_hinf_dof", "verify_dof", "zhou_augmented_plant",
           "zhou_paper_plant"]
