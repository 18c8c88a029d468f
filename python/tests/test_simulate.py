"""`vibrobot.simulate` and `vibrobot.Params` against `vibrobot simulate`."""

import json
import sys

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT, ticks_while


def test_the_package_is_the_installed_wheel():
    # The tests run in a fresh virtual environment holding the wheel, not the source tree.
    assert vibrobot.__file__.startswith(sys.prefix), vibrobot.__file__
    assert vibrobot._core.__file__.endswith((".so", ".pyd"))


@pytest.mark.parametrize(
    "sets, options, kwargs",
    [
        ([], [], {}),
        (["omega=50", "F=300"], [], {"omega": 50, "F": 300}),
        (["omega=40", "mu=0.5", "t_end=2"], ["--steady-periods", "4"], {"omega": 40, "mu": 0.5, "t_end": 2, "steady_periods": 4}),
        (["t_end=1"], ["--method", "adaptive", "--rtol", "1e-9"], {"t_end": 1, "method": "adaptive", "rtol": 1e-9}),
        (["t_end=0.5"], ["--method", "timestep", "--dt", "1e-4"], {"t_end": 0.5, "method": "timestep", "dt": 1e-4}),
    ],
)
def test_simulate_equals_the_cli_json(cli, sets, options, kwargs):
    args = ["simulate", "--json", *options]
    for s in sets:
        args += ["--set", s]
    expected = json.loads(cli(*args).stdout)
    run = vibrobot.simulate(**kwargs, record=False)
    # Same numbers to the last bit: both sides print/parse shortest round-trip floats.
    assert run.summary() == expected
    assert list(run.summary()) == [*vibrobot.MEASUREMENTS, "method", "steps", "rejected_steps"]
    for k, v in expected.items():
        assert getattr(run, k) == v


def test_the_default_scenario_is_the_papers_number():
    # README: equation (8) with the paper's input data gives x2(5 s) = -0.0320523 m.
    run = vibrobot.simulate(record=False)
    assert abs(run.x2_end - (-0.0320523)) < 1e-6


def test_trajectory_arrays_equal_the_cli_trajectory_csv(cli, tmp_path):
    cli("simulate", "--set", "omega=50", "--t-end", "1", "--out", tmp_path)
    csv = pd.read_csv(tmp_path / "trajectory.csv", **EXACT)
    run = vibrobot.simulate(omega=50, t_end=1)
    n = len(csv)
    for name in ("t", "x1", "v1", "x2", "v2"):
        arr = getattr(run, name)
        assert arr.dtype == np.float64 and arr.shape == (n,), name
        np.testing.assert_array_equal(arr, csv[name].to_numpy(np.float64), err_msg=name)
    assert run.mode.shape == (n,) and run.mode.dtype.kind == "U"
    assert list(run.mode) == list(csv["mode"])
    assert run.event.dtype == np.bool_
    np.testing.assert_array_equal(run.event, csv["event"].to_numpy() == 1)
    # Samples every period/200 (omega = 50: 2000 periods in 1 s... min with t_end/2000) plus
    # every event: the rows at the spacing are those without the event flag, start and end.
    assert run.t[0] == 0.0 and run.t[-1] == 1.0
    assert np.all(np.diff(run.t) >= 0)
    frame = run.to_pandas()
    assert list(frame.columns) == ["t", "x1", "v1", "x2", "v2", "mode", "event"]
    assert len(frame) == n


def test_spacing_sets_the_samples_and_record_false_records_nothing():
    run = vibrobot.simulate(t_end=1, spacing=0.01)
    grid = run.t[~run.event]
    # Start, 100 samples at k * 0.01 s (the last at 1 s).
    assert len(grid) == 101
    np.testing.assert_allclose(grid, np.arange(101) * 0.01, rtol=0, atol=1e-12)
    quiet = vibrobot.simulate(t_end=1, record=False)
    assert quiet.t.shape == (0,) and quiet.t.dtype == np.float64
    assert quiet.summary() == {**run.summary()}


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"omega": -1}, "omega"),
        ({"m": 0}, "m"),
        ({"ratio": 1.5}, "ratio"),
        ({"F": float("nan")}, "F"),
        ({"t_end": float("inf")}, "t_end"),
        ({"c": "stiff"}, "c"),
        ({"omeg": 30}, "omeg"),
        ({"method": "rk4"}, "method"),
        ({"method": "timestep", "rtol": 1e-8}, "rtol"),
        ({"dt": 1e-4}, "dt"),
        ({"method": "timestep", "dt": 10.0}, "dt"),
        ({"rtol": 1.0}, "rtol"),
        ({"steady_periods": 1000}, "steady_periods"),
        ({"steady_periods": -1}, "steady_periods"),
        ({"spacing": 0.0}, "spacing"),
    ],
)
def test_invalid_input_raises_naming_the_field(kwargs, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.simulate(**kwargs)
    assert isinstance(info.value, ValueError)
    assert info.value.field == field
    assert field.split("_")[0] in str(info.value)


def test_a_run_that_cannot_finish_raises_simulation_error():
    # 50 steps cover the 24 excitation periods of 5 s but not the run's 167 segments.
    with pytest.raises(vibrobot.SimulationError, match="step limit of 50"):
        vibrobot.simulate(max_steps=50, record=False)
    # Fewer steps than periods cannot fit at all: refused before the run.
    with pytest.raises(vibrobot.ParameterError, match="max_steps"):
        vibrobot.simulate(max_steps=10, record=False)


def test_params_defaults_validation_and_units():
    p = vibrobot.Params()
    assert (p.m, p.M, p.c, p.c1, p.F, p.omega, p.f1, p.g, p.t_end) == (0.25, 5.5, 100.0, 3000.0, 100.0, 30.0, 0.17, 9.81, 5.0)
    text = repr(vibrobot.Params(omega=50))
    assert "omega=50.0 rad/s" in text and "M=5.5 kg" in text and "c1=3000.0 N/m" in text
    with pytest.raises(vibrobot.ParameterError) as info:
        p.delta = -0.04
    assert info.value.field == "delta"
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.Params(mass=1)
    assert info.value.field == "mass"
    with pytest.raises(AttributeError):
        p.nothing
    q = p.replace(omega=50)
    assert q.omega == 50.0 and p.omega == 30.0 and q != p
    assert list(p.to_dict()) == [s for s in vibrobot.Params.SPECS]
    assert "rad/s" in vibrobot.Params.describe()
    # A Params object plus keyword overrides.
    run = vibrobot.simulate(q, F=300, record=False)
    assert run.params == q.replace(F=300)
    assert run.summary() == vibrobot.simulate(omega=50, F=300, record=False).summary()


def test_simulate_releases_the_gil():
    assert ticks_while(lambda: vibrobot.simulate(t_end=20, record=False)) > 1000


@pytest.mark.parametrize(
    "kwargs, field, words",
    [
        # 5e8 samples of 5 s: more than the 10^7 a recording takes.
        ({"spacing": 1e-8}, "spacing", "5e-7 s"),
        ({"record": False, "spacing": 0.01}, "spacing", "record=False"),
        ({"record": "no"}, "record", "True or False"),
        # A contact shorter than 10^4 steps of the clock at t_end = 5 s.
        ({"c1": 1e30}, "c1", "at most 3.031e21 N/m"),
    ],
)
def test_what_a_run_cannot_hold_or_resolve_is_refused(kwargs, field, words):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.simulate(**kwargs)
    assert info.value.field == field
    assert words in str(info.value)


def test_a_misspelt_option_or_parameter_is_named_with_its_closest_match():
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.optimize({"F": (0, 300)}, budgett=20)
    assert info.value.field == "budgett"
    assert "did you mean the option `budget`?" in str(info.value)
    with pytest.raises(vibrobot.ParameterError, match="did you mean the parameter `omega`"):
        vibrobot.simulate(omgea=30)
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.sweep({"F": [50, 100]}, zzz=1)
    assert "options: grid, steady_periods, threads, force" in str(info.value)


def test_option_messages_spell_the_keyword_as_python_does():
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.simulate(steady_periods=1000)
    assert info.value.field == "steady_periods"
    assert "option `steady_periods` = 1000" in str(info.value)
    assert "steady-periods" not in str(info.value)
