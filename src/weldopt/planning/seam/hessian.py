"""The seam NLP's Hessian of the Lagrangian, assembled from its block-tridiagonal structure.

:func:`weldopt.planning.seam.nlp.build_seam_nlp` hands it to IPOPT instead of CasADi's second
derivatives of the mapped MX graph (``tests/test_plan.py`` checks it against those to 1e-9).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import casadi

__all__ = ["lagrangian_hessian"]


def lagrangian_hessian(
    g1: casadi.Function,
    nlp: dict,
    X: casadi.MX,
    P: casadi.MX,
    inv_ds: casadi.MX,
    w: casadi.MX,
) -> casadi.Function:
    """The upper triangle of the Hessian of the Lagrangian, assembled from its known structure.

    ``L = lam_f f + lam_g . g``: the increment constraints are linear and the objective is
    quadratic, so the Hessian is block-tridiagonal: a dense 6x6 block per sample (the Hessian of
    ``lam_k . g_sample(q_k)``, from one mapped SX function, plus the objective's diagonal) and an
    identity band between neighbouring samples (the smoothness term). Built this way it costs a
    few microseconds per sample; CasADi's own second derivatives of the mapped MX graph cost
    about 20 (it is checked against them in the tests).
    """
    import casadi as ca
    import numpy as np

    from weldopt.planning.seam.sample_cache import DERIVATIVE_OPTIONS, kept

    N = X.shape[1]
    n_p = P.shape[0]
    h1 = kept(
        ("hessian", id(g1), n_p), lambda: _sample_hessian(g1, n_p, DERIVATIVE_OPTIONS), pin=g1
    )
    n_g = nlp["g"].numel()
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", n_g)
    c = 2 * w[0] * inv_ds**2 / (N - 1)  # smoothness weight of each interval
    z = ca.MX.zeros(1, 1)
    diag_row = 2 * w[1] / N + ca.horzcat(z, c) + ca.horzcat(c, z)
    band_row = -ca.horzcat(z, c)
    nz = ca.vec(
        h1.map(N)(X, P, ca.reshape(lam_g[: 6 * N], 6, N), lam_f * diag_row, lam_f * band_row)
    )
    # sample 0 has no band above it: drop those 6 entries; the rest is in column-major order
    per = 27
    first_band = np.cumsum([0] + [2 + j for j in range(5)])  # positions of the band entries
    keep = np.setdiff1d(np.arange(per * N), first_band)
    rows, cols = [], []
    for j in range(6):
        rows.append(np.r_[-6 + j, np.arange(j + 1)])
        cols.append(np.full(j + 2, j))
    r1, c1 = np.concatenate(rows), np.concatenate(cols)
    R = (r1[None, :] + 6 * np.arange(N)[:, None]).ravel()
    C = (c1[None, :] + 6 * np.arange(N)[:, None]).ravel()
    ok = R >= 0
    n_x = nlp["x"].numel()  # the joints, then any clearance slacks (whose block is zero)
    sp = ca.Sparsity.triplet(n_x, n_x, R[ok].tolist(), C[ok].tolist())
    hess = ca.MX(sp, nz[keep.tolist()])
    return ca.Function(
        "nlp_hess_l",
        [nlp["x"], nlp["p"], lam_f, lam_g],
        [hess],
        ["x", "p", "lam_f", "lam_g"],
        ["hess"],
    )


def _sample_hessian(
    g1: casadi.Function, n_p: int, options: dict[str, bool] | None = None
) -> casadi.Function:
    """One sample's block of the Hessian, as an SX function of ``(q, p, lam, diag, band)``.

    Its 27 values: per column, the band entry above the block, then the upper triangle of
    ``hess(lam . g1(q, p)) + diag I`` down to the diagonal. ``options`` are the Function's
    (:data:`~weldopt.planning.seam.sample_cache.DERIVATIVE_OPTIONS`).
    """
    import casadi as ca

    q = ca.SX.sym("q", 6)
    p = ca.SX.sym("p", n_p)
    lam = ca.SX.sym("lam", 6)
    diag = ca.SX.sym("diag")
    band = ca.SX.sym("band")
    H = ca.hessian(ca.dot(lam, g1(q, p)), q)[0]
    # per column j of a sample's block: the band entry above the block, then rows 0..j
    entries = []
    for j in range(6):
        entries.append(band)
        entries.extend(H[i, j] + (diag if i == j else 0) for i in range(j + 1))
    return ca.Function(
        "h_sample", [q, p, lam, diag, band], [ca.vertcat(*entries)], dict(options or {})
    )
