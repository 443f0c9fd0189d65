"""Universal approximators shared by the adaptive controllers and soft sensors."""

from forcelab.approximators.fuzzy import APPENDIX_II_CENTRES, APPENDIX_II_SPREAD, FuzzyBasis
from forcelab.approximators.rbf import RBFBank, RBFNetwork, gaussian_basis

__all__ = ["RBFNetwork", "RBFBank", "gaussian_basis", "FuzzyBasis", "APPENDIX_II_CENTRES",
           "APPENDIX_II_SPREAD"]
