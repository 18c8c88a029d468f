"""The steady-state analysis: `vibrobot.orbit`, `bifurcate`, `continue_orbit` and `basins`,
against runs of `vibrobot.simulate` and the `vibrobot orbit --json` of the command line."""

import json
import os
import subprocess

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT, ticks_while
from test_interrupt import test_ctrl_c_stops_a_long_call as stops_on_ctrl_c

# The paper's robot at a drive where it moves on a stable period-1 orbit.
DRIVE = {"F": 10, "omega": 25}
STATE = ["x1_rel", "v1", "v2"]


def test_an_orbit_comes_back_to_its_start():
    o = vibrobot.orbit(**DRIVE)
    assert o["period_multiple"] == 1 and o["stable"]
    assert o["spectral_radius"] < 1 and len(o["multipliers"]) == 3
    assert list(o["start"]) == ["x1_0", "v1_0", "x2_0", "v2_0", "xi"]
    assert list(o["fixed_point"]) == STATE
    assert o["start"]["x2_0"] == 0 and o["jacobian"] == "finite-differences"
    k = o["period_multiple"]
    run = vibrobot.simulate(**DRIVE, **o["start"], t_end=k * o["period"], record=False)
    assert abs(run.x2_end - o["advance_per_period"] * k) < 1e-9
    start = o["start"]
    end = (run.x1_end - run.x2_end, run.v1_end, run.v2_end)
    assert np.allclose(end, (start["x1_0"], start["v1_0"], start["v2_0"]), rtol=0, atol=1e-9)
    assert o["steady_speed"] == pytest.approx(run.x2_end / run.t_end, rel=1e-12)


def test_the_variational_jacobian_gives_the_same_multipliers():
    fd = vibrobot.orbit(**DRIVE)
    var = vibrobot.orbit(**DRIVE, jacobian="variational")
    assert var["jacobian"] == "variational"
    assert np.allclose(var["multipliers"], fd["multipliers"], rtol=0, atol=1e-6)


def test_an_orbit_of_params_equals_one_of_keywords():
    assert vibrobot.orbit(vibrobot.Params(**DRIVE)) == vibrobot.orbit(**DRIVE)


@pytest.mark.parametrize(
    "options, field",
    [
        ({"max_period": 0}, "max_period"),
        ({"max_period": 1000}, "max_period"),
        ({"max_period": 1.5}, "max_period"),
        ({"transient_periods": -1}, "transient_periods"),
        ({"transient_periods": 10**8}, "transient_periods"),
        ({"jacobian": "exact"}, "jacobian"),
        ({"omega": -1}, "omega"),
        ({"omeg": 25}, "omeg"),
        ({"model": "three-legged"}, "model"),
    ],
)
def test_bad_orbit_input_raises_naming_the_field(options, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.orbit(**options)
    assert info.value.field == field


def test_no_orbit_found_is_a_simulation_error():
    # At F = 50 N, omega = 15 rad/s the samples do not repeat with period 1.
    with pytest.raises(vibrobot.SimulationError, match="no orbit of period up to 1"):
        vibrobot.orbit(F=50, omega=15, max_period=1)


COLUMNS = ["omega", "direction", "sample", *STATE, "advance", "speed", "mean_speed", "status"]


def test_an_orbit_diagram_has_a_row_per_recorded_period():
    values = np.linspace(24, 26, 3)
    d = vibrobot.bifurcate("omega", values, F=10, record_periods=20)
    assert list(d.columns) == COLUMNS
    assert len(d) == 3 * 20 and (d["status"] == "ok").all()
    assert list(d["omega"]) == list(np.repeat(values, 20))
    assert list(d["sample"]) == list(range(20)) * 3 and d["sample"].dtype == np.int64
    assert (d["direction"] == "independent").all()
    # A period-1 orbit: every sample of a value the same, its speed the orbit's.
    at25 = d[d["omega"] == 25]
    assert np.ptp(at25["x1_rel"]) < 1e-9
    assert at25["speed"].iloc[-1] == pytest.approx(vibrobot.orbit(**DRIVE)["steady_speed"], rel=1e-6)
    # The default record.
    assert len(vibrobot.bifurcate("omega", [25.0], F=10)) == 50
    # The same on one thread.
    one = vibrobot.bifurcate("omega", values, F=10, record_periods=20, threads=1)
    pd.testing.assert_frame_equal(one, d, check_exact=True)


def test_a_chained_diagram_runs_every_value_in_order():
    values = [24.0, 25.0, 26.0]
    both = vibrobot.bifurcate("omega", values, F=10, record_periods=5, direction="both")
    assert len(both) == 2 * 3 * 5
    assert list(both["direction"].unique()) == ["up", "down"]
    assert list(both["omega"].iloc[::5]) == values + values[::-1]
    # The first run of a chain starts from the scenario's start, as an independent one.
    up = vibrobot.bifurcate("omega", values, F=10, record_periods=5, direction="up")
    alone = vibrobot.bifurcate("omega", values[:1], F=10, record_periods=5)
    state = ["sample", *STATE, "advance", "speed", "mean_speed"]
    pd.testing.assert_frame_equal(up[state].iloc[:5], alone[state], check_exact=True)
    down = vibrobot.bifurcate("omega", values, F=10, record_periods=5, direction="down")
    assert list(down["omega"].iloc[::5]) == values[::-1]


@pytest.mark.parametrize(
    "args, options, field",
    [
        (("omega", [25]), {"direction": "sideways"}, "direction"),
        (("omega", [25]), {"direction": None}, "direction"),
        (("omeg", [25]), {}, "omeg"),
        ((3, [25]), {}, "key"),
        (("omega", []), {}, "values"),
        (("omega", [25, -1]), {}, "omega"),
        (("omega", [25]), {"omega": 30}, "omega"),
        (("omega", [25]), {"record_periods": 0}, "record_periods"),
        (("omega", [25]), {"transient_periods": -1}, "transient_periods"),
        (("omega", [25]), {"threads": 0}, "threads"),
    ],
)
def test_bad_diagram_input_raises_naming_the_field(args, options, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.bifurcate(*args, **options)
    assert info.value.field == field


def test_a_basin_map_classifies_every_cell():
    grid = {"x1_0": np.linspace(-0.03, 0.03, 3), "v1_0": np.linspace(-1, 1, 3)}
    b = vibrobot.basins(grid, **DRIVE)
    cells, attractors = b["cells"], b["attractors"]
    assert list(cells.columns) == ["x1_0", "v1_0", "attractor", "period", "speed", *STATE, "status"]
    assert len(cells) == 9 and (cells["status"] == "ok").all()
    # The first key slowest.
    assert list(cells["x1_0"]) == list(np.repeat(grid["x1_0"], 3))
    assert list(cells["v1_0"]) == list(grid["v1_0"]) * 3
    assert list(attractors.columns) == ["attractor", "period", "speed", "cells", "label"]
    assert attractors["cells"].sum() == 9
    assert list(attractors["attractor"]) == list(range(len(attractors)))
    # Every cell's attractor is one of the table's, with its period.
    for _, cell in cells.iterrows():
        a = attractors.iloc[int(cell["attractor"])]
        assert cell["period"] == a["period"]


@pytest.mark.parametrize(
    "grid, options, field",
    [
        ({"x1_0": [0.0, 0.01]}, {}, "grid"),
        ({"x1_0": [0.0], "v1_0": [0.0], "F": [10]}, {}, "grid"),
        ({}, {}, "grid"),
        ([0.0, 1.0], {}, "grid"),
        ({"x1_0": [0.0], "v1_O": [0.0]}, {}, "v1_O"),
        ({"x1_0": [0.0], "omega": [-1.0]}, {}, "omega"),
        ({"x1_0": [0.0], "v1_0": [0.0]}, {"max_period": 0}, "max_period"),
        ({"x1_0": [0.0], "v1_0": [0.0]}, {"v1_0": 1.0}, "v1_0"),
    ],
)
def test_bad_basin_input_raises_naming_the_field(grid, options, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.basins(grid, **options)
    assert info.value.field == field


def test_an_orbit_is_followed_over_omega():
    c = vibrobot.continue_orbit("omega", 25, 26, F=10)
    assert list(c) == ["points", "bifurcations", "period_multiple", "ended", "start"]
    points = c["points"]
    assert list(points.columns[:5]) == ["point", "omega", *STATE]
    assert points["omega"].iloc[0] == 25 and points["omega"].iloc[-1] >= 26
    assert (np.diff(points["omega"]) > 0).all()
    assert c["period_multiple"] == 1 and "left the range" in c["ended"]
    assert list(c["bifurcations"].columns) == ["kind", "omega", "after", "before", "mu_re", "mu_im"]
    # It starts on the orbit that `orbit` finds.
    start = vibrobot.orbit(**DRIVE)
    assert c["start"] == start
    assert list(points[STATE].iloc[0]) == list(start["fixed_point"].values())


@pytest.mark.parametrize(
    "args, field",
    [
        (("omega", 25, 25), "stop"),
        (("omega", 25, -1), "omega"),
        (("omeg", 25, 26), "omeg"),
        (("omega", "a", 26), "start"),
        (("F", 25, 26), "F"),
    ],
)
def test_bad_continuation_input_raises_naming_the_field(args, field):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.continue_orbit(*args, F=10)
    assert info.value.field == field


def test_basins_release_the_gil():
    grid = {"x1_0": np.linspace(-0.03, 0.03, 4), "v1_0": np.linspace(-1, 1, 4)}
    assert ticks_while(lambda: vibrobot.basins(grid, **DRIVE, threads=1)) > 1000


@pytest.mark.parametrize(
    "call",
    [
        'vibrobot.bifurcate("omega", np.linspace(20, 40, 10**5), F=10)',
        'vibrobot.bifurcate("omega", np.linspace(20, 40, 10**5), F=10, direction="up")',
        'vibrobot.basins({"x1_0": np.linspace(-0.03, 0.03, 400), "v1_0": np.linspace(-1, 1, 400)}, F=10)',
    ],
    ids=["bifurcate", "bifurcate up", "basins"],
)
def test_ctrl_c_stops_a_long_map(call):
    stops_on_ctrl_c(call)


@pytest.fixture(scope="module")
def steady_cli():
    """A function giving the `vibrobot` binary of ``$VIBROBOT_CLI`` where it has the command
    asked for, and skipping the test where it has not."""
    exe = os.environ.get("VIBROBOT_CLI")

    def with_command(command):
        if not exe:
            pytest.skip("VIBROBOT_CLI is not set")
        try:
            help_run = subprocess.run([exe, command, "--help"], capture_output=True, text=True)
        except OSError as e:
            pytest.skip(f"cannot run {exe}: {e}")
        if help_run.returncode != 0:
            pytest.skip(f"{exe} has no `{command}` command")
        return lambda *args: subprocess.run(
            [exe, command, *map(str, args)], capture_output=True, text=True, check=True
        )

    return with_command


def read_cli(path, text=()):
    """A CSV file of the CLI, its floats exact; the columns ``text`` as written."""
    return pd.read_csv(path, **EXACT, keep_default_na=False, na_values=[""], dtype={c: str for c in text})


def assert_same_table(ours, theirs):
    assert list(ours.columns) == list(theirs.columns)
    # Columns whose values are all whole read back from the CSV as int64; the values must be
    # the same to the last bit.
    pd.testing.assert_frame_equal(ours, theirs, check_dtype=False, check_exact=True)


def test_orbit_equals_the_cli_json(steady_cli):
    theirs = json.loads(steady_cli("orbit")("--set", "F=10", "--set", "omega=25", "--json").stdout)
    ours = vibrobot.orbit(**DRIVE)
    # The CLI's JSON objects list their fields sorted by name.
    assert sorted(ours) == sorted(theirs)
    for key, value in ours.items():
        # JSON's shortest round-trip numbers parse back to the same floats.
        assert value == theirs[key], key


@pytest.mark.parametrize("direction", ["independent", "both"])
def test_bifurcate_equals_the_cli_csv(steady_cli, tmp_path, direction):
    out = tmp_path / "diagram.csv"
    steady_cli("bifurcate")("--set", "F=10", "--param", "omega=24:26:3", "--record-periods", 4,
                            "--direction", direction, "--out", out)
    ours = vibrobot.bifurcate("omega", np.linspace(24, 26, 3), F=10, record_periods=4, direction=direction)
    assert_same_table(ours, read_cli(out, ["direction", "status"]))


def test_basins_equal_the_cli_csv(steady_cli, tmp_path):
    out = tmp_path / "basins.csv"
    steady_cli("basins")("--set", "F=10", "--set", "omega=25", "--grid", "x1_0=-0.03:0.03:3",
                         "--grid", "v1_0=-1:1:2", "--out", out)
    ours = vibrobot.basins({"x1_0": np.linspace(-0.03, 0.03, 3), "v1_0": np.linspace(-1, 1, 2)}, **DRIVE)
    assert_same_table(ours["cells"], read_cli(out, ["attractor", "status"]))
    (attractors,) = tmp_path.glob("*attractors.csv")
    assert_same_table(ours["attractors"], read_cli(attractors, ["label"]))


def test_continue_orbit_equals_the_cli_csv(steady_cli, tmp_path):
    steady_cli("continue")("--set", "F=10", "--param", "omega=25:26", "--out", tmp_path)
    ours = vibrobot.continue_orbit("omega", 25, 26, F=10)
    assert_same_table(ours["points"], read_cli(tmp_path / "continuation.csv"))
    assert ours["points"]["stable"].dtype == bool
    assert_same_table(ours["bifurcations"], read_cli(tmp_path / "bifurcations.csv", ["kind"]))
