#!/usr/bin/env python3
"""Times vibrobot against its peers, the SciPy peer (``scipy_two_mass.py``) and the numba peer
(``numba_two_mass.py``), on the same scenarios, in one sitting.

Single runs: for each case it runs vibrobot's ``timing`` example (closed-form path, and the
numeric path when SciPy is compared; ``--repeat`` invocations each, each printing its mean per
run), the SciPy peer (one warm-up run, then ``--peer-runs`` timed runs) and the numba peer
(compiled and warmed up first; ``--repeat`` batches of ``--closed-runs`` runs looped inside
compiled code, as vibrobot's example loops inside Rust, and as many runs each called from
Python; each batch gives its mean per run), the vibrobot and numba timings alternating. The
table uses the best of the repetitions (``--stat median`` for the median; the JSON has both).
Agreement on x2(t_end) with vibrobot's closed-form result: ``--tol`` metres for SciPy,
``--numba-tol`` for numba (the same algorithm, so far tighter), and the same segment counts.

The map (numba only; ``--map-repeat 0`` skips it): the 100 x 100 speed map (omega in
[10, 60] rad/s, F in [50, 300] N, both ends included, t_end = 5 s) on ``--threads`` threads,
vibrobot's ``map_timing`` example (rayon, in-process) against the numba peer's ``prange`` map,
``--map-repeat`` times each, alternating, best of them. Agreement point by point: how many
points agree within 1e-9 m, 1e-6 m and 1e-4 m, how many have the same segment count, and the
worst points (ill-conditioned points are reported, not hidden; a wrong event sequence shows as
>= 1e-4 m).

    python3 bench/peers/run.py                     # from the repository root (or anywhere)
    python3 bench/peers/run.py --peers numba       # the numba peer only (faster)
    python3 bench/peers/run.py --json > out.json

Exit status 1 if a single-run case disagrees, or a map point differs by more than
``--map-tol`` metres.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.dont_write_bytecode = True  # keep the source tree clean
sys.path.insert(0, str(HERE))

CASES = {
    "base": {"t_end": 5.0},
    "solidworks": {"F": 300.0, "omega": 50.0, "f2": 0.0, "t_end": 5.0},
    "table1-50": {"omega": 50.0, "t_end": 5.0},
}


def fmt_value(v: float) -> str:
    return repr(float(v))


def example(name: str) -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return (target if target.is_absolute() else ROOT / target) / "release" / "examples" / name


def vibrobot(overrides: dict[str, float], path: str, runs: int) -> dict:
    cmd = [str(example("timing"))]
    for k, v in overrides.items():
        cmd += ["--set", f"{k}={fmt_value(v)}"]
    cmd += ["--runs", str(runs), "--path", path]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def time_vibrobot(overrides, path, runs, repeat):
    results = [vibrobot(overrides, path, runs) for _ in range(repeat)]
    per_run = [r["seconds_per_run"] for r in results]
    return results[0], statistics.median(per_run), min(per_run)


def time_peer(peer, overrides, runs, **kw):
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


def single_runs(a, nb, sp) -> list[dict]:
    rows = []
    for name in a.cases:
        ov = CASES[name]
        row = {"case": name, "overrides": ov}
        closed_times, numba_times, numba_core = [], [], []
        closed = None
        if nb is not None:
            nb_res = nb.simulate(ov)  # compiles on first use (or loads the cache)
            nb.time_runs(ov, 10)
        # Alternate vibrobot and numba, one invocation / batch each per repetition.
        for _ in range(a.repeat):
            r = vibrobot(ov, "closed", a.closed_runs)
            closed = closed or r
            closed_times.append(r["seconds_per_run"])
            if nb is not None:
                numba_times.append(nb.time_runs(ov, a.closed_runs))
                numba_core.append(nb.time_runs_compiled(ov, a.closed_runs))
        pick = min if a.stat == "best" else statistics.median
        closed_s = pick(closed_times)
        row.update({
            "vibrobot_closed_us": closed_s * 1e6,
            "vibrobot_closed_us_median": statistics.median(closed_times) * 1e6,
            "vibrobot_closed_us_best": min(closed_times) * 1e6,
            "x2_vibrobot": closed["x2_end"],
            "segments_vibrobot": closed["segments"],
        })
        agree = True
        if nb is not None:
            # Headline: the runs looped inside compiled code, as vibrobot's timing loops
            # inside Rust; also the same runs each called from Python.
            numba_s = pick(numba_core)
            dx2 = abs(nb_res["x2_end"] - closed["x2_end"])
            ok = dx2 <= a.numba_tol and nb_res["segments"] == closed["segments"]
            agree &= ok
            row.update({
                "numba_us": numba_s * 1e6,
                "numba_us_median": statistics.median(numba_core) * 1e6,
                "numba_us_best": min(numba_core) * 1e6,
                "numba_from_python_us": pick(numba_times) * 1e6,
                "numba_from_python_us_median": statistics.median(numba_times) * 1e6,
                "ratio_numba_closed": numba_s / closed_s,
                "x2_numba": nb_res["x2_end"],
                "abs_dx2_numba": dx2,
                "segments_numba": nb_res["segments"],
                "engagements_numba": nb_res["engagements"],
                "guard_evaluations_numba": nb_res["guard_evaluations"],
                "agree_numba": ok,
            })
        if sp is not None:
            numeric, numeric_med, numeric_best = time_vibrobot(ov, "numeric", a.numeric_runs,
                                                               a.repeat)
            res, peer_med, peer_best = time_peer(sp, ov, a.peer_runs, rtol=a.rtol,
                                                 method=a.method)
            best = a.stat == "best"
            numeric_s = numeric_best if best else numeric_med
            peer_s = peer_best if best else peer_med
            dx2 = abs(res.x2_end - closed["x2_end"])
            ok = dx2 <= a.tol
            agree &= ok
            row.update({
                "vibrobot_numeric_us": numeric_s * 1e6,
                "vibrobot_numeric_us_median": numeric_med * 1e6,
                "scipy_ms": peer_s * 1e3,
                "scipy_ms_median": peer_med * 1e3,
                "ratio_scipy_closed": peer_s / closed_s,
                "ratio_scipy_numeric": peer_s / numeric_s,
                "x2_vibrobot_numeric": numeric["x2_end"],
                "x2_scipy": res.x2_end,
                "abs_dx2": dx2,
                "segments_scipy": res.segments,
                "engagements_scipy": res.engagements,
                "immediate_events_scipy": res.immediate_events,
                "rhs_evals_scipy": res.rhs_evals,
                "agree_scipy": ok,
            })
        row["agree"] = agree
        rows.append(row)
    return rows


def read_dump(path: str) -> list[tuple[float, float, float, int]]:
    out = []
    with open(path) as f:
        for line in f:
            _, om, force, x2, seg = line.split()[:5]
            out.append((float(om), float(force), float(x2), int(seg)))
    return out


def speed_map(a, nb) -> dict:
    """The 100 x 100 map on a.threads threads: vibrobot's map_timing and the numba peer,
    alternating, best of a.map_repeat each; point-by-point agreement."""
    nb.set_threads(a.threads)
    om = nb.axis(10.0, 60.0, 100)
    fo = nb.axis(50.0, 300.0, 100)
    t0 = time.perf_counter()
    nb.map(om, fo, 5.0)  # compiles the parallel map (or loads the cache), starts the threads
    warm = time.perf_counter() - t0
    vb_times, nb_times = [], []
    vb_points = None
    res = None
    with tempfile.TemporaryDirectory() as tmp:
        dump = os.path.join(tmp, "vibrobot_map.txt")
        for i in range(a.map_repeat):
            cmd = [str(example("map_timing")), "--threads", str(a.threads), "--repeat", "1"]
            if i == 0:
                cmd += ["--dump", dump]
            out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True,
                                 text=True).stdout
            vb = json.loads(out.strip().splitlines()[-1])
            vb_times.append(vb["best_s"])
            if i == 0:
                vb_points = read_dump(dump)
            t0 = time.perf_counter()
            res = nb.map(om, fo, 5.0)
            nb_times.append(time.perf_counter() - t0)
    x2, seg, status = res
    n = len(x2)
    assert len(vb_points) == n
    diffs = []
    for j in range(n):
        o, f, x2v, sv = vb_points[j]
        assert o == om[j // len(fo)] and f == fo[j % len(fo)], "the grids differ"
        d = abs(float(x2[j]) - x2v) if status[j] == 0 else float("inf")
        diffs.append((d, j, o, f, x2v, float(x2[j]), sv, int(seg[j])))
    within = {tol: sum(1 for d in diffs if d[0] <= tol) for tol in (1e-9, 1e-6, 1e-4)}
    worst = sorted(diffs, key=lambda d: -d[0])[:a.worst]
    pick = min if a.stat == "best" else statistics.median
    vb_s, nb_s = pick(vb_times), pick(nb_times)
    return {
        "points": n, "threads": a.threads, "t_end": 5.0, "repeat": a.map_repeat,
        "vibrobot_s": vb_s, "numba_s": nb_s, "ratio_numba_vibrobot": nb_s / vb_s,
        "vibrobot_s_all": vb_times, "numba_s_all": nb_times, "numba_warmup_s": warm,
        "numba_threading_layer": nb.numba.threading_layer(),
        "within_1e-9": within[1e-9], "within_1e-6": within[1e-6], "within_1e-4": within[1e-4],
        "beyond_map_tol": sum(1 for d in diffs if not d[0] <= a.map_tol),
        "same_segments": sum(1 for d in diffs if d[6] == d[7]),
        "numba_failed_points": int((status != 0).sum()),
        "worst": [{"index": d[1], "omega": d[2], "F": d[3], "x2_vibrobot": d[4],
                   "x2_numba": d[5], "abs_dx2": d[0], "segments_vibrobot": d[6],
                   "segments_numba": d[7]} for d in worst],
    }


def print_table(doc, a):
    m = doc["machine"]
    versions = ", ".join(f"{k} {m[k]}" for k in ("numpy", "scipy", "numba") if k in m)
    print(f"machine: {m['nproc']} CPUs, {m['cpu']}; Python {m['python']}, {versions}; "
          f"load average (1 min) {doc['load_average_1min'][0]:.2f} at start, "
          f"{doc['load_average_1min'][1]:.2f} at end")
    has_sp = "scipy" in a.peers
    has_nb = "numba" in a.peers
    if has_sp:
        print(f"SciPy peer: solve_ivp {a.method}, rtol={a.rtol:g}, atol=rtol*scales, "
              f"|dx2| <= {a.tol:g} m; {a.peer_runs} peer runs")
    if has_nb:
        print(f"numba peer: closed form + certified root isolation, fastmath "
              f"{doc['numba_peer']['fastmath'] or 'off'}; |dx2| <= {a.numba_tol:g} m and the "
              f"same segment count; {a.repeat} batches of {a.closed_runs} runs looped in "
              f"compiled code (and as many called from Python), alternating with vibrobot")
    print(f"times: {a.stat} of {a.repeat} vibrobot invocations ({a.closed_runs} closed-form runs "
          f"each{', ' + str(a.numeric_runs) + ' numeric' if has_sp else ''})")
    hdr = f"{'case':<11} {'closed us/run':>13}"
    if has_nb:
        hdr += (f" {'numba us/run':>12} {'(from Python)':>13} {'numba/closed':>12}"
                f" {'|dx2| numba':>11}")
    if has_sp:
        hdr += (f" {'numeric us/run':>14} {'SciPy ms/run':>12} {'SciPy/closed':>12}"
                f" {'SciPy/numeric':>13} {'|dx2| SciPy':>11}")
    hdr += f" {'segments':>14}"
    print(hdr)
    print("-" * len(hdr))
    for r in doc["cases"]:
        line = f"{r['case']:<11} {r['vibrobot_closed_us']:>13.1f}"
        seg = f"{r['segments_vibrobot']}"
        if has_nb:
            line += (f" {r['numba_us']:>12.1f} {r['numba_from_python_us']:>13.1f}"
                     f" {r['ratio_numba_closed']:>12.2f} {r['abs_dx2_numba']:>11.1e}")
            seg += f"/{r['segments_numba']}"
        if has_sp:
            line += (f" {r['vibrobot_numeric_us']:>14.1f} {r['scipy_ms']:>12.1f}"
                     f" {r['ratio_scipy_closed']:>12.0f} {r['ratio_scipy_numeric']:>13.0f}"
                     f" {r['abs_dx2']:>11.1e}")
            seg += f"/{r['segments_scipy']}"
        line += f" {seg:>14}{'' if r['agree'] else '  DISAGREE'}"
        print(line)
    names = "vibrobot" + ("/numba" if has_nb else "") + ("/SciPy" if has_sp else "")
    print(f"(segments: {names})")
    mp = doc.get("map")
    if mp:
        print()
        print(f"map {mp['points']} points (omega 10..60 rad/s x F 50..300 N, 100 x 100), "
              f"t_end {mp['t_end']:g} s, {mp['threads']} threads, {a.stat} of {mp['repeat']} "
              f"(alternating):")
        print(f"  vibrobot {mp['vibrobot_s']:.3f} s   numba {mp['numba_s']:.3f} s   "
              f"numba/vibrobot {mp['ratio_numba_vibrobot']:.2f}   (numba threading layer "
              f"{mp['numba_threading_layer']}; first map incl. compile/cache load "
              f"{mp['numba_warmup_s']:.1f} s)")
        print(f"  x2 agreement: {mp['within_1e-9']} within 1e-9 m, {mp['within_1e-6']} within "
              f"1e-6 m, {mp['within_1e-4']} within 1e-4 m; same segment count "
              f"{mp['same_segments']}; numba failures {mp['numba_failed_points']}")
        print("  worst points:")
        print(f"  {'omega':>9} {'F':>9} {'x2 vibrobot':>22} {'x2 numba':>22} {'|dx2|':>9} "
              f"{'segments':>9}")
        for w in mp["worst"]:
            print(f"  {w['omega']:>9.4f} {w['F']:>9.4f} {w['x2_vibrobot']:>22.15e} "
                  f"{w['x2_numba']:>22.15e} {w['abs_dx2']:>9.1e} "
                  f"{str(w['segments_vibrobot']) + '/' + str(w['segments_numba']):>9}")
    print(f"({doc['wall_s']:.0f} s)")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peers", nargs="+", default=["scipy", "numba"], choices=["scipy", "numba"])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--closed-runs", type=int, default=2000,
                    help="runs per vibrobot closed-form timing (and per numba batch)")
    ap.add_argument("--numeric-runs", type=int, default=200, help="runs per vibrobot numeric timing")
    ap.add_argument("--repeat", type=int, default=5,
                    help="vibrobot timing invocations per path (and numba batches)")
    ap.add_argument("--peer-runs", type=int, default=20, help="timed SciPy peer runs")
    ap.add_argument("--rtol", type=float, default=1e-10, help="SciPy peer solve_ivp rtol")
    ap.add_argument("--method", default="DOP853", help="SciPy peer solve_ivp method")
    ap.add_argument("--tol", type=float, default=1e-6,
                    help="SciPy agreement required on x2(t_end), m")
    ap.add_argument("--numba-tol", type=float, default=1e-9,
                    help="numba agreement required on x2(t_end), m")
    ap.add_argument("--map-repeat", type=int, default=5,
                    help="timed maps per tool, alternating (0: no map)")
    ap.add_argument("--threads", type=int, default=2, help="threads for the map")
    ap.add_argument("--map-tol", type=float, default=1e-4,
                    help="largest map difference accepted, m (a wrong event sequence)")
    ap.add_argument("--worst", type=int, default=10, help="worst map points listed")
    ap.add_argument("--stat", choices=["best", "median"], default="best",
                    help="statistic of the repetitions used in the table and ratios")
    ap.add_argument("--json", action="store_true", help="print JSON instead of the table")
    a = ap.parse_args()

    examples = ["timing"] + (["map_timing"] if "numba" in a.peers and a.map_repeat > 0 else [])
    cmd = ["cargo", "build", "--release", "-q", "-p", "vibrobot-core"]
    for e in examples:
        cmd += ["--example", e]
    subprocess.run(cmd, cwd=ROOT, check=True)
    sp = nb = None
    if "scipy" in a.peers:
        import scipy_two_mass as sp  # noqa: E402
    if "numba" in a.peers:
        os.environ.setdefault("NUMBA_NUM_THREADS", str(max(a.threads, os.cpu_count() or 1)))
        import numba_two_mass as nb  # noqa: E402
    t_start = time.perf_counter()
    load_start = os.getloadavg()[0]
    rows = single_runs(a, nb, sp)
    mp = speed_map(a, nb) if nb is not None and a.map_repeat > 0 else None
    import numpy
    machine = {"nproc": os.cpu_count(), "cpu": cpu_model(), "python": platform.python_version(),
               "numpy": numpy.__version__}
    doc = {"machine": machine}
    if sp is not None:
        import scipy
        machine["scipy"] = scipy.__version__
        doc["peer"] = {"method": a.method, "rtol": a.rtol,
                       "atol": "rtol * [delta, delta*omega, delta, delta*omega]",
                       "nudge_s": 1e-12, "timed_runs": a.peer_runs}
    if nb is not None:
        machine["numba"] = nb.numba.__version__
        doc["numba_peer"] = {"fastmath": sorted(nb.FAST), "runs_per_batch": a.closed_runs,
                             "batches": a.repeat}
    doc.update({
        "vibrobot": {"closed_runs": a.closed_runs, "numeric_runs": a.numeric_runs,
                     "repeat": a.repeat},
        "statistic": a.stat + " of the repetitions (vibrobot: of the per-invocation means)",
        "tolerance_m": a.tol,
        "numba_tolerance_m": a.numba_tol,
        "cases": rows,
    })
    if mp is not None:
        doc["map"] = mp
    doc["load_average_1min"] = [load_start, os.getloadavg()[0]]
    doc["wall_s"] = time.perf_counter() - t_start
    if a.json:
        print(json.dumps(doc, indent=2))
    else:
        print_table(doc, a)
    ok = all(r["agree"] for r in rows) and (mp is None or mp["beyond_map_tol"] == 0)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
