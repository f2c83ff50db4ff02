"""The seam NLP's per-sample CasADi functions, built once per thread and reused by every NLP.

:func:`weldopt.planning.seam.nlp.build_seam_nlp` maps one SX function of a sample's
constraints (and :mod:`~weldopt.planning.seam.hessian` and :mod:`~weldopt.planning.seam.jacobian`
one of its Hessian and one of its Jacobian) over the ``N`` samples. They depend on the robot's
kinematics and the formulation, not on ``N``; a study whose seams have many lengths builds an
NLP per sample count, and building these three took about a third of each build (with them
kept, a build of the bundled seam's NLP went from 21–28 to 11–17 ms). An NLP that maps a kept
function is the one built afresh: the same expressions, evaluated the same way.

Each thread keeps its own (as :func:`weldopt.study.point.nlp_for` keeps its NLPs).
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["kept", "kinematics_key", "CACHE_SIZE", "DERIVATIVE_OPTIONS"]

CACHE_SIZE = 32
"""Functions kept per thread (the oldest goes first)."""

DERIVATIVE_OPTIONS = {"cse": True}
"""The Function options of a sample's Jacobian and Hessian blocks: common subexpressions
computed once. CasADi merges only identical operations on identical operands, so every output
is the same float (``tests/test_plan.py``), from 12 % (Jacobian) and 5 % (Hessian) fewer
instructions. The constraint function itself keeps none: it is what the blocks are
differentiated from, and merged nodes would sum their adjoints in another order."""

_F = TypeVar("_F")
_KEPT: dict[tuple, Any] = {}


def kinematics_key(robot: Any) -> tuple[str, bytes]:
    """What a sample's constraints depend on in the robot: its MDH rows and its tool."""
    return repr(tuple(robot.rows)), robot.T_6_tcp.tobytes()


def kept(key: tuple, build: Callable[[], _F], pin: object = None) -> _F:
    """``build()``, kept for this thread under ``key``.

    Args:
        key: What the function depends on (hashable).
        build: Builds it.
        pin: An object the function is built from (another kept function), when ``key`` names
            it by ``id``: the kept function is used only while that very object is the one
            given (an ``id`` may be reused once its object is gone).

    Returns:
        The kept function, or a new one (then kept).
    """
    k = (threading.get_ident(), *key)
    hit = _KEPT.get(k)
    if hit is not None and hit[0] is pin:
        return hit[1]
    value = build()
    if len(_KEPT) >= CACHE_SIZE:
        _KEPT.pop(next(iter(_KEPT)))
    _KEPT[k] = (pin, value)
    return value
