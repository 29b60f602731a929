"""The controllability audit on a Dask cluster: ``audit(specs, samples, shards, client)``
runs the audit's seeded shards as Dask tasks (``dask.distributed``) and joins their
reports with the api's exact merge, so the result equals a one-process run of the same
seed, bit for bit apart from the timing fields (``seconds``, ``samples_per_second``,
``eval_seconds``).

Spec files given by path must be readable by the workers (a shared file system); dicts
and ``System`` objects travel with the task.
"""

from __future__ import annotations

from typing import Any

from . import AuditReport, _audit_options, _audit_specs, _chaplygin, merge

__all__ = ["audit"]


def _shard(specs: Any, options: dict[str, Any], threads: int) -> AuditReport:
    """One shard's report (run on a worker)."""
    return _chaplygin.audit(specs, options, threads)


def audit(
    specs: Any = None,
    samples: int | None = None,
    shards: int = 2,
    client: Any = None,
    *,
    depth: int | None = None,
    seed: int | None = None,
    tolerance: float | None = None,
    threads: int = 0,
) -> AuditReport:
    """The audit of ``specs`` (as ``chaplygin.audit``) split into ``shards`` seeded shards
    (``shard="i/shards"``), each a task on the Dask ``client`` (None: the current
    client, ``distributed.get_client()``), merged exactly. ``threads`` per task (0: one
    per core of the worker; give 1 with one worker process per core)."""
    if client is None:
        from distributed import get_client

        client = get_client()
    plain = _audit_specs(specs)
    futures = [
        client.submit(
            _shard,
            plain,
            _audit_options(samples=samples, depth=depth, seed=seed, tolerance=tolerance,
                           shard=f"{i}/{shards}"),
            threads,
            pure=False,
        )
        for i in range(shards)
    ]
    reports: list[AuditReport] = client.gather(futures)
    return merge(reports)
