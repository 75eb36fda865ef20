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
import re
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
           ("tests/test_master_couplings.py",)),      # the values stay right; the in-place slice is lost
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
    # -- the dynamics core (fmu_src/core/satdyn.c, satdyn_model.c, spatial.h) ---------------------
    Mutant("core: Newton-Euler backward pass subtracts a link's wrench", "fmu_src/core/satdyn.c",
           "tail[k] += wr[i][k];", "tail[k] -= wr[i][k];",
           ("tests/test_core.py", "-k", "forward_dynamics_and_reaction")),
    Mutant("core: D-H row rotation transposed", "fmu_src/core/satdyn.c",
           "R[0] = ct; R[1] = -st * ca; R[2] = st * sa;\n    R[3] = st; R[4] = ct * ca;  R[5] = -ct * sa;\n"
           "    R[6] = 0;  R[7] = sa;       R[8] = ca;",
           "R[0] = ct; R[1] = st; R[2] = 0;\n    R[3] = -st * ca; R[4] = ct * ca;  R[5] = sa;\n"
           "    R[6] = st * sa;  R[7] = -ct * sa;       R[8] = ca;",
           ("tests/test_core.py", "-k", "forward_dynamics_and_reaction or composite_inertia")),
    Mutant("core: composite inertia shifted with the unrotated first moment", "fmu_src/core/satdyn.c",
           "sp_inertia_shift(I, in->m, p, h);", "sp_inertia_shift(I, in->m, p, in->h);",
           ("tests/test_core.py", "-k", "composite_inertia or forward_dynamics_and_reaction")),
    Mutant("core: backward pass skips the first joint of Arm-a", "fmu_src/core/satdyn.c",
           "for (int i = SAT_NA - 1; i >= 0; --i) {", "for (int i = SAT_NA - 1; i > 0; --i) {",
           ("tests/test_core.py", "-k", "forward_dynamics_and_reaction or composite_inertia")),
    Mutant("core: frame position advanced along the old x axis", "fmu_src/core/satdyn.c",
           "f->s[i] += row->a * xn + row->d * z;", "f->s[i] += row->a * x + row->d * z;",
           ("tests/test_core.py", "-k", "kinematics_and_jacobians")),
    Mutant("core: gyroscopic term w x I w with the wrong sign", "fmu_src/core/satdyn.c",
           "out[3 + i] = u[i] + Iwd[i] + g[i];", "out[3 + i] = u[i] + Iwd[i] - g[i];",
           ("tests/test_core.py", "-k", "forward_dynamics_and_reaction")),
    Mutant("core: Arm-b's backward pass stops before its first joint", "fmu_src/core/satdyn.c",
           "for (int n = NU - 1; n >= 0; --n) {", "for (int n = NU - 1; n > 0; --n) {",
           ("tests/test_core.py", "-k", "arm_b_alone or composite_inertia")),
    Mutant("core: lumped body's parallel axis with the other body's mass (Eq. 19)", "fmu_src/core/satdyn_model.c",
           "sp_parallel_axis(I, b2->mass, d2);", "sp_parallel_axis(I, b1->mass, d2);",
           ("tests/test_core.py", "-k", "composite_inertia or forward_dynamics_and_reaction")),
    Mutant("core: first moment from the unsymmetrised inertia's centre off by the mass", "fmu_src/core/satdyn_model.c",
           "out->mcom[i] = mass * com[i];", "out->mcom[i] = com[i];",
           ("tests/test_core.py", "-k", "forward_dynamics_and_reaction or momentum")),
    # -- the controller core (fmu_src/core/satctl.c) ---------------------------------------------
    Mutant("controller core: wheel allocation row with rw y and z swapped", "fmu_src/core/satctl.c",
           "map[3 * r + 1] * rw[1] + map[3 * r + 2] * rw[2];", "map[3 * r + 1] * rw[2] + map[3 * r + 2] * rw[1];",
           ("tests/test_controller_allocation.py",)),
    Mutant("controller core: wheel torque adds the thrusters' torque (Eq. 27)", "fmu_src/core/satctl.c",
           "rw[j] = T0[j] - tau[j];", "rw[j] = T0[j] + tau[j];",
           ("tests/test_controller_allocation.py",)),
    Mutant("controller core: wheel map without the minus of Eq. 28-29", "fmu_src/core/satctl.c",
           "m->wheel_map[c][i] = -(adj[i] / det);", "m->wheel_map[c][i] = (adj[i] / det);",
           ("tests/test_controller_allocation.py",)),
    Mutant("controller core: the -k thruster fires with the signed command", "fmu_src/core/satctl.c",
           "thrust[model->pair_minus[k]] = g < 0.0 ? 0.0 : g;", "thrust[model->pair_minus[k]] = g < 0.0 ? 0.0 : f;",
           ("tests/test_controller_allocation.py",)),
    Mutant("controller core: backup wheel 4 replaced by wheel 3", "fmu_src/core/satctl.c",
           "working[n] = 3;", "working[n] = 2;",
           ("tests/test_controller_core.py", "-k", "allocation_is_the_allocator")),
    Mutant("controller core: feedforward clipped to the lower bound from above", "fmu_src/core/satctl.c",
           "out->ff[i] = v > hi ? hi : v;", "out->ff[i] = v > hi ? lo : v;",
           ("tests/test_controller_core.py",)),
    Mutant("controller core: attitude damping gain halved", "fmu_src/core/satctl.c",
           "model->gain_de[3 + i][3 + j] = kd_o * J_b[3 * i + j];",
           "model->gain_de[3 + i][3 + j] = 0.5 * kd_o * J_b[3 * i + j];",
           ("tests/test_controller_core.py",)),
    Mutant("controller core: force to the base frame with R instead of R^T", "fmu_src/core/satctl.c",
           "F0[j] = out->cmd[0] * b.R[j] + out->cmd[1] * b.R[3 + j] + out->cmd[2] * b.R[6 + j];",
           "F0[j] = out->cmd[0] * b.R[3 * j] + out->cmd[1] * b.R[3 * j + 1] + out->cmd[2] * b.R[3 * j + 2];",
           ("tests/test_controller_core.py",)),
    # -- the plant FMU's actuators (fmu_src/plant_fmu/model.c) -----------------------------------
    Mutant("plant FMU: wheel torque above tau_max clipped to -tau_max", "fmu_src/plant_fmu/model.c",
           "tau = tau < -tmax ? -tmax : (tau > tmax ? tmax : tau);",
           "tau = tau < -tmax ? -tmax : (tau > tmax ? -tmax : tau);",
           ("tests/test_plant_fmu.py", "tests/test_plant_fmu_outputs.py", "tests/test_mutants_plant.py")),
    Mutant("plant FMU: speed limit cuts the braking torque", "fmu_src/plant_fmu/model.c",
           "(speed >= smax && tau > 0.0)", "(speed >= smax && tau < 0.0)",
           ("tests/test_plant_fmu.py", "-k", "speed_limit")),
    Mutant("plant FMU: wheel reaction on the base with the wrong sign", "fmu_src/plant_fmu/model.c",
           "T0[j] -= tau * a[j];", "T0[j] += tau * a[j];",
           ("tests/test_plant_fmu.py", "-k", "model_exchange_derivatives")),
    Mutant("plant FMU: thruster force limited at twice Fmax", "fmu_src/plant_fmu/model.c",
           "f = f < 0.0 ? 0.0 : (f > fmax ? fmax : f);", "f = f < 0.0 ? 0.0 : (f > 2.0 * fmax ? fmax : f);",
           ("tests/test_plant_fmu.py", "tests/test_plant_fmu_outputs.py", "tests/test_mutants_plant.py")),
    # -- the master's C loop (ssp/master_loop.c) -------------------------------------------------
    Mutant("master: Jacobi steps every slot before pushing its inputs (C loop)", "ssp/master_loop.c",
           "            for (int32_t i = 0; i < n_slots; ++i)\n                if (sm_push(&slots[i], i, v, k, t, f))\n"
           "                    return 1;\n            for (int32_t i = 0; i < n_slots; ++i)\n"
           "                if (sm_step(&slots[i], i, t, h, k, f))\n                    return 1;\n",
           "            for (int32_t i = 0; i < n_slots; ++i)\n                if (sm_step(&slots[i], i, t, h, k, f))\n"
           "                    return 1;\n            for (int32_t i = 0; i < n_slots; ++i)\n"
           "                if (sm_push(&slots[i], i, v, k, t, f))\n                    return 1;\n",
           ("tests/test_master_couplings.py",)),
    Mutant("master: recorded row one step early (C loop)", "ssp/master_loop.c",
           "double *row = rows + (k + 1) * n_cols;", "double *row = rows + k * n_cols;",
           ("tests/test_master_couplings.py", "tests/test_master.py")),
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


def _installed_layout(scratch: Path, worktree: bool) -> Path:
    """Export the sources into ``scratch/layout`` laid out as installed (``satfmu/controller/`` ...).

    mutmut names a mutant by the module its file's path gives, so the files must sit where the
    import ``satfmu.controller.laws`` finds them. The project's own ``satfmu/`` files are copied
    twice: as the package and at ``satfmu/satfmu/`` where ``fmu_src``'s bundler (its root is
    ``fmu_src/..``) reads them.

    Parameters
    ----------
    scratch : Path
        An empty scratch folder.
    worktree : bool
        Take the files of the work tree (tracked files, with their uncommitted edits) instead of HEAD.

    Returns
    -------
    Path
        The folder to run ``mutmut`` in (it holds ``pyproject.toml``, ``tests/``, ``docs/``).
    """
    src = scratch / "src"
    src.mkdir(parents=True)
    if worktree:
        files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True).stdout
        for name in filter(None, files.decode().split("\0")):
            if (ROOT / name).is_file():
                (src / name).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(ROOT / name, src / name)
        for f in (ROOT / "tests").glob("test_mutants_*.py"):   # new test files not yet committed
            shutil.copy2(f, src / "tests" / f.name)
    else:
        archive = subprocess.run(["git", "archive", "HEAD"], cwd=ROOT, check=True, capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=archive, check=True)
    layout = scratch / "layout"
    shutil.copytree(src / "satfmu", layout / "satfmu")
    shutil.copytree(src / "satfmu", layout / "satfmu" / "satfmu")
    for name in PACKAGES:
        shutil.copytree(src / name, layout / "satfmu" / name)
    for name in ("tests", "docs", "pyproject.toml", "README.md"):
        (shutil.copytree if (src / name).is_dir() else shutil.copy2)(src / name, layout / name)
    return layout


def run_mutmut(names: list[str], worktree: bool, keep: bool) -> int:
    """Run mutmut over the numerics ``[tool.mutmut]`` names and print the score per module.

    Parameters
    ----------
    names : list of str
        mutmut's mutant names or globs (``satfmu.controller.laws*``); empty for every mutant.
    worktree : bool
        Mutate the work tree's files instead of HEAD's (see :func:`_installed_layout`).
    keep : bool
        Keep the scratch folder (its ``layout/mutants/`` holds mutmut's results for ``mutmut show``).

    Returns
    -------
    int
        0, or mutmut's exit status when it failed.
    """
    mutmut = Path(sys.executable).with_name("mutmut")
    if not mutmut.exists():
        print("error: mutmut is not installed: pip install -e '.[dev]'", file=sys.stderr)
        return 2
    scratch = Path(tempfile.mkdtemp(prefix="satfmu_mutmut_"))
    try:
        layout = _installed_layout(scratch, worktree)
        env = {**os.environ, "SATFMU_BUILD_DIR": str(scratch / "build"), "PYTHONPATH": ""}
        t0 = time.perf_counter()
        proc = subprocess.run([str(mutmut), "run", *names], cwd=layout, env=env)
        if proc.returncode != 0:
            return proc.returncode
        out = subprocess.run([str(mutmut), "results", "--all", "true"], cwd=layout, env=env,
                             capture_output=True, text=True, check=True).stdout
        score: dict[str, list[int]] = {}
        survivors = []
        for line in out.splitlines():
            name, _, status = line.strip().rpartition(": ")
            if not name or status in ("not checked", "skipped"):
                continue
            module = name.split(".x", 1)[0].split(".xǁ", 1)[0]
            s = score.setdefault(module, [0, 0])
            s[0] += status in ("killed", "timeout", "segfault")
            s[1] += 1
            if status in ("survived", "no tests"):
                survivors.append(f"{name}: {status}")
        print(f"\nmutmut: {time.perf_counter() - t0:.0f} s; survivors:")
        print("\n".join(f"  {s}" for s in survivors) or "  none")
        print("\nmutation score (killed / mutants tested):")
        for module, (killed, total) in sorted(score.items()):
            print(f"  {module:28s} {killed}/{total}  {100.0 * killed / total:.0f} %")
        if keep:
            print(f"\nresults kept in {layout} (cd there; mutmut show NAME)")
        return 0
    finally:
        if not keep:
            shutil.rmtree(scratch, ignore_errors=True)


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
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-n", "0", "-p", "no:cacheprovider",
                               *(str(src / t) if t.startswith("tests/") else t for t in m.tests)],
                              cwd=scratch, env=env, capture_output=True, text=True, timeout=3600)
        if re.search(r"\.[ch]:\d+:\d+: error:", proc.stdout + proc.stderr):
            # the strict flags (-Werror) refused the edit: no test judged it, so it is not scored
            verdict = "NOT COMPILED: " + re.findall(r"\S+\.[ch]:\d+:\d+: error:.*", proc.stdout + proc.stderr)[0]
        elif proc.returncode == 0:
            verdict = "survived" + (f" (equivalent: {m.equivalent})" if m.equivalent else "")
        elif proc.returncode == 1:
            failed = [ln.split(" ", 1)[1].split(" - ")[0] for ln in proc.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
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
    p.add_argument("--mutmut", nargs="*", metavar="NAME", default=None,
                   help="instead of the hand-written mutants, run mutmut over the numerics that "
                        "pyproject.toml's [tool.mutmut] names (every mutant, or those NAMEs/globs, "
                        "e.g. 'satfmu.controller.laws*') and print the score per module")
    p.add_argument("--worktree", action="store_true",
                   help="with --mutmut: mutate the work tree's files (uncommitted edits and new "
                        "tests/test_mutants_*.py included) instead of HEAD's")
    args = p.parse_args(argv)
    if args.mutmut is not None:
        return run_mutmut(args.mutmut, args.worktree, args.keep)
    chosen = [m for m in MUTANTS if args.only is None or args.only in m.name]
    if args.list:
        for m in chosen:
            print(f"{m.name}  [{m.file}]" + ("  (equivalent)" if m.equivalent else ""))
        return 0
    score: dict[str, list[int]] = {}
    for m in chosen:
        verdict, seconds = run(m, args.keep)
        print(f"{m.name}: {verdict} ({seconds:.0f} s)", flush=True)
        if m.equivalent or verdict.startswith(("NOT APPLIED", "NOT COMPILED", "ERROR")):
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
