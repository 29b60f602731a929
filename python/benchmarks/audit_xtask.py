"""The audit through Python against `cargo xtask controllability-audit` on the same
specs, samples, seed and threads: the wall time of each (the xtask binary's whole run,
start-up included, and the Python call alone), alternated, the minimum over `repeats`
rounds each (other processes share the cores), and the two reports compared apart from
their timing fields.

Run: python audit_xtask.py XTASK_BINARY [samples] [repeats] [threads]
(XTASK_BINARY: the release build, `cargo build --release -p xtask` puts it at
target/release/xtask)."""

from __future__ import annotations

import json
import math
import pathlib
import subprocess
import sys
import tempfile
import time

import chaplygin as ch

ROOT = pathlib.Path(__file__).resolve().parents[2]
TIMING = ("seconds", "samples_per_second", "eval_seconds")


def untimed(report: dict) -> list[dict]:
    return [{k: v for k, v in row.items() if k not in TIMING} for row in report["rows"]]


def main(xtask: str, samples: int, repeats: int, threads: int) -> None:
    specs = [str(p) for p in sorted((ROOT / "examples" / "systems").glob("*.json"))]
    rust, python = math.inf, math.inf
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "audit.json"
        for _ in range(repeats):
            start = time.perf_counter()
            subprocess.run([xtask, "controllability-audit", "--quiet", "--samples", str(samples),
                            "--threads", str(threads), "--json", str(out), *specs],
                           check=True, capture_output=True)
            rust = min(rust, time.perf_counter() - start)
            start = time.perf_counter()
            report = ch.audit(specs, samples=samples, threads=threads)
            python = min(python, time.perf_counter() - start)
        by_xtask = json.loads(out.read_text())
    same = untimed(by_xtask) == untimed(report.to_dict())
    print(f"{len(specs)} system files x {samples} samples, {threads} thread(s), "
          f"min of {repeats}: xtask {rust:.3f} s, Python {python:.3f} s, "
          f"ratio {python / rust:.3f}; reports equal apart from timing: {same}")
    # The default set of built-in systems (no spec files), the same way.
    rust, python = math.inf, math.inf
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "audit.json"
        for _ in range(repeats):
            start = time.perf_counter()
            subprocess.run([xtask, "controllability-audit", "--quiet", "--samples", str(samples),
                            "--threads", str(threads), "--json", str(out)],
                           check=True, capture_output=True)
            rust = min(rust, time.perf_counter() - start)
            start = time.perf_counter()
            report = ch.audit(samples=samples, threads=threads)
            python = min(python, time.perf_counter() - start)
        by_xtask = json.loads(out.read_text())
    same = untimed(by_xtask) == untimed(report.to_dict())
    print(f"default set ({len(report.rows)} systems) x {samples} samples, {threads} thread(s), "
          f"min of {repeats}: xtask {rust:.3f} s, Python {python:.3f} s, "
          f"ratio {python / rust:.3f}; reports equal apart from timing: {same}")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[0], int(args[1]) if len(args) > 1 else 20000,
         int(args[2]) if len(args) > 2 else 5, int(args[3]) if len(args) > 3 else 1)
