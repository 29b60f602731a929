"""track and Controller: the closed-loop run of the api (as `chaplygin track` writes
it, with numpy arrays), and the same request's law stepped in a Python loop around the
Rust plant."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chaplygin
from conftest import EXAMPLES, example

TRACK_EXAMPLES = sorted(p.name for p in EXAMPLES.glob("track_*.json"))


def test_there_are_track_examples() -> None:
    assert TRACK_EXAMPLES


@pytest.mark.parametrize("name", TRACK_EXAMPLES)
def test_track_is_the_command_lines(name: str, cli) -> None:
    run = chaplygin.track(example(name))
    assert run.to_json() == cli(["track", str(EXAMPLES / name)]).rstrip("\n")
    assert run.to_json(pretty=True) == cli(["track", str(EXAMPLES / name), "--pretty"]).rstrip("\n")


@pytest.mark.parametrize("name", TRACK_EXAMPLES)
def test_track_arrays_are_the_response(name: str) -> None:
    request = example(name)
    run = chaplygin.track(request)
    d = run.to_dict()
    assert d == json.loads(run.to_json())
    system = {
        "knife_edge": lambda: chaplygin.KnifeEdge(chaplygin.Plane()),
        "rolling_disk": lambda: chaplygin.RollingDisk(chaplygin.Plane(), 1.0),
        "rolling_sphere": lambda: chaplygin.RollingSphere(chaplygin.Plane(), 1.0),
        "knife_edge_dynamic": lambda: chaplygin.KnifeEdgeDynamic(chaplygin.Plane()),
    }[request["system"]]()
    k = len(d["times"])
    assert run.times.tolist() == d["times"]
    assert run.states.shape == (k, len(system.state_names))
    # The arrays are the response's numbers, bit for bit: System.state writes them back.
    assert [system.state(q) for q in run.states] == d["states"]
    assert [system.state(q) for q in run.reference_states] == d["reference_states"]
    assert run.errors.tolist() == d["errors"]
    assert run.error_names == d["error_names"]
    assert run.durations.tolist() == [s["duration"] for s in d["segments"]]
    names = system.control_names
    assert run.controls.tolist() == [[s["controls"][n] for n in names] for s in d["segments"]]
    assert run.controller == d["controller"] and run.summary == d["summary"]
    assert run.segments == d["segments"] and run.slips == d.get("slips", [])
    assert run.gramian_singular_values == d.get("gramian_singular_values")
    assert system.state(run.start) == d["start"]


def plant_of(request: dict) -> chaplygin.System:
    """The plant of a track request: the model's system, with the plant's surface and
    radius where they are given."""
    plant = request.get("plant", {})
    surface = plant.get("surface", request["surface"])
    if request["system"] == "knife_edge":
        return chaplygin.KnifeEdge(surface)
    if request["system"] == "knife_edge_dynamic":
        return chaplygin.KnifeEdgeDynamic(surface)
    if request["system"] == "rolling_sphere":
        return chaplygin.RollingSphere(surface, plant.get("ball_radius", request["ball_radius"]))
    return chaplygin.RollingDisk(surface, plant.get("disk_radius", request["disk_radius"]))


@pytest.mark.parametrize("name", TRACK_EXAMPLES)
def test_a_python_loop_around_the_plant_reaches_what_track_reports(name: str) -> None:
    # Without the disturbance (its noise is drawn inside track's own loop), the law
    # stepped here with the plant integrated period by period by `simulate` is track's
    # closed loop.
    request = {k: v for k, v in example(name).items() if k != "disturbance"}
    reported = chaplygin.track(request)
    ctl = chaplygin.controller(request)
    plant = plant_of(request)
    assert ctl.state_names == plant.state_names and ctl.control_names == plant.control_names
    h, horizon = ctl.control_period, ctl.horizon
    integrator = {"integrator": request["integrator"]} if "integrator" in request else {}
    q, t, k = ctl.start, 0.0, 0
    states, errors = [q], [ctl.error(0.0, q)]
    while t < horizon - 1e-9 * h:
        t_next = min((k + 1) * h, horizon)
        u = ctl(t, q)
        segment = {"duration": t_next - t, "controls": dict(zip(plant.control_names, u))}
        run = chaplygin.simulate(system=plant, start=plant.state(q), segments=[segment],
                                 **integrator)
        q, t, k = run.final_state, t_next, k + 1
        states.append(q)
        errors.append(ctl.error(t, q))
    assert len(states) == len(reported.times)
    # `simulate` projects its start onto Q (track's loop does not between periods): the
    # runs differ by rounding, amplified over the run; 1e-9 is far below the tracking
    # errors (1e-3 and up) and above what was seen (1e-12).
    np.testing.assert_allclose(np.array(states), reported.states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(errors), reported.errors, rtol=0, atol=1e-9)
    # The summary's error is over the tracked coordinates: the ball's frame angle (its
    # last error component) is a gauge.
    tracked = errors[-1][:-1] if request["system"] == "rolling_sphere" else errors[-1]
    assert np.linalg.norm(tracked) == pytest.approx(reported.summary["final_error"], abs=1e-9)


def test_controller_reference_and_settings() -> None:
    request = example("track_knife_edge_torus.json")
    ctl = chaplygin.controller(request)
    assert ctl.kind == "lqr" and ctl.control_period == 0.01 and ctl.horizon == 8.0
    assert ctl.duration == 8.0 and ctl.error_names == ["along_track", "cross_track", "heading"]
    assert ctl.gramian_singular_values == chaplygin.track(request).gramian_singular_values
    q_ref, u_ref = ctl.reference(0.0)
    assert q_ref.tolist() == [2.7, 0.0, 0.0, 0.0, 1.0, 0.0] and u_ref.tolist() == [1.0, 0.5]
    # On the reference, the law gives the reference's controls and the error is 0.
    np.testing.assert_allclose(ctl(0.0, q_ref), u_ref, atol=1e-12)
    assert np.abs(ctl.error(0.0, q_ref)).max() < 1e-12
    # Keywords and a System object make the same request.
    fields = {k: v for k, v in request.items() if k not in ("system", "surface")}
    by_keywords = chaplygin.controller(
        system=chaplygin.KnifeEdge(chaplygin.Torus(2.0, 0.7)), **fields)
    assert by_keywords(1.0, ctl.start).tolist() == ctl(1.0, ctl.start).tolist()


@pytest.mark.parametrize("edit, field", [
    (lambda r: r.update(control_period=0.0), "control_period"),
    (lambda r: r["controller"].update(kind="pid"), "controller.kind"),
    (lambda r: r["controller"]["weights"].update(control=-1.0), "controller.weights.control"),
    (lambda r: r["start"].update(x=[2.7, 0.0, 0.1]), "start.x"),
    (lambda r: r.update(colour="red"), ""),
])
def test_bad_requests_name_the_field(edit, field: str, cli_error) -> None:
    request = example("track_knife_edge_torus.json")
    edit(request)
    for make in (chaplygin.track, chaplygin.controller):
        with pytest.raises(chaplygin.RequestError) as error:
            make(request)
        if field:
            assert error.value.field == field
    # The command line's one line, field and value, is the exception's message.
    assert cli_error(["track", "-"], json.dumps(request)) == f"error: {error.value}"


def test_bad_steps_are_typed_errors() -> None:
    ctl = chaplygin.controller(example("track_knife_edge_torus.json"))
    with pytest.raises(chaplygin.RequestError) as error:
        ctl(9.0, ctl.start)
    assert error.value.field == "t"
    with pytest.raises(chaplygin.RequestError) as error:
        ctl(0.0, [np.nan, 0, 0, 0, 1, 0])
    assert error.value.field == "q[0]"
    with pytest.raises(chaplygin.RequestError) as error:
        ctl(0.0, [1.0, 2.0])
    assert error.value.field == "q"
