"""The controller's internal model of the combined system and its Newton-Euler feedforward.

Model uncertainty (``model.uncertainty`` = u, -1 < u < 1): the controller believes every
mass and every inertia tensor of the combined system to be (1 + u) times the
true one -- the base, the seven Arm-a links, the captured target, every Arm-b
cross and link, and the camera. Geometry (D-H rows, mounting poses, centres of
mass, the grasp) is exact. The scaling is deterministic: u > 0 overestimates the
inertial parameters by the fraction u (the paper's sweep), u < 0 underestimates them.

Because the Newton-Euler recursion is linear in the inertial parameters, the
feedforward computed with this model is exactly (1 + u) times the true
reaction wrench for the same motion: the feedforward's residual is u times the
reaction. (The reaction changes sign between the quintic's acceleration and
deceleration phases, so either sign of the error raises the peak base
error; the paper's sweep overestimates.)

Per-body model error (``model.<body>.mass_error``, ``model.<body>.inertia_error`` = e, e > -1;
:class:`ModelError`): on top of the common factor, the controller's mass of one body is
(1 + u)(1 + e_m) times the true one and its inertia tensor (about its own centre of mass)
(1 + u)(1 + e_J) times the true one. The bodies are the base, each Arm-a link, the target, and
the Arm-b cross, link and camera (one cross and one link body serve all five segments, as in the
parameter set). A tensor scaled by a positive factor stays a valid inertia (positive definite,
triangle inequality), and a mass changed with its centre of mass kept is a valid body, so every
draw of a Monte Carlo campaign is a physically possible model. All errors zero (the default) is
exactly the common scaling above.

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
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError
from ..plant.parameters import Parameters


class UncertaintyError(ParameterError):
    """model.uncertainty is not a finite number in (-1, 1)."""


def check_uncertainty(u) -> float:
    """The model uncertainty u as a float, checked: finite and in (-1, 1).

    Parameters
    ----------
    u : float
        The relative error of every mass and inertia.

    Returns
    -------
    float
        `u`.

    Raises
    ------
    UncertaintyError
        When `u` is not a finite number in (-1, 1).
    """
    if isinstance(u, bool) or not isinstance(u, (int, float)) or not math.isfinite(u):
        raise UncertaintyError(f"model.uncertainty = {u!r}: must be a finite number")
    if not -1.0 < u < 1.0:
        raise UncertaintyError(f"model.uncertainty = {u!r}: must be in (-1, 1) (the fraction by which the "
                               f"controller over- or underestimates every mass and inertia, e.g. 0.05 or -0.05)")
    return float(u)


def body_names(params: Parameters) -> tuple[str, ...]:
    """The bodies whose mass and inertia the internal model may get wrong, in a fixed order."""
    return (("base",) + tuple(f"armA.link[{i + 1}]" for i in range(len(params.arm_a.links)))
            + ("target", "armB.cross", "armB.link", "armB.camera"))


@dataclass(frozen=True)
class ModelError:
    """Relative errors of the internal model per body (names of :func:`body_names`; absent = 0).

    Parameters
    ----------
    mass : dict, optional
        Body name -> relative mass error (> -1).
    inertia : dict, optional
        Body name -> relative inertia error (> -1).
    """
    mass: dict = field(default_factory=dict)
    inertia: dict = field(default_factory=dict)

    def check(self, params: Parameters) -> None:
        names = set(body_names(params))
        for kind, errors in (("mass", self.mass), ("inertia", self.inertia)):
            for name, e in errors.items():
                if name not in names:
                    raise UncertaintyError(f"{kind} error of {name!r}: no such body (bodies: {', '.join(body_names(params))})")
                if isinstance(e, bool) or not isinstance(e, (int, float)) or not math.isfinite(e) or e <= -1.0:
                    raise UncertaintyError(f"model.{name}.{kind}_error = {e!r}: must be a finite relative error > -1 "
                                           f"(the internal model's {kind} is (1 + e) times the true one)")


def scaled_parameters(params: Parameters, factor: float, errors: ModelError | None = None) -> Parameters:
    """The parameter set with every mass and inertia multiplied by ``factor`` (> 0) and, per body, by
    (1 + its error) from ``errors``; geometry unchanged."""
    if not (math.isfinite(factor) and factor > 0.0):
        raise UncertaintyError(f"mass scale factor {factor!r}: must be finite and > 0")
    errors = errors or ModelError()
    errors.check(params)

    def scaled(name: str, b):
        fm = factor * (1.0 + errors.mass.get(name, 0.0))
        fj = factor * (1.0 + errors.inertia.get(name, 0.0))
        return dataclasses.replace(b, mass=b.mass * fm, inertia=b.inertia * fj)

    a, b = params.arm_a, params.arm_b
    return dataclasses.replace(
        params,
        base=scaled("base", params.base),
        arm_a=dataclasses.replace(a, links=tuple(scaled(f"armA.link[{i + 1}]", link) for i, link in enumerate(a.links))),
        arm_b=dataclasses.replace(b, cross=scaled("armB.cross", b.cross), link=scaled("armB.link", b.link),
                                  camera=scaled("armB.camera", b.camera)),
        target=scaled("target", params.target),
    )


class InternalModel:
    """The controller's (possibly perturbed) model on the C core, and the feedforward of Eq. 20.

    Parameters
    ----------
    params : Parameters
        The true parameter set.
    uncertainty : float, optional
        The relative error of every mass and inertia, in (-1, 1) (default 0).
    library : str or Path, optional
        The C core library.
    errors : ModelError, optional
        Per-body errors on top of `uncertainty`.

    Raises
    ------
    UncertaintyError
        When `uncertainty` or an error is out of range.
    """

    def __init__(self, params: Parameters, uncertainty: float = 0.0, library=None, errors: ModelError | None = None):
        from ..plant.cdynamics import CoreModel

        self.uncertainty = check_uncertainty(uncertainty)
        self.errors = errors or ModelError()
        self.params = scaled_parameters(params, 1.0 + self.uncertainty, self.errors)
        self.core = CoreModel(self.params, library)
        self._zero_acc = np.zeros(6)
        self._wrench = np.zeros(6)

    def feedforward(self, r, R, v, w, q, qd, qdd, accel=None) -> np.ndarray:
        """[F_ff; T_ff]: the arms' wrench on the base moving at (v, w) with acceleration accel = [a; alpha]
        (None: zero) (Eq. 20). A view, reused."""
        acc = self._zero_acc if accel is None else accel
        return self.core.reaction_wrench_at(r, R, v, w, q, qd, qdd, acc, out=self._wrench)
