"""`vibrobot.sweep` against `vibrobot sweep`'s CSV."""

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT, ticks_while


def read_cli(path):
    # Exact floats: the CLI writes shortest round-trip numbers.
    return pd.read_csv(path, **EXACT, keep_default_na=False, na_values=[""])


def assert_same_table(ours, cli_table):
    assert list(ours.columns) == list(cli_table.columns)
    # The values must be the same to the last bit.
    pd.testing.assert_frame_equal(ours, cli_table, check_dtype=False, check_exact=True)
    # Real columns are float64 in both, whole numbers too (the CLI writes a grid of 10, 20, ...
    # and t_end = 2 as 10.0, 20.0, 2.0: written as 10, pandas read them as int64).
    for name in cli_table.columns:
        if name not in ("steady_periods", "impacts", "segments", "status"):
            assert cli_table[name].dtype == ours[name].dtype == np.float64, name
    for name in ("steady_periods", "impacts", "segments"):
        if not ours[name].isna().any():
            assert ours[name].dtype == np.int64


def test_sweep_equals_the_cli_csv(cli, tmp_path):
    out = tmp_path / "map.csv"
    cli("sweep", "--grid", "omega=10:60:11", "--grid", "F=50:300:3", "--t-end", "2", "--out", out)
    ours = vibrobot.sweep({"omega": np.linspace(10, 60, 11), "F": np.linspace(50, 300, 3)}, t_end=2)
    assert len(ours) == 33
    assert_same_table(ours, read_cli(out))
    assert (ours["status"] == "ok").all()


def test_failed_points_and_a_swept_t_end_match_the_cli(cli, tmp_path):
    # omega = 5 rad/s has a period of 1.26 s: a 1 s run holds no whole period, so 2 steady
    # periods are impossible and that point's status says so; the others run.
    out = tmp_path / "t.csv"
    cli("sweep", "--grid", "t_end=1:3:3", "--grid", "omega=5:65:4", "--steady-periods", "2",
        "--set", "F=200", "--out", out)
    ours = vibrobot.sweep({"t_end": np.linspace(1, 3, 3), "omega": np.linspace(5, 65, 4)},
                          steady_periods=2, F=200)
    assert ours.columns[0] == "grid_t_end"
    failed = ours[ours["status"] != "ok"]
    assert len(failed) >= 1 and failed["mean_speed"].isna().all()
    # The status names the option as each front end spells it; otherwise the same text.
    assert "steady_periods" in failed["status"].iloc[0]
    theirs = read_cli(out)
    theirs["status"] = theirs["status"].str.replace("steady-periods", "steady_periods")
    assert_same_table(ours, theirs)


def test_grid_order_threads_and_params():
    grid = {"F": [100, 300], "omega": [30.0, 40.0, 50.0]}
    a = vibrobot.sweep(grid, t_end=1, threads=1)
    b = vibrobot.sweep(grid, vibrobot.Params(t_end=1), threads=2)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    # First key slowest.
    assert list(a["F"]) == [100, 100, 100, 300, 300, 300]
    assert list(a["omega"]) == [30, 40, 50] * 2
    one = vibrobot.simulate(F=300, omega=40, t_end=1, record=False).summary()
    row = a.iloc[4]
    for k in vibrobot.MEASUREMENTS:
        assert row[k] == one[k], k
    # A scalar is a one-value axis.
    assert len(vibrobot.sweep({"omega": 50.0}, t_end=0.5)) == 1


@pytest.mark.parametrize(
    "grid, fixed, field",
    [
        ({"omeg": [1, 2]}, {}, "omeg"),
        ({"omega": [10, -1]}, {}, "omega"),
        ({"omega": [10, float("nan")]}, {}, "omega"),
        ({"omega": []}, {}, "omega"),
        ({"omega": ["fast"]}, {}, "omega"),
        ({"omega": [10]}, {"omega": 20}, "omega"),
        ({"omega": [10]}, {"f1": -0.1}, "f1"),
        ({"omega": [[10, 20]]}, {}, "omega"),
        ({}, {}, "grid"),
        ({"omega": [10]}, {"threads": 0}, "threads"),
    ],
)
def test_bad_grids_raise_naming_the_field(grid, fixed, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.sweep(grid, **fixed)
    assert info.value.field == field


def test_sweep_releases_the_gil():
    assert ticks_while(lambda: vibrobot.sweep({"omega": np.linspace(10, 60, 40)}, threads=1)) > 1000


def test_a_grid_too_large_to_hold_is_refused_before_anything_runs():
    # 10^4 x 10^4 x 10^3 points would need terabytes for the table.
    grid = {"omega": np.linspace(10, 60, 10**4), "F": np.linspace(1, 300, 10**4), "m": np.linspace(0.1, 1, 10**3)}
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.sweep(grid)
    assert info.value.field == "grid"
    assert "100000000000 points" in str(info.value) and "force=True" in str(info.value)


def test_sweep_options_are_checked_before_the_points_run():
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.sweep({"omega": [20, 30]}, steady_periods=0)
    assert info.value.field == "steady_periods"
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.sweep({"omega": [20, 30]}, force="yes")
    assert info.value.field == "force"


def test_grid_size_refuses_what_sweep_refuses():
    assert vibrobot.grid_size({"omega": [10, 20, 30], "F": np.linspace(50, 300, 4)}) == 12
    for bad, field in [({}, "grid"), ([1, 2], "grid"), ({"omega": []}, "omega"), ({"omeg": [1]}, "omeg")]:
        with pytest.raises(vibrobot.ParameterError) as info:
            vibrobot.grid_size(bad)
        assert info.value.field == field


def test_a_huge_number_is_shown_short_in_the_message():
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.simulate(F=10**400)
    assert info.value.field == "F"
    assert "(401 characters)" in str(info.value) and len(str(info.value)) < 100
