"""`vibrobot.simulate(schedule=...)` against `vibrobot simulate --schedule`."""

import json

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT

# Hold 30 rad/s, ramp to 50 rad/s, hold, then switch the drive off (README's schedule, shorter).
STAGES = [
    {"until": 1.0, "omega": 30},
    {"until": 2.0, "omega": 50, "ramp": True},
    {"until": 3.0},
    {"until": 3.5, "F": 0},
]
TOML = """
[[stage]]
until = 1.0
omega = 30

[[stage]]
until = 2.0
omega = 50
ramp = true

[[stage]]
until = 3.0

[[stage]]
until = 3.5
F = 0
"""


def test_a_schedule_equals_the_cli_json_and_trajectory(cli, tmp_path):
    path = tmp_path / "schedule.toml"
    path.write_text(TOML)
    out = tmp_path / "out"
    printed = cli("simulate", "--set", "mu=3", "--t-end", "4", "--schedule", path, "--json", "--out", out)
    run = vibrobot.simulate(mu=3, t_end=4, schedule=STAGES)
    assert run.summary() == json.loads(printed.stdout)
    csv = pd.read_csv(out / "trajectory.csv", **EXACT)
    for name in ("t", "x1", "v1", "x2", "v2"):
        np.testing.assert_array_equal(getattr(run, name), csv[name].to_numpy(np.float64), err_msg=name)
    assert list(run.mode) == list(csv["mode"])
    np.testing.assert_array_equal(run.event, csv["event"].to_numpy() == 1)


def test_a_schedule_that_never_changes_the_drive_is_the_plain_run():
    plain = vibrobot.simulate(record=False)
    same = vibrobot.simulate(record=False, schedule=[{"until": 2, "F": 100, "omega": 30}, {"until": 5}])
    assert same.summary() == plain.summary()


@pytest.mark.parametrize(
    "schedule, needle",
    [
        ([], "at least one stage"),
        ("until=1", "list of stages"),
        ({"until": 1}, "list of stages"),
        ([5], "stage 1 must be a dict"),
        ([{"F": 3}], "stage 1: `until`"),
        ([{"until": 1, "freq": 3}], "unknown key `freq`"),
        ([{"until": 1, "F": "big"}], "stage 1: stage key `F`"),
        ([{"until": 1, "ramp": 1}], "`ramp`"),
        ([{"until": 2}, {"until": 1}], "stage 2: `until` = 1"),
        ([{"until": 2, "omega": 0}], "`omega`"),
    ],
)
def test_bad_schedules_name_the_stage(schedule, needle):
    with pytest.raises(vibrobot.ParameterError) as e:
        vibrobot.simulate(schedule=schedule, record=False)
    assert e.value.field == "schedule"
    assert needle in str(e.value), str(e.value)


def test_a_two_sided_schedule_equals_the_cli(cli, tmp_path):
    # `vibrobot simulate --model two-sided --schedule`: the same stages on the robot with a
    # rear stop (c2 = 500 N/m), field for field and sample for sample.
    path = tmp_path / "schedule.toml"
    path.write_text(TOML)
    out = tmp_path / "out"
    printed = cli("simulate", "--model", "two-sided", "--set", "c2=500", "--set", "mu=3",
                  "--t-end", "4", "--schedule", path, "--json", "--out", out)
    run = vibrobot.simulate(model="two-sided", c2=500, mu=3, t_end=4, schedule=STAGES)
    assert run.summary() == json.loads(printed.stdout)
    csv = pd.read_csv(out / "trajectory.csv", **EXACT)
    assert list(csv.columns) == list(run.columns)
    for name in run.columns:
        if name not in ("mode", "event"):
            np.testing.assert_array_equal(getattr(run, name), csv[name].to_numpy(np.float64), err_msg=name)
    assert list(run.mode) == list(csv["mode"])
    np.testing.assert_array_equal(run.event, csv["event"].to_numpy() == 1)
