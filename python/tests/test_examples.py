"""The examples of python/examples, each run with MPLBACKEND=Agg into a temporary PNG."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).resolve().parents[1] / "examples").glob("*.py"))


def test_there_are_examples() -> None:
    assert len(EXAMPLES) == 4


@pytest.mark.parametrize("script", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs_and_draws(script: pathlib.Path, tmp_path) -> None:
    out = tmp_path / f"{script.stem}.png"
    done = subprocess.run([sys.executable, str(script), str(out)], cwd=tmp_path,
                          env={**os.environ, "MPLBACKEND": "Agg"}, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 10_000
    # A PNG.
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
