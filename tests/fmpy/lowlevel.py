"""Drive a Spindle FMU through fmpy's low-level FMU2Slave API.

usage: lowlevel.py FMU WORKDIR

The FMU must have the inputs `command` and `bias`, the outputs `x`, `v`, `xf`, the fixed
model parameter `m` and the tunable block parameter `springDamper.k1`
(tests/models/fmu_test_rig.mo). Prints one JSON line: a list of
{"check": name, "ok": bool, "detail": text}. Exit status 0 even when checks fail (the
Rust test reports them); a crash of the Python process is a failure by itself.
"""
import json
import os
import shutil
import struct
import sys
import traceback
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException, calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.logging import addLoggerProxy

FMU, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
MD = read_model_description(FMU)
VR = {v.name: v.valueReference for v in MD.modelVariables}
OUT = [VR["x"], VR["v"], VR["xf"]]
STEP = float(MD.defaultExperiment.stepSize)
RESULTS = []
LOG = []


def _logger(env, name, status, category, message):
    LOG.append((name.decode(), status, category.decode(), message.decode()))


CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.logger = fmi2CallbackLoggerTYPE(_logger)
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
addLoggerProxy(byref(CALLBACKS))


def check(name, ok, detail=""):
    RESULTS.append({"check": name, "ok": bool(ok), "detail": str(detail)})


def bits(values):
    return b"".join(struct.pack("<d", v) for v in values)


UNZIP = extract(FMU, unzipdir=os.path.join(WORK, "unzipped"))


def slave(name, unzip=UNZIP):
    s = FMU2Slave(
        guid=MD.guid,
        unzipDirectory=unzip,
        modelIdentifier=MD.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate(callbacks=CALLBACKS)
    return s


def start(s, params=None, inputs=None, stop=None):
    s.setupExperiment(startTime=0.0, stopTime=stop)
    s.enterInitializationMode()
    for k, v in (params or {}).items():
        s.setReal([VR[k]], [v])
    for k, v in (inputs or {}).items():
        s.setReal([VR[k]], [v])
    s.exitInitializationMode()


def run(s, n, t=0.0, h=None):
    h = STEP if h is None else h
    rows = []
    for _ in range(n):
        s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        rows.append(s.getReal(OUT))
    return t, rows


def expect_error(name, s, fn):
    """`fn` must fail with fmi2Error, log a message naming the instance with a category,
    and leave the Python process (and, for usage errors, the instance) alive."""
    before = len(LOG)
    try:
        fn()
    except FMICallException as e:
        logged = LOG[before:]
        ok = e.status == 3 and any(
            n == s.instanceName and c == "logStatusError" and st == 3 for (n, st, c, _) in logged
        )
        check(name, ok, f"status {e.status}; log: {logged}")
        return
    except Exception as e:  # any other exception is a failure of the check
        check(name, False, f"unexpected {type(e).__name__}: {e}")
        return
    check(name, False, "the call succeeded")


def body():
    # 1. Two instances with different parameters, stepping interleaved, each equal bit
    #    for bit to the same instance run alone.
    a, b = slave("a"), slave("b")
    start(a)
    start(b, params={"m": 4.0, "springDamper.k1": 12.0})
    ra, rb = [], []
    t = 0.0
    for _ in range(150):
        a.doStep(t, STEP)
        b.doStep(t, STEP)
        t += STEP
        ra.append(a.getReal(OUT))
        rb.append(b.getReal(OUT))
    solo = slave("solo")
    start(solo, params={"m": 4.0, "springDamper.k1": 12.0})
    _, rs = run(solo, 150)
    solo.reset()
    start(solo)
    _, rs_a = run(solo, 150)
    check("two instances differ", bits(sum(ra, [])) != bits(sum(rb, [])), f"a {ra[-1]} b {rb[-1]}")
    check("interleaved b equals b alone (bitwise)", bits(sum(rb, [])) == bits(sum(rs, [])), f"{rb[-1]} vs {rs[-1]}")
    check("interleaved a equals a alone, after reset (bitwise)", bits(sum(ra, [])) == bits(sum(rs_a, [])), f"{ra[-1]} vs {rs_a[-1]}")
    check("fixed parameter m=4 took effect", abs(b.getReal([VR["m"]])[0] - 4.0) == 0.0, b.getReal([VR["m"]]))

    # 2. Reset and rerun give identical outputs.
    a.reset()
    start(a)
    _, ra2 = run(a, 150)
    check("reset and rerun identical (bitwise)", bits(sum(ra, [])) == bits(sum(ra2, [])), f"{ra[-1]} vs {ra2[-1]}")

    # 3. FMU state: get, serialize, deserialize, set; repeated steps bit-identical, and the
    #    input values travel with the state.
    s = slave("state")
    start(s)
    t, _ = run(s, 40)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    s.freeFMUstate(state)
    _, first = run(s, 60, t)
    s.setReal([VR["command"]], [-3.0])
    s.setReal([VR["springDamper.k1"]], [20.0])
    t_mid, changed = run(s, 30, t + 60 * STEP)
    state2 = s.deSerializeFMUstate(blob)
    s.setFMUstate(state2)
    cmd_back = s.getReal([VR["command"]])[0]
    k1_back = s.getReal([VR["springDamper.k1"]])[0]
    _, again = run(s, 60, t)
    s.freeFMUstate(state2)
    check("state restore repeats steps bit for bit", bits(sum(first, [])) == bits(sum(again, [])), f"{first[-1]} vs {again[-1]}")
    check("state restores inputs and tunable parameters", cmd_back == 1.5 and k1_back == 8.0, f"command {cmd_back}, k1 {k1_back}")
    check("changed input changed the trajectory", bits(sum(changed, [])) != bits(sum(first[:30], [])), "")
    # A second round trip through another instance of the same FMU.
    other = slave("other")
    start(other)
    st3 = other.deSerializeFMUstate(blob)
    other.setFMUstate(st3)
    other.freeFMUstate(st3)
    _, again2 = run(other, 60, t)
    check("state moves between instances bit for bit", bits(sum(first, [])) == bits(sum(again2, [])), "")

    # 4. Variable communication step sizes land on the same solution.
    u = slave("uniform")
    start(u)
    _, ru = run(u, 100)
    w = slave("variable")
    start(w)
    steps = [0.001, 0.004, 0.025, 0.0005, 0.0695, 0.1, 0.3, 0.05, 0.2, 0.15, 0.1]
    tv = 0.0
    for h in steps:
        w.doStep(tv, h)
        tv += h
    rv = w.getReal(OUT)
    lst = w.getRealStatus(fmi2LastSuccessfulTime)
    scale = max(abs(x) for x in ru[-1]) or 1.0
    err = max(abs(p - q) for p, q in zip(rv, ru[-1])) / scale
    check("variable step sizes reach the same state", abs(tv - 1.0) < 1e-12 and err < 1e-5, f"t {tv}, rel diff {err:.3g}, {rv} vs {ru[-1]}")
    check("fmi2LastSuccessfulTime is the current time", lst == tv, f"{lst} vs {tv}")
    check("fmi2Terminated is false", w.getBooleanStatus(fmi2Terminated) is False, "")

    # 5. Wrong calls return fmi2Error, are logged, and do not kill the process.
    e = slave("wrong")
    expect_error("doStep in Instantiated", e, lambda: e.doStep(0.0, STEP))
    e.setupExperiment(startTime=0.0)
    e.enterInitializationMode()
    expect_error("doStep before exitInitializationMode", e, lambda: e.doStep(0.0, STEP))
    e.exitInitializationMode()
    expect_error("set fixed parameter after initialization", e, lambda: e.setReal([VR["m"]], [3.0]))
    expect_error("unknown value reference (get)", e, lambda: e.getReal([999999]))
    expect_error("unknown value reference (set)", e, lambda: e.setReal([999999], [1.0]))
    expect_error("step size zero", e, lambda: e.doStep(0.0, 0.0))
    expect_error("negative step size", e, lambda: e.doStep(0.0, -STEP))
    e.doStep(0.0, STEP)
    expect_error("communication point is not the current time", e, lambda: e.doStep(0.5, STEP))
    expect_error("communication point in the past", e, lambda: e.doStep(0.0, STEP))
    expect_error("set an output", e, lambda: e.setReal([VR["x"]], [1.0]))
    expect_error("exitInitializationMode twice", e, lambda: e.exitInitializationMode())
    expect_error("garbage serialized state", e, lambda: e.deSerializeFMUstate(b"not a state at all"))
    expect_error("unsupported fmi2GetDirectionalDerivative", e, lambda: e.getDirectionalDerivative([VR["x"]], [VR["command"]], [1.0]))
    expect_error("unsupported fmi2CancelStep", e, lambda: e.cancelStep())
    # After all that, the instance still steps from where it was.
    e.doStep(STEP, STEP)
    check("instance usable after refused calls", abs(e.getRealStatus(fmi2LastSuccessfulTime) - 2 * STEP) < 1e-15, "")
    e.terminate()
    expect_error("doStep after terminate", e, lambda: e.doStep(2 * STEP, STEP))

    # 6. A resource path with a space (and a percent sign) in it.
    spaced = os.path.join(WORK, "dir with space %41")
    shutil.copytree(UNZIP, spaced)
    sp = slave("spaced", unzip=spaced)
    start(sp)
    _, rsp = run(sp, 150)
    check("resource path with a space", bits(sum(rsp, [])) == bits(sum(ra, [])), f"{rsp[-1]} vs {ra[-1]}")

    # 7. A tunable parameter between steps changes the response from then on.
    p = slave("tune")
    start(p)
    t, _ = run(p, 50)
    p.setReal([VR["springDamper.k1"]], [30.0])
    _, rp = run(p, 100, t)
    check("tunable parameter takes effect between steps", bits(sum(rp, [])) != bits(sum(ra[50:150], [])) and p.getReal([VR["springDamper.k1"]])[0] == 30.0, "")

    # 8. Debug logging with categories.
    d = slave("debug")
    n0 = len(LOG)
    d.setDebugLogging(True, ["logSolver"])
    start(d)
    run(d, 3)
    solver = [m for m in LOG[n0:] if m[2] == "logSolver" and m[0] == "debug"]
    check("logSolver messages when enabled", len(solver) >= 3, solver[:2])
    expect_error("unknown log category", d, lambda: d.setDebugLogging(True, ["logNonsense"]))
    d.setDebugLogging(False, [])
    n1 = len(LOG)
    run(d, 3, 3 * STEP)
    check("no debug messages when logging is off", len(LOG) == n1, LOG[n1:])
    ev = slave("events")
    ev.setDebugLogging(True, ["logEvents"])
    start(ev)
    n2 = len(LOG)
    run(ev, 300)
    events = [m for m in LOG[n2:] if m[0] == "events" and m[2] == "logEvents"]
    others = [m for m in LOG[n2:] if m[0] == "events" and m[2] != "logEvents"]
    check("logEvents reports the dead-zone crossings", len(events) >= 2 and all("event at t" in m[3] for m in events) and not others, events[:3])
    ev.freeInstance()

    # 9. With a stop time the FMU may integrate ahead (speculate) while the master only
    #    steps; every interaction falls back to exact stops. The outputs must agree with
    #    exact stepping to the integration tolerance, and every run must be repeatable.
    def scenario(name, stop):
        q = slave(name)
        q.setDebugLogging(True, ["logSolver"])
        start(q, stop=stop)
        t, r1 = run(q, 60)
        q.setReal([VR["command"]], [-0.5])
        t, r2 = run(q, 60, t)
        st = q.getFMUstate()
        blob = q.serializeFMUstate(st)
        q.freeFMUstate(st)
        t2, r3 = run(q, 80, t)
        q.doStep(t2, 0.035)
        r4 = q.getReal(OUT)
        st = q.deSerializeFMUstate(blob)
        q.setFMUstate(st)
        q.freeFMUstate(st)
        _, r3b = run(q, 80, t)
        q.freeInstance()
        return r1 + r2 + r3 + [r4], r3b

    exact, exact_again = scenario("exact", None)
    spec, spec_again = scenario("ahead", 4.0)
    spec2, _ = scenario("ahead2", 4.0)
    scale = max(abs(x) for row in exact for x in row)
    err = max(abs(p - q) for r1, r2 in zip(exact, spec) for p, q in zip(r1, r2)) / scale
    ahead = [m for m in LOG if m[0] == "ahead" and "speculating" in m[3]]
    exact_ahead = [m for m in LOG if m[0] == "exact" and "speculating" in m[3]]
    check("with a stop time the FMU steps ahead, without one it does not", len(ahead) >= 50 and not exact_ahead, f"{len(ahead)} {len(exact_ahead)}")
    check("stepping ahead agrees with exact stops", err < 1e-5, f"rel diff {err:.3g}")
    check("stepping ahead is repeatable (bitwise)", bits(sum(spec, [])) == bits(sum(spec2, [])), "")
    check("state restore while stepping ahead repeats bit for bit", bits(sum(spec[120:200], [])) == bits(sum(spec_again, [])), "")
    check("input change while stepping ahead takes effect", bits(sum(spec[60:120], [])) != bits(sum(ra[60:120], [])), "")

    for x in [a, b, solo, s, other, u, w, e, sp, p, d]:
        x.freeInstance()


try:
    body()
except Exception:
    check("script ran to the end", False, traceback.format_exc())
else:
    check("script ran to the end", True)
print(json.dumps(RESULTS))
