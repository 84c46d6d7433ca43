"""Master overhead of `spindle simulate FILE.fmu` against fmpy's simulate_fmu.

usage: target/fmpy-venv/bin/python python/fmu_import_bench.py [--steps N] [--repeats R]

1. Co-Simulation: a trivial FMU (Spindle's export of the library block Blocks.Math.Gain,
   a compiled runtime) stepped N times with a fixed communication step; the median over
   R runs of the whole command (unpack, load, N × (fmi2SetReal, fmi2DoStep, fmi2GetReal),
   CSV) and of its stepping loop as the command reports it, per communication step,
   against fmpy's simulate_fmu (which also unpacks and loads) with the same step.
2. Model Exchange: the bouncing ball of the import tests (C, compiled here) over 1.8 s
   (three impacts), rtol 1e-6: Spindle's BDF against fmpy's CVode (median wall times;
   Spindle's steps as it reports them).

Run from the workspace root after `cargo build --release`.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile

import fmpy

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPINDLE = os.path.join(ROOT, "target", "release", "spindle")


def run_spindle(args):
    t0 = time.perf_counter()
    o = subprocess.run([SPINDLE, *args], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if o.returncode != 0:
        sys.exit(f"spindle {' '.join(args)} failed: {o.stderr}")
    return wall, o.stderr


def median_of(repeats, f):
    return statistics.median(f() for _ in range(repeats))


def bench_cs(tmp, steps, repeats):
    fmu = os.path.join(tmp, "gain.fmu")
    run_spindle(["export", "--block", "Blocks.Math.Gain", "-o", fmu])
    inputs = os.path.join(tmp, "in.csv")
    with open(inputs, "w") as f:
        f.write("time,u\n0,0\n1,1\n")
    h = 1.0 / steps
    out = os.path.join(tmp, "gain.csv")
    args = ["simulate", fmu, "--stop", "1", "--step", repr(h), "--input", inputs, "--out", out]
    runs = [run_spindle(args) for _ in range(repeats)]
    spindle = statistics.median(w for w, _ in runs)
    loop = statistics.median(
        float(re.search(r" in ([0-9.]+) s:", log).group(1)) for _, log in runs
    )
    import numpy as np

    signal = np.array([(0.0, 0.0), (1.0, 1.0)], dtype=[("time", np.float64), ("u", np.float64)])

    def fmpy_run():
        t0 = time.perf_counter()
        fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=h, input=signal)
        return time.perf_counter() - t0

    reference = median_of(repeats, fmpy_run)
    print(f"Co-Simulation, Blocks.Math.Gain FMU, {steps} communication steps of {h:g} s, input interpolated:")
    print(f"  spindle simulate: {spindle:.3f} s whole command ({spindle / steps * 1e6:.2f} µs per step), of which the stepping loop {loop:.3f} s ({loop / steps * 1e6:.2f} µs per step)")
    print(f"  fmpy simulate_fmu: {reference:.3f} s  ({reference / steps * 1e6:.2f} µs per step)")
    print(f"  ratio spindle/fmpy: {spindle / reference:.3f} (whole command), {loop / reference:.3f} (stepping loop)")


def bench_me(tmp, repeats):
    models = os.path.join(ROOT, "tests", "fmu_import_models")
    so = os.path.join(tmp, "bouncing_ball_me.so")
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", so, os.path.join(models, "bouncing_ball_me.c")], check=True)
    fmu = os.path.join(tmp, "bouncing_ball_me.fmu")
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(os.path.join(models, "bouncing_ball_me.xml"), "modelDescription.xml")
        z.write(so, "binaries/linux64/bouncing_ball_me.so")
    out = os.path.join(tmp, "ball.csv")
    args = ["simulate", fmu, "--interface", "me", "--stop", "1.8", "--step", "0.01", "--rtol", "1e-6", "--out", out]
    spindle = median_of(repeats, lambda: run_spindle(args)[0])
    _, log = run_spindle(args)
    m = re.search(r"(\d+) steps, (\d+) derivative evaluations, (\d+) Jacobians, (\d+) events", log)

    def fmpy_run():
        t0 = time.perf_counter()
        fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=1.8, output_interval=0.01, relative_tolerance=1e-6)
        return time.perf_counter() - t0

    reference = median_of(repeats, fmpy_run)
    print("Model Exchange, bouncing ball to 1.8 s (3 impacts), rtol 1e-6, output every 0.01 s:")
    print(f"  spindle (BDF): {spindle:.4f} s whole command; {m.group(1)} steps, {m.group(2)} derivative evaluations, {m.group(3)} Jacobians, {m.group(4)} events")
    print(f"  fmpy (CVode): {reference:.4f} s")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        bench_cs(tmp, a.steps, a.repeats)
        bench_me(tmp, a.repeats)


if __name__ == "__main__":
    main()
