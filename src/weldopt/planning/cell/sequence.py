"""The order and directions of a job's seams that minimise the air time.

Each seam ``i`` may be run in direction ``d`` (0 as given, 1 reversed when allowed); running it
starts at configuration ``first[i][d]`` and ends at ``last[i][d]``. The cost of an air move is
its duration (:func:`weldopt.planning.timing.time_law.joint_move`, the straight jerk-limited move;
detours are not known yet when the order is chosen). The tour starts and ends at home.

Up to :data:`EXACT_LIMIT` seams the order is exact (Held-Karp dynamic programming over the
subsets of seams and the last seam and its direction, ``O(2^n n^2)``); beyond, a heuristic:
nearest neighbour from home, then 2-opt reversal of sub-sequences (directions flipped with
them) and per-seam direction flips until no move improves the tour.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["EXACT_LIMIT", "SEQUENCE_ORDERS", "REVERSE_MODES", "best_order"]

EXACT_LIMIT = 8
SEQUENCE_ORDERS = ("given", "shortest")
REVERSE_MODES = ("allow", "never")

Step = tuple[int, int]  # (seam, direction)


def _tour_cost(tour: list[Step], home_to: Callable, between: Callable, to_home: Callable) -> float:
    c = home_to(*tour[0]) + to_home(*tour[-1])
    for a, b in zip(tour[:-1], tour[1:], strict=True):
        c += between(a, b)
    return c


def best_order(
    n: int,
    directions: int,
    home_to: Callable[[int, int], float],
    between: Callable[[Step, Step], float],
    to_home: Callable[[int, int], float],
) -> tuple[list[Step], float]:
    """The tour of least cost.

    Args:
        n: Number of seams.
        directions: 1 (as given only) or 2 (either way).
        home_to: Cost [s] from home to the start of seam ``i`` run in direction ``d``.
        between: Cost [s] from the end of ``(i, d)`` to the start of ``(j, e)``.
        to_home: Cost [s] from the end of ``(i, d)`` back home.

    Returns:
        ``([(seam, direction), ...], cost [s])``.
    """
    if n <= EXACT_LIMIT:
        return _held_karp(n, directions, home_to, between, to_home)
    return _heuristic(n, directions, home_to, between, to_home)


def _held_karp(n, directions, home_to, between, to_home):  # type: ignore[no-untyped-def]
    full = (1 << n) - 1
    best: dict[tuple[int, int, int], tuple[float, tuple[int, int, int] | None]] = {}
    for i in range(n):
        for d in range(directions):
            best[(1 << i, i, d)] = (home_to(i, d), None)
    for mask in range(1, full + 1):
        for i in range(n):
            for d in range(directions):
                key = (mask, i, d)
                if key not in best:
                    continue
                c0 = best[key][0]
                for j in range(n):
                    if mask & (1 << j):
                        continue
                    for e in range(directions):
                        nk = (mask | (1 << j), j, e)
                        c = c0 + between((i, d), (j, e))
                        if nk not in best or c < best[nk][0] - 1e-12:
                            best[nk] = (c, key)
    end = min(
        ((full, i, d) for i in range(n) for d in range(directions)),
        key=lambda k: (best[k][0] + to_home(k[1], k[2]), k),
    )
    cost = best[end][0] + to_home(end[1], end[2])
    tour: list[Step] = []
    k: tuple[int, int, int] | None = end
    while k is not None:
        tour.append((k[1], k[2]))
        k = best[k][1]
    return tour[::-1], cost


def _heuristic(n, directions, home_to, between, to_home):  # type: ignore[no-untyped-def]
    left = set(range(n))
    tour: list[Step] = []
    while left:
        cands = [(i, d) for i in sorted(left) for d in range(directions)]
        prev = tour[-1] if tour else None
        step = min(cands, key=lambda s: home_to(*s) if prev is None else between(prev, s))
        tour.append(step)
        left.remove(step[0])
    cost = _tour_cost(tour, home_to, between, to_home)
    improved = True
    while improved:
        improved = False
        for a in range(n):
            for b in range(a + 1, n + 1):
                seg = [(i, (1 - d) if directions == 2 else d) for i, d in tour[a:b][::-1]]
                cand = tour[:a] + seg + tour[b:]
                c = _tour_cost(cand, home_to, between, to_home)
                if c < cost - 1e-9:
                    tour, cost, improved = cand, c, True
    return tour, cost
