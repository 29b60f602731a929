"""simulate, plan, brackets and stlc: the api's responses, as the command line writes
them, with the states as numpy arrays."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chaplygin
from conftest import EXAMPLES, example, plan_examples, simulate_examples


NAMES = {
    "knife_edge": chaplygin.KnifeEdge(chaplygin.Plane()).state_names,
    "rolling_disk": chaplygin.RollingDisk(chaplygin.Plane(), 1.0).state_names,
    "rolling_sphere": chaplygin.RollingSphere(chaplygin.Plane(), 1.0).state_names,
}
# A dynamic extension's state: the kinematic state, then the kinematic controls as rates;
# the ball under gravity: contact point, attitude, angular velocity (docs/systems.md).
NAMES["knife_edge_dynamic"] = (
    NAMES["knife_edge"] + chaplygin.KnifeEdge(chaplygin.Plane()).control_names)
NAMES["rolling_sphere_dynamic"] = (
    NAMES["rolling_sphere"] + chaplygin.RollingSphere(chaplygin.Plane(), 1.0).control_names)
NAMES["ball_gravity"] = NAMES["rolling_sphere"][:12] + ["Omega1", "Omega2", "Omega3"]


def component(state: dict, name: str) -> float:
    """One named ambient coordinate (`x2`, `heading1`, `R21`, `roll_rate`) of a
    response state, read from its JSON fields."""
    if name.startswith("R"):
        return state["attitude"][int(name[1]) - 1][int(name[2]) - 1]
    if name in ("roll_rate", "steer_rate", "speed", "turn_rate", "omega1", "omega2"):
        return state[name]
    if name.startswith("Omega"):
        return state["angular_velocity"][int(name[-1]) - 1]
    part, i = name[:-1], int(name[-1]) - 1
    if part in ("x", "heading"):
        return state[part][i]
    return state["frame"][part][i]


def vector(system: str, state: dict) -> list[float]:
    """A response state in the order of the system's `state_names`."""
    return [component(state, n) for n in NAMES[system]]


@pytest.mark.parametrize("name", simulate_examples())
def test_simulate_examples_arrays_and_dict(name: str) -> None:
    request = example(name)
    run = chaplygin.simulate(request)
    state_vector = lambda s: vector(request["system"], s)  # noqa: E731
    d = run.to_dict()
    assert d == json.loads(run.to_json())
    k = len(d["trajectory"])
    assert run.t.shape == (k,) and run.t.dtype == np.float64
    assert run.states.shape[0] == k
    # The arrays are the response's numbers, bit for bit.
    assert run.t.tolist() == [p["t"] for p in d["trajectory"]]
    assert run.states.tolist() == [state_vector(p) for p in d["trajectory"]]
    assert run.final_state.tolist() == state_vector(d["final"])
    assert run.segment_ends.tolist() == [state_vector(s) for s in d["segment_ends"]]
    assert (run.steps, run.rejected_steps, run.evaluations) == (
        d["steps"], d["rejected_steps"], d["evaluations"])


@pytest.mark.parametrize("name", simulate_examples() + plan_examples())
def test_responses_are_the_command_lines(name: str, cli) -> None:
    command = "plan" if name.startswith("plan_") else "simulate"
    request = example(name)
    result = (chaplygin.plan if command == "plan" else chaplygin.simulate)(request)
    assert result.to_json() == cli([command, str(EXAMPLES / name)]).rstrip("\n")
    pretty = cli([command, str(EXAMPLES / name), "--pretty"]).rstrip("\n")
    assert result.to_json(pretty=True) == pretty


def test_keywords_and_objects_make_the_same_request() -> None:
    request = example("knife_edge_torus.json")
    by_dict = chaplygin.simulate(request).to_dict()
    fields = {k: v for k, v in request.items() if k not in ("system", "surface")}
    by_keywords = chaplygin.simulate(
        system="knife_edge", surface=request["surface"], **fields).to_dict()
    surface = chaplygin.Torus(major_radius=5.0, minor_radius=2.0)
    by_objects = chaplygin.simulate(system=chaplygin.KnifeEdge(surface), **fields).to_dict()
    fields["start"] = {k: np.array(v) for k, v in fields["start"].items()}
    by_arrays = chaplygin.simulate(system=chaplygin.KnifeEdge(surface), **fields).to_dict()
    assert by_dict == by_keywords == by_objects == by_arrays


@pytest.mark.parametrize("name", plan_examples())
def test_plans_integrate_to_their_goal(name: str) -> None:
    request = example(name)
    result = chaplygin.plan(request)
    state_vector = lambda s: vector(request["system"], s)  # noqa: E731
    d = result.to_dict()
    m = len(d["segments"])
    assert result.durations.tolist() == [s["duration"] for s in d["segments"]]
    assert result.waypoints.shape[0] == m
    assert result.waypoints.tolist() == [state_vector(s) for s in d["waypoints"]]
    assert result.start.tolist() == state_vector(d["start"])
    assert result.goal.tolist() == state_vector(d["goal"])
    assert result.segments == d["segments"] and result.info == d["info"]
    assert result.flags == d["flags"] and result.error == d["error"]
    # The segments are a simulate schedule as they are: integrate them from the start
    # planned from and compare with the plan's own integration.
    replay = {
        "system": request["system"],
        "surface": request["surface"],
        "start": d["start"],
        "segments": [{"duration": s["duration"], "controls": s["controls"]}
                     for s in d["segments"]],
    }
    for key in ("disk_radius", "ball_radius"):
        if key in request:
            replay[key] = request[key]
    run = chaplygin.simulate(replay)
    # Both integrate the same segments with DOP853 at rtol = atol = 1e-12 (the plan's
    # verification may use closed forms): they agree far below the plan's error scale.
    np.testing.assert_allclose(run.final_state, result.final_state, atol=1e-7)
    position = np.linalg.norm(run.final_state[:3] - result.goal[:3])
    assert position < 1e-6, position


def test_request_errors_name_the_field() -> None:
    request = example("knife_edge_torus.json")
    request["segments"][0]["controls"]["speed"] = "fast"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate(request)
    assert caught.value.field == "segments[0].controls.speed"
    assert str(caught.value).startswith("segments[0].controls.speed: ")
    assert "\n" not in str(caught.value)
    assert isinstance(caught.value, chaplygin.Error)

    request = example("knife_edge_torus.json")
    request["start"]["x"] = [9.0, 0.0, 0.0]
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate(request)
    assert caught.value.field is not None and caught.value.field.startswith("start")

    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate({"system": "knife_edge"})
    assert caught.value.field == "request"


def test_error_messages_are_the_command_lines(cli) -> None:
    request = example("knife_edge_torus.json")
    request["surface"]["minor_radius"] = -2.0
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate(request)
    import subprocess
    import os
    done = subprocess.run([os.environ["CHAPLYGIN_CLI"], "simulate", "-"],
                          input=json.dumps(request), capture_output=True, text=True)
    assert done.returncode == 1
    assert done.stderr.strip().endswith(str(caught.value)), (done.stderr, str(caught.value))


def test_plan_errors_are_plan_errors() -> None:
    # The knife edge cannot reach a point off the plane it lives on: the geodesic
    # planner has nothing to shoot at, and the goal is refused as off Q.
    request = example("plan_knife_edge_plane.json")
    request["goal"]["x"] = [0.0, 0.0, 1.0]
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.plan(request)
    assert caught.value.field is not None and caught.value.field.startswith("goal")
    assert isinstance(caught.value, chaplygin.PlanError)


def test_integration_errors() -> None:
    request = example("knife_edge_torus.json")
    request["integrator"]["max_steps"] = 3
    with pytest.raises(chaplygin.IntegrationError) as caught:
        chaplygin.simulate(request)
    assert caught.value.field is None
    assert str(caught.value).startswith("integration failed")


def test_exception_hierarchy() -> None:
    for cls in (chaplygin.RequestError, chaplygin.IntegrationError,
                chaplygin.NonFiniteError, chaplygin.ManifoldError):
        assert issubclass(cls, chaplygin.Error)
    assert issubclass(chaplygin.PlanError, chaplygin.RequestError)
    assert issubclass(chaplygin.Error, Exception)


HEISENBERG = {
    "name": "heisenberg",
    "state": ["x", "y", "z"],
    "parameters": {"a": 1.0},
    "drift": ["0", "0", "0"],
    "controls": [["1", "0", "-a*y/2"], ["0", "1", "a*x/2"]],
    "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
    "equilibrium": {"x": 0, "y": 0, "z": 0},
}


def test_brackets_rank_and_report(tmp_path) -> None:
    report = chaplygin.brackets(HEISENBERG, depth=2, at={"x": 0.3, "y": -0.1})
    assert report.rank == 3 and report.full_rank and report.depth == 2
    d = report.to_dict()
    assert d == json.loads(report.to_json())
    assert d["at"] == [0.3, -0.1, 0.0]
    g1g2 = next(b for b in d["brackets"] if b["bracket"] == "[g1,g2]")
    assert g1g2["value"] == [0.0, 0.0, 1.0]
    assert report.singular_values == d["rank"]["singular_values"]
    # A file, and the text form of --at.
    path = tmp_path / "heisenberg.json"
    path.write_text(json.dumps(HEISENBERG))
    assert chaplygin.brackets(path, depth=2, at="x=0.3,y=-0.1").to_dict() == d
    assert chaplygin.brackets(str(path), depth=2, at="x=0.3,y=-0.1").to_dict() == d


def test_brackets_of_built_in_systems() -> None:
    ball = chaplygin.RollingSphere(chaplygin.Sphere(2.0), 1.0)
    report = chaplygin.brackets(ball, depth=3, at={})
    assert report.full_rank
    by_dict = chaplygin.brackets(
        {"system": "rolling_sphere", "surface": {"type": "sphere", "radius": 2.0},
         "ball_radius": 1.0}, depth=3, at={})
    assert by_dict.to_dict() == report.to_dict()


def test_stlc() -> None:
    bad = {"name": "x2' = x1^2", "state": ["x1", "x2"], "drift": ["0", "x1^2"],
           "controls": [["1", "0"]], "equilibrium": {"x1": 0, "x2": 0}}
    report = chaplygin.stlc(bad, depth=3)
    assert report.verdict == "not shown" and report.to_dict()["verdict"] == "not shown"
    assert "[g1,[g1,f]]" in str(report)
    disk = chaplygin.RollingDisk(chaplygin.Plane(), 0.2)
    held = chaplygin.stlc(disk, depth=3, at={"roll_rate": 0, "steer_rate": 0})
    assert "verdict: sufficient condition holds" in str(held)
    assert held.accessibility_rank == held.dimension


def test_brackets_and_stlc_match_the_command_line(cli, tmp_path) -> None:
    path = tmp_path / "heisenberg.json"
    path.write_text(json.dumps(HEISENBERG))
    args = ["--depth", "2", "--at", "x=0.3,y=-0.1"]
    report = chaplygin.brackets(path, depth=2, at="x=0.3,y=-0.1")
    assert str(report).rstrip("\n") == cli(["brackets", str(path), *args]).rstrip("\n")
    assert report.to_json() == cli(["brackets", str(path), *args, "--json"]).rstrip("\n")
    assert json.loads(report.to_json(pretty=False)) == report.to_dict()
    s = chaplygin.stlc(path, depth=2)
    assert str(s).rstrip("\n") == cli(["stlc", str(path), "--depth", "2"]).rstrip("\n")
    assert s.to_json() == cli(["stlc", str(path), "--depth", "2", "--json"]).rstrip("\n")


def test_bracket_option_errors() -> None:
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.brackets(HEISENBERG, tolerance=1.5)
    assert caught.value.field == "tolerance"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.brackets(HEISENBERG, at={"x": float("nan")})
    assert caught.value.field == "at"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.brackets({**HEISENBERG, "controls": [["1", "0", "w"]]})
    assert caught.value.field == "spec"
    with pytest.raises(FileNotFoundError):
        chaplygin.brackets("/nonexistent/spec.json")
