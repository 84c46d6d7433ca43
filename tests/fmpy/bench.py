"""Benchmark (not a test): `spindle simulate` versus fmpy driving the exported FMU.

usage: python tests/fmpy/bench.py SPINDLE MODEL [REPEATS]

SPINDLE is the CLI (use the release build, target/release/spindle). For the model's
default communication step and for one 10x smaller, reports the best of REPEATS
(default 3) wall times of:
  native   `spindle simulate MODEL --interval DT --vars OUTPUTS --out FILE` (whole
           process: parse, build, integrate, write the CSV of the same variables fmpy
           records, the FMU's outputs); `all vars` records every variable (the default);
  fmpy     `fmpy.simulate_fmu(FMU, output_interval=DT)` (unpack, load, instantiate,
           step, record) in this Python process;
  exact    the same with SPINDLE_FMU_EXACT_STEPS=1 (an exact integrator stop at every
           communication point, what a master that interacts at every step gets);
  ME       `fmpy.simulate_fmu(FMU, fmi_type="ModelExchange", output_interval=DT)`:
           fmpy's CVode integrating the FMU's states at the model's tolerance.
"""
import os
import subprocess
import sys
import tempfile
import time

import fmpy


def best(f, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main():
    spindle, model = sys.argv[1], sys.argv[2]
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 3
    tmp = tempfile.mkdtemp(prefix="spindle-bench-")
    fmu = os.path.join(tmp, "bench.fmu")
    t0 = time.perf_counter()
    subprocess.run([spindle, "export", model, "-o", fmu], check=True, capture_output=True)
    export_s = time.perf_counter() - t0
    md = fmpy.read_model_description(fmu)
    dt0 = float(md.defaultExperiment.stepSize)
    tol = float(md.defaultExperiment.tolerance)
    stop = float(md.defaultExperiment.stopTime)
    print(f"model {model}: stop {stop} s, default step {dt0} s; export took {export_s:.3f} s")
    outputs = ",".join(v.name for v in md.modelVariables if v.causality == "output")
    print(f"{'step':>10} {'points':>8} {'all vars':>9} {'native s':>9} {'fmpy s':>9} {'ratio':>6} {'exact s':>9} {'ratio':>6} {'ME s':>9} {'ratio':>6}")
    for dt in (dt0, dt0 / 10):
        out = os.path.join(tmp, "native.csv")
        native_all = best(lambda: subprocess.run(
            [spindle, "simulate", model, "--interval", repr(dt), "--out", out],
            check=True, capture_output=True), repeats)
        native = best(lambda: subprocess.run(
            [spindle, "simulate", model, "--interval", repr(dt), "--vars", outputs, "--out", out],
            check=True, capture_output=True), repeats)
        fm = best(lambda: fmpy.simulate_fmu(fmu, output_interval=dt), repeats)
        os.environ["SPINDLE_FMU_EXACT_STEPS"] = "1"
        exact = best(lambda: fmpy.simulate_fmu(fmu, output_interval=dt), 1)
        del os.environ["SPINDLE_FMU_EXACT_STEPS"]
        me = best(lambda: fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", output_interval=dt,
                                            relative_tolerance=tol), 1)
        n = round(stop / dt)
        print(f"{dt:>10.3g} {n:>8} {native_all:>9.3f} {native:>9.3f} {fm:>9.3f} {fm / native:>6.2f} {exact:>9.3f} {exact / native:>6.2f} {me:>9.3f} {me / native:>6.2f}")


if __name__ == "__main__":
    main()
