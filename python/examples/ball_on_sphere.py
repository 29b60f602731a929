"""Plan Example 5.4.2 (the ball rolling on a sphere between two contact points and
attitudes), integrate the plan's segments with `simulate`, and draw the contact path on
the sphere and the attitude error. Run: python ball_on_sphere.py [OUT.png]."""

from __future__ import annotations

import json
import pathlib
import sys

import matplotlib.pyplot as plt
import numpy as np

import chaplygin as ch

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main(out: str) -> None:
    request = json.loads((ROOT / "examples" / "plan_rolling_sphere_sphere.json").read_text())
    plan = ch.plan(request)
    run = ch.simulate(
        system="rolling_sphere", surface=request["surface"],
        ball_radius=request["ball_radius"], start=plan.to_dict()["start"],
        segments=plan.segments, sample_dt=0.05)
    x = run.states[:, :3]
    goal = plan.goal
    # The attitude R (state_names R11, R21, ...: column by column) against the goal's.
    r = run.states[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    r_goal = goal[3:12].reshape(3, 3).T
    angle = np.arccos(np.clip((np.einsum("kji,jl->kil", r, r_goal).trace(axis1=1, axis2=2)
                               - 1) / 2, -1, 1))
    fig = plt.figure(figsize=(10, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    radius = float(np.linalg.norm(x[0]))  # the sphere about the origin, through the start
    ax.plot_wireframe(radius * np.cos(u) * np.sin(v), radius * np.sin(u) * np.sin(v),
                      radius * np.cos(v), color="0.85", linewidth=0.5)
    ax.plot(*x.T, color="C0", label="contact point")
    ax.scatter(*goal[:3], color="C3", label="goal")
    ax.set_title(f"{len(plan.segments)} segments, {plan.info['planner']} planner")
    ax.legend()
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot(run.t, angle)
    ax2.set_xlabel("t")
    ax2.set_ylabel("angle of R^T R_goal (rad)")
    ax2.set_title(f"final position error {plan.error['position']:.1e}")
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "ball_on_sphere.png")
