"""Universal approximators shared by the adaptive controllers and soft sensors."""

from forcelab.approximators.fuzzy import APPENDIX_II_CENTRES, APPENDIX_II_SPREAD, FuzzyBasis
from forcelab.approximators.rbf import RBFNetwork, gaussian_basis

__all__ = ["RBFNetwork", "gaussian_basis", "FuzzyBasis", "APPENDIX_II_CENTRES",
           "APPENDIX_II_SPREAD"]
