"""Drive a Spindle FMI 3.0 FMU through fmpy's low-level FMU3Slave and FMU3Model API.

usage: lowlevel3.py FMU WORKDIR

Works on any Spindle 3.0 export with Float64 outputs (scalars or arrays) and at least one
continuous state; an export with Int32 parameters gets the Int32 checks too. Prints one JSON line: a list of {"check": name, "ok": bool, "detail":
text}. Exit status 0 even when checks fail (the Rust test reports them); a crash of the
Python process is a failure by itself.
"""
import json
import os
import struct
import sys
import traceback
from ctypes import POINTER, c_double

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model, FMU3Slave

FMU, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
MD = read_model_description(FMU)
OUTPUTS = [v for v in MD.modelVariables if v.causality == "output" and v.type == "Float64"]
OUT_VRS = [v.valueReference for v in OUTPUTS]
N_OUT = sum(int(np.prod(v.shape)) if v.shape else 1 for v in OUTPUTS)
STEP = float(MD.defaultExperiment.stepSize)
INT32 = [v for v in MD.modelVariables if v.type == "Int32" and v.causality == "parameter"]
RESULTS = []
LOG = []


def _log(env, status, category, message):
    LOG.append((status, category.decode(), message.decode()))


def check(name, ok, detail=""):
    RESULTS.append({"check": name, "ok": bool(ok), "detail": str(detail)})


def bits(values):
    return b"".join(struct.pack("<d", v) for v in values)


UNZIP = extract(FMU, unzipdir=os.path.join(WORK, "unzipped"))


def slave(name, **options):
    s = FMU3Slave(
        guid=MD.guid,
        unzipDirectory=UNZIP,
        modelIdentifier=MD.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate(logMessage=_log, **options)
    return s


def started(name):
    s = slave(name)
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    return s


def run(s, t, n):
    """n steps from t; returns the time reached and the outputs there."""
    for _ in range(n):
        s.doStep(t, STEP)
        t += STEP
    return t, list(s.getFloat64(OUT_VRS, N_OUT))


def refused(name, f, says):
    """`f` must fail with fmi3Error and log a message containing `says`."""
    LOG.clear()
    try:
        f()
    except FMICallException as e:
        logged = " | ".join(m for _, _, m in LOG)
        check(name, says in logged, f"{e}; logged: {logged}")
        return
    except Exception as e:  # instantiation failures are plain exceptions in fmpy
        logged = " | ".join(m for _, _, m in LOG)
        check(name, says in logged, f"{e}; logged: {logged}")
        return
    check(name, False, "the call succeeded")


def state_checks():
    a = started("a")
    t, _ = run(a, 0.0, 10)
    state = a.getFMUState()
    t_end, first = run(a, t, 10)
    a.setFMUState(state)
    _, again = run(a, t, 10)
    check("state restore repeats steps bit for bit", bits(first) == bits(again), f"{first} vs {again}")
    blob = a.serializeFMUState(state)
    b = started("b")
    moved = b.deserializeFMUState(blob)
    b.setFMUState(moved)
    _, in_b = run(b, t, 10)
    check("serialized state moves between instances bit for bit", bits(first) == bits(in_b), f"{first} vs {in_b}")
    flags = a.doStep(t_end, STEP)
    check(
        "doStep: no event handling, no early return, lastSuccessfulTime at the step's end",
        flags[0] is False and flags[1] is False and flags[2] is False and flags[3] == t_end + STEP,
        flags,
    )
    a.freeFMUState(state)
    b.freeFMUState(moved)
    refused("unknown value reference (get)", lambda: a.getFloat64([999999]), "unknown value reference 999999")
    if N_OUT > 1:
        refused("nValues that is not the arrays' size", lambda: a.getFloat64(OUT_VRS, N_OUT - 1), "nValues")
    refused("time cannot be set", lambda: a.setFloat64([0], [1.0]), "independent variable")
    for s in (a, b):
        s.terminate()
        s.freeInstance()
    refused("event mode in Co-Simulation", lambda: slave("c", eventModeUsed=True), "eventModeUsed")


def int32_checks():
    if not INT32:
        return
    vr, start = INT32[0].valueReference, int(INT32[0].start)
    s = slave("int32")
    s.enterInitializationMode(startTime=0.0)
    got = s.getInt32([vr])
    check("Int32 parameter reads its start value", got == [start], got)
    s.setInt32([vr], [start + 1])
    got = s.getInt32([vr])
    check("Int32 parameter set in initialisation reads back", got == [start + 1], got)
    refused("Int32 get of a Float64 variable", lambda: s.getInt32([0]), "is Float64, not Int32")
    refused("Float64 get of an Int32 variable", lambda: s.getFloat64([vr]), "is Int32, not Float64")
    refused("Int32 get with nValues that is not the size", lambda: s.getInt32([vr], 2), "nValues")
    refused("Int32 unknown value reference", lambda: s.setInt32([999999], [1]), "unknown value reference 999999")
    s.exitInitializationMode()
    t, _ = run(s, 0.0, 1)
    got = s.getInt32([vr])
    check("Int32 parameter keeps its value after initialisation", got == [start + 1], got)
    refused("a fixed Int32 parameter cannot be set after initialisation", lambda: s.setInt32([vr], [start]), "fixed parameter")
    s.terminate()
    s.freeInstance()


def model_exchange_checks():
    if MD.modelExchange is None:
        return
    m = FMU3Model(
        guid=MD.guid,
        unzipDirectory=UNZIP,
        modelIdentifier=MD.modelExchange.modelIdentifier,
        instanceName="me",
    )
    m.instantiate(logMessage=_log)
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    flags = m.updateDiscreteStates()
    check("Model Exchange: updateDiscreteStates after initialisation asks for no more iterations", flags[0] is False, flags)
    m.enterContinuousTimeMode()
    n = MD.numberOfContinuousStates
    x = np.zeros(n)
    dx = np.zeros(n)
    m.getContinuousStates(x.ctypes.data_as(POINTER(c_double)), n)
    m.getContinuousStateDerivatives(dx.ctypes.data_as(POINTER(c_double)), n)
    check("Model Exchange: states and derivatives are finite", np.all(np.isfinite(x)) and np.all(np.isfinite(dx)), (x, dx))
    m.terminate()
    m.freeInstance()


def main():
    try:
        state_checks()
        int32_checks()
        model_exchange_checks()
        check("script ran to the end", True)
    except Exception:
        check("script ran to the end", False, traceback.format_exc())
    print(json.dumps(RESULTS))


if __name__ == "__main__":
    main()
