"""The SSP 1.0 package of a URDF robot's plant and controller FMUs: ``<out>/<robot>.ssp``, which ``satfmu run
--ssp <robot>.ssp [--method ffpd|pd] [--fmi 3]`` runs (docs/urdf-plant.md).

Written as the study's package is (:mod:`.author`: the same components ``plant`` and ``controller``,
connectors and connections by name -- the controller's outputs to the plant's inputs, the plant's base state,
torque joints' states and wheel flags ``wheel.ok[k]`` to the controller --, one parameter binding per component
from an ``.ssv`` under ``resources/``, the fixed master step as an OSP annotation), with the variants
``ffpd_c.ssd`` and ``pd_c.ssd`` (``_fmi3`` for FMI 3.0; ``SystemStructure.ssd`` is FF+PD with FMI 2.0), the
controller's ``method`` parameter selecting the law. ``satfmu run --ssp <robot>.ssp --wheel-fail K@T`` sets the
plant's ``wheel.fail_time[K]`` (K of 1..4).
"""
from __future__ import annotations

from pathlib import Path

from .author import (AuthoringError, checked_xml, fmu_parameter_values, pair_ssd, parameter_set_xml, read_fmu,
                     wire_by_name, write_package)
from .cases import Case

#: the laws of a tree controller's package: case method -> the controller's ``method`` value
METHODS = {"ffpd": 1, "pd": 2}


def build_tree_ssp(robot_name: str, fmu_dir: str | Path, stop_time: float, step: float = 0.01,
                   out: str | Path | None = None) -> tuple[Path, bool]:
    """Write the package of a robot's four FMUs (``<name>.fmu``, ``<name>_fmi3.fmu``, ``<name>_controller.fmu``,
    ``<name>_controller_fmi3.fmu`` in ``fmu_dir``).

    Parameters
    ----------
    robot_name : str
        The FMUs' stem (the robot's FMI name).
    fmu_dir : str or Path
        Their folder.
    stop_time, step : float
        The default experiment's stop time and fixed master step (s).
    out : str, Path or None
        The archive (default ``<fmu_dir>/<robot_name>.ssp``).

    Returns
    -------
    tuple of (Path, bool)
        The archive and whether it was (re)written (an identical one is left alone).

    Raises
    ------
    AuthoringError
        A missing FMU, or connectors that do not match.
    """
    fmu_dir = Path(fmu_dir)
    out = Path(out) if out is not None else fmu_dir / f"{robot_name}.ssp"
    files: dict[str, bytes] = {}
    for fmi, suffix in ((2, ""), (3, "_fmi3")):
        plant_file, controller_file = f"{robot_name}{suffix}.fmu", f"{robot_name}_controller{suffix}.fmu"
        plant, controller = read_fmu(fmu_dir / plant_file), read_fmu(fmu_dir / controller_file)
        wiring = wire_by_name(plant, controller)
        plant_ssv = f"plant_nominal{suffix}.ssv"
        files[f"resources/{plant_ssv}"] = checked_xml(
            parameter_set_xml(fmu_parameter_values(plant), f"plant of {robot_name}"), plant_ssv)
        values = fmu_parameter_values(controller)
        if "method" not in values:
            raise AuthoringError(f"{controller_file}: no parameter 'method' to select the control law")
        for method, code in METHODS.items():
            case = Case(method)
            ssv = f"controller_{method}{suffix}.ssv"
            files[f"resources/{ssv}"] = checked_xml(parameter_set_xml({**values, "method": ("Integer", code)},
                                                    f"controller of {robot_name}: {case.label}"), ssv)
            ssd = checked_xml(pair_ssd(
                f"{robot_name}_{case.variant(fmi).removesuffix('.ssd')}",
                f"Free-floating robot {robot_name}: base controller {case.label} ({controller_file}); FMI {fmi}.0 FMUs",
                robot_name, f"{controller_file} (FF+PD / PD base stabilisation, joint trajectory) coupled to "
                f"{plant_file} (the robot's tree dynamics)", (controller_file, controller, ssv),
                (plant_file, plant, plant_ssv), wiring, stop_time, step), case.variant(fmi))
            files[case.variant(fmi)] = ssd
            if fmi == 2 and method == "ffpd":
                files["SystemStructure.ssd"] = ssd
        for name in (plant_file, controller_file):
            files[f"resources/{name}"] = (fmu_dir / name).read_bytes()
    return write_package(files, out)
