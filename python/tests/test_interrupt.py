"""Ctrl-C stops every long call, promptly, with KeyboardInterrupt.

Each call runs in a child interpreter (SIGINT at Python's default handler) that prints a line
just before starting; the test sends SIGINT a second later and expects the child to end with
KeyboardInterrupt within a few seconds. Uninterrupted, every one of these calls would run for
minutes.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

CALLS = {
    # 10^6 points of 5 s: about a minute per core.
    "sweep": 'vibrobot.sweep({"omega": np.linspace(10, 60, 1000), "F": np.linspace(50, 300, 1000)})',
    "sweep on one thread": 'vibrobot.sweep({"omega": np.linspace(10, 60, 1000), "F": np.linspace(50, 300, 1000)}, threads=1)',
    "optimize": 'vibrobot.optimize({"F": (0, 300), "omega": (1, 120)}, budget=10**5)',
    "control": "vibrobot.control(0.05, points=1000)",
    # 5e9 time steps in one run.
    "one long run": 'vibrobot.simulate(method="timestep", dt=1e-9, record=False)',
    # A run of 10^6 s on the closed form (about 5 million periods, half a minute and more).
    "one long recorded run": "vibrobot.simulate(t_end=1e6)",
}


@pytest.mark.parametrize("call", CALLS.values(), ids=list(CALLS))
def test_ctrl_c_stops_a_long_call(call):
    code = f"import numpy as np, vibrobot\nprint('started', flush=True)\n{call}\nprint('finished', flush=True)\n"
    child = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(1.0)
        assert child.poll() is None, "the call ended before the signal"
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=10)
        stopped_after = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert "finished" not in out
    assert child.returncode != 0
    assert "KeyboardInterrupt" in err, err
    assert stopped_after < 5.0, stopped_after


def test_a_call_without_a_signal_is_not_slowed_by_the_watch():
    # The watch looks at signals every 50 ms of a run: a short run returns at once, and many
    # in a row take no longer than their runs.
    import vibrobot

    started = time.monotonic()
    for _ in range(200):
        vibrobot.simulate(t_end=0.05, record=False)
    assert time.monotonic() - started < 2.0


def test_a_run_off_the_main_thread_is_not_watched():
    # Signal handlers run on the main thread only: a run on another thread never waits for
    # the GIL to look for them, and gives the same result.
    import threading

    import vibrobot

    here = vibrobot.simulate(t_end=1, record=False).summary()
    there = {}
    worker = threading.Thread(target=lambda: there.update(vibrobot.simulate(t_end=1, record=False).summary()))
    worker.start()
    worker.join()
    assert there == here
