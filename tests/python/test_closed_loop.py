"""ScaraClosedLoop.fmu, the closed loop as one co-simulation FMU, through fmpy.

What is checked: stepped at 1 ms with its default parameters it reproduces
``scara simulate --controller nrc --reference sine`` (the ``SCARA_SIM_CSV`` run) to 1e-9
rad; the disturbance input acts on the arm; a communication step that is not a whole
number of control periods is an ``fmi2Error`` with a message naming ``control_period``,
and changes nothing; FMU states roll back and serialize.
"""

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi1 import FMICallException

from test_fmus import Slave, load_inprocess

MODEL = "ScaraClosedLoop"
OUT = ["q1", "q2", "dq1", "dq2", "qd1", "qd2", "tau1", "tau2"]


@pytest.fixture
def loop(fmu_dir, tmp_path):
    unzipdir = extract(str(fmu_dir / f"{MODEL}.fmu"), unzipdir=str(tmp_path / "unzipped"))
    s = Slave(fmu_dir / f"{MODEL}.fmu", unzipdir, "loop")
    yield s
    s.fmu.freeInstance()


def test_simulate_fmu_at_1_ms_reproduces_scara_simulate(fmu_dir, inprocess_csv):
    expected = load_inprocess(inprocess_csv)
    res = simulate_fmu(str(fmu_dir / f"{MODEL}.fmu"), stop_time=2.0, step_size=1e-3,
                       output_interval=1e-3, output=OUT)
    assert len(res) == len(expected)
    assert np.max(np.abs(res["time"] - expected["time"])) < 1e-12
    for col in OUT:
        err = np.max(np.abs(res[col] - expected[col]))
        # The FMU repeats the simulator's own closed-loop step (measured: 0, bit for bit).
        assert err <= 1e-9, f"{col}: max difference {err:.3e}"


def test_the_disturbance_input_pushes_the_arm(fmu_dir):
    signals = np.array([(0.0, 5.0, 0.0), (1.0, 5.0, 0.0)],
                       dtype=[("time", np.float64), ("tau_dist1", np.float64),
                              ("tau_dist2", np.float64)])
    kw = dict(stop_time=1.0, step_size=1e-3, output_interval=1e-3, output=OUT)
    pushed = simulate_fmu(str(fmu_dir / f"{MODEL}.fmu"), input=signals, **kw)
    free = simulate_fmu(str(fmu_dir / f"{MODEL}.fmu"), **kw)
    assert np.max(np.abs(pushed["q1"] - free["q1"])) > 1e-4
    # NRC answers the push with about -5 N.m more on joint 1 (measured: the mean over the
    # last half second differs by 5 N.m to within 0.5).
    late = pushed["time"] > 0.5
    assert abs(np.mean(pushed["tau1"][late] - free["tau1"][late]) + 5.0) < 0.5


def test_a_step_that_is_not_a_whole_number_of_periods_is_refused(loop):
    loop.init()
    before = loop.get(*OUT)
    with pytest.raises(FMICallException):
        loop.fmu.doStep(0.0, 1.5e-3)
    assert any(status == 3 and "control_period" in text for status, _, text in loop.messages)
    assert loop.md.coSimulation.canHandleVariableCommunicationStepSize is False
    # Refused before anything changed: the outputs are as they were, and a whole number
    # of periods steps as usual.
    assert loop.get(*OUT) == before
    loop.fmu.doStep(0.0, 2e-3)


def test_state_rollback_and_serialization_reproduce_the_run(loop):
    loop.init()
    for k in range(100):
        loop.fmu.doStep(k * 1e-3, 1e-3)
    state = loop.fmu.getFMUstate()
    blob = loop.fmu.serializeFMUstate(state)
    ahead = []
    for k in range(100, 300):
        loop.fmu.doStep(k * 1e-3, 1e-3)
        ahead.append(loop.get(*OUT))
    loop.fmu.setFMUstate(state)
    again = []
    for k in range(100, 300):
        loop.fmu.doStep(k * 1e-3, 1e-3)
        again.append(loop.get(*OUT))
    assert again == ahead
    restored = loop.fmu.deSerializeFMUstate(blob)
    loop.fmu.setFMUstate(restored)
    for k in range(100, 300, 2):
        loop.fmu.doStep(k * 1e-3, 2e-3)
    assert loop.get(*OUT) == ahead[-1]
    loop.fmu.freeFMUstate(state)
    loop.fmu.freeFMUstate(restored)
