"""satfmu.analysis."""
