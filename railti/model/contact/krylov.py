"""Restarted GMRES with right preconditioning for the Newton steps of TANG.

A lean replacement of :func:`scipy.sparse.linalg.gmres` for long vectors and few iterations:
the Arnoldi basis is a (restart+1) × n array, orthogonalised by classical Gram–Schmidt, once
more where the norm drops by cancellation (Kahan's "twice is enough"; BLAS matrix–vector
products instead of a Python loop over the basis); the Hessenberg matrix is reduced by Givens
rotations as it grows, so the residual norm of each iterate is known without a least-squares
solve, and the small triangular system is solved once per cycle.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular


def gmres(matvec, b: np.ndarray, precond=None, *, rtol: float = 1e-8, restart: int = 40,
          max_restarts: int = 20, x0: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Solve J x = b with J given by ``matvec``; M ≈ J⁻¹ by ``precond`` (right preconditioning).

    Stops when |b − J x| ≤ rtol |b| (true residual, checked at every restart) or after
    max_restarts cycles. Returns (x, number of mat-vecs); the caller checks the outcome on the
    nonlinear residual, so a cycle that stalls is not an error here.
    """
    precond = precond or (lambda v: v)
    n = b.size
    x = np.zeros(n) if x0 is None else x0.astype(np.float64, copy=True)
    bnorm = float(np.linalg.norm(b))
    if bnorm == 0.0:
        return np.zeros(n), 0
    count = 0
    r = b - matvec(x) if x0 is not None else b.copy()
    count += x0 is not None
    m = min(restart, n)
    V = np.empty((m + 1, n))
    Z = np.empty((m, n))
    for _ in range(max_restarts):
        beta = float(np.linalg.norm(r))
        if beta <= rtol * bnorm:
            break
        R = np.zeros((m, m))  # the rotated (upper triangular) Hessenberg matrix
        cs, sn = [0.0] * m, [0.0] * m
        rhs = [beta] + [0.0] * m  # Qᵀ β e1
        V[0] = r / beta
        k_done = 0
        for k in range(m):
            Z[k] = precond(V[k])
            w = matvec(Z[k])
            count += 1
            before = float(np.linalg.norm(w))
            h = V[:k + 1] @ w
            w -= h @ V[:k + 1]
            after = float(np.linalg.norm(w))
            if after < 0.7 * before:  # cancellation: orthogonalise once more ("twice is enough")
                h2 = V[:k + 1] @ w
                w -= h2 @ V[:k + 1]
                h += h2
                after = float(np.linalg.norm(w))
            col = h.tolist() + [after]
            for i in range(k):
                col[i], col[i + 1] = cs[i] * col[i] + sn[i] * col[i + 1], \
                    -sn[i] * col[i] + cs[i] * col[i + 1]
            rho = math.hypot(col[k], after)
            if rho == 0.0:
                break  # J Z[k] lies in the earlier basis: singular direction, keep x so far
            cs[k], sn[k] = col[k] / rho, after / rho
            col[k] = rho
            rhs[k + 1] = -sn[k] * rhs[k]
            rhs[k] = cs[k] * rhs[k]
            R[:k + 1, k] = col[:k + 1]
            k_done = k + 1
            if after <= 1e-300 or abs(rhs[k + 1]) <= rtol * bnorm:
                break
            V[k + 1] = w / after
        y = solve_triangular(R[:k_done, :k_done], np.asarray(rhs[:k_done]), check_finite=False)
        x += y @ Z[:k_done]
        r = b - matvec(x)
        count += 1
    return x, count
