"""The seam NLP's constraint Jacobian, assembled from its block structure.

:func:`weldopt.planning.seam.nlp.build_seam_nlp` hands it to IPOPT (``nlpsol``'s ``jac_g``)
instead of CasADi's Jacobian of the mapped MX graph, which seeds the mapped sample function
once per colour of the block-diagonal pattern (six forward sweeps through the FK of every
sample); here one mapped SX function gives each sample's 6x6 block in a single evaluation,
3x faster on 201 samples. ``tests/test_plan.py`` checks it against CasADi's own Jacobian.

The rows, as :func:`~weldopt.planning.seam.nlp.build_seam_nlp` orders them: the 6 constraints
of each sample (block ``dg_k/dq_k``), the ``6 (N - 1)`` joint increments ``q_{k+1} - q_k``
(``+1`` and ``-1``), then ``C`` clearance rows per sample ``c_jk . q_k + σ_jk`` (the row's
parameters, and ``1`` for its slack).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import casadi

__all__ = ["constraint_jacobian"]


def constraint_jacobian(
    g1: casadi.Function, nlp: dict, X: casadi.MX, P: casadi.MX, Cs: casadi.MX, slots: int
) -> casadi.Function:
    """The Jacobian of the seam NLP's constraints, ``(x, p) -> (g, jac_g_x)``.

    Args:
        g1: The sample function ``g(q, p)`` (6 values; SX).
        nlp: The NLP (``x``, ``p``, ``g``) whose constraints these are.
        X: ``(6, N)`` the joint variables (the first ``6 N`` of ``x``, column-major).
        P: ``(n_p, N)`` the per-sample target parameters.
        Cs: ``(6, C N)`` the clearance rows' parameters (slot-major).
        slots: ``C``, clearance rows per sample.

    Returns:
        The function IPOPT calls for the constraints and their Jacobian (sparse,
        ``(6 N + 6 (N - 1) + C N) x (6 N + C N)``).
    """
    import casadi as ca
    import numpy as np

    from weldopt.planning.seam.sample_cache import DERIVATIVE_OPTIONS, kept

    N = X.shape[1]
    n_p = P.shape[0]
    j1 = kept(
        ("jacobian", id(g1), n_p), lambda: _sample_jacobian(g1, n_p, DERIVATIVE_OPTIONS), pin=g1
    )
    sp1 = j1.sparsity_out(0)
    r1, c1 = (np.asarray(v, dtype=np.int64) for v in sp1.get_triplet())
    blocks = j1.map(N)(X, P)  # (6, 6 N): the samples' blocks side by side, J's pattern each
    n_block = r1.size
    k = np.arange(N)[:, None]
    rows = [(6 * k + r1).ravel()]
    cols = [(6 * k + c1).ravel()]
    values = [blocks.nz[:]] if n_block else []
    # the increments q_{k+1} - q_k: row 6 N + 6 k + i
    m = np.arange(6 * (N - 1))
    rows += [6 * N + m, 6 * N + m]
    cols += [m + 6, m]
    values.append(ca.MX(ca.DM(np.r_[np.ones(m.size), -np.ones(m.size)])))
    if slots:
        base = 6 * N + 6 * (N - 1)
        jk = np.arange(slots * N)  # row base + j N + k, slack 6 N + j N + k
        i = np.arange(6)
        rows += [np.repeat(base + jk, 6), base + jk]
        cols += [(6 * (jk % N))[:, None].repeat(6, 1).ravel() + np.tile(i, jk.size), 6 * N + jk]
        values += [ca.vec(Cs), ca.MX(ca.DM(np.ones(jk.size)))]  # Cs column jN+k, rows i
    r, c = np.concatenate(rows), np.concatenate(cols)
    order = np.lexsort((r, c))  # compressed-column order: by column, then row
    n_g, n_x = nlp["g"].numel(), nlp["x"].numel()
    sp = ca.Sparsity.triplet(n_g, n_x, r[order].tolist(), c[order].tolist())
    nz = ca.vertcat(*values)[order.tolist()]
    return ca.Function(
        "nlp_jac_g",
        [nlp["x"], nlp["p"]],
        [nlp["g"], ca.MX(sp, nz)],
        ["x", "p"],
        ["g", "jac_g_x"],
    )


def _sample_jacobian(
    g1: casadi.Function, n_p: int, options: dict[str, bool] | None = None
) -> casadi.Function:
    """One sample's 6x6 block ``dg/dq`` as an SX function of ``(q, p)``.

    ``options`` are the Function's (:data:`~weldopt.planning.seam.sample_cache.DERIVATIVE_OPTIONS`).
    """
    import casadi as ca

    q = ca.SX.sym("q", 6)
    p = ca.SX.sym("p", n_p)
    return ca.Function("dg_sample", [q, p], [ca.jacobian(g1(q, p), q)], dict(options or {}))
