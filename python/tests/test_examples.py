"""The Python examples run."""

import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"


def test_fig8_draws_the_figure(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig8.png"
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "fig8.py"), "--points", "6", "--out", str(out)],
        capture_output=True, text=True, check=True,
    )
    assert "12 runs" in done.stdout
    assert out.stat().st_size > 10_000
