"""`vibrobot.dask.sweep` on a local Dask cluster of two worker processes on loopback."""

import numpy as np
import pandas as pd
import pytest

import vibrobot
import vibrobot.dask

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    )
    client = distributed.Client(cluster)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


GRID = {"omega": np.linspace(10, 60, 9), "F": np.linspace(50, 300, 4)}


@pytest.mark.parametrize("chunks", [None, 1, 5, 36, 100])
def test_the_dask_sweep_equals_the_local_sweep(client, chunks):
    local = vibrobot.sweep(GRID, t_end=1)
    remote = vibrobot.dask.sweep(client, GRID, chunks=chunks, t_end=1)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)


TWO_SIDED = {"c2": np.linspace(0, 3000, 4), "omega": np.linspace(20, 50, 4)}


@pytest.mark.parametrize("chunks", [None, 3])
def test_a_two_sided_dask_sweep_equals_the_local_sweep(client, chunks):
    local = vibrobot.sweep(TWO_SIDED, model="two-sided", t_end=1)
    remote = vibrobot.dask.sweep(client, TWO_SIDED, chunks=chunks, model="two-sided", t_end=1)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    assert list(remote.columns[:2]) == ["c2", "omega"] and len(remote) == 16
    # The robot from a Params, as in vibrobot.sweep.
    p = vibrobot.Params(model="two-sided", t_end=1)
    pd.testing.assert_frame_equal(vibrobot.dask.sweep(client, TWO_SIDED, p, chunks=chunks), local, check_exact=True)


# A grid over one key of each robot beyond the two-mass family, and its drive's frequency.
OTHERS = {
    "nonlinear": "c3",
    "anisotropic": "fb1",
    "rotors": "me1",
    "electromagnetic": "F",
    "jumping": "F",
}


@pytest.mark.parametrize("model", sorted(OTHERS))
def test_every_robot_sweeps_on_dask_as_it_does_locally(client, model):
    key = OTHERS[model]
    base = vibrobot.Params(model=model).to_dict()[key]
    grid = {key: np.linspace(0.5 * base, base, 3) if base else [0.0, 1e3], "omega": [20.0, 30.0]}
    local = vibrobot.sweep(grid, model=model, t_end=1)
    remote = vibrobot.dask.sweep(client, grid, chunks=2, model=model, t_end=1)
    pd.testing.assert_frame_equal(remote, local, check_exact=True)
    assert (local["status"] == "ok").all(), local["status"].tolist()


def test_the_work_is_spread_over_both_workers(client):
    assert len(client.scheduler_info()["workers"]) == 2
    remote = vibrobot.dask.sweep(client, GRID, chunks=3, steady_periods=2, t_end=1)
    pd.testing.assert_frame_equal(remote, vibrobot.sweep(GRID, steady_periods=2, t_end=1), check_exact=True)


def test_bad_input_raises_before_any_task(client):
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.dask.sweep(client, {"omega": [10, -1]})
    assert info.value.field == "omega"
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.dask.sweep(client, GRID, chunks=0)
    assert info.value.field == "chunks"


@pytest.mark.parametrize(
    "options, field",
    [
        ({"threads_per_task": 0}, "threads_per_task"),
        ({"threads_per_task": "x"}, "threads_per_task"),
        ({"steady_periods": 0}, "steady_periods"),
        ({"model": "three-sided"}, "model"),
        ({"delta2": 0.05}, "delta2"),
    ],
)
def test_the_sweeps_checks_run_on_the_client(options, field):
    # No client is needed to refuse: every check of vibrobot.sweep runs before any task.
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.dask.sweep(None, GRID, **options)
    assert info.value.field == field
    huge = {"omega": np.linspace(10, 60, 10**4), "F": np.linspace(1, 300, 10**4)}
    with pytest.raises(vibrobot.ParameterError) as info:
        vibrobot.dask.sweep(None, {**huge, "m": np.linspace(0.1, 1, 1000)})
    assert info.value.field == "grid"
