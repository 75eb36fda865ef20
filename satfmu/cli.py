"""The ``satfmu`` command line: one sub-command per job of the toolchain."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from satfmu.errors import SatfmuError


def _cmd_model(args: argparse.Namespace) -> int:
    from satfmu.plant import ParameterError, build_model, load_parameters
    from satfmu.plant.summary import format_robot_summary, format_summary, robot_summary, summary

    try:
        if args.from_urdf is not None:
            from satfmu.plant.urdf import load_urdf
            s = robot_summary(load_urdf(args.from_urdf))
            print(json.dumps(s, indent=2) if args.json else format_robot_summary(s))
            return 0
        params = load_parameters(args.params)
        model = build_model(params)
    except ParameterError as exc:
        print(f"satfmu model: {exc}", file=sys.stderr)
        return 2
    if args.urdf is not None:
        from satfmu.plant.robot import from_parameters
        from satfmu.plant.urdf import write_urdf
        robot = from_parameters(params)
        path = write_urdf(robot, args.urdf)
        print(f"satfmu model: wrote {path} ({len(robot.links)} links, {len(robot.joints)} joints, "
              f"{robot.n_q} joint coordinates, {robot.total_mass:.6g} kg)")
    if args.actuators is not None:
        from satfmu.plant.actuators import write_actuators
        path = write_actuators(params, args.actuators)
        print(f"satfmu model: wrote {path} ({len(params.thrusters)} thrusters, {len(params.wheels)} reaction wheels)")
    if args.urdf is not None or args.actuators is not None:
        return 0
    s = summary(model)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        print(format_summary(s))
    return 0


def _register_model(sub) -> None:
    p = sub.add_parser("model", help="print the reference model's summary (masses, composite inertia, reach)",
                       description="Load and validate a parameter set and print its headline numbers: masses, "
                                   "payload ratio, system centre of mass, the locked 6x6 composite inertia about "
                                   "the base CoM at t = 0, and whether Arm-a reaches the whole mission path.")
    p.add_argument("--params", type=Path, default=None,
                   help="parameter file (JSON); default: the reference set plant/reference_model.json")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--urdf", type=Path, default=None, metavar="OUT.urdf",
                     help="write the parameter set's combined system as a URDF file (target and camera merged "
                          "into the last links, Arm-b's passive joints as mimics) instead of the summary")
    out.add_argument("--from-urdf", type=Path, default=None, metavar="IN.urdf",
                     help="print the summary of a URDF robot instead (masses, joints, joint coordinates, "
                          "frames); --params is then not used")
    p.add_argument("--actuators", type=Path, default=None, metavar="OUT.json",
                   help="write the parameter set's thrusters and reaction wheels as an actuators file of "
                        "`satfmu build --urdf` (docs/urdf-plant.md) instead of the summary (with --urdf: both)")
    p.set_defaults(func=_cmd_model)


#: Each entry adds one sub-command: a function taking argparse's sub-parsers,
#: or "module:function" imported lazily (so `satfmu model` never needs a compiler).
COMMANDS: list = [
    _register_model,
    "satfmu.build:register",
    "satfmu.ssp.cli:register_run",
    "satfmu.ssp.cli:register_validate",
    "satfmu.analysis.report_cli:register",
    "satfmu.analysis.paper:register",
    "satfmu.analysis.montecarlo.cli:register",
]


def build_parser() -> argparse.ArgumentParser:
    from satfmu.build import resolve

    parser = argparse.ArgumentParser(
        prog="satfmu",
        description="FMI co-simulation of base pose stabilisation of a dual-arm space robot "
                    "while it transposes a captured satellite (Hu et al., Sensors 2026).")
    from satfmu import __version__

    parser.add_argument("--version", action="version", version=f"satfmu {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for entry in COMMANDS:
        (resolve(entry) if isinstance(entry, str) else entry)(sub)
    return parser


class _Terminate:
    """SIGTERM as an interrupt: the commands clean up as after Ctrl-C (temporary folders, partial
    results) and :func:`main` returns 143 instead of 130."""

    def __init__(self):
        self.received = False

    def __call__(self, signum, frame):
        self.received = True
        raise KeyboardInterrupt


class _Interrupt:
    """SIGINT as Python's default handler does it (KeyboardInterrupt), remembered: an interrupt raised
    where Python only reports it (a weakref callback of importlib's module locks while the commands
    are imported: "Exception ignored in ...") is lost to the code, so :func:`main` looks here when
    the command has returned and ends with 130 all the same, without that report."""

    def __init__(self):
        self.received = False

    def __call__(self, signum, frame):
        self.received = True
        raise KeyboardInterrupt

    def unraisable(self, previous):
        def hook(info):
            if info.exc_type is KeyboardInterrupt and self.received:
                return               # counted above; main says "interrupted"
            previous(info)
        return hook


def _stopped(command: str, term: _Terminate) -> int:
    print(f"{command}: {'terminated' if term.received else 'interrupted'}", file=sys.stderr)
    return 143 if term.received else 130


def main(argv: list[str] | None = None) -> int:
    """The ``satfmu`` program: parse `argv`, run the command, one line on stderr for a satfmu error.

    Parameters
    ----------
    argv : list of str, optional
        The arguments; default ``sys.argv[1:]`` (the program: SIGINT and SIGTERM then stay ignored
        after the command).

    Returns
    -------
    int
        The exit status: the command's, 2 for a satfmu error, 130 when interrupted, 143 when terminated.
    """
    import os
    import signal

    command = "satfmu"
    term, previous = _Terminate(), None
    interrupt, previous_int, previous_hook = _Interrupt(), None, sys.unraisablehook
    try:
        previous = signal.signal(signal.SIGTERM, term)
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            previous_int = signal.signal(signal.SIGINT, interrupt)
            sys.unraisablehook = interrupt.unraisable(previous_hook)
    except ValueError:      # not the main thread: SIGTERM and SIGINT keep their actions
        pass
    try:   # Ctrl-C while the commands are imported and registered is an interrupt too
        args = build_parser().parse_args(argv)
        command = f"satfmu {args.command}"
        status = args.func(args)
        return _stopped(command, term) if interrupt.received else status
    except SatfmuError as exc:   # a user's input or a failing FMU the command did not word itself: one line
        print(f"{command}: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into a reader that stopped early (`satfmu model | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        return _stopped(command, term)
    except Exception as exc:   # an interrupt that an extension module's import turned into an ImportError
        if not isinstance(exc.__cause__ or exc.__context__, KeyboardInterrupt):
            raise
        return _stopped(command, term)
    finally:
        if argv is None:   # the `satfmu` program: its work is done, the status stands - a Ctrl-C or
            # SIGTERM while the interpreter shuts down (default action restored) must not kill it
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
        else:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)
            if previous_int is not None:
                signal.signal(signal.SIGINT, previous_int)
            sys.unraisablehook = previous_hook


if __name__ == "__main__":
    sys.exit(main())
