"""User systems from a system file (the lie schema, docs/brackets.md): the formulas as
numbers, the check and projection onto the constraints, and brackets / stlc / audit
taking them as the spec they were read from."""

from __future__ import annotations

import json

import numpy as np
import pytest

import chaplygin
from conftest import EXAMPLES

HEISENBERG = EXAMPLES / "systems" / "heisenberg.json"

# The unicycle on the unit sphere, written as a system file: rotations about e3 and e1
# (tangent to the sphere), Q = {x^2 + y^2 + z^2 = 1} of dimension 2.
SPHERE = {
    "name": "sphere_rotations",
    "state": ["x", "y", "z"],
    "parameters": {"w": 2.0},
    "drift": ["0", "0", "0"],
    "controls": [["-w*y", "w*x", "0"], ["0", "-z", "y"]],
    "constraints": ["x^2 + y^2 + z^2 - 1"],
    "sample": {"box": {"x": [-1, 1], "y": [-1, 1], "z": [-1, 1]}},
}


def test_a_system_file_as_numbers() -> None:
    s = chaplygin.System.from_file(HEISENBERG)
    assert isinstance(s, chaplygin.UserSystem)
    assert (s.name, s.state_names, s.control_names) == ("heisenberg", ["x", "y", "z"], ["u1", "u2"])
    assert (s.dimension, s.has_drift, s.parameters) == (3, False, {"a": 1.0})
    q = np.array([0.3, -0.4, 2.0])
    drift, g = s.fields(q)
    # The file's formulas, a = 1: g1 = (1, 0, -y/2), g2 = (0, 1, x/2).
    assert drift.tolist() == [0.0, 0.0, 0.0]
    assert g.tolist() == [[1.0, 0.0, 0.2], [0.0, 1.0, 0.15]]
    np.testing.assert_array_equal(s.velocity(q, [2.0, -1.0]), 2.0 * g[0] - g[1])
    qs = np.array([q, 2 * q, -q])
    drifts, gs = s.fields(qs)
    assert drifts.shape == (3, 3) and gs.shape == (3, 2, 3)
    assert gs[1].tolist() == s.fields(2 * q)[1].tolist()
    assert s.velocity(qs, [1.0, 0.0]).tolist() == gs[:, 0].tolist()
    assert s.residuals(q).shape == (0,)
    s.check(qs)
    assert s.project(qs).tolist() == qs.tolist()
    assert s.to_dict() == json.loads(HEISENBERG.read_text())
    assert s.spec == HEISENBERG


def test_constraints_check_and_projection() -> None:
    s = chaplygin.System.from_dict(SPHERE)
    assert (s.dimension, s.has_drift) == (2, True)
    q = s.project([0.5, 0.5, 0.9])
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-15)
    # Gauss-Newton with minimum-norm steps from a point on a ray stays on the ray.
    np.testing.assert_allclose(q / np.linalg.norm(q), np.array([0.5, 0.5, 0.9]) / np.linalg.norm([0.5, 0.5, 0.9]), atol=1e-15)
    s.check(q)
    assert abs(s.residuals(q)[0]) < 1e-14
    _, g = s.fields(q)
    # The fields are tangent to the sphere: grad c . g = 2 q . g = 0.
    np.testing.assert_allclose(g @ q, [0.0, 0.0], atol=1e-15)
    with pytest.raises(chaplygin.ManifoldError) as error:
        s.check([0.0, 0.0, 1.1])
    assert error.value.field == "constraints[0]"
    with pytest.raises(chaplygin.ManifoldError) as error:
        s.check(np.array([q, [0.0, 0.0, 1.1]]))
    assert error.value.field == "q[1].constraints[0]"
    # The origin is a singular point of the constraint: no projection from it.
    with pytest.raises(chaplygin.ManifoldError) as error:
        s.project([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert error.value.field == "q[1]"
    with pytest.raises(chaplygin.RequestError) as error:
        s.fields([np.nan, 0.0, 1.0])
    assert error.value.field == "q[0]"
    with pytest.raises(chaplygin.RequestError) as error:
        s.velocity(q, [1.0, np.inf])
    assert error.value.field == "u[1]"
    with pytest.raises(ValueError):
        s.fields([1.0, 0.0])


def test_a_pole_of_a_formula_is_an_error_not_a_nan() -> None:
    s = chaplygin.System.from_dict({"name": "p", "state": ["x"], "controls": [["1/x"]]})
    assert s.fields([2.0])[1].tolist() == [[0.5]]
    with pytest.raises(chaplygin.RequestError) as error:
        s.fields([0.0])
    assert error.value.field == "q" and "controls[0][0]" in str(error.value)


def test_brackets_stlc_and_audit_take_them_as_their_spec() -> None:
    from_file = chaplygin.System.from_file(HEISENBERG)
    assert chaplygin.brackets(from_file).to_dict() == chaplygin.brackets(HEISENBERG).to_dict()
    assert str(chaplygin.stlc(from_file)) == str(chaplygin.stlc(str(HEISENBERG)))
    inline = chaplygin.System.from_dict(json.loads(HEISENBERG.read_text()))
    assert chaplygin.brackets(inline, depth=2, at={"x": 0.1}).rank == 3
    by_object = chaplygin.audit([from_file, chaplygin.System.from_dict(SPHERE)], samples=64)
    by_spec = chaplygin.audit([str(HEISENBERG), SPHERE], samples=64)
    strip = lambda r: [{k: v for k, v in row.items() if k not in ("seconds", "samples_per_second", "eval_seconds")} for row in r.rows]  # noqa: E731
    assert strip(by_object) == strip(by_spec)
    assert by_object.rows[0]["spec"] == str(HEISENBERG)
    assert by_object.all_full_rank


@pytest.mark.parametrize("edit, inner", [
    (lambda s: s["controls"][1].__setitem__(2, "x/2 + q"), "controls[1][2]"),
    (lambda s: s.__setitem__("drift", ["0", "0"]), "drift"),
    (lambda s: s.__setitem__("colour", "red"), "colour"),
    (lambda s: s["sample"]["box"].__setitem__("w", [0, 1]), "sample.box"),
])
def test_bad_files_are_refused_as_the_command_line_refuses_them(edit, inner: str, tmp_path,
                                                                cli_error) -> None:
    spec = json.loads(json.dumps(SPHERE))
    edit(spec)
    with pytest.raises(chaplygin.RequestError) as error:
        chaplygin.System.from_dict(spec)
    assert error.value.field == "spec" and inner in str(error.value)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(spec))
    with pytest.raises(chaplygin.RequestError) as error:
        chaplygin.System.from_file(path)
    assert error.value.field == str(path)
    # The command line's one line for the same file.
    assert cli_error(["brackets", str(path)]) == f"error: {error.value}"
