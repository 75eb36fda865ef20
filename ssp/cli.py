"""The ``satfmu run`` and ``satfmu validate`` sub-commands (registered in satfmu/cli.py COMMANDS)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return x


def _fraction(text: str) -> float:
    """--uncertainty: a number, checked as the controller checks model.uncertainty (one rule)."""
    from satfmu.controller.internal_model import UncertaintyError, check_uncertainty

    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    try:
        return check_uncertainty(x)
    except UncertaintyError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _wheel_failure(text: str) -> tuple[int, float]:
    """K@T: wheel K (1..4) fails at T seconds."""
    wheel, sep, when = text.partition("@")
    try:
        k, t = int(wheel), float(when)
    except ValueError:
        k, t = 0, float("nan")
    if not sep or k not in (1, 2, 3, 4) or not (t >= 0.0 and t < float("inf")):
        raise argparse.ArgumentTypeError(f"expected K@T, wheel K in 1..4 failing at T >= 0 s (e.g. 1@20), got {text!r}")
    return k, t


def _stem(text: str) -> str:
    """--name: a plain file name, so that the results stay in --out."""
    from .results import OutputError, check_stem

    try:
        return check_stem(text)
    except OutputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _fmu_option(text: str) -> tuple[str, Path]:
    """COMPONENT=PATH of --fmu: the study's component (controller or plant) and an existing .fmu file."""
    from .cases import CONTROLLER, PLANT

    name, sep, path = text.partition("=")
    name, path = name.strip(), Path(path.strip())
    if not sep or name not in (CONTROLLER, PLANT) or not str(path) or path.suffix.lower() != ".fmu":
        raise argparse.ArgumentTypeError(f"expected {CONTROLLER}=PATH or {PLANT}=PATH with PATH an .fmu file, "
                                         f"e.g. --fmu controller=my_controller.fmu; got {text!r}")
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{path}: no such FMU file")
    return name, path


def _setting(text: str) -> tuple[str, str]:
    """COMPONENT.VARIABLE=VALUE of --set (the value is converted to the variable's type by the master)."""
    name, sep, value = text.partition("=")
    name, value = name.strip(), value.strip()
    if not sep or "." not in name or not value:
        raise argparse.ArgumentTypeError(f"expected COMPONENT.VARIABLE=VALUE, e.g. controller.gain.pos.kp_bar=2.0, "
                                         f"got {text!r}")
    return name, value


def add_parameter_options(p: argparse.ArgumentParser, what: str = "this run") -> None:
    """``--set COMPONENT.VARIABLE=VALUE`` (repeatable) and ``--params FILE``: parameter values for the
    co-simulations of a command (:mod:`satfmu.ssp.overrides`); read with :func:`parameter_values`.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    what : str, optional
        What the values are for, in the help texts (default ``"this run"``).
    """
    p.add_argument("--set", action="append", type=_setting, default=[], metavar="COMPONENT.VARIABLE=VALUE",
                   help=f"set a parameter of {what}, e.g. --set controller.gain.pos.kp_bar=2.0 --set "
                        f"plant.base.mass=2100 (repeatable; checked against the FMU's variables, types and ranges; "
                        f"the values go into the metrics; wins over --params)")
    p.add_argument("--params", type=Path, default=None, metavar="FILE",
                   help=f"parameter values of {what} from a JSON or TOML file: "
                        f'{{"controller.gain.pos.kp_bar": 2.0}}, by component {{"plant": {{"base.mass": 2100}}}}, or a '
                        f"full parameter set in the shape of plant/reference_model.json (docs/parameters.md)")


def parameter_values(args: argparse.Namespace) -> dict:
    """The merged ``--params`` and ``--set`` values of a command's arguments (ParameterFileError if bad).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments, with ``params`` and ``set``.

    Returns
    -------
    dict
        ``component.variable`` -> value, ``--set`` winning over ``--params``.

    Raises
    ------
    ParameterFileError
        When the file or a ``--set`` item is bad (:func:`satfmu.ssp.overrides.parameter_values`).
    """
    from .overrides import parameter_values as merge

    return merge(args.params, args.set)


def add_run_options(p: argparse.ArgumentParser, *, unset: bool = False, step: float | None = None) -> None:
    """``--master``, ``--step``, ``--stop``, ``--fmi``: how the commands that co-simulate run each
    co-simulation, with one validation. ``unset``: no defaults (a campaign file decides); ``step``: a
    default step instead of the package's.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    unset : bool, optional
        No defaults, keyword only (default False).
    step : float, optional
        The default of ``--step``, keyword only; None for the package's.
    """
    from .master import ALGORITHMS

    p.add_argument("--master", choices=list(ALGORITHMS), default=None if unset else "jacobi",
                   help="Jacobi (both FMUs step from the same values) or Gauss-Seidel (controller first, the plant "
                        "sees its fresh outputs); default jacobi")
    p.add_argument("--step", type=_positive, default=step, metavar="H",
                   help=f"communication step in s (default {step:g})" if step is not None else
                        "communication step in s (default: the package's, 0.01)")
    p.add_argument("--stop", type=_positive, default=None, metavar="T",
                   help="stop time in s (default: the package's default experiment, the 60 s mission)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=None if unset else 2,
                   help="FMI version of the FMUs (default 2)")


def add_controller_option(p: argparse.ArgumentParser, default: str | None = "") -> None:
    """``--controller c|python``: which controller FMU runs (the commands that co-simulate share it).
    ``default``: "" = the project's default controller; None = unset (a campaign file decides).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    default : str or None, optional
        The option's default: ``""`` the project's default controller, None unset.
    """
    from .cases import CONTROLLER_LABELS, CONTROLLERS, DEFAULT_CONTROLLER

    p.add_argument("--controller", choices=list(CONTROLLERS), default=DEFAULT_CONTROLLER if default == "" else default,
                   help="controller FMU: " + "; ".join(f"{k} = {v}" for k, v in CONTROLLER_LABELS.items())
                        + f". Both compute the same numbers (default {DEFAULT_CONTROLLER})")


def add_format_option(p: argparse.ArgumentParser, default: str = "csv") -> None:
    """``--format csv|mat|npz``: the file format of the time series a run writes (docs/results.md).

    Parameters
    ----------
    p : argparse.ArgumentParser
        The command's parser.
    default : str, optional
        The option's default (``"csv"``).
    """
    from .results import FORMATS

    p.add_argument("--format", choices=list(FORMATS), default=default,
                   help="time series file: csv = <name>.csv (plain, one header line) with the units in "
                        "<name>.units.json; mat = <name>.mat for MATLAB (one variable per signal, a units struct, the "
                        "metrics); npz = <name>.npz, compressed float64 for NumPy (about 40 %% of the CSV). The "
                        f"metrics are always in <name>_metrics.json (default {default})")


def _fmt(v) -> str:
    if isinstance(v, list):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def cmd_run(args: argparse.Namespace) -> int:
    from .cases import Case
    from .interface import ModelInfo
    from .master import MasterError
    from .reader import SSPError
    from .results import result_paths, units_path
    from .run import default_build_dir, run_case

    case = Case(args.method, args.uncertainty, compensated=args.tracking == "compensated",
                estimated_accel=args.base_accel == "estimated", wheel_failure=args.wheel_fail)
    if args.ssp is None:                # the study's package: built first when needed, as every command does
        from satfmu.build import ensure_built
        ensure_built()
    out = args.out if args.out is not None else default_build_dir() / "runs"
    fmus = dict(args.fmu)
    if len(fmus) < len(args.fmu):
        print("satfmu run: --fmu names a component twice", file=sys.stderr)
        return 2
    who = "_".join(Path(fmus[k]).stem for k in sorted(fmus)) or args.controller
    stem = args.name or f"{case.name}_{who}_{args.master.replace('-', '_')}_fmi{args.fmi}"
    try:
        result = run_case(case, fmi=args.fmi, controller=args.controller, master=args.master, step=args.step,
                          format=args.format,
                          stop=args.stop, ssp=args.ssp, out=out, stem=stem, progress=not args.no_progress,
                          fmus=fmus, report=lambda line: print(f"satfmu run: warning: {line}", file=sys.stderr),
                          parameters=parameter_values(args))
    except MasterError as err:
        if err.result is None:           # refused before it started: bad step, stop time, parameter
            print(f"satfmu run: {err}", file=sys.stderr)
            return 2
        print(f"satfmu run: the co-simulation stopped: {err}", file=sys.stderr)
        series, js = result_paths(out, stem, format=args.format)
        print(f"satfmu run: partial results ({len(err.result)} rows) written to {series} and {js}", file=sys.stderr)
        return 1
    except (FileNotFoundError, SSPError, ValueError) as exc:   # OutputError too: --out unusable or busy
        print(f"satfmu run: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        print(f"satfmu run: cannot write the results in {out}: {exc}", file=sys.stderr)
        return 1
    m = result.metrics()
    ran = (f"{args.controller} controller" if "controller" in m
           else f"controller {ModelInfo.from_dict(m['controller_model']).label()}")
    if fmus.get("plant"):
        ran += f", plant {ModelInfo.from_dict(m['plant_model']).label()}"
    print(f"{m['label']}: {ran}, {m['master']} master, h = {m['step_s']:g} s, "
          f"FMI {m['fmi_version']}, "
          f"0 to {m['end_time_s']:g} s in {m['wall_time_s']:.2f} s wall")
    for key in ("base_pos_absmax_mm", "base_att_absmax_deg", "target_pos_absmax_mm", "target_att_absmax_deg",
                "peak_thrust_N", "peak_thrust_cmd_N", "thrust_saturation_share", "peak_wheel_torque_Nm",
                "peak_wheel_torque_cmd_Nm", "wheel_saturation_share", "thruster_impulse_Ns"):
        if key in m:
            print(f"  {key:24s} {_fmt(m[key])}")
    for line in m.get("warnings", ()):
        print(f"satfmu run: WARNING: {line}", file=sys.stderr)
    series, js = result_paths(out, stem, format=args.format)
    written = [series] + ([units_path(series)] if args.format == "csv" else []) + [js]
    print("written: " + ", ".join(map(str, written)))
    return 0


def register_run(sub) -> None:
    from .cases import METHODS

    p = sub.add_parser(
        "run", help="run one co-simulation of the SSP package (CSV time series + JSON metrics)",
        description="Co-simulate the transposition study from the SSP package: the BaseController FMU and the "
                    "CombinedSystem plant FMU on a fixed communication step. Writes <out>/<name>.csv (time, then "
                    "one column per recorded output, named component.variable; their units, from the FMUs' "
                    "modelDescriptions, in <name>.units.json) or, with --format, <name>.mat / <name>.npz, and "
                    "<out>/<name>_metrics.json (maximum base and target errors, commanded and applied actuator "
                    "peaks, saturation shares, timing; docs/metrics.md). A WARNING line says when the plant "
                    "limited the thrust or wheel torque. If an FMU fails or a value becomes "
                    "non-finite the run stops with a message and the partial results are written.")
    p.add_argument("--method", choices=list(METHODS), default="ffpd",
                   help="base controller: ffpd = feedforward + PD (the paper's method), pd, backstepping "
                        "(default ffpd)")
    p.add_argument("--uncertainty", type=_fraction, default=0.0, metavar="U",
                   help="model uncertainty of the controller's internal model, a fraction (0.05 = 5 %%; default 0)")
    p.add_argument("--tracking", choices=("planned", "compensated"), default="planned",
                   help="arm tracking: planned = the joints follow the plan made for the desired base pose (the "
                        "paper's); compensated = solved again every step for the measured base pose, so that the "
                        "target follows its planned inertial path (default planned)")
    p.add_argument("--base-accel", choices=("zero", "estimated"), default="zero",
                   help="base acceleration in the FF+PD feedforward: zero, or estimated from the measured "
                        "velocities (default zero)")
    p.add_argument("--wheel-fail", type=_wheel_failure, default=None, metavar="K@T",
                   help="reaction wheel K (1..4) fails in the plant at T s (e.g. 1@20); the controller switches "
                        "to the backup wheel 4 when it sees the plant's wheel.ok[K] go to 0")
    add_parameter_options(p)
    add_run_options(p)
    add_controller_option(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help="output directory (default build/runs)")
    add_format_option(p)
    p.add_argument("--name", type=_stem, default=None,
                   help="file name stem, a plain name (default <case>_<controller>_<master>_fmi<N>). While the "
                        "run works it holds <out>/<name>.lock (a second run of that name is refused) and the "
                        "earlier results of that name are removed; an interrupted run (Ctrl-C, SIGTERM) writes "
                        "what it has as <name>.partial.csv and <name>.partial_metrics.json")
    p.add_argument("--ssp", type=Path, default=None,
                   help="the SSP package (default build/ssp/Transposition.ssp, built first if needed)")
    p.add_argument("--fmu", action="append", type=_fmu_option, default=[], metavar="COMPONENT=PATH",
                   help="run your own FMU in place of the package's controller or plant, e.g. --fmu "
                        "controller=my_controller.fmu (repeatable, once per component; the package is not "
                        "changed). It is checked before the run against the connectors the system connects "
                        "(missing ones are named); the package's parameter values it has no variable for are not "
                        "applied (a warning says how many); the run is labelled by its modelName, and by the "
                        "method only when it has the parameter 'method' (docs/own-controller.md, docs/own-plant.md)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)


def cmd_validate(args: argparse.Namespace) -> int:
    from .run import default_ssp
    from .validate import validate_path

    if args.path is None:               # the study's package: built first when needed, as every command does
        from satfmu.build import ensure_built
        ensure_built()
    path = args.path if args.path is not None else default_ssp()
    reports = validate_path(path, stop=args.stop, step=args.step, all_variants=args.all_variants)
    for r in reports:
        print(r.text())
    bad = [r for r in reports if not r.ok]
    n_checks = sum(len(r.checks) for r in reports)
    n_failed = sum(not c.ok for r in reports for c in r.checks)
    if bad:
        print(f"VERDICT: FAILED - {n_failed} of {n_checks} checks failed in {len(bad)} of {len(reports)} file(s)")
        return 1
    print(f"VERDICT: OK - {n_checks} checks passed for {len(reports)} file(s)")
    return 0


def register_validate(sub) -> None:
    p = sub.add_parser(
        "validate", help="check FMUs and SSP packages: schemas, fmpy validation, a short run",
        description="Validate an SSP package (SSP 1.0 schemas of every .ssd/.ssv/.ssm, every variant read and "
                    "wired, parameter bindings applied, fmpy validation of every FMU, a short co-simulation), an "
                    "FMU (fmpy validation and a short standalone run) or every .ssp and .fmu below a directory. "
                    "Prints a verdict; exit status 0 when everything passes.")
    p.add_argument("path", nargs="?", type=Path, default=None,
                   help="an .ssp, .ssd, .fmu or a directory (default: the study's package <build>/ssp/Transposition.ssp, "
                        "built first if needed)")
    p.add_argument("--stop", type=_positive, default=1.0, metavar="T",
                   help="length of the short run in s (default 1; FMUs alone: at most 0.1)")
    p.add_argument("--step", type=_positive, default=None, metavar="H", help="communication step of the short run")
    p.add_argument("--all-variants", action="store_true", help="run every variant, not only SystemStructure.ssd")
    p.set_defaults(func=cmd_validate)
