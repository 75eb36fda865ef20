"""satfmu.fmu_src."""
