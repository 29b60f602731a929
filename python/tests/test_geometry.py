"""Surfaces and systems: geometry's phi, n, N and projection, and the systems' fields,
check and project, vectorised over numpy arrays."""

from __future__ import annotations

import numpy as np
import pytest

import chaplygin

RNG = np.random.default_rng(7)

SURFACES = [
    chaplygin.Plane(),
    chaplygin.Plane(point=[0, 0, 1], normal=[0, 1, 1]),
    chaplygin.Sphere(2.0),
    chaplygin.Hyperboloid(),
    chaplygin.Torus(5.0, 2.0),
    chaplygin.Ellipsoid([2.0, 1.0, 0.5]),
    chaplygin.Cylinder(1.5),
    chaplygin.Implicit("x1^2/4 + x2^2 + x3^2 - 1"),
]


def on(surface: chaplygin.Surface, k: int) -> np.ndarray:
    """k points of the surface: seeded points near it, projected."""
    return surface.project(RNG.uniform(-2.5, 2.5, size=(k, 3)) + [0.3, 0.2, 0.1])


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_vectorised_is_pointwise(surface: chaplygin.Surface) -> None:
    x = on(surface, 16)
    assert x.shape == (16, 3)
    phi, n, big_n = surface.phi(x), surface.normal(x), surface.shape_operator(x)
    assert phi.shape == (16,) and n.shape == (16, 3) and big_n.shape == (16, 3, 3)
    for i, p in enumerate(x):
        assert surface.phi(p) == phi[i]
        assert isinstance(surface.phi(p), float)
        assert surface.normal(p).tolist() == n[i].tolist()
        assert surface.shape_operator(p).tolist() == big_n[i].tolist()
        assert surface.project(p).tolist() == x[i].tolist()
    # Unit normals (rounding of a normalisation); n^T N t = 0 for t tangent (|n| = 1
    # along M, so n's derivative along M is tangent); tolerances are rounding of O(1)
    # terms.
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(
        np.einsum("ki,kij,kjl->kl", n, big_n, tangent_projector(n)), 0.0, atol=1e-12)


def tangent_projector(n: np.ndarray) -> np.ndarray:
    """P = I - n n^T for each row of n."""
    return np.eye(3) - np.einsum("ki,kj->kij", n, n)


def on_tangents(big_n: np.ndarray, n: np.ndarray) -> np.ndarray:
    """P N P: the shape operator on the tangent planes (what any extension of n off M
    agrees on)."""
    p = tangent_projector(n)
    return np.einsum("kij,kjl,klm->kim", p, big_n, p)


def test_sphere_and_formula_agree_with_closed_forms() -> None:
    sphere = chaplygin.Sphere(radius=2.0)
    x = on(sphere, 8)
    np.testing.assert_allclose(np.linalg.norm(x, axis=1), 2.0, rtol=1e-12)
    np.testing.assert_allclose(sphere.normal(x), x / 2.0, atol=1e-14)
    # On the tangent planes N is 1/R on the sphere of radius R.
    n = sphere.normal(x)
    np.testing.assert_allclose(on_tangents(sphere.shape_operator(x), n),
                               tangent_projector(n) / 2.0, atol=1e-14)
    # The formula surface of the ellipsoid (2, 1, 1) has the built-in's normals.
    formula = chaplygin.Implicit("x1^2/4 + x2^2 + x3^2 - 1")
    built_in = chaplygin.Ellipsoid([2.0, 1.0, 1.0])
    y = on(built_in, 8)
    np.testing.assert_allclose(formula.phi(y), 0.0, atol=1e-12)
    np.testing.assert_allclose(formula.normal(y), built_in.normal(y), atol=1e-13)
    n = built_in.normal(y)
    np.testing.assert_allclose(on_tangents(formula.shape_operator(y), n),
                               on_tangents(built_in.shape_operator(y), n), atol=1e-12)


def test_surface_errors_name_the_field() -> None:
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.Torus(major_radius=1.0, minor_radius=2.0)
    assert caught.value.field is not None and caught.value.field.startswith("surface.")
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.Implicit("x1^2 + x4")
    assert caught.value.field == "surface.phi"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.Surface({"type": "sphere", "radius": 1, "colour": "red"})
    with pytest.raises(ValueError):
        chaplygin.Sphere().phi([1.0, 2.0])
    assert chaplygin.Sphere(3.0).to_dict() == {"type": "sphere", "radius": 3.0}
    assert chaplygin.Surface({"type": "torus"}).name == "torus"


def test_projection_failure_is_a_manifold_error() -> None:
    # The centre of a sphere: grad phi = 0, Newton cannot start.
    with pytest.raises(chaplygin.ManifoldError) as caught:
        chaplygin.Sphere().project([[1.0, 0, 0], [0.0, 0.0, 0.0]])
    assert caught.value.field == "x[1]"


@pytest.mark.parametrize("surface", SURFACES[2:6], ids=lambda s: s.name)
def test_systems_fields_velocity_check_project(surface: chaplygin.Surface) -> None:
    for system in (chaplygin.KnifeEdge(surface), chaplygin.RollingDisk(surface, 0.5),
                   chaplygin.RollingSphere(surface, 0.5)):
        n = len(system.state_names)
        assert isinstance(system, chaplygin.System)
        raw = np.hstack([on(surface, 6), RNG.normal(size=(6, n - 3))])
        if system.name == "rolling_sphere":
            # An attitude near the identity (a random matrix may be a reflection, which
            # project refuses), written column by column as in state_names.
            raw[:, 3:12] = np.eye(3).reshape(-1) + 0.1 * RNG.normal(size=(6, 9))
        q = system.project(raw)
        assert q.shape == (6, n)
        system.check(q)
        for row in q:
            system.check(row)
        drift, g = system.fields(q)
        assert drift.shape == (6, n) and g.shape == (6, 2, n)
        u = RNG.normal(size=(6, 2))
        v = system.velocity(q, u)
        # velocity is f + g1 u1 + g2 u2 (Eq. (2.1)) summed in the same order.
        np.testing.assert_allclose(
            v, drift + g[:, 0] * u[:, :1] + g[:, 1] * u[:, 1:], rtol=1e-15, atol=1e-15)
        assert system.velocity(q[0], u[0]).tolist() == v[0].tolist()
        np.testing.assert_array_equal(system.velocity(q, u[0]),
                                      np.array([system.velocity(r, u[0]) for r in q]))
        assert system.has_drift == (system.name == "rolling_disk")
        r = system.residuals(q[0])
        assert r["surface_distance"] <= 1e-9


def test_check_names_the_state_and_part() -> None:
    knife = chaplygin.KnifeEdge(chaplygin.Sphere())
    q = np.array([[1.0, 0, 0, 0, 1, 0], [1.0, 0, 0, 1, 0, 0]])
    knife.check(q[0])
    with pytest.raises(chaplygin.ManifoldError) as caught:
        knife.check(q)
    assert caught.value.field == "q[1].heading"
    with pytest.raises(chaplygin.ManifoldError) as caught:
        knife.check(q[1])
    assert caught.value.field == "heading"
    with pytest.raises(chaplygin.RequestError) as caught:
        chaplygin.RollingDisk(chaplygin.Plane(), -1.0)
    assert caught.value.field == "disk_radius"


def test_a_system_names_its_request_fields() -> None:
    ball = chaplygin.RollingSphere({"type": "sphere", "radius": 2.0}, 1.0)
    assert ball.to_dict() == {"system": "rolling_sphere",
                              "surface": {"type": "sphere", "radius": 2.0},
                              "ball_radius": 1.0}
    assert ball.control_names == ["omega1", "omega2"] and ball.dimension == 6
