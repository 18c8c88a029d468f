#!/usr/bin/env python3
"""Times vibrobot against the SciPy peer (``scipy_two_mass.py``) on the same scenarios.

For each case it runs vibrobot's ``timing`` example (closed-form and numeric paths, each
``--repeat`` invocations, each printing its mean per run) and the peer (one warm-up run, then
``--peer-runs`` timed runs); the table uses the best of the repetitions (``--stat median`` for
the median; the JSON has both). It checks that the peer's x2(t_end) agrees with vibrobot's
closed-form result to ``--tol`` metres, and prints a table (or JSON with ``--json``).

    python3 bench/peers/run.py                 # from the repository root (or anywhere)
    python3 bench/peers/run.py --json > out.json

Exit status 1 if any case disagrees.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, str(HERE))

import scipy_two_mass as peer  # noqa: E402

CASES = {
    "base": {"t_end": 5.0},
    "solidworks": {"F": 300.0, "omega": 50.0, "f2": 0.0, "t_end": 5.0},
    "table1-50": {"omega": 50.0, "t_end": 5.0},
}


def fmt_value(v: float) -> str:
    return repr(float(v))


def vibrobot(overrides: dict[str, float], path: str, runs: int) -> dict:
    cmd = ["cargo", "run", "--release", "-q", "-p", "vibrobot-core", "--example", "timing", "--"]
    for k, v in overrides.items():
        cmd += ["--set", f"{k}={fmt_value(v)}"]
    cmd += ["--runs", str(runs), "--path", path]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def time_vibrobot(overrides, path, runs, repeat):
    results = [vibrobot(overrides, path, runs) for _ in range(repeat)]
    per_run = [r["seconds_per_run"] for r in results]
    return results[0], statistics.median(per_run), min(per_run)


def time_peer(overrides, runs, **kw):
    result = peer.simulate(overrides, **kw)  # warm-up (imports, caches)
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        peer.simulate(overrides, **kw)
        times.append(time.perf_counter() - t0)
    return result, statistics.median(times), min(times)


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--closed-runs", type=int, default=2000, help="runs per vibrobot closed-form timing")
    ap.add_argument("--numeric-runs", type=int, default=200, help="runs per vibrobot numeric timing")
    ap.add_argument("--repeat", type=int, default=5, help="vibrobot timing invocations per path")
    ap.add_argument("--peer-runs", type=int, default=20, help="timed peer runs")
    ap.add_argument("--rtol", type=float, default=1e-10, help="peer solve_ivp rtol")
    ap.add_argument("--method", default="DOP853", help="peer solve_ivp method")
    ap.add_argument("--tol", type=float, default=1e-6, help="agreement required on x2(t_end), m")
    ap.add_argument("--stat", choices=["best", "median"], default="best",
                    help="statistic of the repetitions used in the table and ratios")
    ap.add_argument("--json", action="store_true", help="print JSON instead of the table")
    a = ap.parse_args()

    subprocess.run(["cargo", "build", "--release", "-q", "-p", "vibrobot-core", "--example", "timing"],
                   cwd=ROOT, check=True)
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]
    rows = []
    for name in a.cases:
        ov = CASES[name]
        closed, closed_med, closed_best = time_vibrobot(ov, "closed", a.closed_runs, a.repeat)
        numeric, numeric_med, numeric_best = time_vibrobot(ov, "numeric", a.numeric_runs, a.repeat)
        res, peer_med, peer_best = time_peer(ov, a.peer_runs, rtol=a.rtol, method=a.method)
        best = a.stat == "best"
        closed_s = closed_best if best else closed_med
        numeric_s = numeric_best if best else numeric_med
        peer_s = peer_best if best else peer_med
        dx2 = abs(res.x2_end - closed["x2_end"])
        rows.append({
            "case": name,
            "overrides": ov,
            "vibrobot_closed_us": closed_s * 1e6,
            "vibrobot_numeric_us": numeric_s * 1e6,
            "scipy_ms": peer_s * 1e3,
            "vibrobot_closed_us_median": closed_med * 1e6,
            "vibrobot_numeric_us_median": numeric_med * 1e6,
            "scipy_ms_median": peer_med * 1e3,
            "ratio_scipy_closed": peer_s / closed_s,
            "ratio_scipy_numeric": peer_s / numeric_s,
            "x2_vibrobot": closed["x2_end"],
            "x2_vibrobot_numeric": numeric["x2_end"],
            "x2_scipy": res.x2_end,
            "abs_dx2": dx2,
            "segments_vibrobot": closed["segments"],
            "segments_scipy": res.segments,
            "engagements_scipy": res.engagements,
            "immediate_events_scipy": res.immediate_events,
            "rhs_evals_scipy": res.rhs_evals,
            "agree": dx2 <= a.tol,
        })
    import numpy
    import scipy
    doc = {
        "machine": {"nproc": os.cpu_count(), "cpu": cpu_model(), "python": platform.python_version(),
                    "numpy": numpy.__version__, "scipy": scipy.__version__},
        "peer": {"method": a.method, "rtol": a.rtol, "atol": "rtol * [delta, delta*omega, delta, delta*omega]",
                 "nudge_s": 1e-12, "timed_runs": a.peer_runs},
        "vibrobot": {"closed_runs": a.closed_runs, "numeric_runs": a.numeric_runs,
                     "repeat": a.repeat},
        "statistic": a.stat + " of the repetitions (vibrobot: of the per-invocation means)",
        "load_average_1min": [load_start, os.getloadavg()[0]],
        "tolerance_m": a.tol,
        "wall_s": time.perf_counter() - t_start,
        "cases": rows,
    }
    if a.json:
        print(json.dumps(doc, indent=2))
    else:
        m = doc["machine"]
        print(f"machine: {m['nproc']} CPUs, {m['cpu']}; Python {m['python']}, "
              f"NumPy {m['numpy']}, SciPy {m['scipy']}; load average (1 min) "
              f"{doc['load_average_1min'][0]:.2f} at start, {doc['load_average_1min'][1]:.2f} at end")
        print(f"peer: solve_ivp {a.method}, rtol={a.rtol:g}, atol=rtol*scales; "
              f"agreement required: |dx2| <= {a.tol:g} m; times: {a.stat} of "
              f"{a.repeat}x vibrobot invocations, {a.peer_runs} peer runs")
        hdr = (f"{'case':<11} {'closed us/run':>13} {'numeric us/run':>14} {'SciPy ms/run':>12} "
               f"{'SciPy/closed':>12} {'SciPy/numeric':>13} {'|dx2| m':>9} {'segments v/p':>12}")
        print(hdr)
        print("-" * len(hdr))
        for r in rows:
            seg = f"{r['segments_vibrobot']}/{r['segments_scipy']}"
            print(f"{r['case']:<11} {r['vibrobot_closed_us']:>13.1f} {r['vibrobot_numeric_us']:>14.1f} "
                  f"{r['scipy_ms']:>12.1f} {r['ratio_scipy_closed']:>12.0f} {r['ratio_scipy_numeric']:>13.0f} "
                  f"{r['abs_dx2']:>9.1e} {seg:>12}{'' if r['agree'] else '  DISAGREE'}")
        print(f"({doc['wall_s']:.0f} s)")
    return 0 if all(r["agree"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
