"""Sweeps over a Dask ``distributed`` cluster.

:func:`sweep` splits a grid's points into chunks of consecutive indices, evaluates each chunk
on a worker with :func:`vibrobot.sweep`'s code, and gathers one DataFrame in grid order. Since a
point's row depends on its index alone, the result equals the local :func:`vibrobot.sweep` for
any chunking and any number of workers. The workers need ``vibrobot`` installed (the same
wheel as the client)::

    from distributed import Client, LocalCluster
    import numpy as np
    import vibrobot.dask

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        table = vibrobot.dask.sweep(client, {"omega": np.linspace(10, 60, 101)}, F=100)
        rear = vibrobot.dask.sweep(client, {"c2": np.linspace(0, 3000, 31)}, model="two-sided")
"""

from __future__ import annotations

import math
from typing import Any, Optional

from . import (
    GridSpec,
    Params,
    _axes,
    _count,
    _error,
    _merge_params,
    _option,
    _points,
    _robot_for,
    _sweep_chunk,
    _sweep_columns,
)

__all__ = ["sweep"]


def sweep(
    client: Any,
    grid: GridSpec,
    params: Optional[Params] = None,
    *,
    chunks: Optional[int] = None,
    threads_per_task: Optional[int] = 1,
    steady_periods: Optional[int] = None,
    force: bool = False,
    model: Optional[str] = None,
    **fixed: float,
):
    """Evaluate ``grid`` (as :func:`vibrobot.sweep`) on the workers of ``client``, a
    ``distributed.Client``.

    ``chunks`` is the number of points per task (default: about four tasks per worker thread,
    so that a slow chunk does not leave the other workers idle); each task runs its points on
    ``threads_per_task`` threads (default 1: Dask's worker threads are the parallelism).
    ``model`` names the robot (as ``vibrobot sweep --model``; default: that of ``params``, else
    ``paper``). Returns the same DataFrame as ``vibrobot.sweep(grid, params, model=model,
    **fixed)``, and refuses what it refuses (a grid of more than 10 million points without ``force=True`` among it), here,
    before any task is submitted.
    """
    import pandas as pd

    robot = _robot_for(model, params)
    axes = _axes(robot, grid, fixed)
    base = _merge_params(robot, params, fixed, sweep)
    steady = _option("steady_periods", steady_periods, int, 2**32 - 1)
    # None: every core of the worker, as vibrobot.sweep's threads=None.
    threads = None if threads_per_task is None else _count("threads_per_task", threads_per_task, 1024)
    if threads is not None and threads < 1:
        raise _error("threads_per_task", f"option `threads_per_task` = {threads_per_task!r} is not allowed: expected 1 to 1024 threads, or None")
    # Every check of a sweep, on the client: the same call with no point to run.
    _sweep_columns(robot.name, axes, base, steady, threads, [], force)
    total = _points(axes)
    if chunks is None:
        slots = sum(client.nthreads().values()) or 1
        chunks = max(1, math.ceil(total / (4 * slots)))
    chunks = _option("chunks", chunks, int)
    if chunks < 1:
        raise _error("chunks", f"option `chunks` = {chunks} is not allowed: use at least 1 point per task")
    ranges = [range(s, min(s + chunks, total)) for s in range(0, total, chunks)]
    # Scatter the grid once instead of pickling it into every task.
    axes_f, base_f = client.scatter([axes, base], broadcast=True, hash=False)
    futures = [
        client.submit(_sweep_chunk, robot.name, axes_f, base_f, steady, threads, r, force, pure=False)
        for r in ranges
    ]
    parts = client.gather(futures)
    return pd.concat(parts, ignore_index=True)
