"""Validate an FMU with fmpy and simulate it over its default experiment.

usage: simulate.py FMU OUT_CSV [NAME=VALUE ...]

Writes the recorded outputs (every output variable, at fmpy's default output grid,
which is the DefaultExperiment stepSize) to OUT_CSV with full precision, and prints one
JSON line: {"problems": [...], "rows": N, "columns": [...], "seconds": wall time}.
"""
import json
import sys
import time

import fmpy
from fmpy.validation import validate_fmu


def main():
    fmu, out = sys.argv[1], sys.argv[2]
    start_values = {}
    for a in sys.argv[3:]:
        k, v = a.split("=", 1)
        start_values[k] = float(v)
    problems = validate_fmu(fmu)
    t0 = time.perf_counter()
    result = fmpy.simulate_fmu(fmu, start_values=start_values)
    seconds = time.perf_counter() - t0
    names = list(result.dtype.names)
    with open(out, "w") as f:
        f.write(",".join(names) + "\n")
        for row in result:
            f.write(",".join(repr(float(x)) for x in row) + "\n")
    print(json.dumps({"problems": problems, "rows": len(result), "columns": names, "seconds": seconds}))


if __name__ == "__main__":
    main()
