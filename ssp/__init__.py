"""satfmu.ssp."""
