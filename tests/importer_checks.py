"""What the importer tests of both C FMUs (tests/test_controller_c_fmu.py, tests/test_plant_fmu_importers.py)
check alike: a binary rebuilt from the FMU's own sources, a run in libcosim, a plain C host under
valgrind, and two runs of the same FMU compared."""
from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from satfmu.fmu_src import cc
from satfmu.fmu_src.fmu_build import fmi_headers_dir


def rebuilt_from_sources(fmu: Path, tmp_path: Path, model_identifier: str) -> Path:
    """The FMU unpacked into ``tmp_path/fmu`` with its binaries deleted and rebuilt by fmpy from the
    sources it carries (skips the test without cmake).

    fmpy's CMake project on fmpy/c-code compiles the files listed in <SourceFiles> /
    buildDescription.xml, with only fmpy's FMI headers and sources/ on the include path.
    """
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed (fmpy builds with CMake)")
    from fmpy.build import build_platform_binary

    unzipped = tmp_path / "fmu"
    shutil.unpack_archive(fmu, unzipped, "zip")
    shutil.rmtree(unzipped / "binaries")
    build_dir = tmp_path / "cmake"
    build_dir.mkdir()
    build_platform_binary(unzipped, build_dir=build_dir)
    (binary,) = (unzipped / "binaries").rglob(f"{model_identifier}.*")
    assert binary.stat().st_size > 0
    return unzipped


def relative_differences(got: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """Per column (one output each), the largest |got - reference| over the rows relative to the
    column's largest |reference| (1e-300 for a column of zeros)."""
    scale = np.maximum(np.abs(reference).max(axis=0), 1e-300)
    return np.max(np.abs(np.asarray(got) - reference), axis=0) / scale


def libcosim_run(fmu: Path, instance_name: str, start: dict, outputs: list[str], steps: int, h: float,
                 integers=()) -> np.ndarray:
    """``steps`` steps of ``h`` of an FMI 2 FMU alone in libcosim (skips the test without libcosimpy),
    after the start values ``start`` (the names in ``integers`` as integers); the rows of ``outputs``
    after each step."""
    pytest.importorskip("libcosimpy")
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    execution = CosimExecution.from_step_size(round(h * 1e9))           # libcosim counts nanoseconds
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=instance_name))
    refs = {v.name.decode(): v.reference for v in execution.slave_variables(index)}
    for name, value in start.items():
        initial = execution.integer_initial_value if name in integers else execution.real_initial_value
        assert initial(index, refs[name], value)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    rows = []
    for _ in range(steps):
        assert execution.step(1)
        rows.append(observer.last_real_values(index, [refs[n] for n in outputs]))
    assert execution.status().current_time == steps * round(h * 1e9)
    return np.array(rows)


def valgrind_c_host(driver: str, fmu: Path, tmp_path: Path, args: list[str], timeout: float) -> str:
    """Run the C importer ``tests/<driver>`` (compiled with the FMI headers) on the FMI 2 FMU's binary
    under valgrind (skips the test without valgrind): ``driver binary guid *args``. It must exit 0 with
    no error and no leak; returns valgrind's and the driver's stderr for the test's own checks."""
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed (apt-get install valgrind)")
    program = cc.compile_program([Path(__file__).with_name(driver)], tmp_path / "driver",
                                 include_dirs=[fmi_headers_dir()], libraries=("m", "dl"), extra_flags=("-g",))
    shutil.unpack_archive(fmu, tmp_path / "fmu", "zip")
    (binary,) = (tmp_path / "fmu" / "binaries").rglob("*.so")
    cmd = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--show-leak-kinds=all",
           "--errors-for-leak-kinds=definite,indirect,possible", "--track-origins=yes",
           str(program), str(binary), read_model_description(str(fmu)).guid, *args]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    assert run.returncode == 0, run.stderr[-4000:]
    assert "ERROR SUMMARY: 0 errors" in run.stderr
    assert "definitely lost" not in run.stderr or "definitely lost: 0 bytes" in run.stderr
    return run.stderr
