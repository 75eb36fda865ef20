"""The messages of the SSP author's checks of the FMUs it assembles (ssp/author.py, issue 17).

`satfmu build` (and every command that builds) writes the study's package from the FMUs in the build
folder; a user's own plant or controller FMU dropped there under the study's name meets these checks.
The FMUs here are written by hand: the author reads only their modelDescription.xml (and copies the
archive), so a zip holding one modelDescription.xml is an FMU to it. Each test breaks one thing
the author checks (interface, FMI version, a name, the connectors, the parameters a case needs, the
two controllers' parameters) and checks the words that say what is wrong, on one line.
"""
from __future__ import annotations

import zipfile

import pytest

from satfmu.ssp.author import AuthoringError, build_ssp

from test_error_messages_helpers import raises_one_line

#: the controller parameters the study's cases set (ssp/cases.py), and the plant's (the wheel failure)
CASE_PARAMETERS = [("method", "Integer", "1"), ("model.uncertainty", "Real", "0.0"),
                   ("arm.tracking", "Integer", "0"), ("ff.base_accel", "Integer", "0")]
WHEEL_FAILURE = [("wheel.fail_time[1]", "Real", "-1.0")]


def _md(name: str, inputs=(), outputs=(), parameters=(), cs: bool = True) -> str:
    """An FMI 2.0 modelDescription: (name, type) inputs and outputs, (name, type, start) parameters."""
    rows, vr = [], 0
    out_index = []

    def var(vname, vtype, causality, variability, start=None):
        nonlocal vr
        vr += 1
        attrs = f' start="{start}"' if start is not None else ""
        rows.append(f'<ScalarVariable name="{vname}" valueReference="{vr}" causality="{causality}" '
                    f'variability="{variability}"><{vtype}{attrs}/></ScalarVariable>')
        return len(rows)

    for vname, vtype in inputs:
        var(vname, vtype, "input", "continuous" if vtype == "Real" else "discrete", "0")
    for vname, vtype in outputs:
        out_index.append(var(vname, vtype, "output", "continuous" if vtype == "Real" else "discrete"))
    for vname, vtype, start in parameters:
        var(vname, vtype, "parameter", "fixed", start)
    types = ('<TypeDefinitions><SimpleType name="Mode"><Enumeration><Item name="a" value="1"/></Enumeration>'
             '</SimpleType></TypeDefinitions>')
    interface = f'<CoSimulation modelIdentifier="{name}"/>' if cs else f'<ModelExchange modelIdentifier="{name}"/>'
    outputs_xml = "".join(f'<Unknown index="{i}"/>' for i in out_index)
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" modelName="{name}" '
            f'guid="{{{name}}}">{interface}{types}<ModelVariables>{"".join(rows)}</ModelVariables>'
            f'<ModelStructure><Outputs>{outputs_xml}</Outputs></ModelStructure></fmiModelDescription>\n')


def _fmu(path, md: str):
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("modelDescription.xml", md)
    return path


def _fmi3_md(name: str) -> str:
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="3.0" modelName="{name}" '
            f'instantiationToken="{{{name}}}"><CoSimulation modelIdentifier="{name}"/><ModelVariables>'
            f'<Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>'
            f'</ModelVariables><ModelStructure/></fmiModelDescription>\n')


PLANT_IO = dict(inputs=[("thruster.F[1]", "Real")], outputs=[("base.r[1]", "Real")])
CONTROLLER_IO = dict(inputs=[("base.r[1]", "Real")], outputs=[("thruster.F[1]", "Real")])


def _folder(tmp_path, plant: str | None = None, native: str | None = None, python: str | None = None):
    """A build folder whose fmus/ holds the FMI 2 plant and the two FMI 2 controllers (defaults: a pair that
    fits, with every parameter the cases set)."""
    fmus = tmp_path / "fmus"
    fmus.mkdir(exist_ok=True)
    controller = _md("C", parameters=CASE_PARAMETERS, **CONTROLLER_IO)
    _fmu(fmus / "CombinedSystem.fmu", plant or _md("CombinedSystem", parameters=WHEEL_FAILURE, **PLANT_IO))
    _fmu(fmus / "BaseControllerC.fmu", native or controller)
    _fmu(fmus / "BaseController.fmu", python or controller)
    return tmp_path


def test_a_fitting_pair_of_hand_written_fmus_makes_a_package(tmp_path):
    """The baseline the other tests break in one place: these FMUs pass every check."""
    path, rebuilt = build_ssp(_folder(tmp_path))
    assert rebuilt and path.is_file()
    with zipfile.ZipFile(path) as zf:
        assert "ffpd_wheelfail_c.ssd" in zf.namelist()


def test_the_author_names_an_fmu_without_co_simulation(tmp_path):
    folder = _folder(tmp_path, plant=_md("CombinedSystem", cs=False, **PLANT_IO))
    raises_one_line(AuthoringError, f"{folder / 'fmus' / 'CombinedSystem.fmu'}: the FMU has no Co-Simulation "
                    "interface", build_ssp, folder)


def test_the_author_names_an_fmu_of_the_wrong_fmi_version(tmp_path):
    folder = _folder(tmp_path, native=_fmi3_md("C"))
    raises_one_line(AuthoringError, f"{folder / 'fmus' / 'BaseControllerC.fmu'}: expected an FMI 2 FMU, it is "
                    "FMI 3.0", build_ssp, folder)


def test_the_author_names_a_hyphen(tmp_path):
    plant = _md("CombinedSystem", parameters=WHEEL_FAILURE + [("base-mass", "Real", "2000")], **PLANT_IO)
    raises_one_line(AuthoringError, "CombinedSystem.fmu: parameter 'base-mass' contains a hyphen, which OMSimulator "
                    "and others reject", build_ssp, _folder(tmp_path, plant=plant))
    plant = _md("CombinedSystem", parameters=WHEEL_FAILURE, inputs=PLANT_IO["inputs"],
                outputs=PLANT_IO["outputs"] + [("base-v", "Real")])
    raises_one_line(AuthoringError, "connector 'base-v' contains a hyphen, which OMSimulator and others reject",
                    build_ssp, _folder(tmp_path, plant=plant))


def test_the_author_names_connectors_that_do_not_match(tmp_path):
    lonely = _md("C", parameters=CASE_PARAMETERS, inputs=CONTROLLER_IO["inputs"] + [("base.q[1]", "Real")],
                 outputs=CONTROLLER_IO["outputs"])
    raises_one_line(AuthoringError, "controller inputs without a plant output of the same name: ['base.q[1]']",
                    build_ssp, _folder(tmp_path, native=lonely))
    integer = _md("C", parameters=CASE_PARAMETERS, inputs=[("base.r[1]", "Integer")], outputs=CONTROLLER_IO["outputs"])
    raises_one_line(AuthoringError, "connection base.r[1]: types differ (Real vs Integer)", build_ssp,
                    _folder(tmp_path, native=integer))
    mute = _md("C", parameters=CASE_PARAMETERS, inputs=CONTROLLER_IO["inputs"], outputs=[("thruster.G[1]", "Real")])
    raises_one_line(AuthoringError, "no controller output matches a plant input by name", build_ssp,
                    _folder(tmp_path, native=mute))


def test_the_author_names_a_connector_type_ssp_cannot_carry(tmp_path):
    plant = _md("CombinedSystem", parameters=WHEEL_FAILURE, inputs=PLANT_IO["inputs"],
                outputs=PLANT_IO["outputs"] + [("mode", 'Enumeration declaredType="Mode"')])
    raises_one_line(AuthoringError, "connector 'mode': FMI type Enumeration has no SSP 1.0 equivalent here",
                    build_ssp, _folder(tmp_path, plant=plant))


def test_the_author_names_a_parameter_a_case_needs(tmp_path):
    no_method = _md("C", parameters=CASE_PARAMETERS[1:], **CONTROLLER_IO)
    raises_one_line(AuthoringError, "BaseControllerC.fmu: no parameter 'method' to select the case ffpd", build_ssp,
                    _folder(tmp_path, native=no_method, python=no_method))
    healthy = _md("CombinedSystem", **PLANT_IO)
    raises_one_line(AuthoringError, "CombinedSystem.fmu: no parameter 'wheel.fail_time[1]' to make the case "
                    "ffpd_wheelfail", build_ssp, _folder(tmp_path, plant=healthy))


@pytest.mark.parametrize("python, words", [
    (CASE_PARAMETERS[:3], "BaseController.fmu and BaseControllerC.fmu have different parameters (missing "
                          "['ff.base_accel'], extra []); one parameter set cannot serve both"),
    (CASE_PARAMETERS[::-1], "BaseController.fmu and BaseControllerC.fmu have different parameters (missing [], "
                            "extra [], or another order); one parameter set cannot serve both"),
    ([("method", "Integer", "2")] + CASE_PARAMETERS[1:],
     "parameter method: BaseController.fmu starts at Integer 2, BaseControllerC.fmu at Integer 1; one parameter "
     "set cannot serve both"),
    ([("method", "Real", "1.0")] + CASE_PARAMETERS[1:],
     "parameter method: BaseController.fmu starts at Real 1.0, BaseControllerC.fmu at Integer 1; one parameter "
     "set cannot serve both"),
])
def test_the_author_names_controllers_whose_parameters_differ(tmp_path, python, words):
    raises_one_line(AuthoringError, words, build_ssp,
                    _folder(tmp_path, python=_md("P", parameters=python, **CONTROLLER_IO)))
