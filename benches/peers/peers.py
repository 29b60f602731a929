"""Peer harness of the audit (not run by CI): the brackets and the SVD rank of
`cargo xtask bench-lie` computed with SymPy (lambdify), CasADi (SX function, and its
generated C compiled) and JAX (jit + vmap) on the same sampled points, printed beside
the audit and bench-lie of the same run.

    python3.11 -m venv /work/venvs/peers
    /work/venvs/peers/bin/pip install -r benches/peers/requirements.txt
    /work/venvs/peers/bin/python benches/peers/peers.py --points 100000

For every system, `cargo xtask bench-lie --only SYSTEM --points N --threads T
--write-points FILE` measures tape + rank and the whole audit (sampling included) and
writes the system (state, fields as formulas, constraints, the brackets evaluated) with
the audit's first N samples. Each peer then takes the formulas, forms the same brackets
`[a, b] = Db a - Da b` with its own differentiation, evaluates them and the constraint
Jacobian `C` at the N points, and decides the rank as the audit does: coordinates of the
brackets in an orthonormal basis of `ker C` (`T_q Q`, from the SVD of `C`), singular
values of the coordinates scaled to unit norm, rank = those above `1e-8` times the
largest, margin `s_min / s_max` of the unscaled ones. A peer's time is the evaluation
and the rank of all points (its symbolic set-up and compilation are reported apart,
as bench-lie reports its compile time apart); the audit's time includes its set-up (the
decider: brackets chosen and compiled), which bench-lie also times apart, so the table
gives the audit's rate both with it and after it. The full-rank counts are printed so
that the peers can be checked against each other and the audit.

With `--repeat R` every peer's evaluation runs R times after its one set-up and
bench-lie runs R times, the first before the peers and the others after them; the
table gives the medians (on a shared machine the load moves between the runs, so the
ratio of medians taken in one run is the figure to quote).
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

# The evaluation alone (brackets and constraint Jacobian, before the rank) of the last
# peer that evaluates apart from its rank (not JAX, whose jit fuses both).
EVAL_SECONDS = [None]
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TOLERANCE = 1e-8


def bench_lie(xtask, system, points, threads, path):
    """bench-lie's line for `system`: tape + rank and audit throughput, points/s."""
    run = subprocess.run(
        xtask + ["bench-lie", "--only", system, "--points", str(points),
                 "--threads", str(threads), "--write-points", path],
        cwd=REPO, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"bench-lie --only {system} failed: {run.stderr.strip()}")
    out = run.stdout
    pool = re.search(r"(\d+) threads? ([0-9.]+) M/s; audit ([0-9.]+) M samples/s", out)
    one = re.search(r"tape\+rank 1 thread ([0-9.]+) M/s", out)
    setup = re.search(r"x tape\+rank; set-up ([0-9.]+) ms\)", out)
    if not (pool and one and setup):
        sys.exit(f"cannot read bench-lie's line: {out}")
    audit = float(pool.group(3)) * 1e6
    # The audit's time includes its set-up (the decider: brackets chosen and compiled);
    # the peers' rates do not include theirs. The audit's rate after its set-up is the
    # like-for-like figure. The set-up is timed in a run of its own, so the difference is
    # only as good as that timing: given where the set-up is at most a quarter of the
    # audit's time (a 10 % error in it then moves the rate by at most 3.3 %), else not
    # known (a few points: the audit is mostly set-up).
    seconds, setup = points / audit, float(setup.group(1)) / 1e3
    after = points / (seconds - setup) if setup <= seconds / 4 else None
    return {"tape+rank": float(pool.group(2)) * 1e6, "audit": audit, "after": after,
            "set-up": setup, "tape+rank 1 thread": float(one.group(1)) * 1e6,
            "line": out.strip()}


def parse_label(label):
    """`[g1, [g1, g2]]` as nested pairs of letter names."""
    label = label.replace(" ", "")

    def node(i):
        if label[i] == "[":
            a, i = node(i + 1)
            assert label[i] == ","
            b, i = node(i + 1)
            assert label[i] == "]"
            return (a, b), i + 1
        j = i
        while j < len(label) and label[j] not in ",]":
            j += 1
        return label[i:j], j

    tree, end = node(0)
    assert end == len(label), label
    return tree


def rank_batch(fields, jac, dimension):
    """Rank and margin of `fields` (N x p x n) in `ker jac` (jac: N x k x n), batched."""
    n = fields.shape[2]
    if jac.shape[1] > 0:
        _, _, vt = np.linalg.svd(jac, full_matrices=True)
        basis = vt[:, n - dimension:, :]  # N x d x n, orthonormal rows spanning ker C
        x = np.einsum("npi,ndi->npd", fields, basis)
    else:
        x = fields
    raw = np.linalg.svd(x, compute_uv=False)
    norms = np.linalg.norm(x, axis=2, keepdims=True)
    eq = np.linalg.svd(x / np.where(norms > 0, norms, 1.0), compute_uv=False)
    rank = (eq > TOLERANCE * eq[:, :1]).sum(axis=1)
    margin = raw[:, dimension - 1] / raw[:, 0]
    return rank, margin


def sympy_setup(spec):
    import sympy
    syms = sympy.symbols(spec["state"])
    local = {name: s for name, s in zip(spec["state"], syms)}
    local.update({"ln": sympy.log, "atan2": sympy.atan2})
    from sympy.parsing.sympy_parser import (convert_xor, parse_expr,
                                            standard_transformations)
    tr = standard_transformations + (convert_xor,)

    def parse(text):
        return parse_expr(text, local_dict=local, transformations=tr)

    return sympy, syms, parse


def sympy_peer(spec, points):
    sympy, syms, parse = sympy_setup(spec)
    t = time.perf_counter()
    x = sympy.Matrix(syms)
    letters = {name: sympy.Matrix([parse(e) for e in f]) for name, f in spec["letters"]}

    def field(tree):
        if isinstance(tree, str):
            return letters[tree]
        a, b = field(tree[0]), field(tree[1])
        return b.jacobian(x) * a - a.jacobian(x) * b

    fields = [list(field(parse_label(l))) for l in spec["brackets"]]
    cons = sympy.Matrix([parse(c) for c in spec["constraints"]])
    jac = cons.jacobian(x).tolist() if len(cons) else []
    f = sympy.lambdify(syms, fields, "numpy")
    g = sympy.lambdify(syms, jac, "numpy")
    setup = time.perf_counter() - t
    cols = [points[:, i] for i in range(points.shape[1])]
    n_pts = points.shape[0]

    def run():
        t = time.perf_counter()
        b = np.stack([np.stack([np.broadcast_to(np.asarray(v, float), (n_pts,)) for v in row],
                               axis=1) for row in f(*cols)], axis=1)
        c = (np.stack([np.stack([np.broadcast_to(np.asarray(v, float), (n_pts,)) for v in row],
                                axis=1) for row in g(*cols)], axis=1)
             if jac else np.zeros((n_pts, 0, points.shape[1])))
        EVAL_SECONDS[0] = time.perf_counter() - t
        rank, margin = rank_batch(b, c, spec["dimension"])
        return time.perf_counter() - t, rank, margin

    return setup, run


def casadi_function(spec):
    import casadi as ca
    import sympy
    _, syms, parse = sympy_setup(spec)
    q = ca.SX.sym("q", len(syms))
    to_sx = {"sqrt": ca.sqrt, "sin": ca.sin, "cos": ca.cos, "exp": ca.exp, "log": ca.log,
             "atan2": ca.atan2}

    def sx(exprs):
        if not exprs:
            return ca.SX(0, 1)
        fn = sympy.lambdify(syms, exprs, modules=[to_sx])
        return ca.vertcat(*fn(*[q[i] for i in range(len(syms))]))

    letters = {name: sx([parse(e) for e in f]) for name, f in spec["letters"]}

    def field(tree):
        if isinstance(tree, str):
            return letters[tree]
        a, b = field(tree[0]), field(tree[1])
        return ca.mtimes(ca.jacobian(b, q), a) - ca.mtimes(ca.jacobian(a, q), b)

    fields = ca.vertcat(*[field(parse_label(l)) for l in spec["brackets"]])
    cons = sx([parse(c) for c in spec["constraints"]])
    jac = ca.reshape(ca.jacobian(cons, q).T, -1, 1) if cons.shape[0] else ca.SX(0, 1)
    return ca, ca.Function("brackets", [q], [fields, jac])


def casadi_eval(fn, spec, points):
    n_pts, n = points.shape
    p, k = len(spec["brackets"]), len(spec["constraints"])
    mapped = fn.map(n_pts)
    t = time.perf_counter()
    b, c = mapped(points.T)
    b = np.asarray(b).T.reshape(n_pts, p, n)
    c = np.asarray(c).T.reshape(n_pts, k, n) if k else np.zeros((n_pts, 0, n))
    EVAL_SECONDS[0] = time.perf_counter() - t
    rank, margin = rank_batch(b, c, spec["dimension"])
    return time.perf_counter() - t, rank, margin


def casadi_sx_peer(spec, points):
    t = time.perf_counter()
    _, fn = casadi_function(spec)
    setup = time.perf_counter() - t
    return setup, lambda: casadi_eval(fn, spec, points)


def casadi_c_peer(spec, points):
    t = time.perf_counter()
    ca, fn = casadi_function(spec)
    # Kept until the last evaluation (the run closure holds it).
    d = tempfile.TemporaryDirectory()
    src = os.path.join(d.name, "brackets.c")
    lib = os.path.join(d.name, "brackets.so")
    fn.generate("brackets.c", {"with_header": False})
    os.replace("brackets.c", src)
    subprocess.run(["gcc", "-O3", "-march=native", "-shared", "-fPIC", src, "-o", lib],
                   check=True)
    compiled = ca.external("brackets", lib)
    setup = time.perf_counter() - t

    def run(keep=d):
        return casadi_eval(compiled, spec, points)

    return setup, run


def jax_peer(spec, points):
    os.environ.setdefault("JAX_PLATFORMS", "cpu")
    import jax
    import jax.numpy as jnp
    import sympy
    jax.config.update("jax_enable_x64", True)
    _, syms, parse = sympy_setup(spec)
    to_jnp = {"sqrt": jnp.sqrt, "sin": jnp.sin, "cos": jnp.cos, "exp": jnp.exp, "log": jnp.log,
              "atan2": jnp.arctan2}

    def vector(exprs):
        fn = sympy.lambdify(syms, exprs, modules=[to_jnp])
        return lambda q: jnp.stack([jnp.asarray(v, dtype=jnp.float64) * jnp.ones(())
                                    for v in fn(*[q[i] for i in range(len(syms))])])

    letters = {name: vector([parse(e) for e in f]) for name, f in spec["letters"]}

    def field(tree):
        if isinstance(tree, str):
            return letters[tree]
        a, b = field(tree[0]), field(tree[1])
        return lambda q: jax.jvp(b, (q,), (a(q),))[1] - jax.jvp(a, (q,), (b(q),))[1]

    fields = [field(parse_label(l)) for l in spec["brackets"]]
    cons = vector([parse(c) for c in spec["constraints"]]) if spec["constraints"] else None
    d, n = spec["dimension"], points.shape[1]

    def one(q):
        x = jnp.stack([f(q) for f in fields])
        if cons is not None:
            _, _, vt = jnp.linalg.svd(jax.jacfwd(cons)(q), full_matrices=True)
            x = x @ vt[n - d:, :].T
        raw = jnp.linalg.svd(x, compute_uv=False)
        norms = jnp.linalg.norm(x, axis=1, keepdims=True)
        eq = jnp.linalg.svd(x / jnp.where(norms > 0, norms, 1.0), compute_uv=False)
        return (eq > TOLERANCE * eq[0]).sum(), raw[d - 1] / raw[0]

    t = time.perf_counter()
    run = jax.jit(jax.vmap(one))
    pts = jnp.asarray(points)
    jax.block_until_ready(run(pts))  # compile
    setup = time.perf_counter() - t

    def timed():
        t = time.perf_counter()
        rank, margin = jax.block_until_ready(run(pts))
        return time.perf_counter() - t, np.asarray(rank), np.asarray(margin)

    return setup, timed


PEERS = {"sympy": sympy_peer, "casadi_sx": casadi_sx_peer, "casadi_c": casadi_c_peer,
         "jax": jax_peer}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--threads", type=int, default=1,
                    help="threads of bench-lie's pool and the audit [1]")
    ap.add_argument("--systems", default="knife_edge,knife_edge_sigma,rolling_disk",
                    help="bench-lie --only names, comma separated")
    ap.add_argument("--peers", default=",".join(PEERS))
    ap.add_argument("--xtask", default="cargo xtask",
                    help="the command that runs xtask, e.g. target/release/xtask [cargo xtask]")
    ap.add_argument("--repeat", type=int, default=1,
                    help="timed runs of every peer (after one set-up) and of bench-lie; "
                         "the table gives the medians [1]")
    args = ap.parse_args()
    for name in ("points", "threads", "repeat"):
        if getattr(args, name) < 1:
            sys.exit(f"--{name} must be at least 1, got {getattr(args, name)}")
    unknown = [p for p in args.peers.split(",") if p not in PEERS]
    if unknown:
        sys.exit(f"--peers: unknown peer {', '.join(unknown)} (known: {', '.join(PEERS)})")
    rows = []
    for system in args.systems.split(","):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "points.json")
            ours = [bench_lie(args.xtask.split(), system, args.points, args.threads, path)]
            with open(path) as f:
                spec = json.load(f)
            points = np.asarray(spec["points"], dtype=float)
            print(ours[0]["line"], flush=True)
            row = {"system": f"{spec['system']} on {spec['surface']}", "n": len(points),
                   "peers": {}}
            for name in args.peers.split(","):
                EVAL_SECONDS[0] = None
                setup, run = PEERS[name](spec, points)
                rates = []
                for _ in range(args.repeat):
                    elapsed, rank, margin = run()
                    rates.append(len(points) / elapsed)
                full = int((rank == spec["dimension"]).sum())
                alone = ("" if EVAL_SECONDS[0] is None
                         else f", brackets alone {len(points) / EVAL_SECONDS[0]:.4g} points/s")
                runs = "" if args.repeat == 1 else f" (median of {args.repeat}: " + ", ".join(
                    f"{r:.4g}" for r in rates) + ")"
                print(f"  {name}: {statistics.median(rates):.4g} points/s{runs}{alone} "
                      f"(set-up {setup:.2f} s), full rank {full}/{len(points)}, "
                      f"margin min {np.min(margin):.3e}", flush=True)
                row["peers"][name] = statistics.median(rates)
            for _ in range(args.repeat - 1):
                ours.append(bench_lie(args.xtask.split(), system, args.points, args.threads,
                                      path))
                print(ours[-1]["line"], flush=True)
        for key in ("audit", "tape+rank", "set-up"):
            row[key] = statistics.median(o[key] for o in ours)
        afters = [o["after"] for o in ours if o["after"] is not None]
        row["after"] = statistics.median(afters) if len(afters) == len(ours) else None
        rows.append(row)
    names = args.peers.split(",")
    print()
    print("| system | audit | audit after its set-up | bench-lie tape + rank | "
          + " | ".join(names) + " | audit / best peer | after set-up / best peer |")
    print("|---" * (len(names) + 6) + "|")
    for r in rows:
        best = max(r["peers"].values())
        cells = " | ".join(f"{r['peers'][n] / 1e6:.3g} M/s" for n in names)
        after, ratio = "not known", "-"
        if r["after"] is not None:
            after = f"{r['after'] / 1e6:.3g} M/s ({r['set-up'] * 1e3:.2g} ms)"
            ratio = f"{r['after'] / best:.1f}x"
        print(f"| {r['system']} | {r['audit'] / 1e6:.3g} M/s | {after} | "
              f"{r['tape+rank'] / 1e6:.3g} M/s | {cells} | {r['audit'] / best:.1f}x | {ratio} |")


if __name__ == "__main__":
    main()
