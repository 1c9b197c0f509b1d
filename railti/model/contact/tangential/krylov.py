"""Restarted GMRES with right preconditioning for the Newton steps of TANG.

A lean replacement of :func:`scipy.sparse.linalg.gmres` for long vectors and few iterations:
the Arnoldi basis is a (restart+1) × n array, orthogonalised by classical Gram–Schmidt, once
more where the norm drops by cancellation (Kahan's "twice is enough", see
:data:`_REORTHOGONALISE`); the Hessenberg matrix is reduced by Givens rotations as it grows,
so the residual norm of each iterate is known without a least-squares solve, and the small
triangular system is solved once per cycle. The residual vector of a restart comes from the
Arnoldi relation J Z y = V H y (no mat-vec).

The inner products and basis updates over the long vectors use ``numpy.einsum``, not BLAS:
OpenBLAS splits dot products from 10 000 entries and matrix–vector products from ~9 000 over
its threads, and on this shared 2-core machine a busy second core made each such call wait
~8 ms (a 128² TANG solve took 3 s instead of 0.5 s); einsum's single-threaded loops take
about twice BLAS's single-thread time (~3 µs per dot product of 5 000 entries).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg.lapack import dtrtrs

# Gram–Schmidt once more where the norm dropped below this share (Kahan–Parlett's criterion
# with κ = 10): with DGKS's 0.7 nearly every TANG iteration (98 %) repeated it, as a converging
# Krylov space leaves little of each new vector; at 0.1 about 3 % do, with the same mat-vec
# counts over 12 steady, transient and shift cases (as with no repetition at all)
_REORTHOGONALISE = 0.1


def _norm(w: np.ndarray) -> float:
    return math.sqrt(float(np.einsum("i,i->", w, w)))


# the basis arrays of the last call up to this many float64 entries (8 MB) are kept for the next: a
# Newton step's GMRES(100) on ~1000 unknowns spent ~180 µs (of ~250) allocating fresh ones
_KEEP_BASIS = 1_000_000
_BASIS: list[np.ndarray] = [np.empty(0)]


def _basis(m: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Uninitialised (m + 1, n) and (m, n) arrays for V and Z (kept ones when small enough;
    one caller at a time, as all of TANG)."""
    size = (2 * m + 1) * n
    if size > _KEEP_BASIS:
        return np.empty((m + 1, n)), np.empty((m, n))
    if _BASIS[0].size < size:
        _BASIS[0] = np.empty(size)
    buf = _BASIS[0]
    return buf[:(m + 1) * n].reshape(m + 1, n), buf[(m + 1) * n:size].reshape(m, n)


def gmres(matvec, b: np.ndarray, precond=None, *, rtol: float = 1e-8, restart: int = 40,
          max_restarts: int = 20, x0: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Solve J x = b with J given by ``matvec``; M ≈ J⁻¹ by ``precond`` (right preconditioning).

    Stops when |b − J x| ≤ rtol |b| by the residual of the Arnoldi relation (the Givens
    estimate: the true residual while the basis stays orthogonal, which the second
    Gram–Schmidt pass keeps only where it runs; not checked by a closing mat-vec) or after
    max_restarts cycles. Returns (x, number of mat-vecs); the
    caller checks the outcome on the nonlinear residual, so a cycle that stalls is not an
    error here.
    """
    precond = precond or (lambda v: v)
    n = b.size
    x = np.zeros(n) if x0 is None else x0.astype(np.float64, copy=True)
    bnorm = _norm(b)
    if bnorm == 0.0:
        return np.zeros(n), 0
    count = 0
    r = b - matvec(x) if x0 is not None else b.copy()
    count += x0 is not None
    m = min(restart, n)
    V, Z = _basis(m, n)
    H = np.zeros((m + 1, m))  # the Hessenberg matrix before rotation (for the restart residual)
    for _ in range(max_restarts):
        beta = _norm(r)
        if beta <= rtol * bnorm:
            break
        R = np.zeros((m, m))  # the rotated (upper triangular) Hessenberg matrix
        cs, sn = [0.0] * m, [0.0] * m
        rhs = [beta] + [0.0] * m  # Qᵀ β e1
        np.multiply(r, 1.0 / beta, out=V[0])
        k_done, converged = 0, False
        for k in range(m):
            Z[k] = precond(V[k])
            w = matvec(Z[k])
            count += 1
            basis = V[:k + 1]
            h = np.einsum("ij,j->i", basis, w)
            w -= np.einsum("i,ij->j", h, basis)
            after = _norm(w)
            before = math.sqrt(after * after + float(h @ h))  # |w| before (Pythagoras)
            if after < _REORTHOGONALISE * before:  # cancellation: once more ("twice is enough")
                h2 = np.einsum("ij,j->i", basis, w)
                w -= np.einsum("i,ij->j", h2, basis)
                h += h2
                after = _norm(w)
            H[:k + 1, k] = h
            H[k + 1, k] = after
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
                converged = True
                break
            np.multiply(w, 1.0 / after, out=V[k + 1])
        if k_done == 0:
            break
        y = dtrtrs(R[:k_done, :k_done], np.asarray(rhs[:k_done]), lower=0)[0]  # LAPACK: ~1 µs,
        # scipy.linalg.solve_triangular's checks ~7
        x += np.einsum("i,ij->j", y, Z[:k_done])
        if converged:
            break
        # r − J Z y = V (β e1 − H y): the new residual from the basis, no mat-vec
        c = -(H[:k_done + 1, :k_done] @ y)
        c[0] += beta
        r = np.einsum("i,ij->j", c, V[:k_done + 1])
    return x, count
