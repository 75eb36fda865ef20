"""The `satfmu analyze` command: its options, the parameter settings, the one-line errors and the margin
table it prints. The analysis itself is :mod:`.report`.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

from ..errors import AnalysisError, FMUError
from .channels import DELAY_MODELS, LoopAssumptions
from .report import DEFAULT_OUT, MISSION_TIMES, write_report
from satfmu.plant.parameters import ParameterError


def _cmd_analyze(args: argparse.Namespace) -> int:
    from satfmu.ssp.overrides import ParameterFileError

    from .parameter_settings import analysis_parameters

    try:
        params, record = analysis_parameters(args.params, args.set)
        if record["ignored_parameters"]:
            print(f"satfmu analyze: not part of the linear analysis, not used: "
                  f"{', '.join(record['ignored_parameters'])}", file=sys.stderr)
        given = {"thruster_lag_s": args.thruster_lag, "wheel_lag_s": args.wheel_lag, "delay_s": args.delay,
                 "delay_model": args.delay_model, "pade_order": args.pade_order}
        asm = LoopAssumptions.from_parameters(params, **{k: v for k, v in given.items() if v is not None})
        times = () if args.no_mission else tuple(args.mission_times)
        if args.fmu_dir is None:        # the study's FMUs: built first when needed, as every command does
            from satfmu.build import ensure_built
            ensure_built()
        path = write_report(args.out, params=params, fmu_dir=args.fmu_dir, fmi_version=args.fmi, asm=asm,
                            mission_times=times, settle_s=args.settle, record=record,
                            progress=lambda m: print(f"satfmu analyze: {m}", file=sys.stderr))
    except (ParameterError, ParameterFileError, AnalysisError, FMUError) as exc:
        print(f"satfmu analyze: {exc}", file=sys.stderr)
        return 2
    doc = json.loads((path.parent / "analysis.json").read_text())
    print(f"{'channel':8s} {'GM dB':>8s} {'w_pc':>8s} {'PM deg':>8s} {'w_gc':>8s} {'DM s':>8s} {'Ms':>6s} "
          f"{'zeta':>6s} {'wn':>6s}")
    for n, c in doc["channels"].items():
        print(f"{n:8s} {c['gain_margin_db']:8.2f} {c['phase_crossover_rad_s']:8.2f} {c['phase_margin_deg']:8.2f} "
              f"{c['gain_crossover_rad_s']:8.3f} {c['delay_margin_s']:8.3f} {c['Ms']:6.3f} {c['zeta']:6.3f} "
              f"{c['wn_rad_s']:6.3f}")
    bad = [c["check"] for c in doc["reference_checks"] if not c["ok"]]
    print(f"reference checks: {len(doc['reference_checks']) - len(bad)}/{len(doc['reference_checks'])} ok"
          + (f" (failed: {', '.join(bad)})" if bad else ""))
    print(f"report: {path}")
    return 0


def register(sub) -> None:
    """Add the `analyze` sub-command (registered in satfmu/cli.py COMMANDS).

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-parsers of the ``satfmu`` parser.
    """
    p = sub.add_parser("analyze", help="linearise the plant FMU; margins, sensitivity, error bound; JSON + HTML report",
                       description="Linearise the CombinedSystem plant FMU through its Model Exchange interface, "
                                   "analyse the six base channels with python-control (gain and phase margins, "
                                   "delay margin, Ms, Mt, bandwidth, poles, damping), the sensitivity to mass and "
                                   "inertia uncertainty, the Eq. 44 error bound against a closed-loop run of the "
                                   "FMU, and the linear model against the FMU; writes analysis.json and a "
                                   "self-contained analysis.html.")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--fmu-dir", type=Path, default=None, help="folder of the plant FMUs (default: fmus in the build folder, built "
                                                                  "first if needed)")
    p.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version of the plant FMU to analyse")
    d = {f.name: f.default for f in dataclasses.fields(LoopAssumptions)}     # one place for these defaults
    p.add_argument("--thruster-lag", type=float, default=None,
                   help=f"thruster time constant in s (default {d['thruster_lag_s']:g})")
    p.add_argument("--wheel-lag", type=float, default=None,
                   help=f"reaction-wheel time constant in s (default {d['wheel_lag_s']:g})")
    p.add_argument("--delay", type=float, default=None, help="loop delay in s (default: the control period)")
    p.add_argument("--delay-model", choices=DELAY_MODELS, default=None,
                   help=f"pade: Pade approximant of e^-sT; zoh: the sampled-data loop with a zero-order hold "
                        f"(default {d['delay_model']})")
    p.add_argument("--pade-order", type=int, default=None,
                   help=f"order of the Pade approximant (default {d['pade_order']})")
    p.add_argument("--settle", type=float, default=90.0,
                   help="length of the closed-loop run for the error bound, s (default 90: the slowest "
                        "closed-loop mode, 0.138 rad/s, decays by e^-12)")
    p.add_argument("--mission-times", type=float, nargs="+", default=list(MISSION_TIMES),
                   help="mission times at which the margins are recomputed (default 0 12.68 30 60)")
    p.add_argument("--no-mission", action="store_true", help="skip the margins along the mission (no planning)")
    from satfmu.ssp.cli import add_parameter_options
    add_parameter_options(p, "the analysis (expressed in the parameter set: plant values are the analysed model, "
                             "controller gains the PD law; the rest is reported as not used)")
    p.set_defaults(func=_cmd_analyze)
