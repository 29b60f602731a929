"""The dynamic models through Python: the knife edge and the rolling sphere with dynamic
extension (simulate and rest-to-rest plans) and the ball under gravity, as the command
line runs them, with the states as numpy arrays in the systems' ambient order."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chaplygin
from conftest import EXAMPLES, example

# (example, ambient dimension: knife edge 6 + 2 rates, ball 18 + 2 rates, (x, R, Omega)).
SIMULATE = [
    ("knife_edge_dynamic_sphere.json", 8),
    ("rolling_sphere_dynamic_plane.json", 20),
    ("ball_gravity_bowl.json", 15),
]
PLAN = [
    ("plan_knife_edge_dynamic.json", 8, ("speed", "turn_rate")),
    ("plan_rolling_sphere_dynamic.json", 20, ("omega1", "omega2")),
]


@pytest.mark.parametrize(("name", "n"), SIMULATE)
def test_simulate_arrays_and_dict(name: str, n: int, cli) -> None:
    request = example(name)
    run = chaplygin.simulate(request)
    d = run.to_dict()
    k = len(d["trajectory"])
    assert run.t.shape == (k,) and run.states.shape == (k, n)
    assert run.final_state.shape == (n,)
    assert run.segment_ends.shape == (len(request["segments"]), n)
    assert run.t.tolist() == [p["t"] for p in d["trajectory"]]
    # The contact point is the first three coordinates of every ambient state.
    assert run.states[:, :3].tolist() == [p["x"] for p in d["trajectory"]]
    assert d == json.loads(cli(["simulate", str(EXAMPLES / name)]))


def test_rates_and_angular_velocity_are_the_last_coordinates() -> None:
    run = chaplygin.simulate(example("knife_edge_dynamic_sphere.json"))
    final = run.to_dict()["final"]
    assert run.final_state[6:].tolist() == [final["speed"], final["turn_rate"]]
    ball = chaplygin.simulate(example("ball_gravity_bowl.json"))
    final = ball.to_dict()["final"]
    assert ball.final_state[12:].tolist() == final["angular_velocity"]
    # Row by row in the response, column-major in the ambient state.
    attitude = np.array(final["attitude"])
    assert ball.final_state[3:12].tolist() == attitude.T.reshape(9).tolist()


@pytest.mark.parametrize(("name", "n", "rates"), PLAN)
def test_plans_rest_to_rest_and_replay(name: str, n: int, rates: tuple[str, str], cli) -> None:
    request = example(name)
    result = chaplygin.plan(request)
    d = result.to_dict()
    assert d == json.loads(cli(["plan", str(EXAMPLES / name)]))
    m = len(d["segments"])
    assert result.durations.shape == (m,) and result.waypoints.shape == (m, n)
    assert result.start.shape == result.goal.shape == result.final_state.shape == (n,)
    assert d["info"]["max_accel"] == request["options"]["max_accel"]
    assert all(abs(c) <= request["options"]["max_accel"]
               for s in d["segments"] for c in s["controls"].values())
    for rate in rates:
        assert d["start"][rate] == d["goal"][rate] == 0.0
    # The plan's segments run in simulate as they are and end at the goal, at rest.
    replay = {key: request[key] for key in ("system", "surface", "ball_radius") if key in request}
    replay["start"] = d["start"]
    replay["segments"] = d["segments"]
    run = chaplygin.simulate(replay)
    position = np.linalg.norm(run.final_state[:3] - result.goal[:3])
    assert position < 1e-9, position
    assert np.abs(run.final_state[-2:]).max() < 1e-9


def test_ball_under_gravity_keeps_its_energy_scale() -> None:
    # Without torques the ball in the bowl stays in the bowl and keeps moving.
    request = example("ball_gravity_bowl.json")
    request["segments"] = [{"duration": 5.0}]
    run = chaplygin.simulate(request)
    radii = np.linalg.norm(run.states[:, :3], axis=1)
    np.testing.assert_allclose(radii, 2.0, rtol=1e-12)
    assert np.ptp(run.states[:, 1]) > 0.5
    # The energy summary is the response's, and without torques it is conserved
    # (DOP853 at 1e-12 with projection: the same bound as the Rust test).
    assert run.energy is not None
    start, final, max_change = run.energy
    assert run.to_dict()["energy"] == {"start": start, "final": final, "max_change": max_change}
    assert 0.0 <= max_change < 1e-10 * abs(start)
    assert abs(final - start) <= max_change
    assert chaplygin.simulate(example("knife_edge_dynamic_sphere.json")).energy is None


def test_bad_inputs_name_the_field() -> None:
    request = example("plan_knife_edge_dynamic.json")
    request["options"]["max_accel"] = 0
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.plan(request)
    assert caught.value.field == "options.max_accel"
    request = example("knife_edge_dynamic_sphere.json")
    del request["start"]["speed"]
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate(request)
    assert caught.value.field == "start"
    request = example("ball_gravity_bowl.json")
    request["start"]["velocity"] = [0.0, 1.2, 1.0]
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.simulate(request)
    assert caught.value.field == "start.velocity"


def _classes() -> list[tuple[str, chaplygin.System, int, int]]:
    """The dynamic systems as classes, each on its example's surface: (example, system,
    ambient dimension, number of controls)."""
    return [
        ("knife_edge_dynamic_sphere.json", chaplygin.KnifeEdgeDynamic(chaplygin.Sphere(2.0)), 8, 2),
        (
            "rolling_sphere_dynamic_plane.json",
            chaplygin.RollingSphereDynamic(chaplygin.Plane(), 0.5),
            20,
            2,
        ),
        (
            "ball_gravity_bowl.json",
            chaplygin.BallGravity(chaplygin.Implicit("4 - x1^2 - x2^2 - x3^2"), 0.5),
            15,
            3,
        ),
    ]


@pytest.mark.parametrize(("name", "system", "n", "m"), _classes())
def test_class_names_the_request_and_simulates_the_same(
    name: str, system: chaplygin.System, n: int, m: int
) -> None:
    request = example(name)
    assert system.name == request["system"]
    assert len(system.state_names) == n and len(system.control_names) == m
    assert system.has_drift
    # The class's fields and the request's are the same system: both runs agree bit
    # for bit.
    named = {key: value for key, value in request.items() if key not in system.to_dict()}
    by_class = chaplygin.simulate(system=system, **named)
    by_dict = chaplygin.simulate(request)
    assert by_class.to_dict() == by_dict.to_dict()
    # `state` writes the final state in the request format, as the response does.
    final = by_dict.final_state
    system.check(final)
    assert system.state(final).keys() == by_dict.to_dict()["final"].keys()


@pytest.mark.parametrize(("name", "system", "n", "m"), _classes())
def test_velocity_is_the_integrated_motion(
    name: str, system: chaplygin.System, n: int, m: int
) -> None:
    """`fields` and `velocity` read the same equations as `simulate`: the velocity at a
    state of the example's run, times a short step, is the step the integrator takes
    there with the same constant controls (central difference of two short runs)."""
    request = example(name)
    q = chaplygin.simulate(request).final_state
    drift, controls = system.fields(q)
    assert drift.shape == (n,) and controls.shape == (m, n)
    u = np.linspace(0.3, -0.2, m)
    v = system.velocity(q, u)
    np.testing.assert_allclose(v, drift + u @ controls, rtol=0, atol=1e-14)
    # A batch of states gives a batch of velocities.
    assert system.velocity(np.stack([q, q]), u).shape == (2, n)
    h = 1e-4
    names = system.control_names

    def run(duration: float) -> np.ndarray:
        r = dict(system.to_dict())
        r["start"] = system.state(q)
        r["segments"] = [
            {"duration": duration, "controls": dict(zip(names, u.tolist(), strict=True))}
        ]
        return chaplygin.simulate(r).final_state

    # The forward step of length h against h v: the error is h^2 |qddot| / 2 (about
    # 1e-8 here) plus the integrator's 1e-12 tolerance.
    step = run(h) - q
    np.testing.assert_allclose(step, h * v, rtol=0, atol=1e-7)
    assert np.abs(step).max() > 1e-6


def test_classes_refuse_bad_parameters_naming_them() -> None:
    bowl = chaplygin.Implicit("4 - x1^2 - x2^2 - x3^2")
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.BallGravity(bowl, 0.5, mass=0.0)
    assert caught.value.field == "mass"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.BallGravity(bowl, 0.5, gravity=[0.0, float("nan"), 0.0])
    assert caught.value.field == "gravity"
    for gravity in ([0.0, 0.0], "down", [0.0, 0.0, -9.81, 0.0]):
        with pytest.raises(chaplygin.RequestError) as caught:
            chaplygin.BallGravity(bowl, 0.5, gravity=gravity)
        assert caught.value.field == "gravity", gravity
        assert "3 finite numbers" in str(caught.value)
    assert chaplygin.BallGravity(bowl, 0.5).to_dict()["gravity"] == [0.0, 0.0, -9.81]
    # Simulated, not audited: the brackets say so rather than name its gravity.
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.brackets(chaplygin.BallGravity(bowl, 0.5))
    assert caught.value.field == "spec" and "no bracket formulation" in str(caught.value)
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.RollingSphereDynamic(chaplygin.Plane(), -1.0)
    assert caught.value.field is not None
    ball = chaplygin.BallGravity(bowl, 0.5, mass=2.0, gravity=[0.0, 0.0, -1.0])
    assert ball.to_dict()["mass"] == 2.0 and ball.to_dict()["gravity"] == [0.0, 0.0, -1.0]
    with pytest.raises(ValueError):
        ball.velocity(np.zeros(15), np.zeros(2))
