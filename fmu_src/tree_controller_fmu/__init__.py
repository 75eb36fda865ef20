"""The tree controller FMU: the FF+PD base controller of any URDF robot (issue 16; docs/urdf-plant.md)."""
