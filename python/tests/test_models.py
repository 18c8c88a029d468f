"""The robot chosen by name (`model=`), against the command line's `--model NAME`.

Every expected number here comes from the `vibrobot` binary run on the same input (its
`--json` output, its CSV files), compared to the last bit, or from the robots' tables as
`vibrobot params --model NAME` prints them.
"""

import json
import pickle

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT

# The two-sided robot with a softer rear stop than its default (3000 N/m), so that the rear
# stop matters without dominating.
REAR = {"c2": 500}


def test_models_lists_the_default_robot_first_as_the_cli_does(cli):
    # `vibrobot models --json`: paper (the default), then two-sided.
    theirs = json.loads(cli("models", "--json").stdout)
    ours = vibrobot.models()
    assert ours == [(m["name"], m["summary"]) for m in theirs]
    assert [name for name, _ in ours][:2] == ["paper", "two-sided"]
    assert all(summary for _, summary in ours)


@pytest.mark.parametrize("model", ["paper", "two-sided"])
def test_describe_is_the_cli_params_table(cli, model):
    printed = cli("params", "--model", model).stdout
    assert vibrobot.Params.describe(model=model) + "\n" == printed
    assert vibrobot.Params(model=model).describe() + "\n" == printed
    # 23 parameters for two-sided (19 of paper + delta2, ratio2, c2, mu2), plus the header.
    assert len(printed.splitlines()) == 1 + {"paper": 19, "two-sided": 23}[model]


def test_params_know_their_robot():
    p = vibrobot.Params(model="two-sided")
    # `vibrobot params --model two-sided`: c2 = 3000 N/m, delta2 = 0.04 m, ratio2 = 0.85,
    # mu2 = 0; the paper's keys keep the paper's data (c1 = 3000 N/m).
    assert (p.c2, p.delta2, p.ratio2, p.mu2, p.c1) == (3000.0, 0.04, 0.85, 0.0, 3000.0)
    assert p.model == "two-sided" and vibrobot.Params().model == "paper"
    # Table order: the rear stop's keys just before t_end.
    assert list(p.to_dict())[-5:] == ["delta2", "ratio2", "c2", "mu2", "t_end"]
    assert list(p.specs) == list(p.to_dict())
    assert p.specs["c2"][1:3] == (3000.0, "N/m")
    assert vibrobot.Params().specs == vibrobot.Params.SPECS and "c2" not in vibrobot.Params.SPECS
    # The robot shows in the repr where it is not paper, and survives replace and pickling.
    assert repr(p).startswith("Params(model='two-sided', m=0.25 kg") and "c2=3000.0 N/m" in repr(p)
    assert "model" not in repr(vibrobot.Params())
    q = p.replace(c2=500)
    assert q.model == "two-sided" and q.c2 == 500.0 and p.c2 == 3000.0
    assert pickle.loads(pickle.dumps(q)) == q
    # Equal values on different robots are different Params.
    paper_keys = vibrobot.Params().to_dict()
    assert vibrobot.Params(model="two-sided") != vibrobot.Params()
    assert {k: v for k, v in p.to_dict().items() if k in paper_keys} == paper_keys
    with pytest.raises(AttributeError):
        p.model = "paper"
    with pytest.raises(vibrobot.ParameterError) as info:
        p.replace(model="paper")
    assert info.value.field == "model"


@pytest.mark.parametrize(
    "make, field, words",
    [
        (lambda: vibrobot.Params(model="two-sided", c2=-1), "c2", "c2"),
        (lambda: vibrobot.Params(c2=500), "c2", "robot `paper`"),
        (lambda: vibrobot.Params(model="three-sided"), "model", "three-sided"),
        (lambda: vibrobot.Params(model=2), "model", "paper, two-sided"),
    ],
)
def test_params_refuse_what_the_robot_lacks(make, field, words):
    with pytest.raises(vibrobot.ParameterError) as info:
        make()
    assert info.value.field == field
    assert words in str(info.value), str(info.value)


def test_two_sided_without_its_rear_stop_is_paper_bit_for_bit():
    # c2 = 0 (mu2 is 0 by default): no rear force, the paper's robot exactly.
    paper = vibrobot.simulate(omega=50, F=300, t_end=2)
    bare = vibrobot.simulate(model="two-sided", c2=0, omega=50, F=300, t_end=2)
    assert bare.summary() == paper.summary()
    assert bare.columns == paper.columns
    for name in paper.columns:
        np.testing.assert_array_equal(getattr(bare, name), getattr(paper, name), err_msg=name)
    grid = {"omega": np.linspace(10, 60, 6), "F": [100, 300]}
    pd.testing.assert_frame_equal(
        vibrobot.sweep(grid, model="two-sided", c2=0, t_end=1),
        vibrobot.sweep(grid, t_end=1),
        check_exact=True,
    )
    # With its rear stop (3000 N/m by default) the same drive is another run: in 2 s the body
    # goes 3.4607 m behind the platform without a rear stop, 0.2753 m with it (`vibrobot
    # simulate --model paper|two-sided --set omega=50 --set F=300 --t-end 2 --json`:
    # min_rel_disp -3.4606517074668477 and -0.27531194122246755).
    stopped = vibrobot.simulate(model="two-sided", omega=50, F=300, t_end=2, record=False)
    assert paper.min_rel_disp == pytest.approx(-3.46065, abs=1e-5)
    assert stopped.min_rel_disp == pytest.approx(-0.27531, abs=1e-5)


def test_simulate_equals_the_cli_json_and_trajectory_csv(cli, tmp_path):
    printed = cli("simulate", "--model", "two-sided", "--set", "omega=50", "--set", "F=300",
                  "--json", "--out", tmp_path)
    run = vibrobot.simulate(model="two-sided", omega=50, F=300)
    # Field for field, exact floats (shortest round-trip numbers on both sides).
    assert run.summary() == json.loads(printed.stdout)
    assert run.model == "two-sided" and run.params == vibrobot.Params(model="two-sided", omega=50, F=300)
    csv = pd.read_csv(tmp_path / "trajectory.csv", **EXACT)
    # Every column of the CSV, in its order: the two-mass robot's 12 columns.
    assert list(csv.columns) == list(run.columns)
    assert run.columns == tuple(c[0] for c in vibrobot.trajectory_columns("two-sided"))
    assert len(run.columns) == 12
    n = len(csv)
    for name, _, _, kind in vibrobot.trajectory_columns("two-sided"):
        arr = getattr(run, name)
        assert arr.shape == (n,), name
        if kind in ("time", "value"):
            assert arr.dtype == np.float64, name
            np.testing.assert_array_equal(arr, csv[name].to_numpy(np.float64), err_msg=name)
    assert list(run.mode) == list(csv["mode"])
    np.testing.assert_array_equal(run.event, csv["event"].to_numpy() == 1)
    # The rear stop engages: its mode code `rear` is recorded.
    assert any(m.endswith("/rear") for m in run.mode)
    # to_pandas("all") is the CSV (event as bool); the default keeps the state columns.
    frame = run.to_pandas("all")
    expected = csv.assign(event=csv["event"] == 1)
    pd.testing.assert_frame_equal(frame, expected, check_dtype=False, check_exact=True)
    assert list(run.to_pandas().columns) == ["t", "x1", "v1", "x2", "v2", "mode", "event"]
    assert list(run.to_pandas(["u", "t"]).columns) == ["u", "t"]


def test_the_model_comes_from_params_and_record_false_keeps_every_column():
    p = vibrobot.Params(model="two-sided", t_end=1, **REAR)
    by_params = vibrobot.simulate(p, record=False)
    by_name = vibrobot.simulate(model="two-sided", t_end=1, record=False, **REAR)
    assert by_params.summary() == by_name.summary()
    assert by_params.model == "two-sided"
    for name in by_params.columns:
        assert getattr(by_params, name).shape == (0,), name
    assert by_params.u.dtype == np.float64 and by_params.mode.dtype.kind == "U"
    # Every method runs the two-sided robot (METHODS: the core's names).
    assert vibrobot.METHODS == ("event", "adaptive", "timestep")
    for method in vibrobot.METHODS:
        assert vibrobot.simulate(p, method=method, record=False).method == method


@pytest.mark.parametrize(
    "call, field, words",
    [
        (lambda: vibrobot.simulate(model="three-sided"), "model", "three-sided"),
        (lambda: vibrobot.simulate(c2=1), "c2", "robot `paper`"),
        (lambda: vibrobot.simulate(c2=1), "c2", "model='two-sided'"),
        (lambda: vibrobot.simulate(model="two-sided", c3=1), "c3", "robot `two-sided`"),
        (lambda: vibrobot.simulate(model="two-sided", ratoi2=0.5), "ratoi2", "did you mean the parameter `ratio2`?"),
        (lambda: vibrobot.simulate(modle="two-sided"), "modle", "did you mean the option `model`?"),
        (lambda: vibrobot.simulate(vibrobot.Params(model="two-sided"), model="paper"), "model", "two-sided"),
        (lambda: vibrobot.simulate(model=None, c2=1), "c2", "paper"),
        (lambda: vibrobot.simulate(model=["two-sided"]), "model", "paper, two-sided"),
        (lambda: vibrobot.sweep({"c2": [0, 1]}), "c2", "robot `paper`"),
        (lambda: vibrobot.sweep({"omega": [20]}, model="two-sided", c2=-1), "c2", "c2"),
        (lambda: vibrobot.sweep({"omega": [20]}, model="three-sided"), "model", "three-sided"),
        (lambda: vibrobot.sweep({"omega": [20]}, vibrobot.Params(), model="two-sided"), "model", "paper"),
        (lambda: vibrobot.grid_size({"c2": [0, 1]}), "c2", "paper"),
        (lambda: vibrobot.optimize({"c2": (0, 1)}, budget=20), "vary", "c2"),
        (lambda: vibrobot.optimize({"F": (0, 1)}, model="three-sided", budget=20), "model", "three-sided"),
        (lambda: vibrobot.optimize({"F": (0, 1)}, objective="c2", budget=20), "objective", "robot `paper`"),
        (lambda: vibrobot.optimize({"F": (0, 1)}, constraints=["c2<=1"], budget=20), "constraints", "robot `paper`"),
        (lambda: vibrobot.control(0.05, points=5, model="two-sided", mu22=1), "mu22", "`mu2`"),
        (lambda: vibrobot.control(0.05, points=5, model="three-sided"), "model", "three-sided"),
    ],
)
def test_a_robot_or_key_that_does_not_fit_is_named(call, field, words):
    with pytest.raises(vibrobot.ParameterError) as info:
        call()
    assert info.value.field == field, str(info.value)
    assert words in str(info.value), str(info.value)


def test_grid_size_takes_the_robot():
    assert vibrobot.grid_size({"c2": [0, 500, 3000], "omega": [20, 30]}, model="two-sided") == 6


def read_cli(path):
    return pd.read_csv(path, **EXACT, keep_default_na=False, na_values=[""])


def test_sweep_equals_the_cli_csv(cli, tmp_path):
    out = tmp_path / "rear.csv"
    cli("sweep", "--model", "two-sided", "--grid", "c2=0:3000:3", "--grid", "omega=20:50:4",
        "--t-end", "1", "--out", out)
    ours = vibrobot.sweep({"c2": np.linspace(0, 3000, 3), "omega": np.linspace(20, 50, 4)},
                          model="two-sided", t_end=1)
    theirs = read_cli(out)
    # 3 x 4 = 12 points, every one ok, the CLI's columns and values to the last bit.
    assert len(ours) == 12 and (ours["status"] == "ok").all()
    assert list(ours.columns) == list(theirs.columns)
    pd.testing.assert_frame_equal(ours, theirs, check_dtype=False, check_exact=True)
    # The same through a two-sided Params.
    same = vibrobot.sweep({"c2": np.linspace(0, 3000, 3), "omega": np.linspace(20, 50, 4)},
                          vibrobot.Params(model="two-sided", t_end=1))
    pd.testing.assert_frame_equal(same, ours, check_exact=True)


OPTIMIZE_ARGS = ["--vary", "c2=0:3000", "--vary", "omega=20:50", "--t-end", "1", "--budget", "20",
                 "--seed", "3"]


def test_optimize_equals_the_cli_json_and_history(cli, tmp_path):
    printed = cli("optimize", "--model", "two-sided", *OPTIMIZE_ARGS, "--set", "F=200",
                  "--constraint", "max_rel_disp<=0.5", "--json", "--out", tmp_path)
    ours = vibrobot.optimize({"c2": (0, 3000), "omega": (20, 50)}, model="two-sided", t_end=1,
                             F=200, budget=20, seed=3, constraints=["max_rel_disp<=0.5"])
    assert ours.summary() == json.loads(printed.stdout)
    # 20 simulations: the budget.
    assert ours.simulations == 20 and list(ours.best) == ["c2", "omega"]
    cli_history = pd.read_csv(tmp_path / "history.csv", **EXACT)
    pd.testing.assert_frame_equal(ours.history, cli_history, check_dtype=False, check_exact=True)
    # The best point is a two-sided Params; its own run gives the objective.
    assert ours.params.model == "two-sided" and ours.params.c2 == ours.best["c2"]
    assert vibrobot.simulate(ours.params, record=False).steady_speed == ours.objective


def test_control_equals_the_cli_json_and_its_map(cli, tmp_path):
    printed = cli("control", "--model", "two-sided", "--target-speed", "0.05", "--points", "7",
                  "--t-end", "1", "--set", "c2=500", "--json", "--cache-dir", tmp_path)
    theirs = json.loads(printed.stdout)
    ours = vibrobot.control(0.05, model="two-sided", points=7, t_end=1, **REAR)
    mine = ours.summary()
    for key in ("cached", "cache_file"):
        theirs["map"].pop(key), mine["map"].pop(key)
    assert mine == theirs
    # 7 x 7 = 49 map points.
    assert ours.map["simulations"] == 49 and len(ours.speed_map) == 49
    (cache,) = tmp_path.glob("speed-map-*.csv")
    cached = pd.read_csv(cache, comment="#", **EXACT).drop(columns="crc32")
    pd.testing.assert_frame_equal(ours.speed_map, cached, check_dtype=False, check_exact=True)
    assert ours.params.model == "two-sided" and ours.params.c2 == 500.0
    assert vibrobot.simulate(ours.params, record=False).steady_speed == ours.achieved_speed


def test_errors_pickle_as_the_package_classes():
    # Their module was `_core`, which cannot be imported: a worker's ParameterError reached a
    # Dask or multiprocessing caller as a PicklingError, or as a class no `except` catches.
    import pickle

    for error in (vibrobot.ParameterError("x"), vibrobot.SimulationError("y")):
        back = pickle.loads(pickle.dumps(error))
        assert type(back) is type(error) and str(back) == str(error)


def test_a_varied_key_of_no_robot_is_named_with_the_chosen_robot():
    # `vary` was checked against the paper's table whatever the model.
    with pytest.raises(vibrobot.ParameterError) as e:
        vibrobot.optimize({"omegaa": (10, 20)}, model="two-sided", budget=4)
    assert e.value.field == "vary"
    assert "`two-sided`" in str(e.value) and "delta2" in str(e.value), str(e.value)


def test_a_failed_sweep_point_spells_options_as_python_does():
    table = vibrobot.sweep({"omega": [20.0]}, model="two-sided", t_end=3, steady_periods=10**6)
    assert "steady_periods" in table.status[0] and "steady-periods" not in table.status[0]


@pytest.mark.parametrize("model", [name for name, _ in vibrobot.models()])
def test_every_robot_simulates_as_the_cli_does(cli, tmp_path, model):
    # `vibrobot simulate --model NAME --t-end 1 --json --out DIR` for every robot of the
    # library: the same measurements to the last bit, the same trajectory columns and values,
    # a finite result and a closed energy balance (the robots' defaults).
    printed = cli("simulate", "--model", model, "--t-end", "1", "--json", "--out", tmp_path)
    run = vibrobot.simulate(model=model, t_end=1)
    summary = run.summary()
    assert summary == json.loads(printed.stdout)
    assert all(np.isfinite(v) for v in summary.values() if not isinstance(v, str))
    assert abs(summary["energy_residual"]) < 1e-6
    csv = pd.read_csv(tmp_path / "trajectory.csv", **EXACT)
    assert list(csv.columns) == list(run.columns)
    for name, _, _, kind in vibrobot.trajectory_columns(model):
        if kind in ("time", "value"):
            np.testing.assert_array_equal(getattr(run, name), csv[name].to_numpy(np.float64), err_msg=name)
