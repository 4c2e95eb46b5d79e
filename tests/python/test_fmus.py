"""The packaged FMUs and the SSP, loaded through fmpy as an importer would.

What is checked: fmpy's validation finds no problem; ``simulate_fmu`` runs each FMU; a
closed loop stepped through ``FMU2Slave`` (reference -> controller -> plant, 1 ms) gives
the in-process trajectory to 1e-9 rad; misuse raises ``FMICallException`` with
``fmi2Error`` and a logged message; FMU states roll back and survive another process;
reset-then-rerun is identical; two instances do not disturb each other; ``fmpy.ssp`` runs
the closed-loop SSP within the bound its one-step delay explains.
"""

import json
import math
import pathlib
import shutil
import subprocess
import sys
from ctypes import byref

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2LastSuccessfulTime)
from fmpy.logging import addLoggerProxy
from fmpy.ssp.simulation import simulate_ssp
from fmpy.validation import validate_fmu

MODELS = ("ScaraPlant", "ScaraController", "ScaraReference", "ScaraClosedLoop")
FMI2_ERROR = 3
STEP = 1e-3
PLANT_OUT = ["q1", "q2", "dq1", "dq2"]
REF_OUT = ["qd1", "qd2", "dqd1", "dqd2", "ddqd1", "ddqd2"]
CTRL_IN = PLANT_OUT + REF_OUT


class Slave:
    """An FMU2Slave with its variables by name and the messages its logger received."""

    def __init__(self, fmu_path: pathlib.Path, unzipdir: str, name: str):
        self.md = read_model_description(str(fmu_path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        # Our own callbacks, with fmpy's native proxy formatting the message.
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        self.fmu.instantiate(callbacks=self.callbacks)

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def init(self, **reals):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in reals.items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        return self

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def set(self, name, value):
        self.fmu.setReal([self.vr[name]], [value])

    def set_many(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


@pytest.fixture(scope="session")
def unzipped(fmu_dir, tmp_path_factory):
    out = {}
    for m in MODELS:
        out[m] = extract(str(fmu_dir / f"{m}.fmu"), unzipdir=str(tmp_path_factory.mktemp(m)))
    return out


@pytest.fixture
def slave(fmu_dir, unzipped):
    made = []

    def make(model, name=None):
        s = Slave(fmu_dir / f"{model}.fmu", unzipped[model], name or f"{model}-{len(made)}")
        made.append(s)
        return s

    yield make
    for s in made:
        s.fmu.freeInstance()


def load_inprocess(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    assert len(data) == 2001, f"{path}: expected 2 s at 1 ms"
    return data


def closed_loop(ref, ctl, plant, steps, t0=0.0):
    """reference -> controller -> plant, one communication step each: the controller reads
    the plant and reference outputs at t, its torque is held by the plant over the step."""
    rows = []
    for k in range(steps + 1):
        t = t0 + k * STEP
        r = ref.get(*REF_OUT)
        y = plant.get(*PLANT_OUT)
        ctl.set_many(CTRL_IN, y + r)
        tau = ctl.get("tau1", "tau2")
        rows.append([t] + y + r[:2] + tau)
        if k == steps:
            break
        plant.set_many(["tau1", "tau2"], tau)
        plant.fmu.doStep(t, STEP)
        ctl.fmu.doStep(t, STEP)
        ref.fmu.doStep(t, STEP)
    return np.array(rows)


def start_loop(slave, x0):
    ref = slave("ScaraReference").init()
    ctl = slave("ScaraController").init()
    plant = slave("ScaraPlant").init(q1_start=x0[0], q2_start=x0[1], dq1_start=x0[2],
                                     dq2_start=x0[3])
    return ref, ctl, plant


@pytest.mark.parametrize("model", MODELS)
def test_validate_fmu_finds_no_problem(fmu_dir, model):
    assert validate_fmu(str(fmu_dir / f"{model}.fmu")) == []


@pytest.mark.parametrize("model", MODELS)
def test_every_variable_has_a_description_and_real_units_are_declared(fmu_dir, model):
    md = read_model_description(str(fmu_dir / f"{model}.fmu"))
    units = {u.name for u in md.unitDefinitions}
    assert units, "UnitDefinitions is present"
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real" and v.declaredType is not None and v.declaredType.unit:
            assert v.declaredType.unit in units
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


def test_simulate_fmu_runs_the_plant_with_inputs(fmu_dir):
    t = np.linspace(0, 1, 11)
    signals = np.array([(ti, 1.0, -0.5) for ti in t],
                       dtype=[("time", np.float64), ("tau1", np.float64), ("tau2", np.float64)])
    res = simulate_fmu(str(fmu_dir / "ScaraPlant.fmu"), stop_time=1.0, step_size=1e-3,
                       output_interval=1e-2, input=signals, output=PLANT_OUT,
                       start_values={"friction_model": 1, "dm1": 0.0, "dm2": 0.0, "dm4": 0.0})
    assert set(PLANT_OUT) <= set(res.dtype.names)
    assert len(res) == 101 and np.isfinite(res["q1"]).all()
    # Without friction and from rest, a constant torque moves the arm off its start.
    assert res["q1"][-1] != 0.0 and res["dq1"][-1] != 0.0
    assert res["q1"][0] == 0.0


def test_simulate_fmu_runs_the_reference_and_controller(fmu_dir):
    res = simulate_fmu(str(fmu_dir / "ScaraReference.fmu"), stop_time=2.0, step_size=1e-3,
                       output_interval=0.1, output=REF_OUT)
    np.testing.assert_allclose(res["qd1"], np.pi / 6 * np.sin(res["time"]), atol=1e-12)
    np.testing.assert_allclose(res["dqd2"], np.pi / 6 * np.cos(res["time"]), atol=1e-12)
    # PID at zero error and zero integral commands zero torque; an error gives -Kp e.
    sig = np.array([(0.0, 0.01), (1.0, 0.01)], dtype=[("time", np.float64), ("q1", np.float64)])
    res = simulate_fmu(str(fmu_dir / "ScaraController.fmu"), stop_time=0.01, step_size=1e-3,
                       input=sig, output=["tau1", "tau2"], start_values={"control_law": 1})
    assert res["tau1"][0] == pytest.approx(-120 * 0.01)
    assert res["tau2"][0] == 0.0


def drive_plant(slave, tau1, seconds=2.0, step=STEP, internal_step=1e-4, gaussian=None):
    """The plant FMU from rest under a constant torque [tau1, 0] N.m: angles per step."""
    plant = slave("ScaraPlant")
    plant.fmu.setupExperiment(startTime=0.0)
    plant.fmu.enterInitializationMode()
    plant.set("internal_step", internal_step)
    if gaussian is not None:
        plant.fmu.setInteger([plant.vr["gaussian"]], [gaussian])
    plant.fmu.exitInitializationMode()
    plant.set_many(["tau1", "tau2"], [tau1, 0.0])
    n = round(seconds / step)
    q = []
    for k in range(n):
        plant.fmu.doStep(k * step, step)
        q.append(plant.get("q1", "q2"))
    return np.array(q)


def test_the_plant_is_direction_symmetric_and_converged_when_driven_open_loop(slave):
    # The odd Gaussian form (default): tau1 = +2 and -2 N.m give mirror images exactly.
    up, down = drive_plant(slave, 2.0), drive_plant(slave, -2.0)
    assert np.max(np.abs(up + down)) == 0.0
    # Halving internal_step from its default moves the angles by at most 1e-6 rad
    # (measured: 8.4e-8 rad), and a communication step that is not a multiple of it
    # (0.7 ms: seven whole steps) agrees with a fine run as closely (measured: 7.6e-8 rad).
    fine = drive_plant(slave, 2.0, internal_step=5e-5)
    assert np.max(np.abs(up - fine)) <= 1e-6
    odd_step = drive_plant(slave, 2.0, seconds=2.1, step=7e-4)
    fine_odd = drive_plant(slave, 2.0, seconds=2.1, step=7e-4, internal_step=2.5e-5)
    assert np.max(np.abs(odd_step - fine_odd)) <= 1e-6
    # The printed form of (17), by name: not direction-symmetric (measured: 0.79 rad).
    p_up, p_down = drive_plant(slave, 2.0, gaussian=2), drive_plant(slave, -2.0, gaussian=2)
    assert np.max(np.abs(p_up + p_down)) > 1e-2


def test_closed_loop_through_fmu2slave_matches_the_inprocess_simulation(slave, inprocess_csv):
    expected = load_inprocess(inprocess_csv)
    x0 = [expected[c][0] for c in PLANT_OUT]
    got = closed_loop(*start_loop(slave, x0), steps=2000)
    for i, col in enumerate(["time", "q1", "q2", "dq1", "dq2", "qd1", "qd2", "tau1", "tau2"]):
        err = np.max(np.abs(got[:, i] - expected[col]))
        # Angles and velocities to 1e-9 (measured: below 1e-12); torques carry the
        # controller's gains (P = 260 N.m/rad), so 1e-7 N.m (measured: 2e-11).
        tol = 1e-7 if col.startswith("tau") else 1e-9
        assert err <= tol, f"{col}: max difference {err:.3e}"


def test_each_misuse_is_an_fmi2error_with_a_logged_message(slave):
    plant = slave("ScaraPlant", "misuse")
    fmu = plant.fmu
    cases = [
        ("doStep before initialization", lambda: fmu.doStep(0.0, STEP), "illegal call sequence"),
        ("get before initialization", lambda: plant.get("q1"), "illegal call sequence"),
    ]
    for what, call, text in cases:
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == FMI2_ERROR, what
        assert text in plant.messages[-1][2], (what, plant.messages[-1])
    fmu.setupExperiment(startTime=0.0, stopTime=0.01)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    cases = [
        ("unknown value reference", lambda: fmu.getReal([12345]), "unknown value reference"),
        ("set an output", lambda: plant.set("q1", 1.0), "q1 cannot be set"),
        ("set a fixed parameter", lambda: plant.set("m4", 4.0), "fixed parameter"),
        ("NaN input", lambda: plant.set("tau1", math.nan), "not finite"),
        ("infinite input", lambda: plant.set("tau2", math.inf), "not finite"),
        ("zero step", lambda: fmu.doStep(0.0, 0.0), "must be positive"),
        ("negative step", lambda: fmu.doStep(0.0, -STEP), "must be positive"),
        ("wrong communication point", lambda: fmu.doStep(0.5, STEP), "not where the last step"),
        ("past stopTime", lambda: fmu.doStep(0.0, 0.02), "past stopTime"),
        ("setupExperiment after init", lambda: fmu.setupExperiment(startTime=0.0),
         "illegal call sequence"),
        ("unknown log category", lambda: fmu.setDebugLogging(True, ["nope"]), "unknown log"),
    ]
    for what, call, text in cases:
        n = len(plant.messages)
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == FMI2_ERROR, what
        assert len(plant.messages) == n + 1, what
        status, category, message = plant.messages[-1]
        assert status == FMI2_ERROR and category == "logStatusError", what
        assert text in message, (what, message)
    # None of it broke the instance.
    fmu.doStep(0.0, STEP)
    assert fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(STEP)
    # With logStatusError off, the error is still returned but not logged.
    fmu.setDebugLogging(False, ["logStatusError"])
    n = len(plant.messages)
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, STEP)
    assert len(plant.messages) == n


def test_wrong_guid_and_empty_instance_name_are_refused(fmu_dir, unzipped):
    md = read_model_description(str(fmu_dir / "ScaraPlant.fmu"))
    for guid, name in [("{00000000-0000-0000-0000-000000000000}", "x"), (md.guid, "")]:
        fmu = FMU2Slave(guid=guid, unzipDirectory=unzipped["ScaraPlant"],
                        modelIdentifier="ScaraPlant", instanceName=name)
        with pytest.raises(Exception, match="Failed to instantiate"):
            fmu.instantiate()
        fmu.freeLibrary()


# The second folder makes fmpy pass a resource URI with percent-encoded ' ' and '%'.
@pytest.mark.parametrize("folder", ["plant", "a folder with 100% of a space"])
def test_start_values_shipped_in_resources_are_applied_and_guarded_by_the_guid(
        fmu_dir, tmp_path, folder):
    src = extract(str(fmu_dir / "ScaraPlant.fmu"), unzipdir=str(tmp_path / folder))
    md = read_model_description(str(fmu_dir / "ScaraPlant.fmu"))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=src, modelIdentifier="ScaraPlant",
                    instanceName="resources")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    assert fmu.getReal([vr["m4"]])[0] == float(start["m4"])
    fmu.freeInstance()
    # A start value changed behind the description's back no longer matches its GUID.
    path = pathlib.Path(src, "resources", "start_values.toml")
    path.write_text(path.read_text().replace("m4 = 3.0", "m4 = 3.5"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=src, modelIdentifier="ScaraPlant",
                    instanceName="tampered")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate()
    fmu.freeLibrary()


def test_state_rollback_reproduces_the_trajectory_exactly(slave):
    ref, ctl, plant = start_loop(slave, [0.1, 0.1, np.pi / 6, np.pi / 6])
    closed_loop(ref, ctl, plant, 300)
    states = [s.fmu.getFMUstate() for s in (ref, ctl, plant)]
    first = closed_loop(ref, ctl, plant, 300, t0=0.3)
    for s, st in zip((ref, ctl, plant), states):
        s.fmu.setFMUstate(st)
    again = closed_loop(ref, ctl, plant, 300, t0=0.3)
    assert np.array_equal(first, again)
    for s, st in zip((ref, ctl, plant), states):
        s.fmu.freeFMUstate(st)


CHILD = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
from test_fmus import Slave, closed_loop
from fmpy import extract
spec = json.load(open(sys.argv[2]))
slaves = []
for model, blob in zip(spec["models"], spec["states"]):
    s = Slave(spec["dir"] + "/" + model + ".fmu", extract(spec["dir"] + "/" + model + ".fmu"),
              "child-" + model)
    st = s.fmu.deSerializeFMUstate(bytes.fromhex(blob))
    s.fmu.setFMUstate(st)
    slaves.append(s)
rows = closed_loop(*slaves, spec["steps"], t0=spec["t0"])
json.dump(rows.tolist(), open(sys.argv[3], "w"))
"""


def test_a_serialized_state_continues_identically_in_another_process(slave, fmu_dir, tmp_path):
    ref, ctl, plant = start_loop(slave, [0.1, 0.1, np.pi / 6, np.pi / 6])
    closed_loop(ref, ctl, plant, 250)
    blobs = []
    for s in (ref, ctl, plant):
        st = s.fmu.getFMUstate()
        blobs.append(bytes(s.fmu.serializeFMUstate(st)).hex())
        s.fmu.freeFMUstate(st)
    here = closed_loop(ref, ctl, plant, 250, t0=0.25)
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"models": ["ScaraReference", "ScaraController", "ScaraPlant"],
                                "states": blobs, "dir": str(fmu_dir), "steps": 250, "t0": 0.25}))
    script = tmp_path / "child.py"
    script.write_text(CHILD)
    out = tmp_path / "rows.json"
    subprocess.run([sys.executable, str(script), str(pathlib.Path(__file__).parent), str(spec),
                    str(out)], check=True)
    there = np.array(json.loads(out.read_text()))
    assert np.array_equal(here, there)
    # A state of one FMU is refused by another.
    with pytest.raises(FMICallException):
        plant.fmu.deSerializeFMUstate(bytes.fromhex(blobs[1]))


def test_reset_then_rerun_is_identical(slave):
    x0 = dict(q1_start=0.1, q2_start=0.1, dq1_start=np.pi / 6, dq2_start=np.pi / 6)
    ref, ctl, plant = (slave("ScaraReference").init(), slave("ScaraController").init(),
                       slave("ScaraPlant").init(**x0))
    first = closed_loop(ref, ctl, plant, 400)
    for s in (ref, ctl, plant):
        s.fmu.reset()
    # Reset goes back to the instantiated state, time included: the first step is at 0.
    ref.init(), ctl.init(), plant.init(**x0)
    assert np.array_equal(closed_loop(ref, ctl, plant, 400), first)


def test_two_instances_stepped_alternately_do_not_disturb_each_other(slave):
    alone = closed_loop(*start_loop(slave, [0.1, 0.1, np.pi / 6, np.pi / 6]), 300)
    a = start_loop(slave, [0.1, 0.1, np.pi / 6, np.pi / 6])
    b = start_loop(slave, [-0.3, 0.2, 0.0, 0.0])
    rows_a, rows_b = [], []
    for k in range(300):
        t0 = k * STEP
        rows_b.append(closed_loop(*b, 1, t0=t0)[0])
        rows_a.append(closed_loop(*a, 1, t0=t0)[0])
    assert np.array_equal(np.array(rows_a), alone[:300])
    assert not np.allclose(np.array(rows_b)[:, 1], alone[:300, 1])


def test_ssp_runs_the_closed_loop_within_the_one_step_delay_bound(fmu_dir, slave):
    """fmpy.ssp steps every component from the outputs of the previous step (Jacobi), so
    the controller acts on measurements one communication step old, and every component
    starts from zero inputs. The exact loop above has no such delay. From the same start
    (plant and reference at their defaults: rest at 0, sinusoid), the delayed loop must
    still track, and stay within a bound of the exact one.

    The bound: a 1 ms measurement delay under NRC's gains is a torque error of about
    P |q(t) - q(t - h)| + D |dq(t) - dq(t - h)|, a few hundredths of N.m here, which the
    closed loop turns into a tracking difference of the order of h |dq| = 1e-3 rad at the
    sinusoid's peak velocity pi/6 rad/s. We allow 2e-3 rad; measured: 5.8e-4 rad, in the
    first 0.1 s, where fmpy's zero initial connector values dominate.
    """
    duration = 2.0
    res = simulate_ssp(str(fmu_dir / "ScaraClosedLoop.ssp"), stop_time=duration, step_size=STEP)
    exact = closed_loop(*start_loop(slave, [0.0, 0.0, 0.0, 0.0]), int(round(duration / STEP)))
    n = len(res)
    assert n >= 1999
    # fmpy records the values after each step: row k is the state at (k + 1) h.
    q1_ssp = res["plant.q1"][: n - 1]
    q1_exact = exact[1:n, 1]
    diff = np.max(np.abs(q1_ssp - q1_exact))
    assert 0 < diff < 2e-3, f"max |q1 ssp - q1 exact| = {diff:.3e} rad"
    # And the delayed loop does track the reference at the end.
    assert abs(res["plant.q1"][-1] - res["reference.qd1"][-1]) < 5e-3
