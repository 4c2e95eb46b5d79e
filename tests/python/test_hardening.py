"""Issue 9's cases through fmpy, as an importer sees them: every call returns promptly,
values outside their declared range are refused by name, no output is returned with
fmi2OK unless finite, restored states are checked as initialization checks parameters,
and a state of another FMU is refused.
"""

import json
import math
import time

import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from test_fmus import FMI2_ERROR, REF_OUT, slave, unzipped  # noqa: F401 (fixtures)


def refused(s, call, *needles):
    """``call`` raises fmi2Error and logs one line that contains every needle."""
    n = len(s.messages)
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == FMI2_ERROR
    assert len(s.messages) == n + 1, s.messages[n:]
    message = s.messages[-1][2]
    assert "\n" not in message
    for needle in needles:
        assert needle in message, message
    return message


@pytest.mark.parametrize("model", ["ScaraPlant", "ScaraController", "ScaraReference"])
def test_every_parameter_and_input_declares_min_max_and_a_unit(fmu_dir, model):
    md = read_model_description(str(fmu_dir / f"{model}.fmu"))
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        if v.type == "Real" and v.causality in ("parameter", "input"):
            assert v.min is not None and v.max is not None, v.name
            assert float(v.min) <= float(v.start) <= float(v.max), v.name
            assert v.unit in units, v.name


def test_units_of_the_friction_coefficients_and_nrc_gains(fmu_dir):
    md = read_model_description(str(fmu_dir / "ScaraController.fmu"))
    unit = {v.name: v.unit for v in md.modelVariables}
    assert (unit["d"], unit["c"], unit["l"]) == ("s2/rad", "s2/rad", "1")
    assert (unit["rho"], unit["gamma"], unit["epsilon"]) == ("N.m", "s/(N.m.rad)", "N.m.rad/s")


def test_the_plant_refuses_unbounded_steps_promptly(slave):
    plant = slave("ScaraPlant").init()
    for h in (1e308, 1e4):
        start = time.perf_counter()
        refused(plant, lambda: plant.fmu.doStep(0.0, h), "fmi2DoStep", "RK4 steps")
        assert time.perf_counter() - start < 0.05
    plant.fmu.doStep(0.0, 1e-3)
    assert all(math.isfinite(x) for x in plant.get("q1", "q2", "dq1", "dq2"))


def test_internal_step_below_its_floor_is_refused(slave):
    plant = slave("ScaraPlant")
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    for tiny in (5e-324, 1e-300):
        refused(plant, lambda: plant.set("internal_step", tiny), "internal_step",
                "outside its range [1e-7, 1] s")


def test_the_controller_refuses_extreme_inputs_and_gains(slave):
    ctl = slave("ScaraController")
    ctl.fmu.setupExperiment(startTime=0.0)
    ctl.fmu.enterInitializationMode()
    refused(ctl, lambda: ctl.set("rho", 1e200), "rho = 1e200 N.m is outside its range")
    ctl.fmu.exitInitializationMode()
    refused(ctl, lambda: ctl.set("q1", 1e154), "q1 = 1e154 rad is outside its range")
    assert all(math.isfinite(t) for t in ctl.get("tau1", "tau2"))


def test_a_pid_step_of_1e308_is_refused(slave):
    ctl = slave("ScaraController")
    ctl.fmu.setupExperiment(startTime=0.0)
    ctl.fmu.setInteger([ctl.vr["control_law"]], [1])
    ctl.fmu.enterInitializationMode()
    ctl.fmu.exitInitializationMode()
    ctl.set("q1", 0.1)
    refused(ctl, lambda: ctl.fmu.doStep(0.0, 1e308), "leaves the time range")
    assert all(math.isfinite(t) for t in ctl.get("tau1", "tau2"))


def test_the_reference_refuses_a_sinusoid_of_1e200_rad_per_s(slave):
    ref = slave("ScaraReference")
    ref.fmu.setupExperiment(startTime=0.0)
    ref.fmu.enterInitializationMode()
    refused(ref, lambda: ref.set("sine_omega1", 1e200), "sine_omega1 = 1e200 rad/s")
    ref.fmu.exitInitializationMode()
    assert all(math.isfinite(x) for x in ref.get(*REF_OUT))


def edited_state(s, edit):
    state = s.fmu.getFMUstate()
    doc = json.loads(bytes(s.fmu.serializeFMUstate(state)))
    s.fmu.freeFMUstate(state)
    edit(doc[3]["model"])
    return json.dumps(doc).encode()


@pytest.mark.parametrize("model, edit, needle", [
    ("ScaraPlant", lambda m: m["plant"]["robot"].update(m1=-5.0), "m1 = -5 kg"),
    ("ScaraController", lambda m: m.update(epsilon=0.0), "epsilon = 0 N.m.rad/s"),
    ("ScaraController", lambda m: m.update(law_kind=99), "control_law = 99"),
])
def test_deserialized_states_are_validated(slave, model, edit, needle):
    s = slave(model).init()
    s.fmu.doStep(0.0, 1e-3)
    blob = edited_state(s, edit)
    refused(s, lambda: s.fmu.deSerializeFMUstate(blob), "fmi2DeSerializeFMUstate", needle)


def test_the_plants_state_is_refused_by_the_controller(slave):
    plant = slave("ScaraPlant").init()
    ctl = slave("ScaraController").init()
    state = plant.fmu.getFMUstate()
    refused(ctl, lambda: ctl.fmu.setFMUstate(state), "is not a state of this instance")
    blob = bytes(plant.fmu.serializeFMUstate(state))
    refused(ctl, lambda: ctl.fmu.deSerializeFMUstate(blob),
            'a state of "ScaraPlant" cannot be restored into ScaraController')
    # Neither call touched the controller, and the plant's state is still the plant's.
    ctl.fmu.doStep(0.0, 1e-3)
    plant.fmu.setFMUstate(state)
    plant.fmu.freeFMUstate(state)
