"""Planted bugs (mutants) against the test suite: a developer's check, not part of CI.

Each mutant is one small edit of the sources (a sign, an operand, an order, a skipped step) that
a test should notice. For every mutant this script exports the committed tree (``git archive
HEAD``) into a scratch folder, applies the edit there, and runs the tests named for it against
that copy (``PYTHONPATH`` points at the copy, so the editable install is not used; the C sources
are compiled from the copy into its own build folder). A mutant is *killed* when a test fails,
*survives* when they all pass. The script prints one line per mutant and the score per package.

    .venv/bin/python bench/mutants.py                  # every mutant
    .venv/bin/python bench/mutants.py --only master    # those whose name contains "master"
    .venv/bin/python bench/mutants.py --list

A surviving mutant is either a missing test (write it) or equivalent (it cannot change any
result: say why in its ``equivalent`` field, which the score leaves out).
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("plant", "controller", "ssp", "analysis", "fmu_src")


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str                 # path in the repository
    old: str                  # text replaced (must occur exactly once)
    new: str
    tests: tuple              # pytest arguments (files, -k expressions)
    equivalent: str = ""      # why it cannot change a result (then it is not scored)

    @property
    def package(self) -> str:
        top = self.file.split("/", 1)[0]
        return f"{top} (C)" if self.file.endswith((".c", ".h")) else top


MUTANTS: tuple[Mutant, ...] = (
    # -- the master (ssp/master.py, ssp/master_loop.c) -------------------------------------------
    Mutant("master: Gauss-Seidel in reverse order (C loop)", "ssp/master_loop.c",
           "for (int32_t i = 0; i < n_slots; ++i)\n                if (sm_push(&slots[i], i, v, k, t, f) || sm_step",
           "for (int32_t i = n_slots - 1; i >= 0; --i)\n                if (sm_push(&slots[i], i, v, k, t, f) || sm_step",
           ("tests/test_master_couplings.py",)),
    Mutant("master: Gauss-Seidel in reverse order (Python loop)", "ssp/master.py",
           "for push, step, pull in zip(pushes, steps, pulls):",
           "for push, step, pull in reversed(list(zip(pushes, steps, pulls))):",
           ("tests/test_master_couplings.py",)),
    Mutant("master: connection offset subtracted (C loop)", "ssp/master_loop.c",
           "s->in_buf[j] * s->in_fac[j] + s->in_off[j]", "s->in_buf[j] * s->in_fac[j] - s->in_off[j]",
           ("tests/test_master_couplings.py",)),
    Mutant("master: connection offset subtracted (Python loop)", "ssp/master.py",
           "np.add(buf, off, out=buf)", "np.subtract(buf, off, out=buf)",
           ("tests/test_master_couplings.py",)),
    Mutant("master: inputs not re-sorted by source", "ssp/master.py",
           "order = sorted(range(len(s.in_src)), key=lambda i: s.in_src[i])",
           "order = list(range(len(s.in_src)))",
           ("tests/test_master_couplings.py", "tests/test_master.py"),
           equivalent="the sort only lets contiguous sources skip the gather: without it the inputs are "
                      "gathered by index, the same values (a slower path, not a different result)"),
    # -- the controller's frame change (controller/base_controller.py) ---------------------------
    Mutant("controller: body wrench with R instead of R^T (Python reference)", "controller/base_controller.py",
           "body = u.reshape(2, 3) @ R ", "body = u.reshape(2, 3) @ R.T ",
           ("tests/test_controller_allocation.py",)),
    # -- the plant's integrators (fmu_src/fmi/cosimulation.c) ------------------------------------
    Mutant("plant: fixed-step RK4's fourth stage from the second slope", "fmu_src/fmi/cosimulation.c",
           "xs[j] = x[j] + dt * k3[j];", "xs[j] = x[j] + dt * k2[j];",
           ("tests/test_plant_integration.py",)),
    Mutant("plant: RK4(3)'s fourth stage from the second slope", "fmu_src/fmi/cosimulation.c",
           "{0.0, 0.0, 1.0}, {1.0 / 6.0, 1.0 / 3.0", "{0.0, 1.0, 0.0}, {1.0 / 6.0, 1.0 / 3.0",
           ("tests/test_plant_integration.py",)),
    Mutant("plant: Dormand-Prince's fifth-order weight b3 off", "fmu_src/fmi/cosimulation.c",
           "{35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0}",
           "{35.0 / 384.0, 0.0, 501.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0}",
           ("tests/test_plant_integration.py",)),
)


def _export(scratch: Path) -> Path:
    src = scratch / "src"
    src.mkdir(parents=True)
    archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    pkg = scratch / "pkg" / "satfmu"
    shutil.copytree(src / "satfmu", pkg)
    for name in PACKAGES:
        (pkg / name).symlink_to(src / name, target_is_directory=True)
    return src


def run(m: Mutant, keep: bool = False) -> tuple[str, float]:
    scratch = Path(tempfile.mkdtemp(prefix="satfmu_mutant_"))
    t0 = time.perf_counter()
    try:
        src = _export(scratch)
        path = src / m.file
        text = path.read_text()
        if text.count(m.old) != 1:
            return f"NOT APPLIED ({m.old!r} occurs {text.count(m.old)} times in {m.file})", 0.0
        path.write_text(text.replace(m.old, m.new))
        # run from the scratch folder (not the copy's root, whose satfmu/ would shadow the mapped package)
        env = {**os.environ, "PYTHONPATH": str(scratch / "pkg"), "SATFMU_BUILD_DIR": str(scratch / "build")}
        check = subprocess.run([sys.executable, "-c", "import satfmu.ssp.master as m; print(m.__file__)"],
                               cwd=scratch, env=env, capture_output=True, text=True)
        if not check.stdout.startswith(str(scratch)):
            return f"ERROR: the copy is not the one imported ({check.stdout.strip()}{check.stderr[-300:]})", 0.0
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                               *(str(src / t) if t.startswith("tests/") else t for t in m.tests)],
                              cwd=scratch, env=env, capture_output=True, text=True, timeout=3600)
        if proc.returncode == 0:
            verdict = "survived" + (f" (equivalent: {m.equivalent})" if m.equivalent else "")
        elif proc.returncode == 1:
            failed = [ln.split(" ", 1)[1].split(" - ")[0] for ln in proc.stdout.splitlines() if ln.startswith("FAILED")]
            verdict = "killed by " + (failed[0] if failed else "a failing test")
        else:
            verdict = f"ERROR (pytest exit {proc.returncode}): {proc.stdout[-400:]}{proc.stderr[-400:]}"
        return verdict, time.perf_counter() - t0
    finally:
        if not keep:
            shutil.rmtree(scratch, ignore_errors=True)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", default=None, help="run the mutants whose name contains this text")
    p.add_argument("--list", action="store_true", help="list the mutants and exit")
    p.add_argument("--keep", action="store_true", help="keep the scratch folders")
    args = p.parse_args(argv)
    chosen = [m for m in MUTANTS if args.only is None or args.only in m.name]
    if args.list:
        for m in chosen:
            print(f"{m.name}  [{m.file}]" + ("  (equivalent)" if m.equivalent else ""))
        return 0
    score: dict[str, list[int]] = {}
    for m in chosen:
        verdict, seconds = run(m, args.keep)
        print(f"{m.name}: {verdict} ({seconds:.0f} s)", flush=True)
        if m.equivalent or verdict.startswith(("NOT APPLIED", "ERROR")):
            continue
        s = score.setdefault(m.package, [0, 0])
        s[0] += verdict.startswith("killed")
        s[1] += 1
    print("\nmutation score (killed / scored mutants):")
    for package, (killed, total) in sorted(score.items()):
        print(f"  {package:12s} {killed}/{total}  {100.0 * killed / total:.0f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
