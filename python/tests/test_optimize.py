"""`vibrobot.optimize` against `vibrobot optimize --json` and its history.csv."""

import json

import numpy as np
import pandas as pd
import pytest

import vibrobot
from conftest import EXACT

# A small problem that runs in well under a second: 1 s runs, 40 simulations.
ARGS = ["--vary", "F=50:300", "--vary", "omega=20:50", "--t-end", "1", "--budget", "40", "--seed", "3"]
KWARGS = dict(vary={"F": (50, 300), "omega": (20, 50)}, t_end=1, budget=40, seed=3)


def test_optimize_equals_the_cli_json_and_history(cli, tmp_path):
    constraint = "max_rel_disp<=0.5"
    out = cli("optimize", *ARGS, "--constraint", constraint, "--json", "--out", tmp_path)
    ours = vibrobot.optimize(**KWARGS, constraints=[constraint])
    assert ours.summary() == json.loads(out.stdout)
    assert ours.feasible and ours.simulations == 40
    assert list(ours.best) == ["F", "omega"]
    # The best point's parameters, and its measurements from a run of its own.
    assert ours.params.F == ours.best["F"] and ours.params.t_end == 1.0
    run = vibrobot.simulate(ours.params, record=False)
    assert run.steady_speed == ours.objective == ours.measurements["steady_speed"]
    cli_history = pd.read_csv(tmp_path / "history.csv", **EXACT)
    pd.testing.assert_frame_equal(ours.history, cli_history, check_dtype=False, check_exact=True)
    best_so_far = ours.history["best_steady_speed"].to_numpy()
    assert np.all(np.diff(best_so_far[~np.isnan(best_so_far)]) >= 0)  # maximised


def test_threads_and_sense_and_a_fixed_params():
    one = vibrobot.optimize(**KWARGS, threads=1)
    two = vibrobot.optimize(**KWARGS, threads=2)
    assert one.summary() == two.summary()
    low = vibrobot.optimize(**KWARGS, sense="minimize")
    assert low.sense == "minimize" and low.objective < one.objective
    # Fixed parameters through Params and keywords; a parameter as the objective.
    p = vibrobot.Params(f1=0.2)
    small = vibrobot.optimize({"F": (50, 300)}, p, objective="F", sense="minimize",
                              constraints="impacts>=1", t_end=1, budget=20)
    assert small.params.f1 == 0.2 and small.best["F"] == small.objective
    assert small.constraints[0]["constraint"] == "impacts>=1"


def test_constraints_from_any_iterable():
    listed = vibrobot.optimize(**KWARGS, constraints=["F<=150"])
    generated = vibrobot.optimize(**KWARGS, constraints=(c for c in ["F<=150"]))
    assert generated.summary() == listed.summary()
    assert generated.constraints[0]["constraint"] == "F<=150" and generated.best["F"] <= 150


def test_no_feasible_point_is_reported_not_raised():
    out = vibrobot.optimize(**KWARGS, constraints=["max_rel_disp<=-1"])
    assert not out.feasible and out.violation > 0
    assert out.constraints[0]["satisfied"] is False


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(vary={"F": (300, 50)}), "vary"),
        (dict(vary={"F": (50,)}), "vary"),
        (dict(vary={"nope": (1, 2)}), "vary"),
        (dict(vary={}), "vary"),
        (dict(vary={"F": (50, 300)}, F=100), "F"),
        (dict(vary={"F": (50, "x")}), "F"),
        (dict(vary={"F": (50, 300)}, objective="speed"), "objective"),
        (dict(vary={"F": (50, 300)}, sense="up"), "sense"),
        (dict(vary={"F": (50, 300)}, constraints=["F<150"]), "constraints"),
        (dict(vary={"F": (50, 300)}, constraints=["nope<=1"]), "constraints"),
        (dict(vary={"F": (50, 300)}, budget=3), "budget"),
        (dict(vary={"F": (50, 300)}, budget=-1), "budget"),
        (dict(vary={"F": (50, 300)}, threads=0), "threads"),
        (dict(vary={"omega": (1, 30)}, steady_periods=4), "steady_periods"),
        (dict(vary={"F": (50, 300)}, m=-1), "m"),
        (dict(vary={" F ": (50, 300)}, F=100), "F"),  # a key is a key, spaces or not
        (dict(vary={"F": (50, 10**400)}), "F"),
        (dict(vary={"F": (50, 300)}, budget=None), "budget"),
        (dict(vary={"F": (50, 300)}, budget="20"), "budget"),
        (dict(vary={"F": (50, 300)}, budget=True), "budget"),
        (dict(vary={"F": (50, 300)}, budget=np.True_), "budget"),
        (dict(vary={"F": (50, 300)}, budget=10**30), "budget"),
        (dict(vary={"F": (50, 300)}, seed=2**64), "seed"),
        (dict(vary={"F": (50, 300)}, threads=2000), "threads"),
        (dict(vary={"F": (50, 300)}, steady_periods=2**40), "steady_periods"),
        (dict(vary={"F": (50, 300)}, constraints=None), "constraints"),
        (dict(vary={"F": (50, 300)}, constraints=5), "constraints"),
    ],
)
def test_bad_input_names_the_argument(kwargs, field):
    with pytest.raises(vibrobot.ParameterError) as e:
        vibrobot.optimize(**kwargs)
    assert e.value.field == field, str(e.value)


def test_a_budget_beyond_what_a_search_keeps_is_refused():
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.optimize({"F": (0, 300), "omega": (1, 120)}, budget=10**12)
    assert info.value.field == "budget"
    assert "the 100000 a search takes" in str(info.value)


def test_an_objective_undefined_at_every_point_raises():
    # F = 0: no drive work, so the efficiency (distance per unit of drive work) is 0/0.
    with pytest.raises(vibrobot.SimulationError, match="`efficiency` is NaN at every simulated point"):
        vibrobot.optimize({"omega": (1, 120)}, objective="efficiency", budget=20, F=0, t_end=0.5)
