"""chaplygin: nonholonomic systems on surfaces, from Python.

A thin layer over the Rust crate ``chaplygin-api``, the one contract that the
``chaplygin`` command line also calls: a request is a dict in the command line's JSON
format (or keyword arguments naming its fields), the api reads and validates it, and the
result is a typed object whose arrays are numpy and whose ``to_dict()`` is exactly the
command line's JSON response.

- ``simulate(request)``, ``plan(request)``: ``Simulation`` (``t`` of shape (k,),
  ``states`` (k, n)) and ``Plan``;
- ``brackets(spec)``, ``stlc(spec)``: Lie brackets with the rank at a point, and
  Sussmann's check;
- ``audit(specs)`` and ``chaplygin.dask.audit``: the seeded controllability audit;
- ``track(request)``: closed-loop tracking (``Tracking``), and ``controller(request)``:
  the same request's feedback law as a ``Controller``, ``u = controller(t, q)`` in a
  Python loop around any plant;
- surfaces ``Plane``, ``Sphere``, ``Hyperboloid``, ``Torus``, ``Ellipsoid``,
  ``Cylinder``, ``Implicit(phi)`` and systems ``KnifeEdge``, ``RollingDisk``,
  ``RollingSphere``, ``KnifeEdgeDynamic``, ``RollingSphereDynamic``, ``BallGravity``,
  vectorised over numpy arrays; user systems from a system file,
  ``System.from_dict(spec)`` / ``System.from_file(path)`` (``UserSystem``);
- errors: ``chaplygin.Error`` and its subclasses, with the command line's one-line
  message and the request field as ``.field``.
"""

from __future__ import annotations

import os
from collections import abc
from typing import Any, Mapping

from . import _chaplygin
from ._chaplygin import (
    AuditReport,
    BallGravity,
    BracketsReport,
    Controller,
    Error,
    IntegrationError,
    KnifeEdge,
    KnifeEdgeDynamic,
    ManifoldError,
    NonFiniteError,
    Plan,
    PlanError,
    RequestError,
    RollingDisk,
    RollingSphere,
    RollingSphereDynamic,
    Simulation,
    StlcReport,
    Surface,
    System,
    Tracking,
    UserSystem,
    merge,
)

__version__: str = _chaplygin.__version__

__all__ = [
    "AuditReport",
    "BallGravity",
    "BracketsReport",
    "Controller",
    "Cylinder",
    "Ellipsoid",
    "Error",
    "Hyperboloid",
    "Implicit",
    "IntegrationError",
    "KnifeEdge",
    "KnifeEdgeDynamic",
    "ManifoldError",
    "NonFiniteError",
    "Plan",
    "PlanError",
    "Plane",
    "RequestError",
    "RollingDisk",
    "RollingSphere",
    "RollingSphereDynamic",
    "Simulation",
    "Sphere",
    "StlcReport",
    "Surface",
    "System",
    "Torus",
    "Tracking",
    "UserSystem",
    "audit",
    "brackets",
    "controller",
    "merge",
    "plan",
    "simulate",
    "stlc",
    "track",
]


def _given(kind: str, **fields: Any) -> dict[str, Any]:
    """The surface object of ``kind`` with the fields given (the rest take the api's
    defaults, which live in Rust only)."""
    spec: dict[str, Any] = {"type": kind}
    spec.update({k: v for k, v in fields.items() if v is not None})
    return spec


class Plane(Surface):
    """The plane through ``point`` normal to ``normal`` (default: ``x3 = 0``)."""

    def __new__(cls, point: Any = None, normal: Any = None) -> "Plane":
        return super().__new__(cls, _plain(_given("plane", point=point, normal=normal)))


class Sphere(Surface):
    """The sphere of ``radius`` about ``center`` (default: the unit sphere)."""

    def __new__(cls, radius: float | None = None, center: Any = None) -> "Sphere":
        return super().__new__(cls, _plain(_given("sphere", radius=radius, center=center)))


class Hyperboloid(Surface):
    """The one-sheet hyperboloid (3.17) with waist radius ``waist``."""

    def __new__(cls, waist: float | None = None) -> "Hyperboloid":
        return super().__new__(cls, _plain(_given("hyperboloid", waist=waist)))


class Torus(Surface):
    """The torus (3.23) with major radius ``R`` and minor radius ``r``."""

    def __new__(
        cls, major_radius: float | None = None, minor_radius: float | None = None
    ) -> "Torus":
        spec = _given("torus", major_radius=major_radius, minor_radius=minor_radius)
        return super().__new__(cls, _plain(spec))


class Ellipsoid(Surface):
    """The ellipsoid with semi-axes ``(a, b, c)``."""

    def __new__(cls, semi_axes: Any = None) -> "Ellipsoid":
        return super().__new__(cls, _plain(_given("ellipsoid", semi_axes=semi_axes)))


class Cylinder(Surface):
    """The cylinder of ``radius`` about ``e3``."""

    def __new__(cls, radius: float | None = None) -> "Cylinder":
        return super().__new__(cls, _plain(_given("cylinder", radius=radius)))


class Implicit(Surface):
    """``M = {phi(x) = 0}`` from a formula in ``x1, x2, x3``
    (``Implicit("x1^2/4 + x2^2 + x3^2 - 1")``); ``sample_box`` ``[[lo, hi]] * 3`` is
    needed only where points are sampled (``brackets``, ``audit``)."""

    def __new__(cls, phi: str, sample_box: Any = None) -> "Implicit":
        return super().__new__(cls, _plain(_given("implicit", phi=phi, sample_box=sample_box)))


_SCALARS = (str, int, float, bool, type(None))


def _plain(value: Any) -> Any:
    """``value`` with numpy arrays and scalars, tuples, surfaces and systems turned into
    the JSON-like objects the api reads (no field is checked here). Plain JSON values are
    tested first: this runs on every request."""
    if isinstance(value, _SCALARS):
        return value
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (Surface, System)):
        return value.to_dict()
    if isinstance(value, abc.Mapping):
        return {k: _plain(v) for k, v in value.items()}
    tolist = getattr(value, "tolist", None)
    if tolist is not None and not isinstance(value, bytes):
        return _plain(tolist())
    return value


def _request(request: Mapping[str, Any] | None, fields: Mapping[str, Any]) -> dict[str, Any]:
    """The request dict: ``request`` with ``fields`` added; a ``system`` given as a
    ``System`` object stands for its fields (``system``, ``surface``, the radius)."""
    body: dict[str, Any] = dict(request or {})
    for key, value in fields.items():
        if key in body:
            raise TypeError(f"{key} given both in the request dict and as a keyword")
        body[key] = value
    system = body.get("system")
    if isinstance(system, System):
        named = system.to_dict()
        clash = sorted(k for k in named if k != "system" and k in body)
        if clash:
            raise TypeError(f"{', '.join(clash)} given beside a System, which names it")
        body.update(named)
    plain: dict[str, Any] = _plain(body)
    return plain


def _call(run: Any, request: Mapping[str, Any] | None, fields: Mapping[str, Any]) -> Any:
    """``run`` on the request: a plain JSON dict goes to the api as it is (the module
    converts it, refusing with ``TypeError`` anything that is not JSON: a numpy value,
    a ``System``); only then is it made plain by ``_request``."""
    if not fields and type(request) is dict:
        try:
            return run(request)
        except TypeError:
            pass
    return run(_request(request, fields))


def simulate(request: Mapping[str, Any] | None = None, /, **fields: Any) -> Simulation:
    """Integrates a schedule of constant controls: ``simulate(request_dict)`` or
    ``simulate(system=KnifeEdge(Torus(5, 2)), start={...}, segments=[...])``.

    The request is ``chaplygin simulate``'s (docs/simulate.md). Returns a
    ``Simulation``; raises ``RequestError`` (``.field`` names the field),
    ``IntegrationError`` or ``NonFiniteError``. The GIL is released while it runs."""
    result: Simulation = _call(_chaplygin.simulate, request, fields)
    return result


def plan(request: Mapping[str, Any] | None = None, /, **fields: Any) -> Plan:
    """Plans a maneuver between two states: ``plan(request_dict)`` or
    ``plan(system=RollingSphere(Sphere(2), 1), start={...}, goal={...})``.

    The request is ``chaplygin plan``'s (docs/plan.md). Returns a ``Plan`` whose
    segments ``simulate`` accepts unchanged; raises ``RequestError`` for a malformed
    request and ``PlanError`` when planning fails. The GIL is released while it runs."""
    result: Plan = _call(_chaplygin.plan, request, fields)
    return result


def track(request: Mapping[str, Any] | None = None, /, **fields: Any) -> Tracking:
    """Runs a feedback law in closed loop on a plant: ``track(request_dict)`` or
    ``track(system=KnifeEdge(Torus(2, 0.7)), start={...}, reference={...},
    controller={"kind": "lqr"}, control_period=0.01)``.

    The request is ``chaplygin track``'s (docs/track.md). Returns a ``Tracking``
    (``times`` (k,), ``states`` (k, n), ``errors`` (k, d), ``controls`` (k - 1, 2),
    ``to_dict()`` the command line's response); raises ``RequestError`` (``.field``
    names the field), ``IntegrationError`` or ``NonFiniteError``. The GIL is released
    while it runs."""
    result: Tracking = _call(_chaplygin.track, request, fields)
    return result


def controller(request: Mapping[str, Any] | None = None, /, **fields: Any) -> Controller:
    """The feedback law of a ``track`` request, built as ``track`` builds it (the
    reference integrated on the model, the law on it), for a loop of your own:
    ``u = ctl(t, q)`` gives the controls (2,) to hold from ``t`` on for the measured
    ambient state ``q`` (n,). Arguments as for ``track``; ``ctl.start``,
    ``ctl.control_period`` and ``ctl.horizon`` are the request's, ``ctl.reference(t)``
    and ``ctl.error(t, q)`` what ``track`` reports."""
    result: Controller = _call(Controller, request, fields)
    return result


def _spec(spec: Any) -> Any:
    """A spec dict made plain (surfaces and systems as their dicts, a ``UserSystem`` as
    the dict or the path it was read from); a path as it is."""
    if isinstance(spec, UserSystem):
        return spec.spec
    return _plain(spec) if isinstance(spec, (Mapping, System)) else spec


def brackets(
    spec: Any,
    *,
    depth: int | None = None,
    at: Mapping[str, float] | str | None = None,
    tolerance: float | None = None,
) -> BracketsReport:
    """Every bracket of the Lyndon basis up to ``depth`` and, at the point ``at``
    (``{"x1": 0.5}`` or ``"x1=0.5,..."``, the other states from the spec's equilibrium
    or its first seeded sample), their values and the rank of their span in ``T_q Q``.

    ``spec``: a system file or built-in system request as a dict, a ``System``
    (``KnifeEdge(Torus())``), or the path of a JSON file (docs/lie.md). ``tolerance``:
    the relative rank tolerance in (0, 1). ``str(report)`` is ``chaplygin brackets``'s
    text, ``report.to_dict()`` its ``--json``. The GIL is released while it runs."""
    return _chaplygin.brackets(_spec(spec), depth=depth, at=at, tolerance=tolerance)


def stlc(
    spec: Any,
    *,
    depth: int | None = None,
    at: Mapping[str, float] | str | None = None,
    tolerance: float | None = None,
) -> StlcReport:
    """Sussmann's sufficient condition for small-time local controllability at the
    spec's equilibrium (changed by ``at``), brackets up to ``depth``; arguments as for
    ``brackets``. ``str(report)`` is ``chaplygin stlc``'s text, ``to_dict()`` its
    ``--json``. The GIL is released while it runs."""
    return _chaplygin.stlc(_spec(spec), depth=depth, at=at, tolerance=tolerance)


def _audit_options(**given: Any) -> dict[str, Any]:
    """The audit's options object with the options given (the rest take the api's
    defaults)."""
    return {k: v for k, v in given.items() if v is not None}


def _audit_specs(specs: Any) -> Any:
    """The systems to audit made plain: dicts and ``System`` objects as dicts, paths as
    they are; one spec given alone is a list of one; None for the default set."""
    if specs is None:
        return None
    if isinstance(specs, (Mapping, System, UserSystem, str, os.PathLike)):
        return [_spec(specs)]
    return [_spec(s) for s in specs]


def audit(
    specs: Any = None,
    *,
    samples: int | None = None,
    depth: int | None = None,
    seed: int | None = None,
    shard: str | None = None,
    tolerance: float | None = None,
    keep_margins: bool | None = None,
    threads: int = 0,
) -> AuditReport:
    """The controllability audit of ``cargo xtask controllability-audit``: Chow's rank
    condition (or the accessibility rank) at ``samples`` seeded configurations of each
    system, in parallel on ``threads`` threads (0: one per core).

    ``specs``: a list of built-in system requests or system files (dicts), ``System``
    objects, or paths of JSON files, or one of them alone; None for every built-in
    system on every built-in surface. ``shard="I/N"`` runs the I-th of N slices of the samples (``merge`` joins
    them exactly). Options left None take the api's defaults. ``str(report)`` is the
    Markdown table, ``to_dict()`` the JSON report. The GIL is released while it runs."""
    options = _audit_options(samples=samples, depth=depth, seed=seed, shard=shard,
                             tolerance=tolerance, keep_margins=keep_margins)
    return _chaplygin.audit(_audit_specs(specs), options, threads)
