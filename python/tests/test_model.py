"""spindle.load, Model's tables, Model.simulate and Result, against closed forms and
the command line's CSV."""

import csv
import math
import os
import signal
import threading
import time

import numpy as np
import pytest

import spindle
from conftest import MODELS


def test_load_tables_carry_units_and_descriptions():
    m = spindle.load(MODELS / "first_order.mo")
    assert m.name == "FirstOrder"
    T = m.parameters["T"]
    assert T.value == pytest.approx(0.2) and T.unit == "s" and "time constant" in T.description
    assert list(m.outputs) == ["y"] and m.outputs["y"].description == "lag output"
    assert list(m.states) == ["lag.x"]
    assert m.inputs == {}
    rig = spindle.load(MODELS / "amb_rig.mo")
    assert rig.inputs["omega"].unit == "rad/s"
    assert rig.outputs["coilCurrent[1]"].unit == "A"
    assert len(rig.states) > 30


def test_simulate_follows_the_closed_form():
    r = spindle.load(MODELS / "first_order.mo").simulate()
    assert isinstance(r.time, np.ndarray) and r.time[0] == 0 and r.time[-1] == 1.5
    t, y = r.time, r["y"]
    exact = np.where(t < 0.1, 0.0, 2 * (1 - np.exp(-(t - 0.1) / 0.2)))
    after = t > 0.1
    assert np.max(np.abs(y[after] - exact[after])) < 1e-6
    assert r.units["y"] == "" and "lag.x" in r.names


def test_params_of_load_and_of_a_run():
    m = spindle.load(MODELS / "first_order.mo", params={"k": 3})
    assert m.simulate(stop=5)["y"][-1] == pytest.approx(3, rel=1e-6)
    assert m.simulate(stop=5, params={"k": "4*1"})["y"][-1] == pytest.approx(4, rel=1e-6)
    assert m.parameters["k"].value == 3


def test_result_equals_the_cli_csv_to_the_last_digit(cli, tmp_path):
    out = tmp_path / "r.csv"
    cli("simulate", MODELS / "first_order.mo", "--vars", "y,lag.*", "-p", "k=3", "--out", out)
    with open(out) as f:
        rows = list(csv.reader(f))
    r = spindle.load(MODELS / "first_order.mo").simulate(params={"k": 3}, vars=["y", "lag.*"])
    assert rows[0] == ["time"] + r.names
    table = np.array([[float(x) for x in row] for row in rows[1:]])
    # Times as result tables write them: grid times as their decimals (0.015, where
    # 3 × 0.005 is 0.015000000000000001), within two units in the last place.
    from spindle._files import _table_time

    assert np.array_equal(table[:, 0], [_table_time(t) for t in r.time])
    assert np.all(np.abs(table[:, 0] - r.time) <= 2 * np.spacing(np.abs(r.time)))
    for k, n in enumerate(r.names):
        assert np.array_equal(table[:, k + 1], r[n]), n


def test_columns_are_not_copied():
    r = spindle.load(MODELS / "first_order.mo").simulate(vars=["y"])
    col = r["y"]
    assert col.flags.owndata is False and col.base is not None  # owned by the Rust vector
    assert r["y"] is col


def test_inputs_as_table_and_callable(lag_with_input):
    m = spindle.load(lag_with_input)
    assert list(m.inputs) == ["u"]
    r = m.simulate(stop=2, inputs={"u": ([0, 10], [1.5, 1.5])})
    assert r["y"][-1] == pytest.approx(3.0, rel=1e-6)  # k·u after 20 time constants
    r2 = m.simulate(stop=2, inputs=lambda t: [1.5])
    assert np.array_equal(r["y"], r2["y"])
    with pytest.raises(ValueError, match="no input 'v'"):
        m.simulate(inputs={"v": ([0], [1])})
    with pytest.raises(ZeroDivisionError):
        m.simulate(inputs=lambda t: [1 / 0])


def test_to_pandas_and_plot(tmp_path):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    r = spindle.load(MODELS / "first_order.mo").simulate(vars=["y"])
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.columns) == ["y"]
    assert np.array_equal(df.index.values, r.time)
    ax = r.plot(["y"])
    ax.figure.savefig(tmp_path / "y.png")
    assert (tmp_path / "y.png").stat().st_size > 1000


def test_model_errors_are_located(tmp_path):
    bad = tmp_path / "bad.mo"
    bad.write_text('model Bad\n  Blocks.Continuous.FirstOrdr lag(k = 1);\nend Bad;\n')
    with pytest.raises(spindle.ModelError) as e:
        spindle.load(bad)
    assert e.value.file.endswith("bad.mo") and e.value.line == 2 and e.value.column > 1
    assert f"bad.mo:2:{e.value.column}" in str(e.value)
    with pytest.raises(spindle.ModelError, match="cannot read model file"):
        spindle.load(tmp_path / "missing.mo")
    with pytest.raises(spindle.ModelError, match="kk"):
        spindle.load(MODELS / "first_order.mo", params={"kk": 1})
    assert issubclass(spindle.ModelError, spindle.SpindleError)


def test_bad_run_arguments_raise():
    m = spindle.load(MODELS / "first_order.mo")
    with pytest.raises(ValueError, match="interval"):
        m.simulate(interval=-1)
    with pytest.raises(ValueError, match="tol"):
        m.simulate(tol=float("nan"))
    with pytest.raises(spindle.SimulationError, match="stop time"):
        m.simulate(start=1, stop=0.5)
    with pytest.raises(spindle.SimulationError, match="matches no variable"):
        m.simulate(vars=["nosuch*"])
    with pytest.raises(ValueError, match="finite"):
        m.simulate(params={"k": float("inf")})
    with pytest.raises(KeyError, match="did you mean 'y'"):
        m.simulate(vars=["y"])["yy"]


def test_ctrl_c_interrupts_a_long_run():
    rig = spindle.load(MODELS / "amb_rig.mo")
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    started = time.monotonic()
    result = None
    with pytest.raises(KeyboardInterrupt):
        result = rig.simulate(stop=100.0, vars=["coilCurrent[1]"])
    assert result is None
    assert time.monotonic() - started < 5


def test_help_documents_each_call():
    for f in (spindle.load, spindle.Model.simulate, spindle.Model.linearize,
              spindle.Model.campbell, spindle.Model.response, spindle.Model.export_fmu,
              spindle.load_fmu, spindle.Fmu.simulate, spindle.Fmu.instantiate,
              spindle.TestBench.run, spindle.Result.to_pandas):
        assert f.__doc__ and len(f.__doc__) > 40, f
