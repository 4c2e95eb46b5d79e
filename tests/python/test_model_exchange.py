"""ScaraPlant as model exchange through fmpy: the description, a CVode run against the
co-simulation interface with piecewise-constant torques, and the exact directional
derivatives against central differences of fmi2GetDerivatives. The controller and the
reference are co-simulation only and refuse fmi2ModelExchange."""

import pathlib
from ctypes import byref

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE,
                       fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE, fmi2False, fmi2ModelExchange)
from fmpy.logging import addLoggerProxy
from fmpy.validation import validate_fmu

STATES = ["q1", "q2", "dq1", "dq2", "af1", "af2"]
DERIVATIVES = [f"der({s})" for s in STATES]
KNOWNS = STATES + ["tau1", "tau2"]
OUT = ["q1", "q2", "dq1", "dq2"]


def torques(stop):
    """Piecewise-constant torques, switching every 0.25 s (duplicate time points: fmpy
    applies them as input events in model exchange)."""
    rng = np.random.default_rng(3)
    edges = np.arange(0.0, stop + 1e-12, 0.25)
    levels = np.column_stack([rng.uniform(-1.5, 1.5, len(edges)), rng.uniform(-0.6, 0.6, len(edges))])
    rows = [(0.0, *levels[0])]
    for k in range(1, len(edges)):
        rows += [(edges[k], *levels[k - 1]), (edges[k], *levels[k])]
    return np.array(rows, dtype=[("time", float), ("tau1", float), ("tau2", float)])


def test_the_plant_declares_both_interfaces_with_one_identifier(fmu_dir):
    path = str(fmu_dir / "ScaraPlant.fmu")
    assert validate_fmu(path) == []
    md = read_model_description(path)
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier == "ScaraPlant"
    assert md.modelExchange.providesDirectionalDerivative
    assert md.coSimulation.providesDirectionalDerivative
    assert md.numberOfContinuousStates == 6 and md.numberOfEventIndicators == 2
    assert [d.variable.name for d in md.derivatives] == DERIVATIVES
    assert [d.variable.derivative.name for d in md.derivatives] == STATES
    for m in ("ScaraController", "ScaraReference"):
        md = read_model_description(str(fmu_dir / f"{m}.fmu"))
        assert md.modelExchange is None and md.coSimulation is not None


@pytest.mark.parametrize("model", ["ScaraController", "ScaraReference"])
def test_cosimulation_only_fmus_refuse_model_exchange(fmu_dir, tmp_path, model):
    # fmpy's FMU2Model cannot even load them (they export no model-exchange function), so
    # ask fmi2Instantiate for fmi2ModelExchange directly.
    path = str(fmu_dir / f"{model}.fmu")
    md = read_model_description(path)
    unzipdir = extract(path, unzipdir=str(tmp_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=model,
                    instanceName="me")
    messages = []
    logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, message:
                                    messages.append(message.decode()))
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = logger
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    c = fmu.fmi2Instantiate(b"me", fmi2ModelExchange, md.guid.encode(),
                            pathlib.Path(unzipdir, "resources").as_uri().encode(),
                            byref(callbacks), fmi2False, fmi2False)
    assert not c
    assert any("co-simulation only, not model exchange" in m for m in messages), messages
    fmu.freeLibrary()


# The co-simulation side runs RK4 at internal_step = 1e-5 s: at the default 1e-4 s its own
# error (the smooth sign's stiff friction near rest) is 9e-7 rad and 1.1e-5 rad/s here,
# above what CVode reaches. Measured (2 s, torques switching every 0.25 s), the largest
# differences were, at rtol 1e-6: 1.4e-6 rad and 2.1e-5 rad/s; at rtol 1e-8: 3.1e-8 rad and
# 8.5e-7 rad/s. The bounds: 1000 rtol on the angles, 1e4 rtol on the velocities.
@pytest.mark.parametrize("rtol", [1e-6, 1e-8])
def test_cvode_model_exchange_agrees_with_cosimulation(fmu_dir, rtol):
    path = str(fmu_dir / "ScaraPlant.fmu")
    stop = 2.0
    u = torques(stop)
    me = simulate_fmu(path, fmi_type="ModelExchange", solver="CVode", relative_tolerance=rtol,
                      stop_time=stop, input=u, output_interval=1e-3, output=OUT)
    cs = simulate_fmu(path, fmi_type="CoSimulation", stop_time=stop, input=u,
                      output_interval=1e-3, output=OUT, start_values={"internal_step": 1e-5})
    # Compare at the regular output points (model exchange also records the events).
    t = cs["time"]
    _, first = np.unique(me["time"], return_index=True)
    me = me[first]
    for name, bound in zip(OUT, [1e3 * rtol] * 2 + [1e4 * rtol] * 2):
        diff = np.max(np.abs(np.interp(t, me["time"], me[name]) - cs[name]))
        print(f"{name}: largest difference {diff:.1e} at rtol {rtol:.0e}")
        assert diff <= bound, f"{name}: {diff:.2e} > {bound:.0e} at rtol {rtol:.0e}"
        assert np.max(np.abs(cs[name])) > 0.05, f"{name} moved"


class Model:
    """The plant as an FMU2Model in continuous-time mode."""

    def __init__(self, fmu_dir, tmp_path, sign_function=None):
        path = str(fmu_dir / "ScaraPlant.fmu")
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Model(guid=self.md.guid, unzipDirectory=extract(path, unzipdir=str(tmp_path)),
                             modelIdentifier="ScaraPlant", instanceName="jacobian")
        self.fmu.instantiate()
        if sign_function is not None:
            self.fmu.setInteger([self.vr["sign_function"]], [sign_function])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        assert not self.fmu.newDiscreteStates()[0]
        self.fmu.enterContinuousTimeMode()

    def derivatives(self, x, tau):
        self.fmu.setContinuousStates(np.ctypeslib.as_ctypes(np.array(x, dtype=float)), 6)
        self.fmu.setReal([self.vr["tau1"], self.vr["tau2"]], list(tau))
        dx = np.zeros(6)
        self.fmu.getDerivatives(np.ctypeslib.as_ctypes(dx), 6)
        return dx

    def jacobian(self, x, tau):
        self.derivatives(x, tau)
        unknowns = [self.vr[d] for d in DERIVATIVES]
        cols = [self.fmu.getDirectionalDerivative(unknowns, [self.vr[k]], [1.0]) for k in KNOWNS]
        return np.array(cols).T


@pytest.mark.parametrize("sign_function", [None, 1])
def test_directional_derivatives_match_central_differences(fmu_dir, tmp_path, sign_function):
    m = Model(fmu_dir, tmp_path, sign_function)
    rng = np.random.default_rng(11)
    for _ in range(5):
        x = np.concatenate([rng.uniform(-2, 2, 2), rng.choice([-1, 1], 2) * rng.uniform(0.01, 1.5, 2),
                            rng.uniform(-2, 2, 2)])
        tau = rng.uniform(-1, 1, 2)
        jac = m.jacobian(x, tau)
        known = np.concatenate([x, tau])
        for j in range(8):
            h = 1e-6 * max(abs(known[j]), 1e-2)
            up, down = known.copy(), known.copy()
            up[j] += h
            down[j] -= h
            fd = (m.derivatives(up[:6], up[6:]) - m.derivatives(down[:6], down[6:])) / (2 * h)
            # Relative 1e-6, with the rounding of the difference quotient as the floor.
            floor = 1e-5 * np.abs(jac).max(axis=1) + 1e-6
            assert np.all(np.abs(jac[:, j] - fd) <= 1e-6 * np.abs(fd) + floor), (KNOWNS[j], jac[:, j], fd)
        # A combined seed is the Jacobian times the seed.
        seed = rng.uniform(-1, 1, 8)
        m.derivatives(x, tau)
        combined = m.fmu.getDirectionalDerivative([m.vr[d] for d in DERIVATIVES],
                                                  [m.vr[k] for k in KNOWNS], list(seed))
        np.testing.assert_allclose(combined, jac @ seed, rtol=1e-12, atol=1e-9)
    m.fmu.terminate()
    m.fmu.freeInstance()
