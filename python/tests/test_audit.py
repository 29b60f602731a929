"""The audit: the api's run and exact merge, and the same audit split into shards on a
Dask LocalCluster of two worker processes, equal to a one-process run of the same seed
bit for bit apart from the timing fields."""

from __future__ import annotations

import pickle

import pytest

import distributed

import chaplygin
import chaplygin.dask

TIMING = ("seconds", "samples_per_second", "eval_seconds")

HEISENBERG = {
    "name": "heisenberg",
    "state": ["x", "y", "z"],
    "parameters": {"a": 1.0},
    "drift": ["0", "0", "0"],
    "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]],
    "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
}

SPECS = [
    chaplygin.RollingSphere(chaplygin.Sphere(2.0), 1.0),
    chaplygin.KnifeEdge(chaplygin.Torus(5.0, 2.0)),
    {"system": "rolling_disk", "surface": {"type": "ellipsoid"}, "disk_radius": 0.25},
    HEISENBERG,
]


def untimed(report: chaplygin.AuditReport) -> list[dict]:
    """The rows without their timing fields."""
    rows = report.to_dict()["rows"]
    assert rows, "empty report"
    return [{k: v for k, v in row.items() if k not in TIMING} for row in rows]


def test_shards_merge_to_the_whole_run(tmp_path) -> None:
    whole = chaplygin.audit(SPECS, samples=1500, seed=3)
    assert [r["system"] for r in whole.rows] == [
        "rolling_sphere", "knife_edge", "rolling_disk", "heisenberg"]
    assert all(r["total_samples"] == 1500 for r in whole.rows)
    assert whole.all_full_rank
    shards = [chaplygin.audit(SPECS, samples=1500, seed=3, shard=f"{i}/3") for i in range(3)]
    # A report crosses processes as its JSON, exactly.
    shards = [pickle.loads(pickle.dumps(s)) for s in reversed(shards)]
    merged = chaplygin.merge(shards)
    assert untimed(merged) == untimed(whole)
    assert chaplygin.AuditReport.from_json(whole.to_json()).to_json() == whole.to_json()
    assert "| rolling_sphere | sphere(R=2) |" in str(whole)
    # A spec file by path: the row names it.
    path = tmp_path / "heisenberg.json"
    path.write_text(__import__("json").dumps(HEISENBERG))
    by_path = chaplygin.audit([path], samples=100, seed=3)
    assert by_path.rows[0]["spec"] == str(path)
    # One spec alone is a list of one.
    assert untimed(chaplygin.audit(path, samples=100, seed=3)) == untimed(by_path)
    alone = chaplygin.audit(SPECS[1], samples=100, seed=3)
    assert untimed(alone) == untimed(chaplygin.audit(SPECS[1:2], samples=100, seed=3))


def test_audit_errors() -> None:
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.audit(SPECS, samples=0)
    assert caught.value.field == "samples"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.audit(SPECS, samples=10, shard="3/2")
    assert caught.value.field is not None and "shard" in caught.value.field
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.audit([{"system": "rolling_sphere", "surface": {"type": "sphere", "radius": -1},
                          "ball_radius": 1.0}])
    assert caught.value.field is not None and caught.value.field.startswith("systems[0]")
    with pytest.raises(chaplygin.RequestError):
        chaplygin.merge([chaplygin.audit(SPECS, samples=10, shard="0/2")])


def test_dask_audit_on_two_worker_processes_equals_one_process() -> None:
    whole = chaplygin.audit(SPECS, samples=4000, seed=11)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            workers = client.scheduler_info()["workers"]
            assert len(workers) == 2
            merged = chaplygin.dask.audit(SPECS, samples=4000, shards=4, client=client,
                                          seed=11, threads=1)
            assert untimed(merged) == untimed(whole)
            # The current client is the default.
            again = chaplygin.dask.audit(SPECS, samples=4000, shards=2, seed=11, threads=1)
            assert untimed(again) == untimed(whole)
