"""Shared fixtures: the repository's example requests and the command line to compare
responses with."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
from typing import Any

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def example(name: str) -> dict[str, Any]:
    """An example request of examples/ as a dict."""
    with open(EXAMPLES / name, encoding="utf-8") as f:
        return json.load(f)


def simulate_examples() -> list[str]:
    """The simulate requests of examples/ (every file but the plan_* and track_* ones)."""
    names = sorted(
        p.name
        for p in EXAMPLES.glob("*.json")
        if not p.name.startswith(("plan_", "track_"))
    )
    assert names, "no simulate example found"
    return names


def plan_examples() -> list[str]:
    """The plan requests of examples/."""
    names = sorted(p.name for p in EXAMPLES.glob("plan_*.json"))
    assert names, "no plan example found"
    return names


def cli_path() -> str:
    """The `chaplygin` binary (CHAPLYGIN_CLI); skips when it is not there."""
    path = os.environ.get("CHAPLYGIN_CLI")
    if not path or not os.path.exists(path):
        pytest.skip("CHAPLYGIN_CLI not set to the chaplygin binary (scripts/test sets it)")
    return path


@pytest.fixture(scope="session")
def cli_error():
    """Runs the `chaplygin` binary on arguments and stdin that it must refuse (exit
    status 1) and returns its one line of standard error; skips without the binary."""
    path = cli_path()

    def run(args: list[str], stdin: str = "") -> str:
        done = subprocess.run([path, *args], input=stdin, capture_output=True, text=True)
        assert done.returncode == 1, done.stdout + done.stderr
        return done.stderr.strip()

    return run


@pytest.fixture(scope="session")
def cli():
    """Runs the `chaplygin` binary (CHAPLYGIN_CLI, which scripts/test sets to the one
    cargo test built) on arguments and stdin; skips when it is not there."""
    path = cli_path()

    def run(args: list[str], stdin: str = "") -> str:
        done = subprocess.run(
            [path, *args], input=stdin, capture_output=True, text=True, check=True
        )
        return done.stdout

    return run
