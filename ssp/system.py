"""A plain system description: what the reader produces and the master executes.

It is independent of XML: components (an FMU each, with the parameter values that
the SSP's bindings give it, already applied), connections from an output to an
input (with the linear transformation of the connection, if any) and the default
experiment. A hierarchy of systems in the SSD is flattened: a component of a
sub-system ``sub`` containing ``plant`` is called ``sub.plant``.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import PackageError

#: SSP connector/parameter types (ssc:Real, ssv:Integer, ...)
SSP_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


class SystemDescriptionError(PackageError):
    """A system description is inconsistent (unknown component, bad connection, ...)."""


@dataclass(frozen=True)
class Connector:
    """One connector of a component as the SSD declares it.

    Parameters
    ----------
    name : str
        The FMU variable it stands for.
    kind : str
        ``input``, ``output``, ``parameter``, ``calculatedParameter`` or ``inout``.
    type : str or None
        One of :data:`SSP_TYPES`; None when the SSD leaves the connector untyped.
    unit : str or None
        The connector's unit, if the SSD gives one.
    """
    name: str
    kind: str                 # input | output | parameter | calculatedParameter | inout
    type: str | None = None   # one of SSP_TYPES, None if the SSD leaves it untyped
    unit: str | None = None


@dataclass(frozen=True)
class Parameter:
    """One value bound to a component variable, with where it came from (for messages).

    Parameters
    ----------
    name : str
        The FMU variable the value is for.
    type : str
        ``Real``, ``Integer``, ``Boolean`` or ``String``.
    value : object
        The value.
    origin : str
        Where the value came from (an .ssv file, an inline binding, ``override``), for messages.
    """
    name: str
    type: str                 # Real | Integer | Boolean | String
    value: Any
    origin: str = ""


@dataclass
class Component:
    """One FMU of the system with the parameter values its bindings give it.

    Parameters
    ----------
    name : str
        The component's name (``sub.component`` for one of a flattened sub-system).
    source : str
        The URI written in the SSD.
    path : Path
        The resolved FMU file.
    implementation : str
        ``any``, ``CoSimulation`` or ``ModelExchange``.
    connectors : dict of str to Connector
        The connectors by name.
    parameters : dict of str to Parameter
        The bound parameter values by variable name.
    step_size_hint : float or None
        A step size the SSD suggests for this component, if any.
    """
    name: str
    source: str                          # the URI written in the SSD
    path: Path                           # the resolved FMU file
    implementation: str = "any"          # any | CoSimulation | ModelExchange
    connectors: dict[str, Connector] = field(default_factory=dict)
    parameters: dict[str, Parameter] = field(default_factory=dict)
    step_size_hint: float | None = None


@dataclass(frozen=True)
class Connection:
    """Data flows from ``start`` (an output) to ``end`` (an input): end = factor * start + offset.

    Parameters
    ----------
    start_component, start_variable : str
        The source: a component and its output.
    end_component, end_variable : str
        The destination: a component and its input.
    factor, offset : float
        The connection's linear transformation.
    """
    start_component: str
    start_variable: str
    end_component: str
    end_variable: str
    factor: float = 1.0
    offset: float = 0.0

    @property
    def start(self) -> str:
        return f"{self.start_component}.{self.start_variable}"

    @property
    def end(self) -> str:
        return f"{self.end_component}.{self.end_variable}"

    @property
    def is_identity(self) -> bool:
        return self.factor == 1.0 and self.offset == 0.0


@dataclass
class SystemDescription:
    """A flat system: components, connections and the default experiment (made by :func:`~.reader.read_ssp`).

    Parameters
    ----------
    name : str
        The system's name.
    components : list of Component
        The components in the SSD's order (the Gauss-Seidel order).
    connections : list of Connection
        The connections, each from an output to an input.
    start_time : float
        The default experiment's start time.
    stop_time : float or None
        Its stop time, if the SSD gives one.
    step_size : float or None
        A fixed master step named in the SSD (OSP annotation), if any.
    source : Path or None
        The .ssp / .ssd it was read from.
    variant : str or None
        The .ssd file name inside the package.
    warnings : list of str
        What the reader ignored, with the reason.
    workdir : object
        Keeps an extracted package alive as long as the description (the files of ``Component.path``).
    """
    name: str
    components: list[Component]
    connections: list[Connection]
    start_time: float = 0.0
    stop_time: float | None = None
    step_size: float | None = None       # a fixed master step named in the SSD (OSP annotation), if any
    source: Path | None = None           # the .ssp / .ssd it was read from
    variant: str | None = None           # the .ssd file name inside the package
    warnings: list[str] = field(default_factory=list)
    #: keeps an extracted package alive as long as the description (files of ``Component.path``)
    workdir: Any = field(default=None, repr=False, compare=False)

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise SystemDescriptionError(f"system {self.name!r} has no component {name!r} "
                           f"(components: {', '.join(c.name for c in self.components)})")

    def split_name(self, name: str) -> tuple[str, str] | None:
        """``component.variable`` -> (component, variable), by the longest component name that prefixes
        it (a flattened sub-system's ``sub.plant`` before ``sub``); None if no component does."""
        comp = max((c.name for c in self.components if name.startswith(c.name + ".")), key=len, default=None)
        return None if comp is None else (comp, name[len(comp) + 1:])

    def set_parameter(self, component: str, name: str, value: Any, type: str | None = None,
                      origin: str = "override") -> None:
        """Override (or add) one parameter value of a component, e.g. from the command line."""
        comp = self.component(component)
        if type is None:
            old = comp.parameters.get(name)
            if old is not None:
                type = old.type
            elif isinstance(value, bool):
                type = "Boolean"
            elif isinstance(value, int):
                type = "Integer"
            elif isinstance(value, str):
                type = "String"
            else:
                type = "Real"
        comp.parameters[name] = Parameter(name, type, value, origin)

    def check(self) -> None:
        """Every connection joins two known components; no input is driven twice."""
        names = [c.name for c in self.components]
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise SystemDescriptionError(f"system {self.name!r}: component names are not unique: {dup}")
        known = set(names)
        driven: dict[str, str] = {}
        for con in self.connections:
            for comp in (con.start_component, con.end_component):
                if comp not in known:
                    raise SystemDescriptionError(f"connection {con.start} -> {con.end}: no component {comp!r}")
            if con.end in driven:
                raise SystemDescriptionError(f"input {con.end} is driven twice: by {driven[con.end]} and by {con.start}")
            driven[con.end] = con.start
