"""Per-point cost of `vibrobot.sweep` against `vibrobot sweep` on the same grid, and of
`vibrobot.dask.sweep` on a local two-worker cluster against the local sweep.

    python python/benchmarks/sweep_overhead.py --cli target/release/vibrobot

Each figure is the best of `--repeat` runs; the CLI's time includes its process start and
writing the CSV, the Python sweep's building the DataFrame. Short runs (`--t-end`, default
0.05 s) expose the overhead per point; the Dask comparison uses the paper's 5 s runs.
"""

import argparse
import os
import subprocess
import tempfile
import time

import numpy as np

import vibrobot
import vibrobot.dask


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--n", type=int, default=100, help="points per axis of the overhead grid")
    ap.add_argument("--t-end", type=float, default=0.05)
    ap.add_argument("--dask-n", type=int, default=40, help="points per axis of the Dask grid")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    n, t_end = args.n, args.t_end
    points = n * n
    out = os.path.join(tempfile.mkdtemp(), "map.csv")
    grid = {"omega": np.linspace(10, 60, n), "F": np.linspace(50, 300, n)}
    for threads in (1, os.cpu_count()):
        cli = best(lambda: subprocess.run(
            [args.cli, "sweep", "--grid", f"omega=10:60:{n}", "--grid", f"F=50:300:{n}",
             "--t-end", str(t_end), "--threads", str(threads), "--out", out],
            check=True, capture_output=True), args.repeat)
        py = best(lambda: vibrobot.sweep(grid, t_end=t_end, threads=threads), args.repeat)
        print(f"{points} points x {t_end} s, {threads} thread(s): CLI {cli:.3f} s "
              f"({1e6 * cli / points:.1f} us/point), vibrobot.sweep {py:.3f} s "
              f"({1e6 * py / points:.1f} us/point); difference {1e6 * (py - cli) / points:+.2f} us/point")

    from distributed import Client, LocalCluster

    m = args.dask_n
    grid = {"omega": np.linspace(10, 60, m), "F": np.linspace(50, 300, m)}
    local = best(lambda: vibrobot.sweep(grid), args.repeat)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        vibrobot.dask.sweep(client, {"omega": [30.0]})  # warm the workers' imports
        dask = best(lambda: vibrobot.dask.sweep(client, grid), args.repeat)
    print(f"{m * m} points x 5 s: local vibrobot.sweep ({os.cpu_count()} threads) {local:.3f} s, "
          f"vibrobot.dask.sweep on 2 worker processes {dask:.3f} s (ratio {dask / local:.2f})")


if __name__ == "__main__":
    main()
