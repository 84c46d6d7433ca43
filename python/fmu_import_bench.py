"""`spindle simulate FILE.fmu` against fmpy's simulate_fmu: master overhead (CS) and
Model Exchange integration (Spindle's BDF against fmpy's CVode).

usage: target/fmpy-venv/bin/python python/fmu_import_bench.py [--repeats R] [--short N1] [--long N2]

Run from the workspace root after `cargo build --release` and the portable runtime
build (`cargo zigbuild --profile fmu --lib --target x86_64-unknown-linux-gnu.2.17`,
README); without it the exported FMU carries the 38 MB debug runtime and the bench
says so.

1. Co-Simulation, two trivial FMUs with one interpolated input, a fixed communication
   step of 10 µs, N1 and N2 steps (stop time N·10 µs):
   - Spindle's export of the library block Blocks.Math.Gain (the portable runtime);
   - the Reference FMU Feedthrough (third-party C, tests/data/fmus/reference-fmus), one
     input and one output recorded.
   Per communication step: the slope (median(N2) − median(N1)) / (N2 − N1) of the
   whole-command wall times, so process start, unpacking, loading and instantiation
   (the intercept, reported as the fixed cost) drop out. Spindle's figure is the whole
   process `spindle simulate X.fmu --out X.csv` (result CSV written); fmpy's is
   `fmpy.simulate_fmu` in this Python process (its import not counted; the result stays
   in memory).
2. Model Exchange, the C bouncing ball of the import tests (to 1.8 s, three impacts) and
   the Reference FMU VanDerPol (μ = 1, to 20 s), output every 10 ms, rtol 1e-6 and 1e-8.
   Median wall times of the whole command and of the integration: Spindle's own timing
   of its run (instantiation to termination), fmpy's simulation loop from its first to
   its last step_finished callback (the first output interval left out). Work: Spindle's
   steps, derivative evaluations (finite-difference Jacobian columns included),
   Jacobians, LU factorisations and error-test failures from its summary line; fmpy's
   from CVode's own counters (right-hand sides with the difference-quotient Jacobian
   columns; linear-solver setups = LU factorisations), summed over the
   re-initialisations at events, and the fmi2GetDerivatives calls counted with fmpy's
   fmi_call_logger (a separate run: the logger is slow). Accuracy on the output grid
   against the closed form of the ball (impact times too) and a classical Runge–Kutta
   reference for Van der Pol (h = 1e-4 s; its own error, from h = 2e-4 s, is printed).

Repeats are interleaved (every case once per round) and medians are reported.
"""
import argparse
import collections
import ctypes
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np

import fmpy
import fmpy.sundials
from fmpy.sundials import cvode

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPINDLE = os.path.join(ROOT, "target", "release", "spindle")
REFERENCE_FMUS = os.path.join(ROOT, "tests", "data", "fmus", "reference-fmus")
MODELS = os.path.join(ROOT, "tests", "fmu_import_models")
CS_STEP = 1e-5
OUTPUT_INTERVAL = 0.01


def hardware():
    model = "unknown CPU"
    with open("/proc/cpuinfo") as f:
        for line in f:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    return f"{model}, {os.cpu_count()} cores"


def run_spindle(args, env=None):
    t0 = time.perf_counter()
    o = subprocess.run([SPINDLE, *args], capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if o.returncode != 0:
        sys.exit(f"spindle {' '.join(args)} failed: {o.stderr}")
    return wall, o.stderr


def interleaved_medians(cases, repeats):
    """Runs every case once per round, `repeats` rounds; the median wall time of each."""
    times = {name: [] for name in cases}
    for _ in range(repeats):
        for name, run in cases.items():
            times[name].append(run())
    return {name: statistics.median(t) for name, t in times.items()}


def wall_of(f):
    def timed():
        t0 = time.perf_counter()
        f()
        return time.perf_counter() - t0

    return timed


# ---------------------------------------------------------------- Co-Simulation


def export_gain(tmp):
    fmu = os.path.join(tmp, "gain.fmu")
    _, log = run_spindle(["export", "--block", "Blocks.Math.Gain", "-o", fmu])
    with zipfile.ZipFile(fmu) as z:
        lib = [i for i in z.infolist() if i.filename.startswith("binaries/")]
        size = sum(i.file_size for i in lib)
    runtime = f"runtime {size / 1e6:.1f} MB"
    warning = [line for line in log.splitlines() if "packing this build's own runtime" in line]
    if warning:
        runtime += f" (NOT the portable build: {warning[0]})"
    return fmu, "u", "y", runtime


def cs_cases(tmp, fmu, input_name, output_name, steps):
    inputs = os.path.join(tmp, f"in_{input_name}.csv")
    with open(inputs, "w") as f:
        f.write(f"time,{input_name}\n0,0\n1,1\n")
    signal = np.array(
        [(0.0, 0.0), (1.0, 1.0)], dtype=[("time", np.float64), (input_name, np.float64)]
    )
    out = os.path.join(tmp, "cs.csv")
    loops = collections.defaultdict(list)
    cases = {}
    for n in steps:
        stop = n * CS_STEP
        args = ["simulate", fmu, "--interface", "cs", "--stop", repr(stop), "--step", repr(CS_STEP),
                "--input", inputs, "--vars", output_name, "--out", out]

        def spindle(args=args, n=n):
            wall, log = run_spindle(args)
            m = re.search(r" in ([0-9.e+-]+) s: (\d+) communication steps", log)
            if int(m.group(2)) != n:
                sys.exit(f"spindle took {m.group(2)} communication steps, expected {n}")
            loops[n].append(float(m.group(1)))
            return wall

        def reference(stop=stop):
            r = fmpy.simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=stop,
                                  output_interval=CS_STEP, input=signal, output=[output_name])
            return r

        cases[("spindle", n)] = spindle
        cases[("fmpy", n)] = wall_of(reference)
    return cases, loops


def bench_cs(tmp, label, fmu, input_name, output_name, steps, repeats):
    cases, loops = cs_cases(tmp, fmu, input_name, output_name, steps)
    med = interleaved_medians(cases, repeats)
    n1, n2 = steps

    def split(tool):
        per_step = (med[(tool, n2)] - med[(tool, n1)]) / (n2 - n1)
        return per_step, med[(tool, n1)] - n1 * per_step, med[(tool, n2)]

    s_step, s_fixed, s_whole = split("spindle")
    f_step, f_fixed, f_whole = split("fmpy")
    loop_step = (statistics.median(loops[n2]) - statistics.median(loops[n1])) / (n2 - n1)
    print(f"\nCS, {label}: steps of {CS_STEP:g} s, input {input_name} interpolated, output {output_name}")
    print("| | Spindle | fmpy | Spindle/fmpy |")
    print("|---|---|---|---|")
    print(f"| per communication step, slope {n1:,} → {n2:,} steps | {s_step * 1e6:.3f} µs | {f_step * 1e6:.2f} µs | {s_step / f_step:.4f} |")
    print(f"| of which Spindle's run (instantiate … terminate, no CSV) | {loop_step * 1e6:.3f} µs | | {loop_step / f_step:.4f} |")
    print(f"| fixed cost (intercept: start, unpack, load, instantiate) | {s_fixed * 1e3:.1f} ms | {f_fixed * 1e3:.1f} ms | {s_fixed / f_fixed:.3f} |")
    print(f"| whole command, {n2:,} steps | {s_whole:.3f} s | {f_whole:.3f} s | {s_whole / f_whole:.3f} |")


# ---------------------------------------------------------------- Model Exchange


def build_ball(tmp):
    so = os.path.join(tmp, "bouncing_ball_me.so")
    subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", so,
                    os.path.join(MODELS, "bouncing_ball_me.c")], check=True)
    fmu = os.path.join(tmp, "bouncing_ball_me.fmu")
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(os.path.join(MODELS, "bouncing_ball_me.xml"), "modelDescription.xml")
        z.write(so, "binaries/linux64/bouncing_ball_me.so")
    return fmu


class Ball:
    """The closed form of the C ball: h0 = 1 m, g = 9.81 m/s², e = 0.7."""

    name, stop, variable = "bouncing ball (C), 1.8 s", 1.8, "h"
    g, e, h0 = 9.81, 0.7, 1.0

    def impacts(self, stop):
        """Impact times up to `stop`; the ball rests after an impact leaving it slower
        than 1 mm/s (as the C model does), which ends the otherwise infinite series."""
        t, w, out = math.sqrt(2 * self.h0 / self.g), math.sqrt(2 * self.g * self.h0), []
        while t <= stop:
            out.append(t)
            w *= self.e
            if w < 1e-3:
                break
            t += 2 * w / self.g
        return out

    def reference(self, times):
        hits = self.impacts(times[-1] + 1.0)
        h = np.empty_like(times)
        for k, t in enumerate(times):
            i = np.searchsorted(hits, t, side="right")
            w = math.sqrt(2 * self.g * self.h0) * self.e**i
            if i == 0:
                h[k] = self.h0 - 0.5 * self.g * t * t
            elif w < 1e-3:
                h[k] = 0.0
            else:
                s = t - hits[i - 1]
                h[k] = w * s - 0.5 * self.g * s * s
        return h


class VanDerPol:
    """x0' = x1, x1' = μ (1 − x0²) x1 − x0, μ = 1, x(0) = (2, 0)."""

    name, stop, variable = "Van der Pol (Reference FMU), 20 s", 20.0, "x0"

    @staticmethod
    def rk4(times, h):
        def f(x0, x1):
            return x1, (1.0 - x0 * x0) * x1 - x0

        x0, x1, t, out = 2.0, 0.0, 0.0, []
        for target in times:
            n = round((target - t) / h)
            for _ in range(n):
                a0, a1 = f(x0, x1)
                b0, b1 = f(x0 + 0.5 * h * a0, x1 + 0.5 * h * a1)
                c0, c1 = f(x0 + 0.5 * h * b0, x1 + 0.5 * h * b1)
                d0, d1 = f(x0 + h * c0, x1 + h * c1)
                x0 += h / 6 * (a0 + 2 * b0 + 2 * c0 + d0)
                x1 += h / 6 * (a1 + 2 * b1 + 2 * c1 + d1)
            t = target
            out.append(x0)
        return np.array(out)

    def __init__(self):
        self.grid = np.round(np.arange(0.0, self.stop + 1e-9, OUTPUT_INTERVAL), 10)
        self.fine = self.rk4(self.grid, 1e-4)
        self.own_error = np.max(np.abs(self.rk4(self.grid, 2e-4) - self.fine)) * 16 / 15

    def reference(self, times):
        return np.interp(times, self.grid, self.fine)


def on_grid(times, values):
    """The rows on the output grid (events add rows between grid points)."""
    k = np.round(times / OUTPUT_INTERVAL)
    keep = np.abs(times - k * OUTPUT_INTERVAL) < 1e-9
    return times[keep], values[keep]


def event_times(times):
    """Times recorded twice: before and after an event."""
    return [times[i] for i in range(1, len(times)) if times[i] == times[i - 1]]


def accuracy(model, times, values):
    t, x = on_grid(np.asarray(times), np.asarray(values))
    err = np.max(np.abs(x - model.reference(t)))
    if isinstance(model, Ball):
        exact = model.impacts(model.stop)
        found = event_times(list(times))
        if len(found) != len(exact):
            return f"{err:.1e} m, {len(found)} impacts (closed form {len(exact)})"
        dt = max(abs(a - b) for a, b in zip(found, exact))
        return f"{err:.1e} m; impact times {dt:.1e} s"
    return f"{err:.1e}"


class CountingCVode(fmpy.sundials.CVodeSolver):
    """fmpy's CVode solver reading CVode's counters after every call; CVodeReInit (at
    each event) zeroes them, so they are summed over the segments."""

    instances = []
    counters = {
        "steps": "CVodeGetNumSteps",
        "rhs": "CVodeGetNumRhsEvals",
        "rhs_jacobian": "CVodeGetNumLinRhsEvals",
        "jacobians": "CVodeGetNumJacEvals",
        "setups": "CVodeGetNumLinSolvSetups",
        "error_tests": "CVodeGetNumErrTestFails",
        "roots": "CVodeGetNumGEvals",
    }

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.done = collections.Counter()
        self.current = collections.Counter()
        CountingCVode.instances.append(self)

    def step(self, t, tNext):
        r = super().step(t, tNext)
        for key, fn in self.counters.items():
            n = ctypes.c_long(0)
            getattr(cvode.sundials_cvode, fn)(ctypes.c_void_p(self.cvode_mem), ctypes.byref(n))
            self.current[key] = n.value
        return r

    def reset(self, time):
        self.done += self.current
        self.current = collections.Counter()
        super().reset(time)

    @classmethod
    def totals(cls):
        t = collections.Counter()
        for s in cls.instances:
            t += s.done + s.current
        cls.instances = []
        return t


def fmpy_me(fmu, stop, rtol, **extra):
    return fmpy.simulate_fmu(fmu, fmi_type="ModelExchange", stop_time=stop,
                             output_interval=OUTPUT_INTERVAL, relative_tolerance=rtol, **extra)


def fmpy_counts(fmu, stop, rtol):
    calls = collections.Counter()

    def logger(*args):
        m = re.match(r"\s*(fmi2\w+)", str(args[-1]))
        if m:
            calls[m.group(1)] += 1

    original = fmpy.sundials.CVodeSolver
    fmpy.sundials.CVodeSolver = CountingCVode
    try:
        fmpy_me(fmu, stop, rtol, fmi_call_logger=logger)
    finally:
        fmpy.sundials.CVodeSolver = original
    return CountingCVode.totals(), calls


def spindle_me_args(fmu, model, rtol, stop, out):
    return ["simulate", fmu, "--interface", "me", "--stop", repr(stop), "--step",
            repr(OUTPUT_INTERVAL), "--rtol", repr(rtol), "--vars", model.variable, "--out", out]


def bench_me(tmp, repeats):
    ball, vdp = Ball(), VanDerPol()
    fmus = [(ball, build_ball(tmp)), (vdp, os.path.join(REFERENCE_FMUS, "VanDerPol.fmu"))]
    print(f"\nME, output every {OUTPUT_INTERVAL:g} s; Van der Pol reference error {vdp.own_error:.1e}")
    print("integration: Spindle's own timing of its run (instantiate … terminate); fmpy's "
          "simulation loop, from its first to its last step_finished callback")
    print("| model | rtol | tool | whole command | integration | steps | derivative evaluations (fmi2GetDerivatives calls) | Jacobians / LU factorisations | error-test failures | max error on the output grid |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for model, fmu in fmus:
        for rtol in (1e-6, 1e-8):
            out = os.path.join(tmp, "me.csv")
            args = spindle_me_args(fmu, model, rtol, model.stop, out)
            loops = collections.defaultdict(list)

            def spindle():
                wall, log = run_spindle(args)
                loops["spindle"].append(float(re.search(r" in ([0-9.e+-]+) s: ", log).group(1)))
                return wall

            def reference():
                marks = []
                fmpy_me(fmu, model.stop, rtol,
                        step_finished=lambda *_: marks.append(time.perf_counter()) or True)
                loops["fmpy"].append(marks[-1] - marks[0])

            med = interleaved_medians({"spindle": spindle, "fmpy": wall_of(reference)}, repeats)
            loop = {k: statistics.median(v) for k, v in loops.items()}
            _, log = run_spindle(args)
            m = re.search(r"(\d+) steps, (\d+) derivative evaluations, (\d+) Jacobians, (\d+) LU factorisations, (\d+) error-test failures", log)
            data = np.genfromtxt(out, delimiter=",", names=True)
            s_acc = accuracy(model, data["time"], data[model.variable])
            r = fmpy_me(fmu, model.stop, rtol, output=[model.variable])
            f_acc = accuracy(model, r["time"], r[model.variable])
            cv, calls = fmpy_counts(fmu, model.stop, rtol)
            print(f"| {model.name} | {rtol:g} | Spindle BDF | {med['spindle'] * 1e3:.1f} ms | {loop['spindle'] * 1e3:.2f} ms | {m.group(1)} | {m.group(2)} | {m.group(3)} / {m.group(4)} | {m.group(5)} | {s_acc} |")
            print(f"| | | fmpy CVode | {med['fmpy'] * 1e3:.1f} ms | {loop['fmpy'] * 1e3:.2f} ms | {cv['steps']} | {cv['rhs'] + cv['rhs_jacobian']} ({calls['fmi2GetDerivatives']}) | {cv['jacobians']} / {cv['setups']} | {cv['error_tests']} | {f_acc} |")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--short", type=int, default=10_000, help="communication steps of the short CS run")
    p.add_argument("--long", type=int, default=100_000, help="communication steps of the long CS run")
    p.add_argument("--skip-cs", action="store_true")
    p.add_argument("--skip-me", action="store_true")
    a = p.parse_args()
    print(f"{hardware()}; fmpy {fmpy.__version__}; medians of {a.repeats} interleaved runs")
    with tempfile.TemporaryDirectory() as tmp:
        if not a.skip_cs:
            gain, u, y, runtime = export_gain(tmp)
            steps = (a.short, a.long)
            bench_cs(tmp, f"Spindle's export of Blocks.Math.Gain ({runtime})", gain, u, y, steps, a.repeats)
            feedthrough = os.path.join(REFERENCE_FMUS, "Feedthrough.fmu")
            bench_cs(tmp, "Reference FMU Feedthrough (C)", feedthrough,
                     "Float64_continuous_input", "Float64_continuous_output", steps, a.repeats)
        if not a.skip_me:
            bench_me(tmp, a.repeats)


if __name__ == "__main__":
    main()
