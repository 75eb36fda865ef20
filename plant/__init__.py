"""satfmu.plant: the combined-system model in Python.

Parameter set (the single source of truth for every number), kinematic tree,
kinematics and an independent numpy Newton-Euler reference.
"""
from .parameters import ParameterError, Parameters, load_parameters
from .model import CombinedSystem, build_model

__all__ = ["ParameterError", "Parameters", "load_parameters", "CombinedSystem", "build_model"]
