"""`vibrobot.control` against `vibrobot control --json` and its cached speed map."""

import json

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT

# An 11 x 11 map of 1 s runs: 121 simulations, well under a second.
ARGS = ["--points", "11", "--t-end", "1"]
KWARGS = dict(points=11, t_end=1)


def test_control_equals_the_cli_json_and_its_map(cli, tmp_path):
    out = cli("control", "--target-speed", "0.05", *ARGS, "--json", "--cache-dir", tmp_path)
    theirs = json.loads(out.stdout)
    ours = vibrobot.control(0.05, **KWARGS)
    mine = ours.summary()
    # The CLI caches its map; the Python call keeps it in the Drive instead.
    for key in ("cached", "cache_file"):
        theirs["map"].pop(key), mine["map"].pop(key)
    assert mine == theirs
    assert abs(ours.achieved_speed - 0.05) <= 0.05 * 0.05
    assert (ours.params.F, ours.params.omega, ours.params.t_end) == (ours.F, ours.omega, 1.0)
    run = vibrobot.simulate(ours.params, record=False)
    assert run.steady_speed == ours.achieved_speed
    # The map: the rows of the CLI's cache file, bit for bit.
    (cache,) = tmp_path.glob("speed-map-*.csv")
    cached = pd.read_csv(cache, comment="#", **EXACT).drop(columns="crc32")
    # (A column of whole numbers reads back as int64.)
    pd.testing.assert_frame_equal(ours.speed_map, cached, check_dtype=False, check_exact=True)
    assert len(ours.speed_map) == 121 and ours.map["simulations"] == 121


def test_an_empty_vary_keeps_the_default_ranges():
    assert vibrobot.control(0.05, vary={}, **KWARGS).summary() == vibrobot.control(0.05, **KWARGS).summary()


def test_ranges_preference_and_fixed_parameters():
    fast = vibrobot.control(0.05, vary={"F": (50, 250), "omega": (20, 50)}, prefer="min-power",
                            **KWARGS)
    assert fast.prefer == "min-power" and 50 <= fast.F <= 250 and 20 <= fast.omega <= 50
    assert fast.map["F"] == (50.0, 250.0, 11)
    damped = vibrobot.control(0.05, vibrobot.Params(mu=0.5), **KWARGS)
    assert damped.params.mu == 0.5
    one = vibrobot.control(0.05, threads=1, **KWARGS)
    assert one.summary() == vibrobot.control(0.05, threads=2, **KWARGS).summary()


@pytest.mark.parametrize(
    "target, kwargs, field",
    [
        (50.0, {}, "target_speed"),  # far beyond any speed on the map
        (float("nan"), {}, "target_speed"),
        (0.05, dict(vary={"m": (1, 2)}), "vary"),
        (0.05, dict(vary={"F": (300, 0)}), "vary"),
        (0.05, dict(F=100), "F"),
        (0.05, dict(omega=30), "omega"),
        (0.05, dict(points=1), "points"),
        (0.05, dict(tolerance=0), "tolerance"),
        (0.05, dict(prefer="fast"), "prefer"),
        (0.05, dict(steady_periods=4), "steady_periods"),  # 1 s at 10 rad/s: one period
        (0.05, dict(threads=0), "threads"),
        (0.05, dict(m=-1), "m"),
        (0.05, dict(points=None), "points"),
        (0.05, dict(points=2**70), "points"),
        (0.05, dict(threads=5000), "threads"),
        ("fast", {}, "target_speed"),
    ],
)
def test_bad_input_names_the_argument(target, kwargs, field):
    args = {**KWARGS, **kwargs}
    with pytest.raises(vibrobot.ParameterError) as e:
        vibrobot.control(target, **args)
    assert e.value.field == field, str(e.value)
