"""A seeded, bounded fuzzer for the four packaged FMUs, through their C interface (ctypes).

Each sequence of calls runs in its own forked process, so a crash is seen as a signal and a
hang as a timeout; the parent collects what each child found. Two kinds of sequence:

* ``calls``: random and adversarial calls of the whole FMI 2.0 co-simulation API (and, for
  the plant, of the model-exchange API, on instances of either type) in any order: instantiation with good and bad arguments, set/get of every variable (and of
  references that do not exist) with values at and beyond the declared ``min``/``max``
  and special values (NaN, inf, 5e-324, 1e308...), steps of any size (0 to 1e308) at
  right and wrong communication points, logging switched on and off, FMU states got, set,
  freed, serialized and deserialized, including another instance's states, another
  model's states (the plant's given to the controller), freed states and pointers that are
  no state at all.
* ``states``: mutated serialized states: bit flips, truncation, garbage appended, numbers
  replaced by adversarial values (out of range, NaN-like tokens, huge enumerations), keys
  removed, the tag, model identifier or GUID changed, and states of the other two models.
  An accepted state is set and driven; it must behave like any other.

What every child asserts, after every call: the status is in 0..4; a ``fmi2GetReal`` with
``fmi2OK`` returned only finite values; every ``fmi2Error`` came with exactly one logged
message of status ``fmi2Error``, on one line (unless the importer switched that category
off, or there was no instance to log for); enumerations read back are items of their type;
no call took longer than ``CALL_LIMIT`` seconds.

Run from pytest (``test_fuzz.py``) or directly, for longer runs::

    python tests/python/fuzz_fmi.py --dir target/test-fmu --seeds 1000

A failure names the model, kind and seed; ``--replay MODEL:KIND:SEED`` reruns that one
sequence in this process, printing each call.
"""

import argparse
import ctypes
import json
import math
import os
import random
import select
import signal
import struct
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from ctypes import (CFUNCTYPE, POINTER, Structure, byref, c_char_p, c_double, c_int, c_size_t,
                    c_uint, c_void_p)

MODELS = ("ScaraPlant", "ScaraController", "ScaraReference", "ScaraClosedLoop")
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
CO_SIMULATION, MODEL_EXCHANGE = 1, 0
# A call that takes longer than this (s) fails the run: every call must be bounded. The
# slowest legal call is a plant step of 1e5 RK4 steps, about 0.15 s on a loaded 2-core
# machine.
CALL_LIMIT = 2.0
# A sequence that takes longer than this (s) is a hang.
SEQUENCE_TIMEOUT = 20.0
CALLS_PER_SEQUENCE = 120
MUTATIONS_PER_SEQUENCE = 40
CATEGORIES = ("logStatusError", "logStatusWarning", "logStatusDiscard", "logCalls")

LOGGER = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)


class Callbacks(Structure):
    # The FMUs declare canNotUseMemoryManagementFunctions and never call back otherwise:
    # allocateMemory, freeMemory and stepFinished are NULL.
    _fields_ = [("logger", LOGGER), ("allocateMemory", c_void_p), ("freeMemory", c_void_p),
                ("stepFinished", c_void_p), ("componentEnvironment", c_void_p)]


class Failure(Exception):
    """A broken guarantee."""


class Variable:
    def __init__(self, e):
        self.name = e.get("name")
        self.vr = int(e.get("valueReference"))
        self.causality = e.get("causality")
        child = e[0]
        self.type = child.tag
        self.min = float(child.get("min")) if child.get("min") is not None else None
        self.max = float(child.get("max")) if child.get("max") is not None else None
        start = child.get("start")
        self.start = None if start is None else (
            float(start) if self.type == "Real" else int(start))


class Model:
    """One packaged FMU: its description and its loaded binary."""

    def __init__(self, fmu_path, scratch):
        with zipfile.ZipFile(fmu_path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
            self.identifier = root.find("CoSimulation").get("modelIdentifier")
            self.guid = root.get("guid")
            self.items = {}
            for t in root.find("TypeDefinitions"):
                enum = t.find("Enumeration")
                if enum is not None:
                    self.items[t.get("name")] = [int(i.get("value")) for i in enum]
            self.variables = []
            for e in root.find("ModelVariables"):
                v = Variable(e)
                if v.type == "Enumeration":
                    v.items = self.items[e[0].get("declaredType")]
                self.variables.append(v)
            folder = os.path.join(scratch, self.identifier)
            z.extractall(folder)
        self.resources = "file://" + os.path.join(folder, "resources")
        lib = ctypes.CDLL(os.path.join(folder, "binaries", "linux64", self.identifier + ".so"))
        self.lib = lib
        P = c_void_p
        sig = {
            "fmi2Instantiate": (P, [c_char_p, c_int, c_char_p, c_char_p, POINTER(Callbacks),
                                    c_int, c_int]),
            "fmi2FreeInstance": (None, [P]),
            "fmi2SetDebugLogging": (c_int, [P, c_int, c_size_t, P]),
            "fmi2SetupExperiment": (c_int, [P, c_int, c_double, c_double, c_int, c_double]),
            "fmi2EnterInitializationMode": (c_int, [P]),
            "fmi2ExitInitializationMode": (c_int, [P]),
            "fmi2Terminate": (c_int, [P]),
            "fmi2Reset": (c_int, [P]),
            "fmi2GetReal": (c_int, [P, P, c_size_t, P]),
            "fmi2GetInteger": (c_int, [P, P, c_size_t, P]),
            "fmi2GetBoolean": (c_int, [P, P, c_size_t, P]),
            "fmi2GetString": (c_int, [P, P, c_size_t, P]),
            "fmi2SetReal": (c_int, [P, P, c_size_t, P]),
            "fmi2SetInteger": (c_int, [P, P, c_size_t, P]),
            "fmi2SetBoolean": (c_int, [P, P, c_size_t, P]),
            "fmi2SetString": (c_int, [P, P, c_size_t, P]),
            "fmi2GetFMUstate": (c_int, [P, POINTER(c_void_p)]),
            "fmi2SetFMUstate": (c_int, [P, P]),
            "fmi2FreeFMUstate": (c_int, [P, POINTER(c_void_p)]),
            "fmi2SerializedFMUstateSize": (c_int, [P, P, POINTER(c_size_t)]),
            "fmi2SerializeFMUstate": (c_int, [P, P, P, c_size_t]),
            "fmi2DeSerializeFMUstate": (c_int, [P, P, c_size_t, POINTER(c_void_p)]),
            "fmi2GetDirectionalDerivative": (c_int, [P, P, c_size_t, P, c_size_t, P, P]),
            "fmi2SetRealInputDerivatives": (c_int, [P, P, c_size_t, P, P]),
            "fmi2GetRealOutputDerivatives": (c_int, [P, P, c_size_t, P, P]),
            "fmi2DoStep": (c_int, [P, c_double, c_double, c_int]),
            "fmi2CancelStep": (c_int, [P]),
            "fmi2GetStatus": (c_int, [P, c_int, P]),
            "fmi2GetRealStatus": (c_int, [P, c_int, P]),
            "fmi2GetIntegerStatus": (c_int, [P, c_int, P]),
            "fmi2GetBooleanStatus": (c_int, [P, c_int, P]),
            "fmi2GetStringStatus": (c_int, [P, c_int, P]),
        }
        # The model-exchange functions, where the library has them (the plant).
        me_sig = {
            "fmi2SetTime": (c_int, [P, c_double]),
            "fmi2SetContinuousStates": (c_int, [P, P, c_size_t]),
            "fmi2GetContinuousStates": (c_int, [P, P, c_size_t]),
            "fmi2GetDerivatives": (c_int, [P, P, c_size_t]),
            "fmi2GetNominalsOfContinuousStates": (c_int, [P, P, c_size_t]),
            "fmi2GetEventIndicators": (c_int, [P, P, c_size_t]),
            "fmi2EnterEventMode": (c_int, [P]),
            "fmi2NewDiscreteStates": (c_int, [P, P]),
            "fmi2EnterContinuousTimeMode": (c_int, [P]),
            "fmi2CompletedIntegratorStep": (c_int, [P, c_int, P, P]),
        }
        self.model_exchange = hasattr(lib, "fmi2SetTime")
        if self.model_exchange:
            sig.update(me_sig)
        self.f = {}
        for name, (res, args) in sig.items():
            fn = getattr(lib, name)
            fn.restype = res
            fn.argtypes = args
            self.f[name] = fn

    def reals(self):
        return [v for v in self.variables if v.type == "Real"]

    def settable_reals(self):
        return [v for v in self.reals() if v.causality in ("parameter", "input")]

    def enums(self):
        return [v for v in self.variables if v.type == "Enumeration"]


def load(fmu_dir):
    scratch = tempfile.mkdtemp(prefix="scara-fuzz-")
    return {m: Model(os.path.join(fmu_dir, m + ".fmu"), scratch) for m in MODELS}


SPECIAL = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-3, math.nan, math.inf, -math.inf, 5e-324, -5e-324,
           1e-300, 1e-160, 2.2250738585072014e-308, 1e154, -1e154, 1e200, 1e308, -1e308,
           1.7976931348623157e308, 1e9, -1e9, 1e4, -1e4, 1e6, -1e6]


def next_after(x, direction):
    if math.isinf(x) or math.isnan(x):
        return x
    return math.nextafter(x, direction)


def real_value(rng, v=None):
    """An adversarial value for variable ``v`` (or for no variable in particular)."""
    k = rng.random()
    if v is not None and v.min is not None and k < 0.45:
        choice = rng.randrange(7)
        if choice == 0:
            return v.min
        if choice == 1:
            return v.max
        if choice == 2:
            return next_after(v.min, -math.inf)
        if choice == 3:
            return next_after(v.max, math.inf)
        if choice == 4 and v.start is not None:
            return v.start
        lo, hi = v.min, v.max
        if choice == 5:
            return rng.uniform(lo, hi)
        # Log-uniform inside the range, where it is one-signed.
        if lo >= 0 and hi > 0:
            return 10 ** rng.uniform(math.log10(max(lo, 1e-12)), math.log10(hi))
        return rng.uniform(lo, hi) * 10 ** -rng.uniform(0, 6)
    if v is not None and v.start is not None and k < 0.6:
        return v.start * rng.choice([1.0, 0.5, 2.0, -1.0, 1e3, 1e-3])
    if k < 0.85:
        return rng.choice(SPECIAL)
    return rng.choice([1, -1]) * 10 ** rng.uniform(-320, 308)


def step_size(rng):
    k = rng.random()
    if k < 0.35:
        return rng.choice([1e-3, 1e-4, 5e-4, 2.5e-4, 3.7e-4, 0.01, 0.1])
    if k < 0.55:
        return rng.choice([0.0, -1e-3, math.nan, math.inf, 1e308, 1e4, 10.0, 10.0001, 1e9,
                           5e-324, 1e-300, 1e-12, 1e-7])
    return 10 ** rng.uniform(-320, 308) * rng.choice([1, 1, 1, -1])


class Instance:
    def __init__(self, model, c, logging_on, has_logger=True):
        self.model = model
        self.c = c
        self.has_logger = has_logger
        self.categories = {k: (True if logging_on else k != "logCalls") for k in CATEGORIES}
        self.time = 0.0
        self.states = []  # handles this instance gave out and has not freed
        self.freed = []   # handles it freed
        self.blobs = []   # its serialized states


class Runner:
    """One sequence, in this process. ``check`` raises Failure on a broken guarantee."""

    def __init__(self, models, model, seed, verbose=False):
        self.models = models
        self.model = models[model]
        self.rng = random.Random(f"{model}:{seed}")
        self.verbose = verbose
        self.messages = []  # (instance name, status, category, message)
        self.logger = LOGGER(self._log)
        self.callbacks = Callbacks(self.logger, None, None, None, None)
        self.instances = []
        self.foreign = []  # instances of the other models, for their states
        self.counts = {"calls": 0, "statuses": [0] * 5, "states_tried": 0, "states_accepted": 0, "slowest_call": 0.0,
                       "slowest_name": ""}
        self.names = 0

    def _log(self, env, instance, status, category, message):
        self.messages.append((instance.decode(errors="replace") if instance else "",
                              status, (category or b"").decode(errors="replace"),
                              (message or b"").decode(errors="replace")))

    # -- the checked call -------------------------------------------------------------
    def call(self, inst, name, *args, model=None):
        """Call ``name`` on ``inst`` (an Instance, or None for NULL); check the status and
        what was logged."""
        model = model or (inst.model if inst else self.model)
        before = len(self.messages)
        start = time.perf_counter()
        status = model.f[name](inst.c if inst else None, *args)
        took = time.perf_counter() - start
        self.counts["calls"] += 1
        if took > self.counts["slowest_call"]:
            self.counts["slowest_call"], self.counts["slowest_name"] = took, name
        logged = self.messages[before:]
        if self.verbose:
            print(f"{name}{args!r} -> {status} {logged}")
        if took > CALL_LIMIT:
            raise Failure(f"{name} took {took:.3f} s")
        if not isinstance(status, int) or not 0 <= status <= 4:
            raise Failure(f"{name} returned status {status!r}")
        self.counts["statuses"][status] += 1
        for (_, st, _, text) in logged:
            if "\n" in text or not text:
                raise Failure(f"{name}: logged message not one line: {text!r}")
        errors = [m for m in logged if m[1] == ERROR]
        if (status == ERROR and inst is not None and inst.has_logger
                and inst.categories["logStatusError"]):
            if len(errors) != 1:
                raise Failure(f"{name} returned fmi2Error with {len(errors)} error messages: "
                              f"{logged}")
        if status != ERROR and errors:
            raise Failure(f"{name} returned {status} but logged an error: {errors}")
        return status

    # -- helpers ----------------------------------------------------------------------
    def instantiate(self, model, good=True):
        self.names += 1
        name = f"i{self.names}".encode()
        guid = model.guid.encode()
        kind = MODEL_EXCHANGE if model.model_exchange and self.rng.random() < 0.4 else CO_SIMULATION
        callbacks = byref(self.callbacks)
        resources = model.resources.encode()
        logging_on = self.rng.random() < 0.2
        if not good:
            k = self.rng.randrange(7)
            if k == 0:
                guid = b"{00000000-0000-0000-0000-000000000000}"
            elif k == 1:
                name = b""
            elif k == 2:
                name = None
            elif k == 3:
                kind = MODEL_EXCHANGE
            elif k == 4:
                callbacks = None
            elif k == 5:
                resources = b"file:///nonexistent/dir"
            else:
                resources = b"http://x/%zz"
        before = len(self.messages)
        start = time.perf_counter()
        c = model.f["fmi2Instantiate"](name, kind, guid, resources, callbacks, 0, logging_on)
        took = time.perf_counter() - start
        self.counts["calls"] += 1
        if took > CALL_LIMIT:
            raise Failure(f"fmi2Instantiate took {took:.3f} s")
        logged = self.messages[before:]
        if not c:
            if callbacks is not None and len([m for m in logged if m[1] == ERROR]) != 1:
                raise Failure(f"fmi2Instantiate returned NULL with messages {logged}")
            return None
        return Instance(model, c, logging_on, has_logger=callbacks is not None)

    def reals_ok(self, inst, vrs, values, status):
        if status == OK:
            for vr, x in zip(vrs, values):
                if not math.isfinite(x):
                    raise Failure(f"{inst.model.identifier}: fmi2GetReal vr {vr} = {x} "
                                  "with fmi2OK")

    def get_all(self, inst):
        reals = inst.model.reals()
        n = len(reals)
        vrs = (c_uint * n)(*[v.vr for v in reals])
        out = (c_double * n)()
        st = self.call(inst, "fmi2GetReal", vrs, n, out)
        self.reals_ok(inst, list(vrs), list(out), st)
        enums = inst.model.enums()
        m = len(enums)
        evrs = (c_uint * m)(*[v.vr for v in enums])
        eout = (c_int * m)()
        st = self.call(inst, "fmi2GetInteger", evrs, m, eout)
        if st == OK:
            for v, x in zip(enums, eout):
                if x not in v.items:
                    raise Failure(f"{v.name} = {x} is not an item of its enumeration")
        return st

    def pick_instance(self):
        return self.rng.choice(self.instances) if self.instances else None

    def other_handle(self, inst):
        """A state handle that is not ``inst``'s: another instance's, another model's, a
        freed one, or no pointer at all."""
        pool = []
        for other in self.instances + self.foreign:
            if other is not inst:
                pool.extend(other.states)
        pool.extend(inst.freed)
        k = self.rng.random()
        if pool and k < 0.6:
            return self.rng.choice(pool)
        return self.rng.choice([0x1, 0x1234, 0xdeadbeef, 0x7fffffffffff, 8, 2 ** 63 + 8,
                                (inst.states[0] + 3) if inst.states else 0x10])

    def foreign_instance(self):
        others = [m for m in MODELS if m != self.model.identifier]
        model = self.models[self.rng.choice(others)]
        f = self.instantiate(model)
        if f is None:
            return None
        for fn, args in [("fmi2SetupExperiment", (0, 0.0, 0.0, 0, 0.0)),
                         ("fmi2EnterInitializationMode", ()),
                         ("fmi2ExitInitializationMode", ())]:
            self.call(f, fn, *args)
        self.call(f, "fmi2DoStep", 0.0, 1e-3, 0)
        h = c_void_p()
        if self.call(f, "fmi2GetFMUstate", byref(h)) == OK:
            f.states.append(h.value)
            f.blobs.append(self.serialize(f, h.value))
        self.foreign.append(f)
        return f

    def serialize(self, inst, handle):
        size = c_size_t()
        if self.call(inst, "fmi2SerializedFMUstateSize", c_void_p(handle), byref(size)) != OK:
            return None
        buf = ctypes.create_string_buffer(max(size.value, 1))
        if self.call(inst, "fmi2SerializeFMUstate", c_void_p(handle), buf, size.value) != OK:
            return None
        return buf.raw[:size.value]

    def deserialize(self, inst, blob):
        h = c_void_p()
        buf = ctypes.create_string_buffer(blob, len(blob)) if blob else None
        st = self.call(inst, "fmi2DeSerializeFMUstate", buf, len(blob), byref(h))
        if st == OK:
            inst.states.append(h.value)
        return st, h.value

    def initialize(self, inst):
        self.call(inst, "fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0)
        self.call(inst, "fmi2EnterInitializationMode")
        self.call(inst, "fmi2ExitInitializationMode")
        inst.time = 0.0

    def drive(self, inst, steps):
        """A few legal steps with inputs inside their ranges."""
        inputs = [v for v in inst.model.reals() if v.causality == "input"]
        for _ in range(steps):
            if inputs:
                vals = [self.rng.uniform(v.min if v.min is not None else -1.0,
                                         v.max if v.max is not None else 1.0)
                        * 10 ** -self.rng.uniform(0, 5) for v in inputs]
                n = len(inputs)
                self.call(inst, "fmi2SetReal", (c_uint * n)(*[v.vr for v in inputs]), n,
                          (c_double * n)(*vals))
            if self.call(inst, "fmi2DoStep", inst.time, 1e-3, 1) == OK:
                inst.time += 1e-3
            self.get_all(inst)

    # -- the two kinds of sequence ----------------------------------------------------
    def run_calls(self):
        rng = self.rng
        first = self.instantiate(self.model)
        if first is not None:
            self.instances.append(first)
        actions = [
            (3, self.a_instantiate), (1, self.a_free_instance), (6, self.a_setup),
            (6, self.a_enter), (6, self.a_exit), (2, self.a_terminate), (2, self.a_reset),
            (3, self.a_logging), (14, self.a_set_real), (5, self.a_set_integer),
            (2, self.a_set_other), (10, self.a_get), (14, self.a_step), (4, self.a_status),
            (2, self.a_unsupported), (4, self.a_get_state), (4, self.a_set_state),
            (3, self.a_free_state), (3, self.a_serialize), (4, self.a_deserialize),
            (2, self.a_foreign), (3, self.a_drive), (1, self.a_null),
            (12 if self.model.model_exchange else 0, self.a_model_exchange),
        ]
        weights = [w for w, _ in actions]
        for _ in range(CALLS_PER_SEQUENCE):
            inst = self.pick_instance()
            action = rng.choices(actions, weights)[0][1]
            if inst is None and action not in (self.a_instantiate, self.a_foreign):
                action = self.a_instantiate
            action(inst)
        for inst in self.instances + self.foreign:
            if inst.states and rng.random() < 0.5:
                for h in list(inst.states):
                    slot = c_void_p(h)
                    self.call(inst, "fmi2FreeFMUstate", byref(slot))
            inst.model.f["fmi2FreeInstance"](inst.c)
        return self.counts

    def a_instantiate(self, inst):
        made = self.instantiate(self.model, good=self.rng.random() < 0.6)
        if made is not None:
            self.instances.append(made)

    def a_free_instance(self, inst):
        if inst is not None and len(self.instances) > 1:
            self.instances.remove(inst)
            inst.model.f["fmi2FreeInstance"](inst.c)
            self.counts["calls"] += 1

    def a_setup(self, inst):
        rng = self.rng
        start = rng.choice([0.0, 0.0, 0.0, real_value(rng), 1e9 - 1.0, -5.0])
        stop_defined = rng.random() < 0.4
        stop = rng.choice([start + 1.0, start + 1e-3, real_value(rng), start - 1.0])
        if self.call(inst, "fmi2SetupExperiment", int(rng.random() < 0.5), real_value(rng),
                     start, int(stop_defined), stop) == OK:
            inst.time = start

    def a_enter(self, inst):
        self.call(inst, "fmi2EnterInitializationMode")

    def a_exit(self, inst):
        self.call(inst, "fmi2ExitInitializationMode")

    def a_terminate(self, inst):
        self.call(inst, "fmi2Terminate")

    def a_reset(self, inst):
        if self.call(inst, "fmi2Reset") == OK:
            inst.time = 0.0

    def a_logging(self, inst):
        rng = self.rng
        on = rng.random() < 0.7
        cats = rng.sample(CATEGORIES + ("noSuchCategory",), rng.randrange(0, 3))
        arr = (c_char_p * max(len(cats), 1))(*[c.encode() for c in cats])
        if rng.random() < 0.05 and cats:
            arr = None
        st = self.call(inst, "fmi2SetDebugLogging", int(on), len(cats),
                       ctypes.cast(arr, c_void_p) if arr is not None else None)
        if st == OK:
            for c in (cats or CATEGORIES):
                inst.categories[c] = on

    def a_set_real(self, inst):
        rng = self.rng
        model = inst.model
        pool = model.settable_reals() if rng.random() < 0.85 else model.variables
        chosen = [rng.choice(pool) for _ in range(rng.randrange(1, 5))]
        vrs = [v.vr for v in chosen]
        if rng.random() < 0.05:
            vrs[0] = rng.choice([9999, 2 ** 32 - 1, len(model.variables)])
        values = [real_value(rng, v) for v in chosen]
        n = len(vrs)
        if rng.random() < 0.03:
            self.call(inst, "fmi2SetReal", None, n, None)
            return
        self.call(inst, "fmi2SetReal", (c_uint * n)(*vrs), n, (c_double * n)(*values))

    def a_set_integer(self, inst):
        rng = self.rng
        enums = inst.model.enums()
        if not enums:
            return
        v = rng.choice(enums)
        value = rng.choice(v.items + [0, -1, 5, 99, 2 ** 31 - 1, -2 ** 31])
        vr = v.vr if rng.random() < 0.9 else rng.choice(inst.model.variables).vr
        self.call(inst, "fmi2SetInteger", (c_uint * 1)(vr), 1, (c_int * 1)(value))

    def a_set_other(self, inst):
        rng = self.rng
        n = rng.choice([0, 1])
        fn = rng.choice(["fmi2SetBoolean", "fmi2SetString", "fmi2GetBoolean", "fmi2GetString"])
        vrs = (c_uint * 1)(0)
        vals = (c_int * 1)(1) if "Boolean" in fn else (c_char_p * 1)(b"x")
        self.call(inst, fn, vrs, n, ctypes.cast(vals, c_void_p))

    def a_get(self, inst):
        rng = self.rng
        if rng.random() < 0.7:
            self.get_all(inst)
            return
        model = inst.model
        chosen = [rng.choice(model.variables).vr for _ in range(rng.randrange(1, 6))]
        if rng.random() < 0.1:
            chosen.append(rng.choice([9999, 2 ** 32 - 1]))
        n = len(chosen)
        out = (c_double * n)()
        st = self.call(inst, "fmi2GetReal", (c_uint * n)(*chosen), n, out)
        self.reals_ok(inst, chosen, list(out), st)

    def a_step(self, inst):
        rng = self.rng
        t = inst.time if rng.random() < 0.85 else real_value(rng)
        h = step_size(rng)
        st = self.call(inst, "fmi2DoStep", t, h, int(rng.random() < 0.5))
        if st == OK:
            inst.time = t + h
        if rng.random() < 0.7:
            self.get_all(inst)

    def a_status(self, inst):
        rng = self.rng
        fn = rng.choice(["fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
                         "fmi2GetBooleanStatus", "fmi2GetStringStatus"])
        kind = rng.choice([0, 1, 2, 3, -1, 99])
        out = ctypes.create_string_buffer(16)
        arg = None if rng.random() < 0.05 else out
        st = self.call(inst, fn, kind, arg)
        if fn == "fmi2GetRealStatus" and st == OK and arg is not None:
            value = struct.unpack("d", out.raw[:8])[0]
            if not math.isfinite(value):
                raise Failure(f"fmi2GetRealStatus gave {value} with fmi2OK")
            if kind == 2:
                inst.time = value

    def a_model_exchange(self, inst):
        """A model-exchange call, right or wrong for the instance's type and state, with
        counts at and beside the declared 6 states and 2 event indicators."""
        rng = self.rng
        fn = rng.choice(["fmi2SetTime", "fmi2SetContinuousStates", "fmi2GetContinuousStates",
                         "fmi2GetDerivatives", "fmi2GetNominalsOfContinuousStates",
                         "fmi2GetEventIndicators", "fmi2EnterEventMode", "fmi2NewDiscreteStates",
                         "fmi2EnterContinuousTimeMode", "fmi2CompletedIntegratorStep",
                         "fmi2GetDirectionalDerivative"])
        n = rng.choice([6, 6, 6, 2, 0, 5, 7])
        if fn == "fmi2SetTime":
            self.call(inst, fn, rng.uniform(0, 10) if rng.random() < 0.7 else real_value(rng))
        elif fn == "fmi2SetContinuousStates":
            x = [rng.uniform(-2, 2) if rng.random() < 0.8 else real_value(rng) for _ in range(n)]
            self.call(inst, fn, (c_double * max(n, 1))(*x) if rng.random() > 0.03 else None, n)
        elif fn in ("fmi2GetContinuousStates", "fmi2GetDerivatives",
                    "fmi2GetNominalsOfContinuousStates", "fmi2GetEventIndicators"):
            out = (c_double * max(n, 1))()
            st = self.call(inst, fn, out if rng.random() > 0.03 else None, n)
            if st == OK and not all(math.isfinite(v) for v in out[:n]):
                raise Failure(f"{fn} gave {list(out[:n])} with fmi2OK")
        elif fn == "fmi2NewDiscreteStates":
            # fmi2EventInfo: five fmi2Boolean and an fmi2Real, 32 bytes; more is harmless.
            buf = ctypes.create_string_buffer(64)
            self.call(inst, fn, buf if rng.random() > 0.05 else None)
        elif fn == "fmi2CompletedIntegratorStep":
            a, b = c_int(), c_int()
            self.call(inst, fn, 1, byref(a) if rng.random() > 0.05 else None,
                      byref(b) if rng.random() > 0.05 else None)
        elif fn == "fmi2GetDirectionalDerivative":
            vrs = [v.vr for v in inst.model.reals()]
            unknown = [rng.choice(vrs) for _ in range(rng.randrange(0, 4))]
            known = [rng.choice(vrs) for _ in range(rng.randrange(0, 4))]
            seed = [rng.uniform(-1, 1) if rng.random() < 0.8 else real_value(rng) for _ in known]
            out = (c_double * max(len(unknown), 1))()
            st = self.call(inst, fn, (c_uint * max(len(unknown), 1))(*unknown), len(unknown),
                           (c_uint * max(len(known), 1))(*known), len(known),
                           (c_double * max(len(known), 1))(*seed), out)
            if st == OK and not all(math.isfinite(v) for v in out[:len(unknown)]):
                raise Failure(f"{fn} gave {list(out)} with fmi2OK")
        else:
            self.call(inst, fn)

    def a_unsupported(self, inst):
        fn = self.rng.choice(["fmi2CancelStep", "fmi2GetDirectionalDerivative",
                              "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives"])
        if fn == "fmi2CancelStep":
            self.call(inst, fn)
        elif fn == "fmi2GetDirectionalDerivative":
            self.call(inst, fn, None, 0, None, 0, None, None)
        else:
            self.call(inst, fn, None, 0, None, None)

    def a_get_state(self, inst):
        rng = self.rng
        k = rng.random()
        if k < 0.6 or not inst.states:
            h = c_void_p()
        elif k < 0.85:
            h = c_void_p(rng.choice(inst.states))
        else:
            h = c_void_p(self.other_handle(inst))
        given = h.value
        st = self.call(inst, "fmi2GetFMUstate", byref(h) if rng.random() > 0.03 else None)
        if st == OK and given is None:
            inst.states.append(h.value)
        if st == OK and given is not None:
            if h.value != given:
                raise Failure("fmi2GetFMUstate moved an existing state")
            if given not in inst.states:
                raise Failure("fmi2GetFMUstate overwrote a state that is not the instance's")

    def a_set_state(self, inst):
        rng = self.rng
        own = rng.random() < 0.6 and inst.states
        h = rng.choice(inst.states) if own else self.other_handle(inst)
        st = self.call(inst, "fmi2SetFMUstate", c_void_p(h))
        if own and st != OK:
            raise Failure(f"fmi2SetFMUstate refused the instance's own state: "
                          f"{self.messages[-1:]}")
        if not own and st == OK and h not in inst.states:
            raise Failure("fmi2SetFMUstate accepted a state that is not the instance's")
        if st == OK:
            inst.time = None
            self.refresh_time(inst)
            self.get_all(inst)

    def refresh_time(self, inst):
        out = (c_double * 1)()
        if self.call(inst, "fmi2GetRealStatus", 2, out) == OK:
            inst.time = out[0]
        else:
            inst.time = 0.0

    def a_free_state(self, inst):
        rng = self.rng
        own = rng.random() < 0.6 and inst.states
        h = rng.choice(inst.states) if own else (None if rng.random() < 0.1
                                                 else self.other_handle(inst))
        slot = c_void_p(h)
        st = self.call(inst, "fmi2FreeFMUstate", byref(slot))
        if own and st != OK:
            raise Failure("fmi2FreeFMUstate refused the instance's own state")
        if st == OK and h is not None:
            # A handle from elsewhere may be the address of one of the instance's states
            # again (memory is reused after a free): then freeing it is right.
            if h not in inst.states:
                raise Failure("fmi2FreeFMUstate freed a state that is not the instance's")
            inst.states.remove(h)
            inst.freed.append(h)
            if slot.value is not None:
                raise Failure("fmi2FreeFMUstate left the pointer")

    def a_serialize(self, inst):
        rng = self.rng
        h = rng.choice(inst.states) if (inst.states and rng.random() < 0.8) \
            else self.other_handle(inst)
        blob = self.serialize(inst, h)
        if blob is not None:
            inst.blobs.append(blob)
            if h not in inst.states:
                raise Failure("a state that is not the instance's was serialized")
        if rng.random() < 0.1 and inst.states:
            # A buffer too small.
            self.call(inst, "fmi2SerializeFMUstate", c_void_p(inst.states[0]),
                      ctypes.create_string_buffer(4), 4)

    def a_deserialize(self, inst):
        rng = self.rng
        blobs = [b for i in self.instances + self.foreign for b in i.blobs]
        if blobs and rng.random() < 0.8:
            blob = mutate(rng, rng.choice(blobs), self.models)
        else:
            blob = bytes(rng.getrandbits(8) for _ in range(rng.randrange(0, 64)))
        st, h = self.deserialize(inst, blob)
        if st == OK:
            self.counts["states_accepted"] += 1
            if rng.random() < 0.7:
                if self.call(inst, "fmi2SetFMUstate", c_void_p(h)) == OK:
                    self.refresh_time(inst)
                    self.get_all(inst)
        self.counts["states_tried"] += 1

    def a_foreign(self, inst):
        f = self.foreign_instance()
        if f is not None and inst is not None and f.states:
            h = f.states[0]
            st = self.call(inst, "fmi2SetFMUstate", c_void_p(h))
            if st == OK:
                raise Failure(f"{inst.model.identifier} accepted a state of "
                              f"{f.model.identifier}")
            if f.blobs and f.blobs[0]:
                st, _ = self.deserialize(inst, f.blobs[0])
                if st == OK:
                    raise Failure(f"{inst.model.identifier} deserialized a state of "
                                  f"{f.model.identifier}")

    def a_null(self, inst):
        """A NULL component: an error, not a crash (nothing to log it through)."""
        fn = self.rng.choice(["fmi2DoStep", "fmi2Reset", "fmi2GetReal", "fmi2SetFMUstate"])
        args = {"fmi2DoStep": (0.0, 1e-3, 0), "fmi2Reset": (),
                "fmi2GetReal": ((c_uint * 1)(0), 1, (c_double * 1)()),
                "fmi2SetFMUstate": (None,)}[fn]
        if self.call(None, fn, *args) != ERROR:
            raise Failure(f"{fn} on a NULL component did not return fmi2Error")
        self.model.f["fmi2FreeInstance"](None)

    def a_drive(self, inst):
        self.drive(inst, self.rng.randrange(1, 20))

    def run_states(self):
        """Mutated serialized states against one instance of the model."""
        rng = self.rng
        inst = self.instantiate(self.model)
        if inst is None:
            raise Failure("instantiation with good arguments failed")
        self.instances.append(inst)
        # Parameters at random within their ranges (a state with anything in it), started
        # and driven; the foreign models' states too.
        self.call(inst, "fmi2SetupExperiment", 0, 0.0, 0.0, int(rng.random() < 0.5), 100.0)
        self.call(inst, "fmi2EnterInitializationMode")
        for v in inst.model.settable_reals():
            if rng.random() < 0.2:
                x = real_value(rng, v)
                self.call(inst, "fmi2SetReal", (c_uint * 1)(v.vr), 1, (c_double * 1)(x))
        self.call(inst, "fmi2ExitInitializationMode")
        inst.time = 0.0
        self.drive(inst, rng.randrange(1, 30))
        blobs = []
        for _ in range(3):
            h = c_void_p()
            if self.call(inst, "fmi2GetFMUstate", byref(h)) == OK:
                inst.states.append(h.value)
                blob = self.serialize(inst, h.value)
                if blob:
                    blobs.append(blob)
            self.drive(inst, 3)
        for _ in range(2):
            f = self.foreign_instance()
        others = [b for f in self.foreign for b in f.blobs if b]
        if not blobs:
            return self.counts
        for _ in range(MUTATIONS_PER_SEQUENCE):
            if others and rng.random() < 0.1:
                blob = rng.choice(others)
                foreign = True
            else:
                blob = mutate(rng, rng.choice(blobs), self.models)
                foreign = False
            st, h = self.deserialize(inst, blob)
            self.counts["states_tried"] += 1
            if st == OK:
                if foreign:
                    raise Failure("a state of another model was deserialized")
                self.counts["states_accepted"] += 1
                if self.call(inst, "fmi2SetFMUstate", c_void_p(h)) != OK:
                    raise Failure("an accepted state could not be set")
                self.refresh_time(inst)
                self.get_all(inst)
                for _ in range(rng.randrange(0, 4)):
                    t = inst.time
                    if self.call(inst, "fmi2DoStep", t, step_size(rng), 1) == OK:
                        self.refresh_time(inst)
                    self.get_all(inst)
                slot = c_void_p(h)
                self.call(inst, "fmi2FreeFMUstate", byref(slot))
                inst.states.remove(h)
        for i in self.instances + self.foreign:
            i.model.f["fmi2FreeInstance"](i.c)
        return self.counts


ADVERSARIAL_JSON = [-5, 0, 99, -1, 2 ** 31, 2 ** 63, 1e308, -1e308, 1e200, 5e-324, 1e-300,
                    0.5, "x", None, True, [], {}, 1.7976931348623157e308, 1e154, 3, 4]


def mutate(rng, blob, models):
    """One mutation of a serialized state."""
    k = rng.random()
    data = bytearray(blob)
    if k < 0.25 and data:
        for _ in range(rng.randrange(1, 9)):
            i = rng.randrange(len(data))
            data[i] ^= 1 << rng.randrange(8)
        return bytes(data)
    if k < 0.35:
        return bytes(data[:rng.randrange(0, len(data) + 1)])
    if k < 0.4:
        return bytes(data) + bytes(rng.getrandbits(8) for _ in range(rng.randrange(1, 32)))
    try:
        doc = json.loads(blob)
    except ValueError:
        return bytes(data)
    if not isinstance(doc, list) or not doc:
        return bytes(data)
    if k < 0.5:
        # The header: tag, model identifier, GUID.
        i = rng.randrange(len(doc) - 1) if len(doc) > 1 else 0
        doc[i] = rng.choice(["scara-fmu-state-1", "", *MODELS,
                             models[rng.choice(MODELS)].guid, 7])
        return json.dumps(doc).encode()
    # A leaf of the snapshot: replaced, removed or retyped.
    leaves = []

    def walk(node, path):
        if isinstance(node, dict):
            for key, child in node.items():
                walk(child, path + [key])
        elif isinstance(node, list):
            for j, child in enumerate(node):
                walk(child, path + [j])
        else:
            leaves.append(path)

    walk(doc[-1], [])
    if not leaves:
        return bytes(data)
    for _ in range(rng.randrange(1, 4)):
        path = rng.choice(leaves)
        parent = doc[-1]
        for p in path[:-1]:
            parent = parent[p]
        last = path[-1]
        old = parent[last]
        r = rng.random()
        if r < 0.1 and isinstance(parent, dict):
            del parent[last]
            leaves = [p for p in leaves if p != path]
            if not leaves:
                break
        elif r < 0.7 and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[last] = rng.choice([old * -1, old * 1e3, old * 1e-3, old + 1e-9,
                                       old * 2, rng.choice(ADVERSARIAL_JSON)])
        else:
            parent[last] = rng.choice(ADVERSARIAL_JSON)
    try:
        text = json.dumps(doc, allow_nan=False)
    except ValueError:
        text = json.dumps(doc)  # "Infinity": not JSON, must be refused
    return text.encode()


def child(models, model, kind, seed, out_fd):
    """The body of one forked child: run, report as JSON on ``out_fd``, exit."""
    code = 0
    try:
        runner = Runner(models, model, seed)
        counts = runner.run_calls() if kind == "calls" else runner.run_states()
        report = {"ok": True, "counts": counts}
    except Failure as e:
        report = {"ok": False, "error": str(e)}
        code = 1
    except BaseException as e:  # a bug in the fuzzer itself is a failure too
        report = {"ok": False, "error": f"fuzzer: {type(e).__name__}: {e}"}
        code = 2
    try:
        os.write(out_fd, json.dumps(report).encode())
    finally:
        os._exit(code)


def run(models, jobs, parallel=2, timeout=SEQUENCE_TIMEOUT):
    """Run ``jobs`` (model, kind, seed), each in a forked child, ``parallel`` at a time.
    Returns (totals, failures)."""
    totals = {"sequences": 0, "calls": 0, "statuses": [0] * 5, "states_tried": 0,
              "states_accepted": 0, "slowest_call": 0.0, "slowest_name": ""}
    failures = []
    pending = list(jobs)
    running = {}  # read fd -> (pid, job, started, chunks)
    while pending or running:
        while pending and len(running) < parallel:
            job = pending.pop(0)
            r, w = os.pipe()
            sys.stdout.flush()
            sys.stderr.flush()
            pid = os.fork()
            if pid == 0:
                os.close(r)
                child(models, *job, w)
            os.close(w)
            running[r] = (pid, job, time.monotonic(), [])
        ready, _, _ = select.select(list(running), [], [], 0.5)
        now = time.monotonic()
        for r in list(running):
            pid, job, started, chunks = running[r]
            done = False
            if r in ready:
                chunk = os.read(r, 1 << 16)
                if chunk:
                    chunks.append(chunk)
                else:
                    done = True
            if not done and now - started > timeout:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                os.close(r)
                del running[r]
                totals["sequences"] += 1
                failures.append((job, f"hang: no result after {timeout} s"))
                continue
            if done:
                _, status = os.waitpid(pid, 0)
                os.close(r)
                del running[r]
                totals["sequences"] += 1
                if os.WIFSIGNALED(status):
                    failures.append((job, f"crash: signal {os.WTERMSIG(status)}"))
                    continue
                try:
                    report = json.loads(b"".join(chunks))
                except ValueError:
                    failures.append((job, f"no report (exit status {status})"))
                    continue
                if not report["ok"]:
                    failures.append((job, report["error"]))
                    continue
                c = report["counts"]
                totals["calls"] += c["calls"]
                totals["states_tried"] += c["states_tried"]
                totals["states_accepted"] += c["states_accepted"]
                totals["statuses"] = [a + b for a, b in zip(totals["statuses"], c["statuses"])]
                if c["slowest_call"] > totals["slowest_call"]:
                    totals["slowest_call"] = c["slowest_call"]
                    totals["slowest_name"] = c["slowest_name"]
    return totals, failures


def jobs_for(seeds, first_seed=0):
    """Per model, ``seeds`` call sequences and ``seeds // 4`` state-mutation sequences."""
    jobs = []
    for s in range(first_seed, first_seed + seeds):
        for m in MODELS:
            jobs.append((m, "calls", s))
            if s % 4 == 0:
                jobs.append((m, "states", s))
    return jobs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dir", required=True, help="folder with the four .fmu files")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--parallel", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--timeout", type=float, default=SEQUENCE_TIMEOUT,
                    help="seconds after which a sequence counts as hung")
    ap.add_argument("--replay", help="MODEL:KIND:SEED, run here, printing every call")
    args = ap.parse_args()
    models = load(args.dir)
    if args.replay:
        model, kind, seed = args.replay.split(":")
        runner = Runner(models, model, int(seed), verbose=True)
        counts = runner.run_calls() if kind == "calls" else runner.run_states()
        print(json.dumps(counts))
        return
    start = time.monotonic()
    totals, failures = run(models, jobs_for(args.seeds, args.first_seed), args.parallel,
                           args.timeout)
    totals["seconds"] = round(time.monotonic() - start, 1)
    print(json.dumps(totals))
    for job, error in failures:
        print(f"FAIL {job[0]}:{job[1]}:{job[2]}: {error}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
