"""``satfmu validate``: check FMUs and SSP packages (schemas, fmpy validation, a short run)."""
from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from .master import Master, MasterError
from .reader import DEFAULT_VARIANT, SSPError, list_variants, open_package, read_ssp
from .schema import validate_ssp
from .system import Component, SystemDescription


@dataclass
class Check:
    name: str
    ok: bool
    detail: str = ""
    problems: list[str] = field(default_factory=list)


@dataclass
class Report:
    path: Path
    checks: list[Check] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    def add(self, name: str, problems: list[str], detail: str = "") -> Check:
        c = Check(name, not problems, detail, problems)
        self.checks.append(c)
        return c

    def text(self, max_problems: int = 8) -> str:
        lines = [str(self.path)]
        for c in self.checks:
            lines.append(f"  {'ok  ' if c.ok else 'FAIL'}  {c.name}" + (f": {c.detail}" if c.detail else ""))
            for p in c.problems[:max_problems]:
                lines.append(f"          - {p}")
            if len(c.problems) > max_problems:
                lines.append(f"          - ... and {len(c.problems) - max_problems} more")
        return "\n".join(lines)


def _fmu_problems(path: Path) -> list[str]:
    from fmpy.validation import validate_fmu

    try:
        return [str(p) for p in validate_fmu(str(path))]
    except Exception as exc:
        return [f"fmpy could not validate it: {exc}"]


def _short_run(system: SystemDescription, stop: float, step: float | None) -> tuple[list[str], str]:
    h = step or system.step_size or 0.01
    t_end = system.start_time + max(1, round(stop / h)) * h
    try:
        with Master(system) as m:
            r = m.run(stop_time=t_end, step=h, progress=False)
    except MasterError as err:
        return [str(err)], ""
    except Exception as exc:  # a broken FMU may fail in unexpected ways: report, don't crash
        return [f"{type(exc).__name__}: {exc}"], ""
    detail = f"{t_end:g} s at h = {h:g} s in {r.info['wall_time_s']:.2f} s wall"
    mt = r.metrics()
    if mt.get("base_pos_absmax_mm") is not None:
        detail += (f"; base deviation {max(mt['base_pos_absmax_mm']):.3g} mm, "
                   f"{max(mt['base_att_absmax_deg']):.3g} deg")
    return [], detail


def validate_package(path: Path, stop: float = 1.0, step: float | None = None,
                     all_variants: bool = False) -> Report:
    report = Report(path)
    schema = validate_ssp(path)
    report.add("SSP 1.0 schemas (SystemStructureDescription, ParameterValues, ParameterMapping)", schema)
    try:   # extracted once (limits checked first) for every variant; removed when validation ends
        package = open_package(path)
        variants = list_variants(path)
    except SSPError as exc:
        report.add("package", [str(exc)])
        return report
    systems: dict[str, SystemDescription] = {}
    try:
        with package:
            _check_variants(report, path, variants, systems, stop, step, all_variants)
    finally:
        systems.clear()
    return report


def _check_variants(report: Report, path: Path, variants: list[str], systems: dict[str, SystemDescription],
                    stop: float, step: float | None, all_variants: bool) -> None:
    problems, warnings = [], []
    for v in variants:
        try:
            systems[v] = read_ssp(path, v, validate=False)
            warnings += [f"{v}: {w}" for w in systems[v].warnings]
        except (SSPError, OSError) as exc:
            problems.append(f"{v}: {exc}")
    report.add(f"variants read and wired ({len(systems)} of {len(variants)})", problems,
               ", ".join(variants[:4]) + (" ..." if len(variants) > 4 else ""))
    report.add("parameter bindings applied", warnings,
               f"{sum(len(c.parameters) for s in systems.values() for c in s.components)} values")
    fmus = {}
    for s in systems.values():
        for c in s.components:
            fmus.setdefault(c.source, c.path)
    for source, fmu in fmus.items():
        report.add(f"FMU {source}: fmpy validation", _fmu_problems(fmu))
    runs = variants if all_variants else ([DEFAULT_VARIANT] if DEFAULT_VARIANT in systems else list(systems)[:1])
    for v in runs:
        if v in systems:
            probs, detail = _short_run(systems[v], stop, step)
            report.add(f"short co-simulation of {v}", probs, detail)


def validate_fmu_file(path: Path, stop: float = 0.1, step: float | None = None) -> Report:
    from fmpy import read_model_description

    report = Report(path)
    report.add("fmpy validation (schema, names, causality, model structure)", _fmu_problems(path))
    try:
        md = read_model_description(str(path))
    except Exception as exc:
        report.add("modelDescription.xml", [str(exc)])
        return report
    if md.coSimulation is None:
        report.add("Co-Simulation interface", ["the FMU has none: no standalone run"])
        return report
    h = step or (md.defaultExperiment.stepSize if md.defaultExperiment and md.defaultExperiment.stepSize
                 else 0.01)
    system = SystemDescription(md.modelName, [Component("fmu", path.name, path)], [], 0.0, None, float(h),
                               path)
    probs, detail = _short_run(system, stop, float(h))
    report.add("standalone run with its start values (inputs unconnected)", probs, detail)
    return report


def validate_path(path: str | Path, stop: float = 1.0, step: float | None = None,
                  all_variants: bool = False) -> list[Report]:
    """The reports of ``satfmu validate PATH``: an FMU, an .ssp or .ssd package, or every .ssp and .fmu below a folder.

    Parameters
    ----------
    path : str or Path
        What to validate.
    stop : float, optional
        The stop time of the short runs (s, default 1; at most 0.1 for a single FMU).
    step : float, optional
        The communication step; default the package's.
    all_variants : bool, optional
        Run every .ssd variant of a package, not only the default (default False).

    Returns
    -------
    list of Report
        One report per FMU or package; a path that cannot be validated gives one failing report.
    """
    path = Path(path)
    if not path.exists():
        r = Report(path)
        r.add("exists", [f"{path}: no such file or directory"])
        return [r]
    if path.suffix == ".fmu":
        return [validate_fmu_file(path, min(stop, 0.1), step)]
    if path.suffix in (".ssp", ".ssd") or (path.is_dir() and (path / DEFAULT_VARIANT).is_file()):
        if path.suffix == ".ssp" and not zipfile.is_zipfile(path):
            r = Report(path)
            r.add("archive", [f"{path}: not a ZIP archive"])
            return [r]
        return [validate_package(path, stop, step, all_variants)]
    if path.is_dir():
        found = sorted(path.rglob("*.ssp")) + sorted(path.rglob("*.fmu"))
        if not found:
            r = Report(path)
            r.add("contents", [f"{path}: no .ssp or .fmu files below it"])
            return [r]
        return [rep for f in found for rep in validate_path(f, stop, step, all_variants)]
    r = Report(path)
    r.add("type", [f"{path}: expected an .ssp, .ssd, .fmu or a directory"])
    return [r]
