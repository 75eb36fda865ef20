"""The connector interface of a component in a system, and the check of an FMU against it.

A system's connections say what a component must provide: the variables the other components
read from it (its **outputs**) and the variables they write into it (its **inputs**), each with the
SSP type (and unit) of the connector the package declares. :func:`interface_of` derives that from a
:class:`~satfmu.ssp.system.SystemDescription`; :func:`check_fmu` holds an FMU's modelDescription
against it:

* a required connector the FMU lacks is an error (all of them in one message, with the FMU's
  near names), and so is a variable of the wrong type, causality or unit;
* an **optional** connector the FMU lacks drops its connection: the signals of
  :data:`OPTIONAL_SIGNALS` (a controller without ``wheel.ok[k]`` assumes every wheel works; a plant
  without it never reports a failure), and the outputs the package declares without connecting them
  (recorded for the results; a metric that needs a missing one is left out);
* the package's parameter values for the component that are not variables of the FMU are not
  applied (a warning with their count and the first names), as SSP 1.0 says for bindings.

:func:`use_fmu` puts a user's FMU in place of a component (``satfmu run --fmu controller=my.fmu``)
and :func:`check_components` checks every component of a system read as it is (the study's FMUs
pass without a word; a foreign FMU in a hand-edited package gets the same warnings and labels).
"""
from __future__ import annotations

import difflib
import functools
import re
from dataclasses import dataclass, field
from pathlib import Path

from .reader import SSPError, compatible_types, fmu_variables
from .system import Component, Parameter, SystemDescription

#: signals a component may lack: the connection is dropped (name prefix -> what happens then)
OPTIONAL_SIGNALS = {
    "wheel.ok[": "the plant's reaction-wheel health (1 works, 0 failed): a controller without these inputs "
                 "assumes every wheel works, a plant without these outputs leaves them at 1",
}
#: how many unapplied parameter names a warning shows
SHOWN = 5


class InterfaceError(SSPError):
    """An FMU does not satisfy the connector interface of the component it should replace."""


@dataclass(frozen=True)
class Port:
    """One connector of a component's interface."""
    name: str
    kind: str                  # "input" (written into the component) or "output" (read from it)
    type: str | None           # SSP type of the package's connector: Real, Integer, ...
    unit: str | None
    peers: tuple[str, ...]     # the other ends, "component.variable"; () for a recorded output
    optional: bool

    @property
    def role(self) -> str:
        if self.peers:
            return ("from " if self.kind == "input" else "to ") + ", ".join(self.peers)
        return "recorded for the results"


@dataclass(frozen=True)
class Interface:
    component: str
    ports: tuple[Port, ...]

    @property
    def required(self) -> list[Port]:
        return [p for p in self.ports if not p.optional]

    @property
    def optional(self) -> list[Port]:
        return [p for p in self.ports if p.optional]


def _optional_signal(name: str) -> bool:
    return name.startswith(tuple(OPTIONAL_SIGNALS))


def interface_of(system: SystemDescription, component: str) -> Interface:
    """The connectors ``component`` must (or may) have in ``system``, in the package's order."""
    comp = system.component(component)
    peers: dict[str, list[str]] = {}
    for con in system.connections:
        if con.end_component == component:
            peers.setdefault(con.end_variable, []).append(con.start)
        if con.start_component == component:
            peers.setdefault(con.start_variable, []).append(con.end)
    ports = []
    for name, con in comp.connectors.items():
        if name not in peers and con.kind != "output":
            continue          # a declared input nothing drives: the FMU keeps its start value
        kind = "output" if con.kind in ("output", "calculatedParameter") else "input"
        ports.append(Port(name, kind, con.type, con.unit, tuple(peers.get(name, ())),
                          optional=name not in peers or _optional_signal(name)))
    return Interface(component, tuple(ports))


@dataclass(frozen=True)
class ModelInfo:
    """What an FMU says it is (modelDescription.xml).

    Parameters
    ----------
    name : str
        The model name.
    fmi_version : str
        The FMI version the FMU declares.
    generation_tool : str or None
        The tool that generated it.
    path : str
        The FMU file.
    """
    name: str
    fmi_version: str
    generation_tool: str | None
    path: str

    def as_dict(self) -> dict:
        return {"model_name": self.name, "fmi_version": self.fmi_version,
                "generation_tool": self.generation_tool, "fmu": self.path}

    @classmethod
    def from_dict(cls, d: dict) -> "ModelInfo":
        """The inverse of :meth:`as_dict` (a run's metrics back to a ModelInfo)."""
        return cls(d["model_name"], d["fmi_version"], d.get("generation_tool"), d.get("fmu", ""))

    def label(self) -> str:
        tool = f", {self.generation_tool}" if self.generation_tool else ""
        return f"{self.name} (FMI {self.fmi_version}{tool})"


@functools.lru_cache(maxsize=32)
def _model_info(path: str, mtime: float) -> ModelInfo:
    from fmpy import read_model_description

    md = read_model_description(path, validate=False)
    return ModelInfo(md.modelName, md.fmiVersion, md.generationTool, path)


def model_info(path: Path) -> ModelInfo:
    fmu_variables(path)             # the reader's checks and message for a missing or broken FMU
    return _model_info(str(path), path.stat().st_mtime)


@dataclass
class FmuCheck:
    """The outcome of :func:`check_fmu`: the FMU satisfies the interface (else InterfaceError)."""
    component: str
    model: ModelInfo
    missing_optional: list[Port] = field(default_factory=list)
    applied: dict[str, Parameter] = field(default_factory=dict)
    not_variables: list[str] = field(default_factory=list)      # bound names the FMU does not have
    not_settable: list[str] = field(default_factory=list)       # variables a value cannot be given to

    @property
    def n_bindings(self) -> int:
        return len(self.applied) + len(self.not_variables) + len(self.not_settable)

    def warnings(self) -> list[str]:
        out = []
        fmu = Path(self.model.path).name
        if Path(fmu).stem != self.model.name:         # e.g. a foreign FMU under the package's file name
            fmu += f" (modelName {self.model.name})"
        if self.not_variables:
            out.append(f"{len(self.not_variables)} of {self.n_bindings} parameter values of the package are not "
                       f"variables of {fmu} ({self.component}) and were not applied: {_first(self.not_variables)}")
        if self.not_settable:
            out.append(f"{len(self.not_settable)} parameter values of the package for {fmu} ({self.component}) "
                       f"were not applied: its variables are not parameters of that type: "
                       f"{_first(self.not_settable)}")
        if self.missing_optional:
            inputs = [p.name for p in self.missing_optional if p.kind == "input"]
            outputs = [p.name for p in self.missing_optional if p.kind == "output"]
            if inputs:
                out.append(f"{fmu} ({self.component}) has none of the optional inputs {_grouped(inputs)}: "
                           f"those connections are dropped")
            if outputs:
                out.append(f"{fmu} ({self.component}) does not provide the optional outputs "
                           f"{_grouped(outputs)}: they are not recorded (and not connected), the results that "
                           f"need them are left out")
        return out


def _grouped(names: list[str]) -> str:
    """``a[1], a[2], a[3], b`` -> ``a[1..3], b`` (consecutive elements of one vector)."""
    groups: list[list] = []
    for name in names:
        stem, _, index = name.partition("[")
        i = int(index[:-1]) if index[:-1].isdigit() else None
        if groups and i is not None and groups[-1][0] == stem and groups[-1][2] == i - 1:
            groups[-1][2] = i
        else:
            groups.append([stem, i, i] if i is not None else [name, None, None])
    return ", ".join(g[0] if g[1] is None else f"{g[0]}[{g[1]}]" if g[1] == g[2] else f"{g[0]}[{g[1]}..{g[2]}]"
                     for g in groups)


def _first(names: list[str], n: int = SHOWN) -> str:
    return ", ".join(names[:n]) + (f", ... ({len(names) - n} more)" if len(names) > n else "")


def check_fmu(interface: Interface, path: Path, bindings: dict[str, Parameter]) -> FmuCheck:
    """Hold the FMU at ``path`` against ``interface``; ``bindings``: the package's values for it.

    Raises InterfaceError naming every missing required connector (with near names of the FMU)
    and every variable of the wrong type, causality or unit."""
    variables = fmu_variables(path)
    check = FmuCheck(interface.component, model_info(path))
    missing, wrong = [], []
    ports = {p.name for p in interface.ports}
    spare = [n for n in variables if n not in ports]        # where a renamed connector would be
    for port in interface.ports:
        var = variables.get(port.name)
        if var is None:
            if port.optional:
                check.missing_optional.append(port)
            else:
                near = difflib.get_close_matches(port.name, spare, n=2, cutoff=0.6)
                missing.append(port.name + (f" (near: {', '.join(near)})" if near else ""))
            continue
        if var.causality != port.kind:
            wrong.append(f"{port.name} has causality {var.causality}, the system needs an {port.kind} ({port.role})")
        elif port.type is not None and var.type != port.type and (port.type, var.type) != ("Integer", "Enumeration"):
            wrong.append(f"{port.name} is {var.type}, the system's connector is {port.type}")
        elif port.unit and var.unit and var.unit != port.unit:
            wrong.append(f"{port.name} is in {var.unit}, the system's connector in {port.unit}")
    fmu = path.name
    problems = []
    if missing:
        problems.append(f"{len(missing)} connector(s) of {interface.component!r} missing: {', '.join(missing)}")
    if wrong:
        problems.append("; ".join(wrong))
    if problems:
        raise InterfaceError(f"{fmu} cannot be the {interface.component}: " + "; ".join(problems)
                             + " (docs/own-controller.md, docs/own-plant.md)")
    for name, p in bindings.items():
        var = variables.get(name)
        if var is None:
            check.not_variables.append(name)
        elif not var.settable_before_init or var.causality not in ("parameter", "structuralParameter") \
                or not compatible_types(p.type, var.type):
            check.not_settable.append(name)
        else:
            check.applied[name] = p
    return check


def use_fmu(system: SystemDescription, component: str, path: str | Path) -> FmuCheck:
    """Put the FMU at ``path`` in place of ``component``'s FMU in ``system`` (in memory: the package is
    not touched): checked by :func:`check_fmu`, the package's parameter values it has applied, the
    others dropped, and the connections of the optional connectors it lacks removed."""
    path = Path(path)
    if not path.is_file():
        raise InterfaceError(f"--fmu {component}={path}: no such FMU file")
    comp = system.component(component)
    check = check_fmu(interface_of(system, component), path, comp.parameters)
    comp.path, comp.source = path.resolve(), str(path)
    _apply(system, comp, check)
    return check


_READER_IGNORED = re.compile(r"component '(?P<comp>[^']*)' has no variable '(?P<var>.*)'; ignored$")


def check_components(system: SystemDescription, replace: dict[str, str | Path] | None = None) -> dict[str, FmuCheck]:
    """Every component of a system: those of ``replace`` (component -> FMU file) by :func:`use_fmu`, the
    others as read (the reader has applied the bindings their FMU has and put the others in the
    system's warnings): the interface holds, and what was not applied is said once, by :meth:`FmuCheck.warnings`.

    Parameters
    ----------
    system : SystemDescription
        The system read from the package.
    replace : dict, optional
        Component name -> FMU file to use instead (``--fmu``).

    Returns
    -------
    dict of str to FmuCheck
        The check of every component.

    Raises
    ------
    InterfaceError
        When `replace` names a component the system does not have, or an FMU does not fit its
        component's interface.
    """
    replace = dict(replace or {})
    names = [c.name for c in system.components]
    unknown = sorted(set(replace) - set(names))
    if unknown:
        raise InterfaceError(f"--fmu {unknown[0]}=...: the system has no component {unknown[0]!r} "
                             f"(components: {', '.join(names)})")
    checks = {}
    for comp in system.components:
        if comp.name in replace:
            checks[comp.name] = use_fmu(system, comp.name, replace[comp.name])
            continue
        ignored = {m["var"]: Parameter(m["var"], "", None) for w in system.warnings
                   if (m := _READER_IGNORED.search(w)) and m["comp"] == comp.name}
        check = check_fmu(interface_of(system, comp.name), comp.path, {**comp.parameters, **ignored})
        _apply(system, comp, check)
        checks[comp.name] = check
    return checks


def _apply(system: SystemDescription, comp: Component, check: FmuCheck) -> None:
    comp.parameters = dict(check.applied)
    lacking = {p.name for p in check.missing_optional}
    for name in lacking:
        comp.connectors.pop(name, None)
    system.connections = [c for c in system.connections
                          if not (c.end_component == comp.name and c.end_variable in lacking)
                          and not (c.start_component == comp.name and c.start_variable in lacking)]


def connector_table(interface: Interface) -> str:
    """The interface as a Markdown table, vectors in one row each (``thruster.F[1..12]``): what
    docs/own-controller.md and docs/own-plant.md show (a test holds them to this)."""
    rows: list[list] = []
    for p in interface.ports:
        stem, _, index = p.name.partition("[")
        peer = sorted({q.split(".", 1)[0] for q in p.peers})
        key = (stem, p.kind, p.type, p.unit, p.optional, tuple(peer))
        if rows and rows[-1][0] == key and index:
            rows[-1][1] += 1
        else:
            rows.append([key, 1, bool(index)])
    lines = ["| connector | kind | type | unit | connected to | required |", "| --- | --- | --- | --- | --- | --- |"]
    for (stem, kind, type_, unit, optional, peer), n, vector in rows:
        name = f"{stem}[1..{n}]" if vector and n > 1 else (f"{stem}[1]" if vector else stem)
        where = ", ".join(peer) if peer else "recorded (results)"
        lines.append(f"| `{name}` | {kind} | {type_ or '-'} | {unit or '-'} | {where} | "
                     f"{'optional' if optional else 'yes'} |")
    return "\n".join(lines)
