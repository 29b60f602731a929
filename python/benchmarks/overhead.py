"""The cost of calling through Python, per call, above the api call itself measured in
Rust (`chaplygin._chaplygin._rust_seconds`: the same request read by the api and run,
each call timed alone, no Python in the loop), in one process on one machine:

- `plan` of Example 3.4.2 (examples/plan_knife_edge_plane.json);
- `simulate` of the T = 1000 torus run (chaplygin_integrator::reference::torus_knife_edge:
  the knife edge on the torus R = 5, r = 2, DOP853 at 1e-12 with projection), without
  samples and with sample_dt = 0.1 (10 001 samples, returned as numpy arrays: no Python
  object per sample).

Calls are timed one by one, Rust and Python interleaved in rounds so that a burst of
load from other processes hits both alike; the figures are the minimum and the median
over all calls. Run: python overhead.py [rounds]."""

from __future__ import annotations

import json
import pathlib
import statistics
import sys
import time

import chaplygin as ch
from chaplygin import _chaplygin

ROOT = pathlib.Path(__file__).resolve().parents[2]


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


def main(rounds: int) -> None:
    with open(ROOT / "examples" / "plan_knife_edge_plane.json", encoding="utf-8") as f:
        example_3_4_2 = json.load(f)
    cases = [
        ("plan, Example 3.4.2", "plan", ch.plan, example_3_4_2, 200),
        ("simulate, torus T = 1000, no samples", "simulate", ch.simulate, torus_run(None), 2),
        ("simulate, torus T = 1000, sample_dt = 0.1", "simulate", ch.simulate, torus_run(0.1), 2),
    ]
    print("| call | Rust (api) min / median | through Python min / median | overhead (medians) | ratio (medians) |")
    print("|---|---|---|---|---|")
    for label, command, call, request, calls in cases:
        rust: list[float] = []
        python: list[float] = []
        for _ in range(rounds):
            rust += _chaplygin._rust_seconds(command, request, calls)
            for _ in range(calls):
                start = time.perf_counter()
                call(request)
                python.append(time.perf_counter() - start)
        r, p = statistics.median(rust), statistics.median(python)
        unit, scale = ("us", 1e6) if r < 1e-3 else ("ms", 1e3)
        print(f"| {label} | {min(rust) * scale:.2f} / {r * scale:.2f} {unit} | "
              f"{min(python) * scale:.2f} / {p * scale:.2f} {unit} | "
              f"{(p - r) * 1e6:.1f} us | {p / r:.3f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10)
