"""Validate an FMU with fmpy and simulate it over its default experiment.

usage: simulate.py FMU OUT_CSV [--interval=DT] [--model-exchange] [--rtol=R] [NAME=VALUE ...]

A VALUE with spaces ("20 -10 5 15") is the start value of an FMI 3.0 array, its elements
row-major.

Simulates from the DefaultExperiment's startTime to its stopTime with one fmi2DoStep per
communication step DT (default: the DefaultExperiment stepSize; fmpy would otherwise
widen it to keep at most 1000 steps) or, with --model-exchange, as a Model Exchange FMU
on fmpy's CVode at relative tolerance R (default: the DefaultExperiment's), with output
points every DT and no extra rows at events; writes every output at every communication point
to OUT_CSV with full precision (an FMI 3.0 array as one column per element, `y[1]`, `y[2]`, ...), and prints one JSON line:
{"problems": [...], "rows": N, "columns": [...], "seconds": wall time of simulate_fmu}.
"""
import itertools
import json
import sys
import time

import fmpy
from fmpy.validation import validate_fmu


def flat_columns(result):
    """The CSV columns of a result: a scalar field as itself, an FMI 3.0 array field as
    one column per element, named `name[i]` or `name[i,j]` (1-based, row-major)."""
    names, columns = [], []
    for name in result.dtype.names:
        shape = result.dtype[name].shape
        if not shape:
            names.append(name)
            columns.append((name, None))
            continue
        for index in itertools.product(*(range(n) for n in shape)):
            names.append("%s[%s]" % (name, ",".join(str(i + 1) for i in index)))
            columns.append((name, index))
    return names, columns


def flat_row(row, columns):
    return [row[name] if index is None else row[name][index] for name, index in columns]


def main():
    fmu, out = sys.argv[1], sys.argv[2]
    start_values = {}
    interval = None
    options = {}
    for a in sys.argv[3:]:
        if a == "--model-exchange":
            options.update(fmi_type="ModelExchange", solver="CVode", record_events=False)
            continue
        k, v = a.split("=", 1)
        if k == "--interval":
            interval = float(v)
        elif k == "--rtol":
            options["relative_tolerance"] = float(v)
        elif " " in v.strip():
            start_values[k] = [float(x) for x in v.split()]
        else:
            start_values[k] = float(v)
    problems = validate_fmu(fmu)
    md = fmpy.read_model_description(fmu)
    if interval is None:
        interval = float(md.defaultExperiment.stepSize)
    t0 = time.perf_counter()
    result = fmpy.simulate_fmu(fmu, start_values=start_values, output_interval=interval, **options)
    seconds = time.perf_counter() - t0
    names, columns = flat_columns(result)
    with open(out, "w") as f:
        f.write(",".join(names) + "\n")
        for row in result:
            f.write(",".join(repr(float(x)) for x in flat_row(row, columns)) + "\n")
    print(json.dumps({"problems": problems, "rows": len(result), "columns": names, "seconds": seconds}))


if __name__ == "__main__":
    main()
