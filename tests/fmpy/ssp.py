"""Run an SSP package with fmpy's SSP support (fmpy.ssp.simulation.simulate_ssp).

usage: ssp.py PACKAGE.ssp OUT_CSV STOP STEP

fmpy validates SystemStructure.ssd against the SSP 1.0 schema when it reads it. Its
simulate_ssp does not apply the description's parameter bindings itself: the parameter
sets they name (`source`) are read with fmpy.ssp.ssd.read_ssv and passed to it. It steps
every FMU from t to t + STEP (Jacobi, inputs from the outputs after the previous step,
zero before the first) and records the values after the step in the row of time t; the
CSV written here puts them at t + STEP, where they belong, with full precision.
"""
import sys

from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd, read_ssv

package, out, stop, step = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
ssd = read_ssd(package)
sets = [read_ssv(package, resource=b.source) for b in ssd.system.parameterBindings if b.source]
assert len(sets) <= 1, "one parameter set at most"
result = simulate_ssp(package, stop_time=stop, step_size=step, parameter_set=sets[0] if sets else None)
names = result.dtype.names
with open(out, "w") as f:
    f.write(",".join(names) + "\n")
    for row in result:
        values = [repr(float(row[0]) + step)] + [repr(float(v)) for v in list(row)[1:]]
        f.write(",".join(values) + "\n")
print(len(result), "rows")
