"""A sweep of the ball-radius ratio r_s / R through the audit: the ball rolling on the
sphere of radius 1 has full rank (Chow) except at r_s = R, where the fraction of full-rank
samples drops to 0 and the margin to rounding. Run: python ball_radius_sweep.py [OUT.png]."""

from __future__ import annotations

import sys

import matplotlib.pyplot as plt

import chaplygin as ch

RATIOS = [0.25, 0.5, 0.75, 0.9, 1.0, 1.1, 1.5, 2.0]


def main(out: str) -> None:
    specs = [ch.RollingSphere(ch.Sphere(1.0), ratio) for ratio in RATIOS]
    report = ch.audit(specs, samples=400, seed=1)
    full = [row["full_rank_fraction"] for row in report.rows]
    margin = [row["margin_median"] for row in report.rows]
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    a.plot(RATIOS, full, "o-")
    a.set_xlabel("ball radius / sphere radius")
    a.set_ylabel("full-rank fraction")
    b.semilogy(RATIOS, margin, "o-")
    b.set_xlabel("ball radius / sphere radius")
    b.set_ylabel("median margin")
    fig.tight_layout()
    fig.savefig(out)
    print(report)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "ball_radius_sweep.png")
