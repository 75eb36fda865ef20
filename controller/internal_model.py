"""The controller's internal model of the combined system and its Newton-Euler feedforward.

Model uncertainty (``model.uncertainty`` = u >= 0): the controller believes every
mass and every inertia tensor of the combined system to be (1 + u) times the
true one -- the base, the seven Arm-a links, the captured target, every Arm-b
cross and link, and the camera. Geometry (D-H rows, mounting poses, centres of
mass, the grasp) is exact. The scaling is deterministic and its sign fixed: the
controller overestimates the inertial parameters by the fraction u.

Because the Newton-Euler recursion is linear in the inertial parameters, the
feedforward computed with this model is exactly (1 + u) times the true
reaction wrench for the same motion: the feedforward's residual is u times the
reaction. (The reaction changes sign between the quintic's acceleration and
deceleration phases, so either sign of the error would raise the peak base
error; the overestimate is the convention here.)

The feedforward (paper Eq. 20) is the wrench both arms exert on the base, the
moment about the base CoM, inertial axes, from the C core's Newton-Euler
recursion (``plant/cdynamics.py``) on the planned joint motion and the measured
base pose and twist. The base acceleration is not measured; the desired one
(zero: the base is to be held still) is used. Feeding back an estimated base
acceleration would put the arms' inertia -- up to nine times the base's own --
into a loop closed with a step of delay.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..plant.parameters import Body, Parameters


class UncertaintyError(ValueError):
    """model.uncertainty is not a finite number in [0, 1)."""


def check_uncertainty(u) -> float:
    if isinstance(u, bool) or not isinstance(u, (int, float)) or not math.isfinite(u):
        raise UncertaintyError(f"model.uncertainty = {u!r}: must be a finite number")
    if u < 0.0:
        raise UncertaintyError(f"model.uncertainty = {u!r}: must be >= 0 (the fraction by which the controller "
                               f"overestimates every mass and inertia, e.g. 0.05)")
    if u >= 1.0:
        raise UncertaintyError(f"model.uncertainty = {u!r}: must be < 1 (a fraction, e.g. 0.05 for 5 %)")
    return float(u)


def scaled_parameters(params: Parameters, factor: float) -> Parameters:
    """The parameter set with every mass and inertia multiplied by ``factor`` (> 0), geometry unchanged."""
    if not (math.isfinite(factor) and factor > 0.0):
        raise UncertaintyError(f"mass scale factor {factor!r}: must be finite and > 0")

    def body(b: Body) -> Body:
        return dataclasses.replace(b, mass=b.mass * factor, inertia=b.inertia * factor)

    a, b, t, base = params.arm_a, params.arm_b, params.target, params.base
    return dataclasses.replace(
        params,
        base=dataclasses.replace(base, mass=base.mass * factor, inertia=base.inertia * factor),
        arm_a=dataclasses.replace(a, links=tuple(body(link) for link in a.links)),
        arm_b=dataclasses.replace(b, cross=body(b.cross), link=body(b.link), camera=body(b.camera)),
        target=dataclasses.replace(t, mass=t.mass * factor, inertia=t.inertia * factor),
    )


class InternalModel:
    """The controller's (possibly perturbed) model on the C core, and the feedforward of Eq. 20."""

    def __init__(self, params: Parameters, uncertainty: float = 0.0, library=None):
        from ..plant.cdynamics import CoreModel

        self.uncertainty = check_uncertainty(uncertainty)
        self.params = scaled_parameters(params, 1.0 + self.uncertainty)
        self.core = CoreModel(self.params, library)
        self._zero_acc = np.zeros(6)
        self._wrench = np.zeros(6)

    def feedforward(self, r, R, v, w, q, qd, qdd) -> np.ndarray:
        """[F_ff; T_ff]: the arms' wrench on the base at zero base acceleration (Eq. 20). A view, reused."""
        return self.core.reaction_wrench_at(r, R, v, w, q, qd, qdd, self._zero_acc, out=self._wrench)
