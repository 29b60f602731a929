"""chaplygin.control.to_iosys: python-control on the Rust fields. Skips without
python-control (an optional dependency)."""

from __future__ import annotations

import numpy as np
import pytest

import chaplygin
from chaplygin.control import to_iosys

ct = pytest.importorskip("control")


def test_linearize_is_the_exact_jacobian_of_the_fields() -> None:
    knife = chaplygin.KnifeEdge(chaplygin.Torus(5.0, 2.0))
    q = knife.project([7.0, 0.1, 0.2, 0.0, 0.6, 0.8])
    u = [1.0, 0.3]
    lin = ct.linearize(to_iosys(knife), q, u)
    # The same system read as lie traces it (its one `fields`), derived symbolically.
    a, b = chaplygin.System.from_dict(knife.to_dict()).linearise(q, u)
    assert a.shape == (6, 6) and b.shape == (6, 2)
    np.testing.assert_array_equal(b, knife.fields(q)[1].T)
    # python-control differentiates by forward differences of step 1e-6: the error is
    # 5e-7 |D^2 F| (|D^2 F| <= 1 here: curvatures of the torus at most 1/2) plus rounding
    # 1e-16 / 1e-6; in u the field is linear, so B is off by rounding only.
    np.testing.assert_allclose(lin.A, a, rtol=0, atol=1e-6)
    np.testing.assert_allclose(lin.B, b, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lin.C, np.eye(6), rtol=0, atol=1e-9)


def test_linearize_of_a_user_system_with_drift() -> None:
    spec = {"name": "pendulum_cart", "state": ["x", "v", "th", "w"],
            "parameters": {"g": 9.81},
            "drift": ["v", "0", "w", "-g*sin(th)"],
            "controls": [["0", "1", "0", "-cos(th)"]]}
    s = chaplygin.System.from_dict(spec)
    q, u = [0.1, 0.2, 0.3, 0.4], [0.5]
    lin = ct.linearize(to_iosys(s), q, u)
    a, b = s.linearise(q, u)
    # d(-g sin th - u cos th)/d th = -g cos th + u sin th.
    assert a[3, 2] == pytest.approx(-9.81 * np.cos(0.3) + 0.5 * np.sin(0.3), abs=1e-15)
    # Forward differences of step 1e-6 on |D^2 F| <= g: 5e-6.
    np.testing.assert_allclose(lin.A, a, rtol=0, atol=1e-5)
    np.testing.assert_allclose(lin.B, b, rtol=0, atol=1e-9)


def test_input_output_response_is_simulate() -> None:
    disk = chaplygin.RollingDisk(chaplygin.Sphere(2.0), 0.3)
    q0 = disk.project([0.0, 0.0, 2.0, 1.0, 0.0, 0.0, 2.0, 0.5])
    u = np.array([0.2, -0.1])
    t = np.linspace(0.0, 3.0, 31)
    response = ct.input_output_response(
        to_iosys(disk), t, np.tile(u, (len(t), 1)).T, q0,
        solve_ivp_method="DOP853", solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-12})
    run = chaplygin.simulate(system=disk, start=disk.state(q0), sample_dt=0.1,
                             segments=[{"duration": 3.0, "controls": {"roll_accel": 0.2, "steer_accel": -0.1}}],
                             integrator={"project": False})
    np.testing.assert_allclose(run.t, t, atol=1e-12)
    # Two DOP853 runs at tolerances near 1e-11 on a smooth field: 1e-8 over 3 s.
    np.testing.assert_allclose(response.states.T, run.states, rtol=0, atol=1e-8)


def test_optimal_control_steers_the_knife_edge_on_a_sphere() -> None:
    opt = pytest.importorskip("control.optimal")
    knife = chaplygin.KnifeEdge(chaplygin.Sphere(1.0))
    system = to_iosys(knife)
    x0 = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
    # A goal known to be reachable in 2 s: where constant controls take the edge.
    reached = chaplygin.simulate(system=knife, start=knife.state(x0), sample_dt=2.0,
                                 segments=[{"duration": 2.0,
                                            "controls": {"speed": 0.5, "turn_rate": 0.4}}])
    goal = reached.states[-1]
    t = np.linspace(0.0, 2.0, 6)
    ivp = {"rtol": 1e-10, "atol": 1e-12}
    result = opt.solve_ocp(
        system, t, x0, opt.quadratic_cost(system, None, np.eye(2)),
        terminal_cost=opt.quadratic_cost(system, 1e2 * np.eye(6), None, x0=goal),
        initial_guess=np.tile([0.3, 0.0], (len(t), 1)).T, print_summary=False,
        solve_ivp_method="DOP853", solve_ivp_kwargs=ivp)
    assert result.success, result.message
    # The optimiser's inputs (linear between the time points), integrated again
    # through the Rust fields: the edge stays on Q and ends at the goal.
    run = ct.input_output_response(system, t, result.inputs, x0, t_eval=t,
                                   solve_ivp_method="DOP853", solve_ivp_kwargs=ivp)
    # Integration at rtol 1e-10 keeps the residuals of |x| = 1, <heading, n> = 0 and
    # |heading| = 1 near 1e-10; 1e-8 leaves a margin of 100.
    knife.check(run.states.T, 1e-8)
    # A terminal weight 1e2 against an input weight 1 leaves the optimum about 1e-3
    # from the goal (measured 1.4e-3; the gap shrinks with the weight ratio, and a larger
    # ratio makes SLSQP stall); 1e-2 says the goal was reached and fails for the
    # unsteered start (0.75 apart).
    assert np.abs(run.states[:, -1] - goal).max() < 1e-2
    assert np.abs(x0 - goal).max() > 0.5
