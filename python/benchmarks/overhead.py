"""The cost of calling through Python, per call, above the api call itself measured in
Rust (`chaplygin._chaplygin._rust_seconds`, the same request read by the api and run, no
Python in the loop), in one process on one machine:

- `plan` of Example 3.4.2 (examples/plan_knife_edge_plane.json);
- `simulate` of the T = 1000 torus run (chaplygin_integrator::reference::torus_knife_edge:
  the knife edge on the torus R = 5, r = 2, DOP853 at 1e-12 with projection), without
  samples and with sample_dt = 0.1 (10 001 samples, returned as numpy arrays).

Each figure is the minimum over `repeats` rounds (other processes share the cores: the
minimum is the run least disturbed by them). Run: python overhead.py [repeats]."""

from __future__ import annotations

import json
import math
import pathlib
import sys
import time

import chaplygin as ch
from chaplygin import _chaplygin

ROOT = pathlib.Path(__file__).resolve().parents[2]


def python_seconds(call, request, calls: int, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(calls):
            call(request)
        best = min(best, (time.perf_counter() - start) / calls)
    return best


def torus_run(sample_dt: float | None) -> dict:
    request = {
        "system": "knife_edge",
        "surface": {"type": "torus", "major_radius": 5.0, "minor_radius": 2.0},
        "start": {"x": [7.0, 0.0, 0.0], "heading": [0.0, 0.5 ** 0.5, 0.5 ** 0.5]},
        "segments": [{"duration": 1000.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}],
        "integrator": {"method": "dop853", "rtol": 1e-12, "atol": 1e-12},
    }
    if sample_dt is not None:
        request["sample_dt"] = sample_dt
    return request


def main(repeats: int) -> None:
    with open(ROOT / "examples" / "plan_knife_edge_plane.json", encoding="utf-8") as f:
        example_3_4_2 = json.load(f)
    cases = [
        ("plan, Example 3.4.2", "plan", ch.plan, example_3_4_2, 2000),
        ("simulate, torus T = 1000, no samples", "simulate", ch.simulate, torus_run(None), 20),
        ("simulate, torus T = 1000, sample_dt = 0.1", "simulate", ch.simulate, torus_run(0.1), 20),
    ]
    print("| call | Rust (api) | through Python | overhead per call | ratio |")
    print("|---|---|---|---|---|")
    for label, command, call, request, calls in cases:
        # Interleaved, so that a burst of load hits both alike.
        rust, python = math.inf, math.inf
        for _ in range(repeats):
            rust = min(rust, min(_chaplygin._rust_seconds(command, request, calls, 1)))
            python = min(python, python_seconds(call, request, calls, 1))
        print(f"| {label} | {rust * 1e6:.1f} us | {python * 1e6:.1f} us | "
              f"{(python - rust) * 1e6:.1f} us | {python / rust:.3f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 7)
