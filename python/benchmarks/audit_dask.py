"""Throughput of the Dask audit: the default audit set (every built-in system on every
built-in surface) at N samples, on a LocalCluster of 1 and of 2 worker processes (one
thread each, shards = 4 x workers), against the one-process run on 1 and 2 threads;
checks each merged report against the one-process one (timings aside) and prints the
wall times. Run: python python/benchmarks/audit_dask.py [N]."""

from __future__ import annotations

import sys
import time

import distributed

import chaplygin
import chaplygin.dask

TIMING = ("seconds", "samples_per_second", "eval_seconds")


def untimed(report: chaplygin.AuditReport) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in TIMING} for r in report.rows]


def main() -> None:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
    rows = len(chaplygin.audit(samples=1).rows)
    reference = None
    for threads in (1, 2):
        t0 = time.perf_counter()
        report = chaplygin.audit(samples=samples, threads=threads)
        wall = time.perf_counter() - t0
        reference = reference or untimed(report)
        print(f"one process, {threads} thread(s): {wall:.2f} s, "
              f"{rows * samples / wall:.3e} samples/s")
    for workers in (1, 2):
        with distributed.LocalCluster(n_workers=workers, threads_per_worker=1,
                                      processes=True, dashboard_address=None) as cluster:
            with distributed.Client(cluster) as client:
                # Warm the workers (import, first call) outside the timing.
                chaplygin.dask.audit(samples=workers, shards=workers, client=client,
                                     threads=1)
                t0 = time.perf_counter()
                report = chaplygin.dask.audit(samples=samples, shards=4 * workers,
                                              client=client, threads=1)
                wall = time.perf_counter() - t0
        assert untimed(report) == reference, "merged report differs"
        print(f"dask, {workers} worker process(es): {wall:.2f} s, "
              f"{rows * samples / wall:.3e} samples/s (report equal to one process)")


if __name__ == "__main__":
    main()
