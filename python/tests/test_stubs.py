"""The type stubs: stubtest checks chaplygin/_chaplygin.pyi against the compiled module
(every name, class, method and signature), and mypy --strict checks the package's Python
half and a user's script against them."""

from __future__ import annotations

import subprocess
import sys
import textwrap

USER = textwrap.dedent("""
    import numpy as np
    import chaplygin as ch

    torus: ch.Surface = ch.Torus(5.0, 2.0)
    knife = ch.KnifeEdge(torus)
    run: ch.Simulation = ch.simulate(
        system=knife, start={"x": [7.0, 0.0, 0.0], "heading": [0.0, 0.6, 0.8]},
        segments=[{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.3}}])
    t: np.ndarray = run.t
    drift, g = knife.fields(run.states)
    names: list[str] = knife.state_names
    report = ch.brackets(knife, depth=2, at={})
    rank: int | None = report.rank
    ctl: ch.Controller = ch.controller(
        system="knife_edge", surface={"type": "plane"},
        start={"x": [0.0, 0.1, 0.0], "heading": [1.0, 0.0, 0.0]},
        reference={"start": {"x": [0.0, 0.0, 0.0], "heading": [1.0, 0.0, 0.0]},
                   "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}}]},
        controller={"kind": "lqr"}, control_period=0.1)
    u: np.ndarray = ctl(0.0, ctl.start)
    state: dict[str, list[float]] = knife.state(ctl.start)
    tracked: ch.Tracking = ch.track(
        system="knife_edge", surface={"type": "plane"}, start=state,
        reference={"start": state, "segments": [{"duration": 1.0, "controls": {"speed": 1.0, "turn_rate": 0.0}}]},
        controller={"kind": "geometric"}, control_period=0.1)
    errors: np.ndarray = tracked.errors
    unicycle: ch.UserSystem = ch.System.from_dict(
        {"name": "unicycle", "state": ["x", "y", "th"],
         "controls": [["cos(th)", "sin(th)", "0"], ["0", "0", "1"]]})
    qdot: np.ndarray = unicycle.velocity([0.0, 0.0, 0.0], [1.0, 0.5])
    a, b = unicycle.linearise([0.0, 0.0, 0.0], [1.0, 0.5])
    drifts: bool = unicycle.has_drift
    from chaplygin.control import to_iosys
    plant = to_iosys(unicycle, name="unicycle")
    model = to_iosys(knife)
    ball = ch.BallGravity(ch.Sphere(3.0), 0.5, mass=2.0)
    torques: list[str] = ball.control_names
    fall: ch.Simulation = ch.simulate(
        system=ball, start={"x": [0.0, 0.0, 3.0], "attitude": {"axis_angle": [0.0, 0.0, 0.0]},
                            "velocity": [0.1, 0.0, 0.0]},
        segments=[{"duration": 0.5}])
    energy: tuple[float, float, float] | None = fall.energy
    wheel = ch.RollingSphereDynamic(ch.Plane(), 0.5)
    knife8 = ch.KnifeEdgeDynamic(torus)
    try:
        ch.Sphere(-1.0)
    except ch.RequestError as e:
        field: str | None = e.field
""")


def run(args: list[str], cwd: str) -> str:
    done = subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True,
                          text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


def test_stubs_match_the_module(tmp_path) -> None:
    # From a folder without python/ on the path: the installed package is checked.
    out = run(["mypy.stubtest", "chaplygin._chaplygin"], str(tmp_path))
    assert "Success" in out


def test_package_and_a_user_script_type_check(tmp_path) -> None:
    script = tmp_path / "user.py"
    script.write_text(USER)
    for target in (["-p", "chaplygin"], [str(script)]):
        out = run(["mypy", "--strict", "--no-incremental", *target], str(tmp_path))
        assert "Success" in out
