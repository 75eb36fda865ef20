"""The native BaseControllerC FMUs: the controller numerics in C (fmu_src/core/satctl.c) on the generic FMI layer."""
