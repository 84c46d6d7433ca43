"""Run an FMU with fmpy's simulate_fmu, as the import tests' reference.

usage: reference_run.py FMU OUT_CSV --interface=cs|me --stop=T --step=H [--rtol=R]
       [--input=IN_CSV] [NAME=VALUE ...]

Writes time and every output at full precision to OUT_CSV (Booleans as 0/1) and prints
one JSON line {"rows": N, "seconds": wall time of simulate_fmu}. The input CSV is read
as Spindle reads it (cross-check format).
"""
import json
import sys
import time

import numpy as np
import fmpy


def main():
    fmu, out = sys.argv[1], sys.argv[2]
    opts, start_values = {}, {}
    for a in sys.argv[3:]:
        k, v = a.split("=", 1)
        if k.startswith("--"):
            opts[k[2:]] = v
        else:
            start_values[k] = float(v)
    md = fmpy.read_model_description(fmu)
    signals = None
    if "input" in opts:
        names = open(opts["input"]).readline().strip().split(",")
        data = np.genfromtxt(opts["input"], delimiter=",", skip_header=1, ndmin=2)
        signals = np.array([tuple(r) for r in data], dtype=[(n, np.float64) for n in names])
    kwargs = dict(
        fmi_type="ModelExchange" if opts["interface"] == "me" else "CoSimulation",
        stop_time=float(opts["stop"]),
        output_interval=float(opts["step"]),
        start_values=start_values,
        input=signals,
    )
    if "rtol" in opts:
        kwargs["relative_tolerance"] = float(opts["rtol"])
    t0 = time.perf_counter()
    result = fmpy.simulate_fmu(fmu, **kwargs)
    seconds = time.perf_counter() - t0
    names = list(result.dtype.names)
    with open(out, "w") as f:
        f.write(",".join(names) + "\n")
        for row in result:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    print(json.dumps({"rows": len(result), "seconds": seconds}))


if __name__ == "__main__":
    main()
