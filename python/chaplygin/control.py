"""python-control adapters: a chaplygin system as a ``control.NonlinearIOSystem``.

``to_iosys(system)`` wraps a ``System`` (``KnifeEdge(...)``, ...) or a ``UserSystem``
(a system file): its update function is the system's Rust ``velocity(x, u)``
(``qdot = f(q) + sum_i g_i(q) u_i``, the one definition of the fields), its output the
full ambient state, so ``ct.linearize``, ``ct.input_output_response`` and
``control.optimal`` work on it. python-control is an optional dependency
(``pip install control``); importing this module does not need it, calling
``to_iosys`` does."""

from __future__ import annotations

from typing import Any

from ._chaplygin import System, UserSystem


def to_iosys(system: System | UserSystem, *, name: str | None = None) -> Any:
    """``system`` as a ``control.NonlinearIOSystem`` with states and outputs named
    ``system.state_names`` (the output is the state) and inputs ``system.control_names``;
    ``name`` defaults to the system's. The update function ``(t, x, u, params)`` calls
    the Rust ``velocity``; a state the fields cannot take (non-finite) raises the
    module's ``RequestError``."""
    import control as ct  # type: ignore[import-untyped,import-not-found,unused-ignore]

    def update(t: float, x: Any, u: Any, params: Any) -> Any:
        return system.velocity(x, u)

    states = list(system.state_names)
    return ct.NonlinearIOSystem(
        update, None, inputs=list(system.control_names), outputs=states, states=states,
        name=name or system.name)
