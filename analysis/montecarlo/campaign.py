"""What a Monte Carlo campaign is: its schema, :class:`Spec`, :class:`Campaign`, :data:`DEFAULT_CAMPAIGN`
and loading a campaign file (JSON or TOML; the format for users: docs/campaign.md).

**Campaign** (a JSON or TOML file and/or command-line options): ``runs``, ``seed``, ``methods``,
``stop``, ``step``, ``master``, ``fmi``, ``controller`` (``c`` the native controller FMU, ``python``
the pythonfmu one) and a ``parameters`` table from FMU parameter names (``component.variable``;
``*`` matches any characters, e.g. ``controller.model.*_error*`` or ``plant.dist.F0[*]``) to a fixed
value or a distribution::

    {"dist": "normal", "mean": 0.0, "std": 0.05}      {"dist": "uniform", "low": -1e-5, "high": 1e-5}
    {"dist": "loguniform", "low": 1e-6, "high": 1e-4}  {"dist": "integers", "low": 0, "high": 2}  (inclusive)
    {"dist": "choice", "values": [0, 1, 2]}

with two options: ``"relative": true`` multiplies the parameter's nominal value (the package's
parameter set) by the draw, ``"same": true`` gives every variable the pattern matches one common
draw (default: each its own). When several keys match one variable the last one wins.
Everything a run changes is a parameter of an FMU: the controller FMU's per-body model error
(``model.<body>.mass_error``, ``inertia_error``), its sensor noise, bias, delay and noise seed
(``sensor.*``; controller/sensor.py), the plant FMU's disturbance profile d0 + d1 sin(2 pi t / T)
(``dist.F0/F1/T0/T1[i]``, ``dist.period``). ``controller.sensor.seed`` is drawn for every run
unless the campaign sets it (draws.py).

This module knows nothing of packages, files of results or Dask: a campaign is checked here
against its own schema only; draws.py resolves it against a package.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from satfmu.plant.parameters import read_data_file
from satfmu.ssp.cases import CONTROLLER, CONTROLLERS, DEFAULT_CONTROLLER, METHODS

from ...errors import ParameterError

#: distributions: name -> (required arguments, optional arguments with defaults)
DISTRIBUTIONS = {
    "normal": (("std",), {"mean": 0.0}),
    "uniform": (("low", "high"), {}),
    "loguniform": (("low", "high"), {}),
    "integers": (("low", "high"), {}),
    "choice": (("values",), {}),
}
_OPTIONS = ("dist", "relative", "same")
#: the parameter that seeds the controller's measurement noise, drawn per run unless set
SENSOR_SEED = f"{CONTROLLER}.sensor.seed"
SEED_MAX = 2**31 - 1
#: the most runs a campaign may ask for (a typo of 10**9 runs would queue for ever)
RUNS_MAX = 10**7
#: bounds of an integers distribution and of the campaign seed: what numpy draws with (int64)
INT_MAX = 2**63 - 1

#: the default campaign: every per-body model error, sensor noise, bias and delay, and the disturbance
#: drawn around the reference mission. The magnitudes are illustrative assumptions of this tool (the
#: paper gives none): 5 % (1 sigma) per mass and inertia, noise of 20 um / 20 urad per sample and
#: 2 um/s / 2 urad/s on the rates, biases up to 10 um / 10 urad, 0-2 control periods of delay, the
#: reference disturbance's constant and periodic parts each scaled by 0-2 and its period 20-80 s.
DEFAULT_CAMPAIGN: dict = {
    "runs": 100,
    "seed": 0,
    "methods": ["ffpd", "pd", "backstepping"],
    "stop": None,
    "step": None,
    "master": "jacobi",
    "fmi": 2,
    "controller": DEFAULT_CONTROLLER,
    "parameters": {
        "controller.model.*_error*": {"dist": "normal", "mean": 0.0, "std": 0.05},
        "controller.sensor.r_std[*]": 2e-5,
        "controller.sensor.euler_std[*]": 2e-5,
        "controller.sensor.v_std[*]": 2e-6,
        "controller.sensor.w_std[*]": 2e-6,
        "controller.sensor.r_bias[*]": {"dist": "uniform", "low": -1e-5, "high": 1e-5},
        "controller.sensor.euler_bias[*]": {"dist": "uniform", "low": -1e-5, "high": 1e-5},
        "controller.sensor.delay": {"dist": "integers", "low": 0, "high": 2},
        "plant.dist.F0[*]": {"dist": "uniform", "low": 0.0, "high": 2.0, "relative": True},
        "plant.dist.T0[*]": {"dist": "uniform", "low": 0.0, "high": 2.0, "relative": True},
        "plant.dist.F1[*]": {"dist": "uniform", "low": 0.0, "high": 2.0, "relative": True},
        "plant.dist.T1[*]": {"dist": "uniform", "low": 0.0, "high": 2.0, "relative": True},
        "plant.dist.period": {"dist": "uniform", "low": 20.0, "high": 80.0},
    },
}


class CampaignError(ParameterError):
    """A campaign description is invalid; the message names the key and the value."""


def _number(x, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not _finite_number(x):
        raise CampaignError(f"{where} = {short_repr(x)}: expected a finite number")
    return float(x)


def _finite_number(x: int | float) -> bool:
    try:
        return math.isfinite(x)
    except OverflowError:   # an integer beyond the float range
        return False


def short_repr(x, limit: int = 60) -> str:
    """``repr(x)`` of at most ``limit`` characters, for error messages (an integer of 400 digits stays readable).

    Parameters
    ----------
    x : object
        The value a message quotes.
    limit : int
        The most characters of ``repr(x)`` kept; a longer one ends in " ...".

    Returns
    -------
    str
        The text, or a description of an integer beyond +-2**63.
    """
    if isinstance(x, int) and not isinstance(x, bool) and not -INT_MAX <= x <= INT_MAX:
        return "an integer beyond +-2**63" if _finite_number(x) else "an integer beyond the float range"
    text = repr(x)
    return text if len(text) <= limit else text[:limit] + " ..."


def _whole(x, lo: int, hi: int) -> bool:
    return not isinstance(x, bool) and isinstance(x, int) and lo <= x <= hi


@dataclass(frozen=True)
class Spec:
    """A fixed value or a distribution for the variables one ``parameters`` key matches.

    Parameters
    ----------
    dist : str or None
        A name of :data:`DISTRIBUTIONS`, or None for a fixed value.
    args : dict
        The distribution's arguments (its optional ones filled in with their defaults).
    value : object
        The fixed value (``dist`` None).
    relative : bool
        The draw multiplies the parameter's nominal value.
    same : bool
        Every variable the key matches takes one common draw.
    """
    dist: str | None                 # None: fixed value
    args: dict = field(default_factory=dict)
    value: Any = None                # the fixed value
    relative: bool = False
    same: bool = False

    @classmethod
    def parse(cls, raw, where: str) -> "Spec":
        """The spec of one ``parameters`` entry of a campaign file.

        Parameters
        ----------
        raw : object
            The entry: a number, a boolean, a string, or a table with ``"dist"``.
        where : str
            Where the entry is, for the messages (``"c.json: parameters['plant.dist.period']"``).

        Returns
        -------
        Spec

        Raises
        ------
        CampaignError
            For an unknown distribution, a missing, unknown or invalid argument or option.
        """
        if not isinstance(raw, dict):
            if isinstance(raw, (bool, str)) or (isinstance(raw, (int, float)) and _finite_number(raw)):
                return cls(None, value=raw)
            raise CampaignError(f"{where} = {short_repr(raw)}: expected a number, a boolean or a distribution "
                                f"{{\"dist\": ...}}")
        dist = raw.get("dist")
        if not isinstance(dist, str) or dist not in DISTRIBUTIONS:
            raise CampaignError(f"{where}: \"dist\" = {short_repr(dist)}: choose one of {', '.join(DISTRIBUTIONS)}")
        required, optional = DISTRIBUTIONS[dist]
        unknown = sorted(set(raw) - set(required) - set(optional) - set(_OPTIONS))
        if unknown:
            raise CampaignError(f"{where}: unknown key(s) {unknown} for a {dist} distribution "
                                f"(it takes {', '.join(required + tuple(optional))}, and relative, same)")
        missing = [k for k in required if k not in raw]
        if missing:
            raise CampaignError(f"{where}: a {dist} distribution needs {', '.join(missing)}")
        args = {**optional, **{k: raw[k] for k in raw if k not in _OPTIONS}}
        for flag in ("relative", "same"):
            if not isinstance(raw.get(flag, False), bool):
                raise CampaignError(f"{where}: \"{flag}\" = {raw[flag]!r}: expected true or false")
        if dist == "choice":
            values = args["values"]
            if not isinstance(values, list) or not values:
                raise CampaignError(f"{where}: \"values\" = {values!r}: expected a non-empty list")
            for v in values:
                if isinstance(v, dict):
                    raise CampaignError(f"{where}.values: {v!r}: a choice is among fixed values, not distributions")
                Spec.parse(v, f"{where}.values")
        elif dist == "integers":
            lo, hi = args["low"], args["high"]
            if not (_whole(lo, -INT_MAX, INT_MAX) and _whole(hi, -INT_MAX, INT_MAX)) or lo > hi:
                raise CampaignError(f"{where}: integers low = {short_repr(lo)}, high = {short_repr(hi)}: "
                                    f"expected integers within +-2**63 with low <= high (both included)")
        else:
            for k in args:
                args[k] = _number(args[k], f"{where}.{k}")
            if dist == "normal" and args["std"] < 0:
                raise CampaignError(f"{where}.std = {args['std']!r}: must be >= 0")
            if dist in ("uniform", "loguniform") and not args["low"] < args["high"]:
                raise CampaignError(f"{where}: low = {args['low']!r} must be < high = {args['high']!r}")
            if dist == "loguniform" and args["low"] <= 0:
                raise CampaignError(f"{where}.low = {args['low']!r}: a loguniform range must be > 0")
        return cls(dist, args, None, bool(raw.get("relative", False)), bool(raw.get("same", False)))

    def draw(self, rng: np.random.Generator):
        """One value of the distribution (not for a fixed value).

        Parameters
        ----------
        rng : numpy.random.Generator
            The stream to draw from (draws.py gives every variable its own).

        Returns
        -------
        float, int or object
            A float (normal, uniform, loguniform), an int (integers) or one of the choice's values.
        """
        a = self.args
        if self.dist == "normal":
            return float(a["mean"] + a["std"] * rng.standard_normal())
        if self.dist == "uniform":
            return float(rng.uniform(a["low"], a["high"]))
        if self.dist == "loguniform":
            return float(math.exp(rng.uniform(math.log(a["low"]), math.log(a["high"]))))
        if self.dist == "integers":
            return int(rng.integers(a["low"], a["high"], endpoint=True))
        return a["values"][int(rng.integers(len(a["values"])))]

    @property
    def integral(self) -> bool:
        """Whether every value the spec gives is an integer (what an Integer parameter takes)."""
        if self.dist is None:
            return isinstance(self.value, int) and not isinstance(self.value, bool)
        if self.dist == "integers":
            return True
        if self.dist == "choice":
            return all(isinstance(v, int) and not isinstance(v, bool) for v in self.args["values"])
        return False

    def describe(self) -> str:
        """The spec in words for summary.md and campaign.json, e.g. ``uniform(0, 2) x nominal``."""
        if self.dist is None:
            text = repr(self.value)
        elif self.dist == "normal":
            text = f"normal(mean {self.args['mean']:g}, std {self.args['std']:g})"
        elif self.dist == "choice":
            text = f"choice({', '.join(map(repr, self.args['values']))})"
        elif self.dist == "integers":
            text = f"integers({self.args['low']}..{self.args['high']})"
        else:
            text = f"{self.dist}({self.args['low']:g}, {self.args['high']:g})"
        return text + (" x nominal" if self.relative else "") + (", one draw for all" if self.same else "")

    def to_json(self):
        """The spec as a campaign file writes it: the fixed value, or its table with ``"dist"``."""
        if self.dist is None:
            return self.value
        out = {"dist": self.dist, **self.args}
        if self.relative:
            out["relative"] = True
        if self.same:
            out["same"] = True
        return out


_CAMPAIGN_KEYS = ("runs", "seed", "methods", "stop", "step", "master", "fmi", "controller", "parameters")


def _default_specs() -> dict:
    return {k: Spec.parse(v, f"the built-in campaign: parameters[{k!r}]") for k, v in DEFAULT_CAMPAIGN["parameters"].items()}


@dataclass
class Campaign:
    """A campaign; the defaults are :data:`DEFAULT_CAMPAIGN`'s (``Campaign()`` is ``Campaign.from_dict({})``).

    Parameters
    ----------
    runs : int
        The number of draws; each runs under every method.
    seed : int
        The campaign seed every draw derives from.
    methods : tuple of str
        The controllers (names of ``satfmu.ssp.cases.METHODS``).
    stop, step : float or None
        Stop time and communication step in s (None: the package's).
    master : str
        ``jacobi`` or ``gauss-seidel``.
    fmi : int
        2 or 3: the FMUs' FMI version.
    controller : str
        ``c`` (the native controller FMU) or ``python`` (the pythonfmu one).
    parameters : dict
        Pattern (``component.variable``, ``*`` any characters) -> :class:`Spec`.
    """
    runs: int = DEFAULT_CAMPAIGN["runs"]
    seed: int = DEFAULT_CAMPAIGN["seed"]
    methods: tuple = tuple(DEFAULT_CAMPAIGN["methods"])
    stop: float | None = DEFAULT_CAMPAIGN["stop"]
    step: float | None = DEFAULT_CAMPAIGN["step"]
    master: str = DEFAULT_CAMPAIGN["master"]
    fmi: int = DEFAULT_CAMPAIGN["fmi"]
    controller: str = DEFAULT_CAMPAIGN["controller"]
    parameters: dict = field(default_factory=_default_specs)     # key (pattern) -> Spec

    @classmethod
    def from_dict(cls, d: dict, where: str = "campaign") -> "Campaign":
        """A campaign from its table; missing keys take :data:`DEFAULT_CAMPAIGN`'s values.

        Parameters
        ----------
        d : dict
            The table (a campaign file's content).
        where : str
            What the table is, for the messages (a file name).

        Returns
        -------
        Campaign
            The table's campaign, completed with the defaults.

        Raises
        ------
        CampaignError
            For an unknown key or an invalid value; the message names both.
        """
        if not isinstance(d, dict):
            raise CampaignError(f"{where}: expected a table of {', '.join(_CAMPAIGN_KEYS)}")
        unknown = sorted(set(d) - set(_CAMPAIGN_KEYS))
        if unknown:
            raise CampaignError(f"{where}: unknown key(s) {unknown}; a campaign has {', '.join(_CAMPAIGN_KEYS)}")
        full = {**DEFAULT_CAMPAIGN, **d}
        runs, seed = full["runs"], full["seed"]
        if not _whole(runs, 1, RUNS_MAX):
            raise CampaignError(f"{where}: runs = {short_repr(runs)}: expected a whole number >= 1 "
                                f"(at most {RUNS_MAX:.0e})")
        if not _whole(seed, 0, INT_MAX):
            raise CampaignError(f"{where}: seed = {short_repr(seed)}: expected a whole number >= 0 (below 2**63)")
        methods = full["methods"]
        if isinstance(methods, str):
            methods = [methods]
        if not isinstance(methods, (list, tuple)) or not methods \
                or any(not isinstance(m, str) or m not in METHODS for m in methods) or len(set(methods)) != len(methods):
            raise CampaignError(f"{where}: methods = {short_repr(methods)}: expected distinct names from "
                                f"{', '.join(METHODS)}")
        for key in ("stop", "step"):
            if full[key] is not None and not _number(full[key], f"{where}: {key}") > 0:
                raise CampaignError(f"{where}: {key} = {full[key]!r}: must be > 0")
        if full["master"] not in ("jacobi", "gauss-seidel"):
            raise CampaignError(f"{where}: master = {short_repr(full['master'])}: choose jacobi or gauss-seidel")
        if isinstance(full["fmi"], bool) or full["fmi"] not in (2, 3):
            raise CampaignError(f"{where}: fmi = {short_repr(full['fmi'])}: choose 2 or 3")
        if full["controller"] not in CONTROLLERS:
            raise CampaignError(f"{where}: controller = {short_repr(full['controller'])}: choose "
                                f"{' or '.join(CONTROLLERS)}")
        table = full["parameters"]
        if not isinstance(table, dict):
            raise CampaignError(f"{where}: parameters: expected a table of parameter name -> value or distribution")
        specs = {}
        for key, raw in table.items():
            if not isinstance(key, str) or "." not in key:
                raise CampaignError(f"{where}: parameters key {key!r}: expected 'component.variable' "
                                    f"(e.g. controller.sensor.delay)")
            specs[key] = Spec.parse(raw, f"{where}: parameters[{key!r}]")
        return cls(int(runs), int(seed), tuple(methods), None if full["stop"] is None else float(full["stop"]),
                   None if full["step"] is None else float(full["step"]), full["master"], int(full["fmi"]),
                   full["controller"], specs)

    @classmethod
    def from_file(cls, path: str | Path) -> "Campaign":
        """A campaign file: TOML when its name ends in ``.toml``, JSON otherwise.

        Parameters
        ----------
        path : str or Path
            The campaign file.

        Returns
        -------
        Campaign
            The file's campaign (:meth:`from_dict` of its table).

        Raises
        ------
        CampaignError
            ``<file>: <problem>`` for a file that cannot be read, is not valid JSON or TOML, or
            describes an invalid campaign.
        """
        return cls.from_dict(read_data_file(path, "campaign file", CampaignError), str(path))

    def to_dict(self) -> dict:
        """The campaign as a table :meth:`from_dict` reads back (campaign.json, summary.json)."""
        return {"runs": self.runs, "seed": self.seed, "methods": list(self.methods), "stop": self.stop,
                "step": self.step, "master": self.master, "fmi": self.fmi, "controller": self.controller,
                "parameters": {k: s.to_json() for k, s in self.parameters.items()}}

    def identity(self) -> dict:
        """What makes two campaigns the same (the number of runs may grow)."""
        d = self.to_dict()
        del d["runs"]
        return d
