"""satfmu: FMI co-simulation of space-robot base stabilisation during target transposition."""
__version__ = "0.1.0"
