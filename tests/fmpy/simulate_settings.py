"""Simulate an FMU with fmpy's simulate_fmu under explicit settings.

usage: simulate_settings.py FMU OUT_CSV --interface=cs|me --start=T0 --stop=T --step=H
           [--rtol=RTOL] [--input=IN_CSV] [--outputs=a,b,...] [NAME=VALUE ...]

Co-Simulation: one fmi2DoStep of H per communication point. Model Exchange: fmpy's
CVode at relative tolerance RTOL with output interval H (events recorded). Inputs from a
CSV in the FMI cross-check format (read by fmpy.util.read_csv). Writes time and the
named outputs (default: fmpy's default, every output) to OUT_CSV with full precision,
Booleans as 0/1.
"""
import sys

import fmpy
from fmpy.util import read_csv


def parse(argv):
    options, start_values = {}, {}
    for a in argv:
        if a.startswith("--"):
            k, v = a[2:].split("=", 1)
            options[k] = v
        else:
            k, v = a.split("=", 1)
            start_values[k] = float(v)
    return options, start_values


def main():
    fmu, out = sys.argv[1], sys.argv[2]
    options, start_values = parse(sys.argv[3:])
    fmi_type = {"cs": "CoSimulation", "me": "ModelExchange"}[options["interface"]]
    step = float(options["step"])
    kwargs = dict(
        fmi_type=fmi_type,
        start_time=float(options["start"]),
        stop_time=float(options["stop"]),
        output_interval=step,
        start_values=start_values,
    )
    if fmi_type == "CoSimulation":
        kwargs["step_size"] = step
    else:
        kwargs["solver"] = "CVode"
        kwargs["relative_tolerance"] = float(options.get("rtol", "1e-6"))
    if "input" in options:
        kwargs["input"] = read_csv(options["input"])
    if "outputs" in options:
        kwargs["output"] = options["outputs"].split(",")
    result = fmpy.simulate_fmu(fmu, **kwargs)
    names = list(result.dtype.names)
    with open(out, "w") as f:
        f.write(",".join(names) + "\n")
        for row in result:
            f.write(",".join(repr(float(x)) for x in row) + "\n")


if __name__ == "__main__":
    main()
