"""The parameters of each run: a campaign resolved against a package (:func:`resolve`) and drawn per run
from the seed (:func:`draw_parameters`).

**Reproducibility**: run ``index`` draws each variable from its own stream,
``numpy.random.SeedSequence(seed, spawn_key=(index, h(name)))`` with h a 64-bit hash
(:func:`stream_key`; a ``same`` pattern: the pattern's name), so any run can be replayed alone
(``replay`` in execution.py, ``satfmu montecarlo --replay INDEX``) and adding a distribution to a
campaign leaves the other draws unchanged. Every index runs under every method with the same draws
(paired comparison).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from satfmu.ssp.cases import CONTROLLER

from .campaign import SEED_MAX, SENSOR_SEED, Campaign, CampaignError, Spec


@dataclass(frozen=True)
class Variable:
    """One FMU parameter the campaign sets.

    Parameters
    ----------
    name : str
        ``component.variable``.
    type : str
        Its SSP type: Real, Integer, Boolean or String.
    nominal : object
        Its value in the package.
    spec : Spec
        The fixed value or distribution of the campaign's key that matched it last.
    stream : str
        The name whose random stream draws it: its own, or the pattern of a ``same`` spec.
    """
    name: str              # component.variable
    type: str              # Real | Integer | Boolean | String (SSP types)
    nominal: Any           # the package's value
    spec: Spec
    stream: str            # the name whose stream draws it (the pattern for a `same` spec)


def parameter_catalogue(system) -> dict[str, tuple[str, Any]]:
    """Every settable parameter of the system: ``component.variable`` -> (SSP type, nominal value).

    Parameters
    ----------
    system : satfmu.ssp.SystemDescription
        A case of the package (its components' FMUs and parameter bindings).

    Returns
    -------
    dict
        ``component.variable`` -> (SSP type, the bound value or the FMU's start value), for every
        scalar parameter that is not a constant, in the FMUs' order.
    """
    from fmpy import read_model_description

    from satfmu.ssp.fmi import FMI_TO_SSP

    out = {}
    for comp in system.components:
        md = read_model_description(str(comp.path), validate=False)
        for v in md.modelVariables:
            if v.causality != "parameter" or v.variability == "constant" or v.dimensions:
                continue
            kind = FMI_TO_SSP.get(v.type, v.type)
            bound = comp.parameters.get(v.name)
            nominal = bound.value if bound is not None else _start(kind, v.start)
            out[f"{comp.name}.{v.name}"] = (kind, nominal)
    return out


def _start(kind: str, text):
    if text is None:
        return None
    if kind == "Real":
        return float(text)
    if kind in ("Integer", "Enumeration"):
        return int(text)
    if kind == "Boolean":
        return str(text).lower() in ("true", "1")
    return text


def _matcher(pattern: str):
    import re
    return re.compile("".join(".*" if ch == "*" else re.escape(ch) for ch in pattern) + r"\Z")


def resolve(campaign: Campaign, catalogue: dict) -> list[Variable]:
    """The variables the campaign sets, in catalogue order; a key matching nothing is an error.

    :data:`SENSOR_SEED` is drawn from 0 .. SEED_MAX for every run unless the campaign sets it.

    Parameters
    ----------
    campaign : Campaign
    catalogue : dict
        :func:`parameter_catalogue` of the package.

    Returns
    -------
    list of Variable

    Raises
    ------
    CampaignError
        For a key that matches no parameter (with the near names), one that sets the controller's
        method, and a spec the matched parameter's type does not take.
    """
    chosen: dict[str, tuple[str, Spec]] = {}
    for key, spec in campaign.parameters.items():
        rx = _matcher(key)
        names = [n for n in catalogue if rx.match(n)]
        if not names:
            import difflib
            close = difflib.get_close_matches(key.replace("*", ""), list(catalogue), n=4, cutoff=0.5)
            raise CampaignError(f"parameters[{key!r}] matches no parameter of the package"
                                + (f" (did you mean {', '.join(close)}?)" if close else ""))
        for n in names:
            if n == f"{CONTROLLER}.method":
                raise CampaignError(f"parameters[{key!r}] sets {n}: the controller is chosen by 'methods'")
            chosen[n] = (key, spec)
    if SENSOR_SEED in catalogue and SENSOR_SEED not in chosen:
        chosen[SENSOR_SEED] = (SENSOR_SEED, Spec("integers", {"low": 0, "high": SEED_MAX}))
    out = []
    for name, (kind, nominal) in catalogue.items():
        if name not in chosen:
            continue
        key, spec = chosen[name]
        where = f"parameters[{key!r}] for {name}"
        if spec.relative:
            if kind != "Real":
                raise CampaignError(f"{where}: 'relative' needs a Real parameter, {name} is {kind}")
            if spec.dist == "choice" or (spec.dist is None and not isinstance(spec.value, (int, float))):
                raise CampaignError(f"{where}: a relative value must be a number or a numeric distribution")
            if not isinstance(nominal, (int, float)) or not math.isfinite(nominal):
                raise CampaignError(f"{where}: 'relative' needs a nominal value; {name} has {nominal!r}")
        if kind == "Real":
            values = spec.args["values"] if spec.dist == "choice" else [spec.value] if spec.dist is None else []
            if any(isinstance(x, (bool, str)) for x in values):
                raise CampaignError(f"{where}: {name} is Real; {values!r} are not all numbers")
        if kind in ("Integer", "Enumeration") and not spec.integral:
            raise CampaignError(f"{where}: {name} is {kind}; give an integer, an integers distribution or a "
                                f"choice of integers")
        if kind == "Boolean" and not (spec.dist is None and isinstance(spec.value, bool) or spec.dist == "choice"):
            raise CampaignError(f"{where}: {name} is Boolean; give true/false or a choice")
        out.append(Variable(name, kind, nominal, spec, key if spec.same else name))
    return out


def stream_key(name: str) -> int:
    """A stable 64-bit number for a variable's (or a ``same`` pattern's) name.

    Parameters
    ----------
    name : str

    Returns
    -------
    int
        The first 8 bytes of its BLAKE2b digest, little-endian (the same on every machine and run).
    """
    return int.from_bytes(hashlib.blake2b(name.encode("utf-8"), digest_size=8).digest(), "little")


def draw_parameters(variables: Iterable[Variable], seed: int, index: int) -> dict:
    """The values of run ``index``: every variable from its own stream of (seed, index, name).

    Parameters
    ----------
    variables : iterable of Variable
        :func:`resolve`'s variables.
    seed : int
        The campaign seed.
    index : int
        The run.

    Returns
    -------
    dict
        ``component.variable`` -> value (a relative draw already multiplied by the nominal value).
    """
    values, cache = {}, {}
    for v in variables:
        if v.spec.dist is None:
            x = v.spec.value
        else:
            if v.stream not in cache:
                rng = np.random.Generator(np.random.PCG64(
                    np.random.SeedSequence(seed, spawn_key=(index, stream_key(v.stream)))))
                cache[v.stream] = v.spec.draw(rng)
            x = cache[v.stream]
        if v.spec.relative:
            x = float(v.nominal) * float(x)
        values[v.name] = x
    return values
