"""A tracking controller in a Python loop around a plant of your own: the LQR law of
examples/track_knife_edge_torus.json (the knife edge on the torus R = 2, r = 0.7) steps
a plant on a slightly fatter torus (r = 0.72, which the law does not know about), with a
measurement delay of one period that track itself cannot model. The plant is the Rust
knife edge, integrated one period at a time by simulate. Draws the reference and the
actual contact path, and the tracking error against time.
Run: python controller_loop.py [OUT.png]."""

from __future__ import annotations

import json
import pathlib
import sys

import matplotlib.pyplot as plt
import numpy as np

import chaplygin as ch

REQUEST = pathlib.Path(__file__).resolve().parents[2] / "examples" / "track_knife_edge_torus.json"


def main(out: str) -> None:
    with open(REQUEST, encoding="utf-8") as f:
        request = json.load(f)
    request.pop("disturbance")
    controller = ch.controller(request)
    plant = ch.KnifeEdge(ch.Torus(major_radius=2.0, minor_radius=0.72))
    # The model's start is off the plant's torus: start from its projection.
    q = plant.project(controller.start)
    h, horizon = controller.control_period, controller.horizon
    times, states, errors = [0.0], [q], [controller.error(0.0, q)]
    measured = q
    t, k = 0.0, 0
    while t < horizon - 1e-9 * h:
        t_next = min((k + 1) * h, horizon)
        u = controller(t, measured)
        run = ch.simulate(system=plant, start=plant.state(q), segments=[
            {"duration": t_next - t, "controls": dict(zip(plant.control_names, u))}])
        # The law sees the state of one period ago (a delay track cannot model).
        measured, q = q, run.final_state
        t, k = t_next, k + 1
        times.append(t)
        states.append(q)
        errors.append(controller.error(t, q))
    x = np.array(states)[:, :3]
    x_ref = np.array([controller.reference(s)[0][:3] for s in times])
    e = np.linalg.norm(np.array(errors), axis=1)
    print(f"{k} periods: |e| from {e[0]:.3g} to {e[-1]:.3g} (max {e.max():.3g})")

    fig = plt.figure(figsize=(10, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*x_ref.T, "k--", label="reference (model, r = 0.7)")
    ax.plot(*x.T, label="plant (r = 0.72), delayed measurement")
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("LQR tracking in a Python loop")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.semilogy(times, e)
    ax2.set_xlabel("t")
    ax2.set_ylabel("|e| (model's chart)")
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "controller_loop.png")
