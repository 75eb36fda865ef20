"""Shared by the SSP and master tests: small synthetic FMUs (pythonfmu) with a closed-form answer,
SSP packages written by hand around them, and the transposition package built once per session.

The synthetic system is a damped oscillator split in two FMUs, the way the study splits the
controller from the plant: ``spring`` (F = -k x - c v, direct feedthrough) and ``mass``
(m x'' = F, integrated exactly over a step with F held). The mass can be told to break:
``fail_time`` makes its position NaN from that time on, ``error_time`` makes doStep fail with a
logged error. Exact solution: x(t) = exp(-zeta w0 t) (x0 cos(wd t) + (v0 + zeta w0 x0)/wd sin(wd t)).
"""
from __future__ import annotations

import functools
import math
import shutil
import tempfile
import textwrap
import zipfile
from pathlib import Path

import numpy as np

MASS_SRC = textwrap.dedent('''
    import math
    from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real
    from pythonfmu.enums import Fmi2Status


    class SatfmuTestMass(Fmi2Slave):
        """A point mass m x'' = F, integrated exactly over a step with F held constant."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.m, self.x0, self.v0 = 2.0, 1.0, 0.0
            self.fail_time, self.error_time = -1.0, -1.0
            self.F, self.x, self.v = 0.0, 1.0, 0.0
            for name in ("m", "x0", "v0", "fail_time", "error_time"):
                self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.tunable))
            self.register_variable(Real("F", causality=Fmi2Causality.input))
            self.register_variable(Real("x", causality=Fmi2Causality.output))
            self.register_variable(Real("v", causality=Fmi2Causality.output))

        def exit_initialization_mode(self):
            self.x, self.v = self.x0, self.v0

        def do_step(self, t, h):
            if 0 <= self.error_time < t + h:
                self.log(f"F = {self.F!r}: the mass refuses to step past t = {self.error_time}", Fmi2Status.error)
                return False
            a = self.F / self.m
            self.x += self.v * h + 0.5 * a * h * h
            self.v += a * h
            if 0 <= self.fail_time < t + h:
                self.x = math.nan
            return True
''')

SPRING_SRC = textwrap.dedent('''
    from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real


    class SatfmuTestSpring(Fmi2Slave):
        """A spring-damper F = -k x - c v (direct feedthrough)."""

        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.k, self.c, self.x, self.v = 8.0, 0.4, 0.0, 0.0
            for name in ("k", "c"):
                self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                            variability=Fmi2Variability.tunable))
            self.register_variable(Real("x", causality=Fmi2Causality.input))
            self.register_variable(Real("v", causality=Fmi2Causality.input))
            self.register_variable(Real("F", causality=Fmi2Causality.output,
                                        getter=lambda: -self.k * self.x - self.c * self.v))

        def do_step(self, t, h):
            return True
''')

M, K, C, X0, V0 = 2.0, 8.0, 0.4, 1.0, 0.0


def exact_position(t, m=M, k=K, c=C, x0=X0, v0=V0):
    w0 = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    wd = w0 * math.sqrt(1.0 - zeta * zeta)
    t = np.asarray(t)
    return np.exp(-zeta * w0 * t) * (x0 * np.cos(wd * t) + (v0 + zeta * w0 * x0) / wd * np.sin(wd * t))


@functools.lru_cache(maxsize=None)
def synthetic_fmus() -> dict[str, Path]:
    """{'mass': SatfmuTestMass.fmu, 'spring': SatfmuTestSpring.fmu}, built once per process."""
    from pythonfmu import FmuBuilder

    out = Path(tempfile.mkdtemp(prefix="satfmu_test_fmus_"))
    paths = {}
    for key, cls, src in (("mass", "SatfmuTestMass", MASS_SRC), ("spring", "SatfmuTestSpring", SPRING_SRC)):
        script = out / f"{cls}.py"
        script.write_text(src)
        paths[key] = Path(FmuBuilder.build_FMU(script, dest=out))
    return paths


NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" '
      'xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations"')


def ssv(name: str, values: dict) -> str:
    rows = "".join(f'<ssv:Parameter name="{k}"><ssv:Real value="{v!r}"/></ssv:Parameter>' for k, v in values.items())
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet {NS} version="1.0" name="{name}">'
            f'<ssv:Parameters>{rows}</ssv:Parameters></ssv:ParameterSet>\n')


def ssd(body: str, name: str = "Oscillator", stop: float = 5.0, step: float = 0.01) -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssd:SystemStructureDescription {NS} version="1.0" '
            f'name="{name}">{body}<ssd:DefaultExperiment startTime="0" stopTime="{stop}"><ssd:Annotations>'
            f'<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm>'
            f'<osp:FixedStepAlgorithm baseStepSize="{step}"/></osp:Algorithm></ssc:Annotation></ssd:Annotations>'
            f'</ssd:DefaultExperiment></ssd:SystemStructureDescription>\n')


SPRING_CONNECTORS = ('<ssd:Connectors><ssd:Connector name="x" kind="input"><ssc:Real/></ssd:Connector>'
                     '<ssd:Connector name="v" kind="input"><ssc:Real/></ssd:Connector>'
                     '<ssd:Connector name="F" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>')
MASS_CONNECTORS = ('<ssd:Connectors><ssd:Connector name="F" kind="input"><ssc:Real/></ssd:Connector>'
                   '<ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>'
                   '<ssd:Connector name="v" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>')


def binding(source: str | None = None, prefix: str | None = None, inline: dict | None = None,
            mapping: str | None = None) -> str:
    attrs = (f' source="{source}"' if source else "") + (f' prefix="{prefix}"' if prefix else "")
    inner = ""
    if inline is not None:
        body = ssv("inline", inline).split("?>", 1)[1].strip()
        inner += f"<ssd:ParameterValues>{body}</ssd:ParameterValues>"
    if mapping is not None:
        inner += f'<ssd:ParameterMapping source="{mapping}"/>'
    return f"<ssd:ParameterBinding{attrs}>{inner}</ssd:ParameterBinding>"


def oscillator_system(spring_bindings: str = "", mass_bindings: str = "", system_bindings: str = "",
                      factor_F: float | None = None, offset_x: float | None = None, reverse: bool = False) -> str:
    """The two FMUs wired in a flat system; optional bindings and transformations."""
    def comp(name, source, connectors, bindings):
        b = f"<ssd:ParameterBindings>{bindings}</ssd:ParameterBindings>" if bindings else ""
        return f'<ssd:Component name="{name}" source="resources/{source}">{connectors}{b}</ssd:Component>'

    def lin(factor=None, offset=None):
        if factor is None and offset is None:
            return ""
        a = (f' factor="{factor!r}"' if factor is not None else "") + (f' offset="{offset!r}"' if offset is not None else "")
        return f"<ssc:LinearTransformation{a}/>"

    def con(a, ac, b, bc, t=""):
        if reverse:   # start/end in the SSD do not say which way data flows
            a, ac, b, bc = b, bc, a, ac
        return (f'<ssd:Connection startElement="{a}" startConnector="{ac}" endElement="{b}" endConnector="{bc}">'
                f'{t}</ssd:Connection>')

    sb = f"<ssd:ParameterBindings>{system_bindings}</ssd:ParameterBindings>" if system_bindings else ""
    return (f'<ssd:System name="Oscillator">{sb}<ssd:Elements>'
            + comp("spring", "SatfmuTestSpring.fmu", SPRING_CONNECTORS, spring_bindings)
            + comp("mass", "SatfmuTestMass.fmu", MASS_CONNECTORS, mass_bindings)
            + "</ssd:Elements><ssd:Connections>"
            + con("mass", "x", "spring", "x", lin(offset=offset_x))
            + con("mass", "v", "spring", "v")
            + con("spring", "F", "mass", "F", lin(factor=factor_F))
            + "</ssd:Connections></ssd:System>")


def write_package(path: Path, files: dict[str, str]) -> Path:
    """An .ssp (zip) with the synthetic FMUs under resources/ and the given text files."""
    fmus = synthetic_fmus()
    with zipfile.ZipFile(path, "w") as zf:
        for name, text in files.items():
            zf.writestr(name, text)
        zf.write(fmus["spring"], "resources/SatfmuTestSpring.fmu")
        zf.write(fmus["mass"], "resources/SatfmuTestMass.fmu")
    return path


@functools.lru_cache(maxsize=None)
def _transposition_package(plant_dir: str) -> Path:
    from satfmu.fmu_src.controller_c_fmu.build import build as build_native_controller
    from satfmu.fmu_src.controller_fmu.build import build_controller_fmus
    from satfmu.ssp.author import build_ssp

    root = Path(tempfile.mkdtemp(prefix="satfmu_test_ssp_"))
    fmus = root / "fmus"
    fmus.mkdir()
    for f in Path(plant_dir).glob("*.fmu"):
        shutil.copy2(f, fmus / f.name)
    build_controller_fmus(fmus)
    build_native_controller(root)
    return build_ssp(root)[0]


def transposition_package(plant_fmus: dict) -> Path:
    """The study's .ssp built from the session's plant FMUs and freshly built controller FMUs, native
    and Python (once)."""
    return _transposition_package(str(Path(plant_fmus[2]).parent))


def add_members(path: Path, members: dict[str, "bytes | int"], level: int = 1) -> Path:
    """Append members to an archive: bytes as they are, an int as that many zero bytes (streamed,
    deflated: a compression bomb without holding it in memory)."""
    with zipfile.ZipFile(path, "a", zipfile.ZIP_DEFLATED, compresslevel=level) as zf:
        for name, data in members.items():
            if isinstance(data, bytes):
                zf.writestr(name, data)
                continue
            with zf.open(name, "w", force_zip64=True) as f:
                chunk = bytes(2**24)
                for start in range(0, data, len(chunk)):
                    f.write(chunk[:min(len(chunk), data - start)])
    return path


def with_parameter_value(package: Path, member: str, name: str, value: float, out: Path) -> Path:
    """A copy of ``package`` in which the .ssv ``member`` gives the Real parameter ``name`` the value
    ``value`` (a user's edit of the package, read back by any SSP importer)."""
    from lxml import etree

    from satfmu.ssp.schema import NS

    with zipfile.ZipFile(package) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == member:
                root = etree.fromstring(data)
                found = root.findall(f".//{{{NS['ssv']}}}Parameter[@name='{name}']/{{{NS['ssv']}}}Real")
                assert len(found) == 1, f"{member}: no Real parameter {name}"
                found[0].set("value", repr(float(value)))
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            dst.writestr(info, data)
    return out


def nested_package(path: Path) -> Path:
    """The oscillator with the spring inside a sub-system ``sub`` (connectors ``xin``, ``Fout``): our reader
    flattens it to components ``sub.spring`` and ``mass``; importers that read flat systems only refuse it."""
    sub = ('<ssd:System name="sub"><ssd:Connectors>'
           '<ssd:Connector name="xin" kind="input"><ssc:Real/></ssd:Connector>'
           '<ssd:Connector name="Fout" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>'
           '<ssd:Elements><ssd:Component name="spring" source="resources/SatfmuTestSpring.fmu">'
           + SPRING_CONNECTORS + '</ssd:Component></ssd:Elements><ssd:Connections>'
           '<ssd:Connection startConnector="xin" endElement="spring" endConnector="x"/>'
           '<ssd:Connection startElement="spring" startConnector="F" endConnector="Fout"/>'
           '</ssd:Connections></ssd:System>')
    mass = '<ssd:Component name="mass" source="resources/SatfmuTestMass.fmu">' + MASS_CONNECTORS + '</ssd:Component>'
    body = ('<ssd:System name="top"><ssd:Elements>' + sub + mass + '</ssd:Elements><ssd:Connections>'
            '<ssd:Connection startElement="mass" startConnector="x" endElement="sub" endConnector="xin"/>'
            '<ssd:Connection startElement="sub" startConnector="Fout" endElement="mass" endConnector="F"/>'
            '</ssd:Connections></ssd:System>')
    return write_package(path, {"SystemStructure.ssd": ssd(body)})
