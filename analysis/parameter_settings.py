"""FMU-variable settings (``--set plant.base.mass=2100``, ``--params FILE``) for the linear analysis.

The co-simulation commands set such values on the FMUs. The analysis works on the parameter set
itself (its numpy model, the gain rule, the bound), so here each setting is expressed in the
parameter set: the numbers of the set that generate the FMUs' variables (as the FMU builders do,
:func:`satfmu.ssp.overrides.fmu_values`) are solved for, so that the variables given take their new
values and every other variable generated from the same numbers keeps its value. For most variables
that is one number of the set with a unit conversion (``plant.armA.dh[2].alpha`` is the row's alpha in
degrees); ``controller.gain.pos.kp_bar`` = wn^2 with kd_bar = 2 zeta wn kept moves both wn and zeta.
A setting that the set cannot express without changing another variable (one component of a unit
vector) is refused, naming the variables it would change. Variables not generated from the set (the
controller's method, the plant's integrator settings) are not part of the analysis: they are
returned as ignored, and the command says so.
"""
from __future__ import annotations

import copy
import difflib

import numpy as np

from satfmu.plant import ParameterError, load_parameters

from ..errors import AnalysisError

#: the change of a number of the set that finds the variables it generates: 1e-3 of its size, at least
#: 1e-3 (large enough that a second-order effect, the other components of a normalised direction, is
#: seen above the round-off)
_SCAN = 1e-3
#: relative step of the finite differences of the solve (the generated values are smooth functions of
#: the numbers: products, squares, degree-to-radian conversions, normalisations)
_PERTURB = 1e-6
#: a solve is accepted when every variable is within this relative distance of its target
_RTOL = 1e-12


def _mirror(path: tuple):
    """The other half of an off-diagonal inertia element (the set's tensors stay symmetric), or None."""
    if len(path) >= 3 and path[-3] == "inertia" and path[-2] != path[-1]:
        return path[:-2] + (path[-1], path[-2])
    return None


def _leaves(d, path=()):
    """Paths of the numbers of a parameter dict (an off-diagonal inertia element once, as its upper half)."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaves(v, path + (i,))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        m = _mirror(path)
        if m is None or path[-2] < path[-1]:
            yield path


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _put(d, path, value) -> None:
    for p in (path, _mirror(path)):
        if p is not None:
            _get(d, p[:-1])[p[-1]] = value


def _values(d: dict) -> dict | None:
    """The FMU variables a parameter dict generates, or None if it is not a valid set."""
    from satfmu.ssp.overrides import fmu_values

    try:
        return fmu_values(load_parameters(d))
    except (ParameterError, ValueError):
        return None


def _perturbed(d: dict, path, sign: float = 1.0) -> dict:
    x = float(_get(d, path))
    out = copy.deepcopy(d)
    _put(out, path, x + sign * _SCAN * max(abs(x), 1.0))
    return out


def _dependencies(d: dict, base: dict) -> dict[str, list]:
    """variable -> the paths of the numbers of ``d`` whose change moves it."""
    deps: dict[str, list] = {}
    for path in _leaves(d):
        moved = _values(_perturbed(d, path))
        if moved is None:
            moved = _values(_perturbed(d, path, -1.0))          # at a bound of its range: the other way
        if moved is None:
            continue
        for name, value in moved.items():
            if value != base.get(name):
                deps.setdefault(name, []).append(path)
    return deps


def _why_invalid(data: dict, unknowns: list, x: np.ndarray) -> str:
    """The parameter set's own message for the nearest attempt (a Newton step for an affine variable
    lands on the value given)."""
    trial = copy.deepcopy(data)
    for p, v in zip(unknowns, x):
        _put(trial, p, float(v))
    try:
        load_parameters(trial)
    except ParameterError as exc:
        return str(exc)
    return ""


def apply_settings(data: dict, settings: dict) -> tuple[dict, list[str]]:
    """The parameter dict ``data`` changed so that it generates the FMU variables ``settings``
    (``{"plant.base.mass": 2100, ...}``); returns (the new dict, the names ignored: not generated from
    the set). Raises :class:`AnalysisError` for a name no FMU has, a non-number, or a value the set
    cannot express."""
    data = copy.deepcopy(data)
    base = _values(data)
    if base is None:
        load_parameters(data)                                   # raises with the set's own message
    if not settings:
        return data, []
    deps = _dependencies(data, base)
    from satfmu.ssp.overrides import fmu_variable_names

    known = fmu_variable_names()
    targets, ignored = {}, []
    for name, value in settings.items():
        if name not in base:
            if name in known:
                ignored.append(name)
                continue
            near = difflib.get_close_matches(name, sorted(known), n=3, cutoff=0.6)
            hint = f"; did you mean {' or '.join(repr(n) for n in near)}?" if near else ""
            raise AnalysisError(f"{name}: no such variable of the plant or the controller FMU{hint}")
        if name not in deps:
            ignored.append(name)
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise AnalysisError(f"{name} = {value!r}: expected a number") from None
        targets[name] = float(value)
    if not targets:
        return data, ignored
    # the numbers to solve for, and every variable they generate (closed under both relations)
    unknowns = sorted({p for n in targets for p in deps[n]}, key=str)
    while True:
        held = sorted({n for n, ps in deps.items() if set(ps) & set(unknowns)})
        more = sorted({p for n in held for p in deps[n]} - set(unknowns), key=str)
        if not more:
            break
        unknowns += more
    goal = np.array([targets.get(n, base[n]) for n in held])
    scale = np.maximum(np.abs(goal), 1e-12)
    x = np.array([float(_get(data, p)) for p in unknowns])

    def residual(xv) -> np.ndarray | None:
        trial = copy.deepcopy(data)
        for p, v in zip(unknowns, xv):
            _put(trial, p, float(v))
        vals = _values(trial)
        return None if vals is None else (np.array([vals[n] for n in held]) - goal) / scale

    r = residual(x)
    tried = x
    for _ in range(20):
        if r is None or np.max(np.abs(r)) <= _RTOL:
            break
        jac = np.empty((len(held), len(unknowns)))
        for j in range(len(unknowns)):
            dx = _PERTURB * max(abs(x[j]), 1e-3)
            xp = x.copy()
            xp[j] += dx
            rp = residual(xp)
            jac[:, j] = 0.0 if rp is None else (rp - r) / dx
        tried = x + np.linalg.lstsq(jac, -r, rcond=None)[0]
        r_new = residual(tried)
        if r_new is None or np.max(np.abs(r_new)) >= np.max(np.abs(r)):
            r = r if r_new is None else r_new
            break
        x, r = tried, r_new
    if r is None or np.max(np.abs(r)) > 1e-9:
        given = ", ".join(f"{n} = {targets[n]:g}" for n in targets)
        off = [n for n, e in zip(held, np.abs(r)) if e > 1e-9 and n not in targets] if r is not None else []
        why = _why_invalid(data, unknowns, tried)
        if why and not off:
            raise AnalysisError(f"{given}: not a valid parameter set with this value ({why})")
        others = off or [n for n in held if n not in targets]
        raise AnalysisError(f"{given}: the parameter set cannot take this value"
                            + (f" without changing {', '.join(others)}" if others else "")
                            + f" (it is generated from {', '.join('.'.join(map(str, p)) for p in unknowns)}); "
                              f"give a parameter file (--params) with the set as you want it")
    for p, v in zip(unknowns, x):
        _put(data, p, float(v))
    return data, ignored


def analysis_parameters(params_file=None, settings=()) -> tuple:
    """The parameter set of ``satfmu analyze --params FILE --set ...``: a full parameter set from the
    file (else the reference set), then the file's settings and the ``--set`` items (they win) expressed
    in it. Returns (Parameters, the record for analysis.json: the settings as applied and the names the
    analysis does not use).

    Parameters
    ----------
    params_file : str or Path, optional
        The ``--params`` file, if any.
    settings : iterable of tuple, optional
        The ``--set`` (name, value) pairs.

    Returns
    -------
    tuple
        (Parameters, dict of the record).

    Raises
    ------
    ParameterFileError
        When the file or a ``--set`` item is bad.
    AnalysisError
        When a setting names no FMU variable, is not a number, or cannot be expressed in the set.
    ParameterError
        When the settings make the parameter set invalid.
    """
    from satfmu.plant.parameters import reference_dict
    from satfmu.ssp.overrides import parameter_values, read_parameter_source

    full, from_file = read_parameter_source(params_file) if params_file is not None else (None, {})
    values = {**from_file, **parameter_values(None, settings)}
    data, ignored = apply_settings(full if full is not None else reference_dict(), values)
    record = {"parameter_file": None if params_file is None else str(params_file),
              "parameters": {k: v for k, v in values.items() if k not in ignored}, "ignored_parameters": ignored}
    return load_parameters(data), record
