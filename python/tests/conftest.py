"""Shared fixtures: the `vibrobot` command line the Python results are compared with."""

import os
import pathlib
import subprocess
import threading

import pandas as pd
import pytest

# Exact floats from the CLI's shortest round-trip numbers: pandas 3 parses them exactly by
# default (and deprecates the option); older pandas need it.
EXACT = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli():
    """A function running the `vibrobot` binary (``$VIBROBOT_CLI``, else the workspace's release
    or debug build) and returning its completed process."""
    candidates = [os.environ.get("VIBROBOT_CLI")] + [
        str(REPO / "target" / p / "vibrobot") for p in ("release", "debug")
    ]
    exe = next((c for c in candidates if c and os.path.isfile(c)), None)
    if exe is None:
        pytest.fail("no vibrobot binary: build it (cargo build --release -p vibrobot-cli) or set VIBROBOT_CLI")

    def run(*args, check=True):
        return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=check)

    return run


def ticks_while(call):
    """How often a pure-Python thread got to run while `call()` ran in this one: many ticks mean
    the call released the GIL."""
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)

    counter = threading.Thread(target=count)
    counter.start()
    try:
        call()
    finally:
        done.set()
        counter.join()
    return len(ticks)
