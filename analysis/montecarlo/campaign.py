"""Monte Carlo campaigns of the transposition co-simulation on Dask: ``satfmu montecarlo``.

The paper checks robustness on a few deterministic model-uncertainty levels only; random
measurement noise and disturbances are its future work. A campaign runs the SSP package many
times with parameters drawn at random, under one or more controllers, and reports statistics.

**Campaign** (:class:`Campaign`; a JSON or TOML file and/or command-line options): ``runs``,
``seed``, ``methods``, ``stop``, ``step``, ``master``, ``fmi``, ``controller`` (``c`` the native controller
FMU, ``python`` the pythonfmu one) and a ``parameters`` table from FMU
parameter names (``component.variable``; ``*`` matches any characters, e.g.
``controller.model.*_error*`` or ``plant.dist.F0[*]``) to a fixed value or a distribution::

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
unless the campaign sets it.

**Reproducibility**: run ``index`` draws each variable from its own stream,
``numpy.random.SeedSequence(seed, spawn_key=(index, h(name)))`` with h a 64-bit hash (a ``same`` pattern: the
pattern's name), so any run can be replayed alone (:func:`replay`, ``--replay INDEX``) and adding
a distribution to a campaign leaves the other draws unchanged. Every index runs under every
method with the same draws (paired comparison).

**Execution** on ``dask.distributed``: a LocalCluster with one single-threaded worker process per
core by default (``--workers N``), or an existing cluster (``--scheduler ADDRESS``). The .ssp is
sent to the workers once (scattered bytes, checked by SHA-256), so workers need satfmu installed but
not the build folder. Each worker process unpacks the package once and keeps one
:class:`satfmu.ssp.Master` (FMU instances reused with reset across runs: creating thousands of
instances in one process is a known failure mode of fmpy). ``--workers 0`` runs in this process
without Dask. A run that fails (an FMU error, a rejected parameter, a worker that dies) is a row
with ``status = failed``, its error text and its parameters; the campaign goes on.

**Output** (``--out DIR``, default build/montecarlo): ``campaign.json`` (the resolved campaign and
the package's SHA-256), ``runs.csv`` streamed one row per run as results arrive (index, method,
seed, status, error, every drawn value, the flattened metrics of ``satfmu run``, and last the
wall time and the worker, the only columns that are not reproducible), then ``summary.json``,
``summary.md`` and ``figures/`` (analysis/montecarlo_report.py). Running the same command again
resumes: finished runs (ok or failed) are skipped, a campaign with more runs extends the file; a
different campaign or package in the same folder is refused (``--fresh`` starts over).
"""
from __future__ import annotations

import argparse
import atexit
import copy
import csv
import hashlib
import io
import json
import math
import os
import shutil
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from satfmu.plant.parameters import check_tree, parse_json, read_text_file
from satfmu.ssp.cases import CONTROLLER, CONTROLLERS, DEFAULT_CONTROLLER, METHODS

from ..errors import ParameterError

# --------------------------------------------------------------------------
# the campaign
# --------------------------------------------------------------------------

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
        raise CampaignError(f"{where} = {_short(x)}: expected a finite number")
    return float(x)


def _finite_number(x: int | float) -> bool:
    try:
        return math.isfinite(x)
    except OverflowError:   # an integer beyond the float range
        return False


def _short(x, limit: int = 60) -> str:
    """``repr(x)`` of at most ``limit`` characters (an integer of 400 digits stays readable)."""
    if isinstance(x, int) and not isinstance(x, bool) and not -INT_MAX <= x <= INT_MAX:
        return "an integer beyond +-2**63" if _finite_number(x) else "an integer beyond the float range"
    text = repr(x)
    return text if len(text) <= limit else text[:limit] + " ..."


def _whole(x, lo: int, hi: int) -> bool:
    return not isinstance(x, bool) and isinstance(x, int) and lo <= x <= hi


@dataclass(frozen=True)
class Spec:
    """A fixed value or a distribution for the variables one ``parameters`` key matches."""
    dist: str | None                 # None: fixed value
    args: dict = field(default_factory=dict)
    value: Any = None                # the fixed value
    relative: bool = False
    same: bool = False

    @classmethod
    def parse(cls, raw, where: str) -> "Spec":
        if not isinstance(raw, dict):
            if isinstance(raw, (bool, str)) or (isinstance(raw, (int, float)) and _finite_number(raw)):
                return cls(None, value=raw)
            raise CampaignError(f"{where} = {_short(raw)}: expected a number, a boolean or a distribution "
                                f"{{\"dist\": ...}}")
        dist = raw.get("dist")
        if not isinstance(dist, str) or dist not in DISTRIBUTIONS:
            raise CampaignError(f"{where}: \"dist\" = {_short(dist)}: choose one of {', '.join(DISTRIBUTIONS)}")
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
                raise CampaignError(f"{where}: integers low = {_short(lo)}, high = {_short(hi)}: expected integers "
                                    f"within +-2**63 with low <= high (both included)")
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
        if self.dist is None:
            return isinstance(self.value, int) and not isinstance(self.value, bool)
        if self.dist == "integers":
            return True
        if self.dist == "choice":
            return all(isinstance(v, int) and not isinstance(v, bool) for v in self.args["values"])
        return False

    def describe(self) -> str:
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
    """A campaign; the defaults are :data:`DEFAULT_CAMPAIGN`'s (``Campaign()`` is ``Campaign.from_dict({})``)."""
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
        if not isinstance(d, dict):
            raise CampaignError(f"{where}: expected a table of {', '.join(_CAMPAIGN_KEYS)}")
        unknown = sorted(set(d) - set(_CAMPAIGN_KEYS))
        if unknown:
            raise CampaignError(f"{where}: unknown key(s) {unknown}; a campaign has {', '.join(_CAMPAIGN_KEYS)}")
        full = {**DEFAULT_CAMPAIGN, **d}
        runs, seed = full["runs"], full["seed"]
        if not _whole(runs, 1, RUNS_MAX):
            raise CampaignError(f"{where}: runs = {_short(runs)}: expected a whole number >= 1 "
                                f"(at most {RUNS_MAX:.0e})")
        if not _whole(seed, 0, INT_MAX):
            raise CampaignError(f"{where}: seed = {_short(seed)}: expected a whole number >= 0 (below 2**63)")
        methods = full["methods"]
        if isinstance(methods, str):
            methods = [methods]
        if not isinstance(methods, (list, tuple)) or not methods \
                or any(not isinstance(m, str) or m not in METHODS for m in methods) or len(set(methods)) != len(methods):
            raise CampaignError(f"{where}: methods = {_short(methods)}: expected distinct names from "
                                f"{', '.join(METHODS)}")
        for key in ("stop", "step"):
            if full[key] is not None and not _number(full[key], f"{where}: {key}") > 0:
                raise CampaignError(f"{where}: {key} = {full[key]!r}: must be > 0")
        if full["master"] not in ("jacobi", "gauss-seidel"):
            raise CampaignError(f"{where}: master = {_short(full['master'])}: choose jacobi or gauss-seidel")
        if isinstance(full["fmi"], bool) or full["fmi"] not in (2, 3):
            raise CampaignError(f"{where}: fmi = {_short(full['fmi'])}: choose 2 or 3")
        if full["controller"] not in CONTROLLERS:
            raise CampaignError(f"{where}: controller = {_short(full['controller'])}: choose "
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
        path = Path(path)
        text = read_text_file(path, "campaign file", CampaignError)   # bounded, UTF-8: "<file>: <problem>"
        if path.suffix.lower() != ".toml":
            return cls.from_dict(parse_json(text, str(path), CampaignError), str(path))
        import tomllib
        try:
            d = tomllib.loads(text)
            check_tree(d, CampaignError)
        except tomllib.TOMLDecodeError as exc:
            raise CampaignError(f"{path}: not valid TOML: {exc}") from None
        except RecursionError:
            raise CampaignError(f"{path}: not valid TOML: arrays and tables nested too deep") from None
        except CampaignError as exc:
            raise CampaignError(f"{path}: {exc}") from None
        return cls.from_dict(d, str(path))

    def to_dict(self) -> dict:
        return {"runs": self.runs, "seed": self.seed, "methods": list(self.methods), "stop": self.stop,
                "step": self.step, "master": self.master, "fmi": self.fmi, "controller": self.controller,
                "parameters": {k: s.to_json() for k, s in self.parameters.items()}}

    def identity(self) -> dict:
        """What makes two campaigns the same (the number of runs may grow)."""
        d = self.to_dict()
        del d["runs"]
        return d


# --------------------------------------------------------------------------
# the campaign resolved against the package: concrete variables and per-run draws
# --------------------------------------------------------------------------

@dataclass(frozen=True)
class Variable:
    """One FMU parameter the campaign sets."""
    name: str              # component.variable
    type: str              # Real | Integer | Boolean | String (SSP types)
    nominal: Any           # the package's value
    spec: Spec
    stream: str            # the name whose stream draws it (the pattern for a `same` spec)


def parameter_catalogue(system) -> dict[str, tuple[str, Any]]:
    """Every settable parameter of the system: ``component.variable`` -> (SSP type, nominal value)."""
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
    """The variables the campaign sets, in catalogue order; a key matching nothing is an error."""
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
    """A stable 64-bit number for a variable's (or a `same` pattern's) name."""
    return int.from_bytes(hashlib.blake2b(name.encode("utf-8"), digest_size=8).digest(), "little")


def draw_parameters(variables: Iterable[Variable], seed: int, index: int) -> dict:
    """The values of run ``index``: every variable from its own stream of (seed, index, name)."""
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


# --------------------------------------------------------------------------
# rows of runs.csv
# --------------------------------------------------------------------------

#: metrics of a run (satfmu.ssp.results.compute_metrics) and their lengths (1 = scalar)
METRICS = (("base_pos_extreme_mm", 3), ("base_att_extreme_deg", 3), ("target_pos_extreme_mm", 3),
           ("target_att_extreme_deg", 3), ("peak_thrust_N", 1), ("peak_thrust_cmd_N", 1), ("thrust_saturation_share", 1),
           ("peak_wheel_torque_Nm", 1), ("peak_wheel_torque_cmd_Nm", 1), ("wheel_saturation_share", 1),
           ("thruster_impulse_Ns", 1), ("wheel_speed_extreme_rad_s", 4), ("end_time_s", 1))
#: scalar summaries: the largest of the three axes' largest magnitudes (docs/metrics.md)
ERRORS = {"base_pos_err_mm": "base_pos_absmax_mm", "base_att_err_deg": "base_att_absmax_deg",
          "target_pos_err_mm": "target_pos_absmax_mm", "target_att_err_deg": "target_att_absmax_deg"}
HEAD = ("index", "method", "seed", "status", "error")
TAIL = ("wall_time_s", "worker")          # not reproducible: left out of comparisons


def metric_columns() -> list[str]:
    cols = list(ERRORS)
    for name, n in METRICS:
        cols += [name] if n == 1 else [f"{name}[{i}]" for i in range(1, n + 1)]
    return cols


def flatten_metrics(m: dict) -> dict:
    out = {}
    for name, n in METRICS:
        value = m.get(name)
        if n == 1:
            out[name] = value
        else:
            value = list(value) if isinstance(value, (list, tuple)) else [None] * n
            for i in range(n):
                out[f"{name}[{i + 1}]"] = value[i] if i < len(value) else None
    for err, src in ERRORS.items():
        value = m.get(src)
        finite = [abs(x) for x in (value or []) if x is not None and math.isfinite(x)]
        out[err] = max(finite) if finite and len(finite) == len(value) else None
    return out


def _cell(x) -> str:
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ""
    return str(x).replace("\r", " ").replace("\n", " ")


# --------------------------------------------------------------------------
# one run, on a worker (or in this process)
# --------------------------------------------------------------------------

_WORKER_LOCK = threading.Lock()
_PACKAGES: dict[str, Path] = {}                   # sha256 -> the .ssp on this machine
_MASTERS: dict[tuple, Any] = {}                   # (sha256, fmi, controller, thread) -> Master


def _package(sha: str, data: bytes | str) -> Path:
    """The package on this machine: the given path, or the scattered bytes written to a file of this
    process's own private folder (``mkdtemp``, mode 0700, removed when the process exits, swept by the
    next satfmu process if this one is killed), checked
    against the campaign's SHA-256 before it is used: no other user or process can substitute it."""
    with _WORKER_LOCK:
        path = _PACKAGES.get(sha)
        if path is not None and path.is_file():
            return path
        if isinstance(data, str):
            path = Path(data)
        else:
            if hashlib.sha256(data).hexdigest() != sha:
                raise RuntimeError(f"the SSP package received by this worker does not match its SHA-256 {sha}")
            from satfmu.ssp.master import private_tmp

            folder = private_tmp("montecarlo")      # 0700, named after this process: swept if it is killed
            atexit.register(shutil.rmtree, folder, ignore_errors=True)
            path = folder / f"{sha[:16]}.ssp"
            path.write_bytes(data)
            if hashlib.sha256(path.read_bytes()).hexdigest() != sha:
                raise RuntimeError(f"{path}: the package written does not read back with its SHA-256 {sha}")
        _PACKAGES[sha] = path
        return path


def worker_master(sha: str, data: bytes | str, fmi: int, controller: str):
    """This process's (and thread's) Master of the package, created once: its FMUs are unpacked once and
    their instances reused with reset by every run."""
    from satfmu.ssp import Master, load_case

    key = (sha, fmi, controller, threading.get_ident())
    master = _MASTERS.get(key)
    if master is None:
        master = Master(load_case("ffpd", fmi=fmi, ssp=_package(sha, data), controller=controller))
        _MASTERS[key] = master
    return master


def run_task(sha: str, data: bytes | str, task: dict) -> dict:
    """One co-simulation of a campaign: the row of runs.csv as a dict (never raises for a failed run;
    status ``timeout`` when it outran ``task["timeout"]`` seconds)."""
    from satfmu.ssp.master import MasterError, MasterTimeout

    t0 = time.perf_counter()
    metrics, status, error = {}, "ok", ""
    try:
        master = worker_master(sha, data, task["fmi"], task["controller"])
        parameters = {f"{CONTROLLER}.method": METHODS[task["method"]], **task["parameters"]}
        try:
            result = master.run(stop_time=task["stop"], step=task["step"], algorithm=task["master"],
                                parameters=parameters, progress=False, timeout=task.get("timeout"))
            metrics = result.metrics()
        except MasterError as err:
            status, error = ("timeout" if isinstance(err, MasterTimeout) else "failed"), str(err)
            if err.result is not None and len(err.result):
                metrics = err.result.metrics()
    except Exception as exc:                  # anything else is recorded too: the campaign goes on
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    return _row(task, status, error, metrics, time.perf_counter() - t0, f"{socket.gethostname()}:{os.getpid()}")


def _row(task: dict, status: str, error: str, metrics: dict, wall_time_s, worker) -> dict:
    """The row of runs.csv of a task (HEAD, the drawn values, the flattened metrics, TAIL)."""
    return {"index": task["index"], "method": task["method"], "seed": task["seed"], "status": status,
            "error": error, **task["parameters"], **flatten_metrics(metrics), "wall_time_s": wall_time_s,
            "worker": worker}


# --------------------------------------------------------------------------
# the campaign's folder: campaign.json, runs.csv (streamed, resumable)
# --------------------------------------------------------------------------

class RunsFile:
    """``runs.csv``: the header, the finished (index, method) pairs, and appending one row at a time."""

    def __init__(self, path: Path, columns: list[str]):
        self.path = Path(path)
        self.columns = columns
        self.done: set[tuple[int, str]] = set()
        if self.path.exists() and self.path.stat().st_size:
            self._load()
        else:
            with self.path.open("w", newline="") as f:
                csv.writer(f).writerow(columns)
        self._file = self.path.open("a", newline="")
        self._writer = csv.writer(self._file)

    def _load(self) -> None:
        raw = self.path.read_bytes()
        rows = _csv_rows(self.path, raw, complete=True)   # checked before the file is touched
        if not rows or rows[0] != self.columns:
            raise CampaignError(f"{self.path}: its columns are not this campaign's (another campaign or "
                                f"package wrote it); use --fresh or another --out")
        for k, row in enumerate(rows[1:], start=2):
            if len(row) != len(self.columns):
                raise CampaignError(f"{self.path}, line {k}: {len(row)} fields, expected {len(self.columns)}")
            self.done.add((_run_index(self.path, k, row[0]), row[1]))
        if not raw.endswith(b"\n"):           # a row cut short by a kill: drop it, it will run again
            self.path.write_bytes(raw[:raw.rfind(b"\n") + 1])

    def append(self, row: dict) -> None:
        self._writer.writerow([_cell(row.get(c)) for c in self.columns])
        self._file.flush()
        self.done.add((int(row["index"]), row["method"]))

    def close(self) -> None:
        self._file.close()


def read_runs(path: str | Path) -> list[dict]:
    """The rows of a runs.csv as dicts of strings (CampaignError ``<file>, line <k>: <problem>`` for a file
    that is not one: binary, not UTF-8, a row of another length, an index that is not a whole number)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CampaignError(f"{path}: cannot read the runs file ({exc.strerror or exc})") from None
    rows = _csv_rows(path, raw)
    if not rows:
        return []
    header, out = rows[0], []
    for k, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise CampaignError(f"{path}, line {k}: {len(row)} fields, expected {len(header)}")
        record = dict(zip(header, row))
        if "index" in record:
            _run_index(path, k, record["index"])
        out.append(record)
    return out


def _csv_rows(path: Path, raw: bytes, complete: bool = False) -> list[list[str]]:
    """The rows of a runs.csv's bytes (``complete``: only the lines that end in a newline; the rest is a row
    cut short); CampaignError for binary (anywhere) or non-UTF-8 content, malformed CSV."""
    hint = "not a runs.csv; use --fresh or another --out"
    nul = raw.find(b"\0")
    if nul >= 0:
        raise CampaignError(f"{path}, line {raw.count(NEWLINE, 0, nul) + 1}: NUL byte: binary data, {hint}")
    if complete:
        raw = raw[:raw.rfind(NEWLINE) + 1]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CampaignError(f"{path}, line {raw.count(NEWLINE, 0, exc.start) + 1}: byte 0x{raw[exc.start]:02x} "
                            f"is not UTF-8, {hint}") from None
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        return list(reader)
    except csv.Error as exc:
        raise CampaignError(f"{path}, line {reader.line_num}: {exc}, {hint}") from None


NEWLINE = b"\n"


def _run_index(path: Path, line: int, cell: str) -> int:
    if not (cell.isascii() and cell.isdigit() and len(cell) <= 18):
        raise CampaignError(f"{path}, line {line}: index: {_short(cell)} is not a run index (a whole number "
                            f">= 0); use --fresh or another --out")
    return int(cell)


@dataclass
class Prepared:
    """A campaign resolved against a package, ready to run."""
    campaign: Campaign
    ssp: Path
    sha: str
    variables: list[Variable]

    @property
    def columns(self) -> list[str]:
        """The columns of runs.csv."""
        return list(HEAD) + self.drawn + metric_columns() + list(TAIL)

    def task(self, index: int, method: str) -> dict:
        c = self.campaign
        drawn = draw_parameters(self.variables, c.seed, index)
        return {"index": index, "method": method, "seed": c.seed, "stop": c.stop, "step": c.step,
                "master": c.master, "fmi": c.fmi, "controller": c.controller, "parameters": drawn}

    @property
    def drawn(self) -> list[str]:
        """Names of the variables that vary from run to run (the rest are fixed values)."""
        return [v.name for v in self.variables if v.spec.dist is not None]

    def description(self) -> dict:
        return {"campaign": self.campaign.to_dict(), "ssp": str(self.ssp), "ssp_sha256": self.sha,
                "variables": {v.name: {"type": v.type, "nominal": v.nominal, "spec": v.spec.describe(),
                                       "drawn": v.spec.dist is not None} for v in self.variables}}


def prepare(campaign: Campaign, ssp: str | Path) -> Prepared:
    from satfmu.ssp import load_case

    ssp = Path(ssp)
    if not ssp.is_file():
        raise FileNotFoundError(f"{ssp}: no SSP package (run `satfmu build` first)")
    sha = hashlib.sha256(ssp.read_bytes()).hexdigest()
    system = load_case("ffpd", fmi=campaign.fmi, ssp=ssp, controller=campaign.controller)
    return Prepared(campaign, ssp, sha, resolve(campaign, parameter_catalogue(system)))


def read_description(path: Path) -> dict:
    """A campaign folder's ``campaign.json``: an object with a valid "campaign" table and the package's
    "ssp_sha256" text; CampaignError ``<file>: <field>: <problem>`` (with the way out) otherwise."""
    hint = "use --fresh to start over or another --out"
    try:
        d = parse_json(read_text_file(path, "campaign description", CampaignError), str(path), CampaignError)
    except CampaignError as exc:
        raise CampaignError(f"{exc}; {hint}") from None
    if not isinstance(d, dict):
        raise CampaignError(f"{path}: expected an object with \"campaign\" and \"ssp_sha256\"; {hint}")
    if not isinstance(d.get("campaign"), dict):
        raise CampaignError(f"{path}: campaign: {'missing' if 'campaign' not in d else 'expected a table'}; {hint}")
    if not isinstance(d.get("ssp_sha256"), str):
        raise CampaignError(f"{path}: ssp_sha256: {'missing' if 'ssp_sha256' not in d else 'expected text'}; "
                            f"{hint}")
    try:
        Campaign.from_dict(d["campaign"], f"{path}: campaign")
    except CampaignError as exc:
        raise CampaignError(f"{exc}; {hint}") from None
    return d


def _check_folder(out: Path, prepared: Prepared, fresh: bool) -> None:
    out.mkdir(parents=True, exist_ok=True)
    desc_path, runs_path = out / "campaign.json", out / "runs.csv"
    if fresh:
        for p in (runs_path, out / "summary.json", out / "summary.md"):
            p.unlink(missing_ok=True)
    elif desc_path.exists() and runs_path.exists():
        old = read_description(desc_path)
        old_campaign = Campaign.from_dict(old["campaign"]).identity()   # checked by read_description
        if old_campaign != prepared.campaign.identity():
            raise CampaignError(f"{out} holds another campaign ({desc_path}); use --fresh to replace it or "
                                f"another --out")
        if old["ssp_sha256"] != prepared.sha:
            raise CampaignError(f"{out}: the campaign there ran another SSP package (SHA-256 "
                                f"{old['ssp_sha256'][:12]}, now {prepared.sha[:12]}: FMUs rebuilt?); "
                                f"use --fresh to start over or another --out")
    desc_path.write_text(json.dumps(prepared.description(), indent=2, default=str) + "\n")


# --------------------------------------------------------------------------
# executors: Dask (LocalCluster or an existing scheduler), or this process
# --------------------------------------------------------------------------

class _Pressed:
    """Ctrl-C (SIGINT) and SIGTERM noticed while a run in this process was going: whatever the run made
    of it (an FMU may turn an interrupt into a failed call), that run is not a result. Installed in
    the main thread only; the previous handlers are restored on exit."""

    def __init__(self):
        self.signals: list[int] = []
        self.previous: dict = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                previous = signal.getsignal(sig)
                signal.signal(sig, self._handle)
                self.previous[sig] = previous
            except ValueError:           # not the main thread: nothing to install
                pass
        return self

    def _handle(self, signum, frame):
        self.signals.append(signum)
        previous = self.previous.get(signum)
        if callable(previous):
            previous(signum, frame)      # the host's (Python's default SIGINT handler raises KeyboardInterrupt)
        if signum == signal.SIGTERM:
            raise SystemExit(128 + signal.SIGTERM)
        raise KeyboardInterrupt

    def __exit__(self, *exc) -> None:
        for sig, previous in self.previous.items():
            signal.signal(sig, previous)


def _run_local(prepared: Prepared, tasks: Iterable[dict], on_row: Callable) -> None:
    with _Pressed() as pressed:
        for task in tasks:
            row = run_task(prepared.sha, str(prepared.ssp), task)
            if pressed.signals:          # interrupted inside the run: not recorded, resume runs it again
                raise KeyboardInterrupt
            on_row(row)


def _failed_row(task: dict, exc: BaseException) -> dict:
    return _row(task, "failed", f"{type(exc).__name__}: {exc}", {}, None, None)


def _run_dask(prepared: Prepared, tasks: Iterable[dict], on_row: Callable, client) -> None:
    from distributed import as_completed

    data = client.scatter(prepared.ssp.read_bytes(), broadcast=True, hash=False)
    workers = max(1, sum(client.nthreads().values()))
    window = max(16, 4 * workers)                  # tasks in flight: a big campaign never floods the scheduler
    pending = iter(tasks)
    by_future = {}

    def submit(task):
        fut = client.submit(run_task, prepared.sha, data, task, pure=False,
                            key=f"satfmu-montecarlo-{task['method']}-{task['index']}-{os.urandom(4).hex()}")
        by_future[fut] = task
        return fut

    queue = as_completed([submit(t) for _, t in zip(range(window), pending)])
    try:
        for fut in queue:
            task = by_future.pop(fut)
            try:
                row = fut.result()
            except Exception as exc:             # a worker died (KilledWorker) or the task could not run
                row = _failed_row(task, exc)
            on_row(row)
            nxt = next(pending, None)
            if nxt is not None:
                queue.add(submit(nxt))
    finally:
        for fut in list(by_future):
            fut.cancel()


class _Cluster:
    """A Dask client: on an existing scheduler, or on a LocalCluster of single-threaded worker processes."""

    def __init__(self, scheduler: str | None, workers: int | None):
        import logging

        from distributed import Client, LocalCluster

        self.cluster = None
        if scheduler:
            self.client = Client(scheduler)
        else:
            n = workers or os.cpu_count() or 1
            self.cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                        dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self.cluster)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_campaign(campaign: Campaign, out: str | Path, *, ssp: str | Path | None = None, workers: int | None = None,
                 scheduler: str | None = None, client=None, fresh: bool = False, progress: bool = True,
                 report: bool = True, run_timeout: float | None = None) -> dict:
    """Run (or resume) a campaign into ``out``; returns {"executed", "skipped", "failed", "rows", "elapsed_s"}.

    ``client``: an existing dask.distributed Client (kept open); else ``scheduler`` (an address), else a
    LocalCluster of ``workers`` processes (default: one per core); ``workers=0`` runs in this process.
    ``run_timeout``: wall-clock seconds per run; a run that outruns it is recorded with status ``timeout``
    (a resource limit of this invocation, not part of the campaign). Runs are drawn as they are
    submitted, so the first rows come at once however many runs the campaign has.
    """
    if run_timeout is not None and not (isinstance(run_timeout, (int, float)) and run_timeout > 0):
        raise CampaignError(f"run timeout = {run_timeout!r}: must be a number of seconds > 0")
    from tqdm import tqdm

    from satfmu.ssp.run import default_ssp

    t0 = time.perf_counter()
    out = Path(out)
    prepared = prepare(campaign, ssp if ssp is not None else default_ssp())
    _check_folder(out, prepared, fresh)
    runs = RunsFile(out / "runs.csv", prepared.columns)
    total = campaign.runs * len(campaign.methods)
    methods = set(campaign.methods)
    done = sum(1 for i, m in runs.done if i < campaign.runs and m in methods)
    todo = ((i, m) for i in range(campaign.runs) for m in campaign.methods if (i, m) not in runs.done)
    counts = {"executed": 0, "failed": 0, "skipped": done}
    bar = tqdm(total=total, initial=counts["skipped"], unit="run", desc="monte carlo", disable=not progress,
               smoothing=0.1)

    def on_row(row: dict) -> None:
        runs.append(row)
        counts["executed"] += 1
        counts["failed"] += row["status"] != "ok"
        bar.update(1)
        if counts["failed"]:
            bar.set_postfix_str(f"{counts['failed']} failed")

    cluster = None
    try:
        tasks = ({**prepared.task(i, m), "timeout": run_timeout} for i, m in todo)   # drawn as they go
        if done < total:
            if client is None and workers == 0 and scheduler is None:
                _run_local(prepared, tasks, on_row)
            else:
                if client is None:
                    cluster = _Cluster(scheduler, workers)
                _run_dask(prepared, tasks, on_row, client or cluster.client)
    finally:
        bar.close()
        runs.close()
        if cluster is not None:
            cluster.close()
    summary = None
    if report:
        from .montecarlo_report import write_report
        summary = write_report(out, prepared)
    return {**counts, "rows": len(runs.done), "elapsed_s": time.perf_counter() - t0, "summary": summary,
            "out": out}


def replay(campaign: Campaign, index: int, method: str, ssp: str | Path | None = None,
           prepared: Prepared | None = None) -> dict:
    """Run ``index`` of the campaign alone, in this process: the row it has in runs.csv.
    ``prepared``: the campaign already resolved against ``ssp`` (else it is resolved here)."""
    from satfmu.ssp.run import default_ssp

    if method not in campaign.methods:
        raise CampaignError(f"method {method!r} is not one of the campaign's ({', '.join(campaign.methods)})")
    if not 0 <= index:
        raise CampaignError(f"run index {index}: must be >= 0")
    if prepared is None:
        prepared = prepare(campaign, ssp if ssp is not None else default_ssp())
    return run_task(prepared.sha, str(prepared.ssp), prepared.task(index, method))


def row_cells(row: dict, columns: list[str]) -> list[str]:
    """A row as runs.csv writes it, reproducible columns only (no wall time, no worker)."""
    return [_cell(row.get(c)) for c in columns if c not in TAIL]


# --------------------------------------------------------------------------
# satfmu montecarlo
# --------------------------------------------------------------------------

def campaign_from_args(args: argparse.Namespace) -> Campaign:
    d = {}
    if args.campaign is not None:
        base = Campaign.from_file(args.campaign).to_dict()
    else:
        base = copy.deepcopy(DEFAULT_CAMPAIGN)
    for key in ("runs", "seed", "stop", "step", "master", "fmi", "controller"):
        value = getattr(args, key)
        if value is not None:
            d[key] = value
    if args.methods:
        d["methods"] = args.methods
    from satfmu.ssp.cli import parameter_values
    from satfmu.ssp.overrides import ParameterFileError

    try:
        fixed = parameter_values(args)      # --params / --set: fixed values of every run, over the campaign's
    except ParameterFileError as exc:
        raise CampaignError(str(exc)) from None
    if fixed:
        d["parameters"] = {**base.get("parameters", {}), **fixed}
    return Campaign.from_dict({**base, **d}, str(args.campaign or "campaign"))


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from satfmu.ssp.run import default_ssp

    try:
        campaign = campaign_from_args(args)
    except CampaignError as exc:
        print(f"satfmu montecarlo: {exc}", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 0:
        print(f"satfmu montecarlo: --workers {args.workers}: must be >= 0", file=sys.stderr)
        return 2
    if args.workers is not None and args.scheduler:
        print("satfmu montecarlo: --workers and --scheduler exclude each other (the cluster has its own workers)",
              file=sys.stderr)
        return 2
    ssp = args.ssp
    if ssp is None:
        from satfmu.build import ensure_built
        ensure_built()
        ssp = default_ssp()
    out = args.out
    try:
        if args.replay is not None:
            return _replay_cli(campaign, args.replay, args.methods or list(campaign.methods), ssp, out)
        if args.report_only:
            from .montecarlo_report import write_report
            write_report(out, prepare(campaign, ssp))
            print(f"written: {out / 'summary.md'}, {out / 'summary.json'}")
            return 0
        res = run_campaign(campaign, out, ssp=ssp, workers=args.workers, scheduler=args.scheduler,
                           fresh=args.fresh, progress=not args.no_progress, run_timeout=args.run_timeout)
    except (CampaignError, FileNotFoundError) as exc:
        print(f"satfmu montecarlo: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"satfmu montecarlo: interrupted; finished runs are in {out / 'runs.csv'}; run the same command "
              f"again to resume", file=sys.stderr)
        return 130
    print(f"{res['executed']} runs executed ({res['failed']} failed), {res['skipped']} already done, "
          f"{res['elapsed_s']:.1f} s")
    if res["summary"] is not None:
        from .montecarlo_report import statistics_table
        print(statistics_table(res["summary"]))
    print(f"written: {out / 'runs.csv'}, {out / 'summary.json'}, {out / 'summary.md'}, {out / 'figures'}")
    return 0


def _replay_cli(campaign: Campaign, index: int, methods: list[str], ssp, out: Path) -> int:
    recorded = {}
    if (out / "runs.csv").exists():
        recorded = {(int(r["index"]), r["method"]): r for r in read_runs(out / "runs.csv")}
    prepared = prepare(campaign, ssp)
    columns = [c for c in prepared.columns if c not in TAIL]
    same = True
    for method in methods:
        row = replay(campaign, index, method, prepared=prepared)
        cells = row_cells(row, prepared.columns)
        print(f"run {index}, {method}: {row['status']}" + (f" ({row['error']})" if row["error"] else ""))
        for c, v in zip(columns, cells):
            print(f"  {c:40s} {v}")
        if (index, method) in recorded:
            old = recorded[(index, method)]
            match = [old[c] for c in columns] == cells
            same &= match
            print(f"  matches its row in {out / 'runs.csv'}: {'yes' if match else 'NO'}")
    return 0 if same else 1


def register(sub) -> None:
    from satfmu.ssp.cli import add_controller_option, add_parameter_options, add_run_options

    p = sub.add_parser(
        "montecarlo", help="Monte Carlo campaign on Dask: random model error, sensor noise, delay, disturbances",
        description="Run the transposition co-simulation many times with parameters drawn per run from a seed "
                    "(model error per mass and inertia, sensor noise, bias and delay, disturbance amplitudes and "
                    "period; the campaign format: docs/campaign.md), under one or more controllers, "
                    "on a Dask LocalCluster (default) or an existing cluster. Streams one row per run to "
                    "<out>/runs.csv (resumable), then writes summary.json, summary.md and figures/. Run again "
                    "with the same options to resume an interrupted campaign.")
    p.add_argument("--campaign", type=Path, default=None, metavar="FILE",
                   help="campaign file (JSON or .toml); options given here override it (default: the built-in "
                        "campaign)")
    p.add_argument("--runs", type=int, default=None, metavar="N", help="number of draws (each under every method)")
    p.add_argument("--methods", nargs="+", choices=list(METHODS), default=None,
                   help="controllers (default: the campaign's; built-in: ffpd pd backstepping)")
    p.add_argument("--seed", type=int, default=None, metavar="S", help="campaign seed (default 0)")
    add_run_options(p, unset=True)
    add_controller_option(p, default=None)
    add_parameter_options(p, "every run of the campaign (a fixed value; it replaces the campaign's entry "
                             "of that name)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786 (default: a LocalCluster)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="LocalCluster worker processes (default: one per core); 0 = run in this process, no Dask")
    p.add_argument("--out", type=Path, default=Path("build/montecarlo"), metavar="DIR",
                   help="output folder (default build/montecarlo)")
    p.add_argument("--ssp", type=Path, default=None, help="the SSP package (default: build it, build/ssp/Transposition.ssp)")
    p.add_argument("--fresh", action="store_true", help="discard the runs already in --out and start over")
    p.add_argument("--run-timeout", type=float, default=None, metavar="S",
                   help="wall-clock limit per run in s: a run that outruns it is recorded with status timeout "
                        "(default: none)")
    p.add_argument("--replay", type=int, default=None, metavar="INDEX",
                   help="run this index alone in this process, print its row and compare it with runs.csv")
    p.add_argument("--report-only", action="store_true", help="only rewrite summary and figures from runs.csv")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_montecarlo)
