"""The knife edge on a surface given by a formula, the ellipsoid
x1^2/4 + x2^2 + x3^2 = 1: a start projected onto Q, a schedule of constant controls,
and the path with its distance to the surface. Run: python knife_edge_formula.py [OUT.png]."""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt
import numpy as np

import chaplygin as ch


def main(out: str) -> None:
    surface = ch.Implicit("x1^2/4 + x2^2 + x3^2 - 1")
    knife = ch.KnifeEdge(surface)
    q0 = knife.project([1.5, 0.5, 0.5, 0.0, 1.0, 0.0])
    knife.check(q0)
    run = ch.simulate(
        system=knife, start={"x": q0[:3], "heading": q0[3:]},
        segments=[{"duration": 4.0, "controls": {"speed": 1.0, "turn_rate": 0.4}},
                  {"duration": 4.0, "controls": {"speed": 1.0, "turn_rate": -0.6}}],
        sample_dt=0.02)
    x = run.states[:, :3]
    fig = plt.figure(figsize=(10, 4.5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax.plot(*x.T)
    ax.set_title("knife edge on x1^2/4 + x2^2 + x3^2 = 1")
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.semilogy(run.t, np.abs(surface.phi(x)) + 1e-300)
    ax2.set_xlabel("t")
    ax2.set_ylabel("|phi(x)|")
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "knife_edge_formula.png")
