"""satfmu.controller."""
