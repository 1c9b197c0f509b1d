"""NORM: the normal contact problem of Kalker's exact theory on a uniform grid (paper §5.1.2).

Given the undeformed distance h (nx, ny) [m] on a :class:`Grid` and either the approach δ [m]
or the total normal force F [N], find the pressure p ≥ 0 [Pa] with

    e = h − δ + A p ≥ 0,    p ≥ 0,    e·p = 0          (paper Eq. 18)

where A is the Boussinesq influence matrix (:mod:`railti.kernels.influence`) applied by FFT.
Solved with a bound-constrained conjugate-gradient method after Polonsky & Keer (1999): CG on
the free elements (p > 0, or p = 0 and penetrating), projection onto p ≥ 0, a restart whenever
the free set changes; for a prescribed force the approach is the mean of h + A p over the contact and the
pressure is rescaled to the force every iteration (the force is then exact and δ is an output).
The CG is preconditioned with the inverse of a circulant (FFT) spectrum of the influence
kernel (Vollebregt's 2014 idea; here Strang's circulant on the unpadded grid,
:func:`railti.kernels.convolution.strang`), which keeps the iteration count nearly
independent of the grid size (8–9 on CONTACT's tractcurv patch from 40² to 512²). Per
iteration: one mat-vec and one preconditioner solve (two FFT pairs, the preconditioner's on
the unpadded grid), plus a mat-vec when the projection changed
the pressure at many elements (at a few, their influence is summed directly); the rest of an
iteration is two launches of serial kernels (:mod:`railti.kernels.norm_cg`, on one work array
per grid shape), no BLAS (its threads stall on a busy machine). Hertz's start, the window's
box and the solution's scalars, gap and residual are kernels on the same work array too: on
small grids a solve's fixed part was NumPy calls of a few µs each.

The iteration starts from Hertz's solution where h is a quadratic form about its minimum, else
from a Hertz-shaped pressure on h's level sets scaled by one mat-vec (unless a warm start is
given), and runs on the bounding box of {h < δ} when that box is small against the grid: the
contact cannot lie elsewhere (u ≥ 0 for p ≥ 0), so the box holds the same solution with FFTs
of its own, smaller size. With the force prescribed, δ comes from a first pass on the whole
grid to 1e-3, and the box is checked against the final δ (re-solved on a larger box if not).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from railti.errors import InputError, SolverError
from railti.model.contact.grid import Grid
from railti.model.contact.halfspace import halfspace
from railti.model.materials import ContactMaterial


#: default tolerance on the relative pressure change Σ|Δp| / Σp of an iteration: force,
#: approach and p_max then lie within ~1e-9 of the converged values (wheelset patches; 1e-10
#: took 4 more iterations)
TOL = 1e-8


@dataclass(frozen=True)
class NormalSolution:
    """Solution of NORM (SI units; arrays of the grid's shape (nx, ny)).

    pressure [Pa]; contact: bool mask of p > 0; gap: deformed distance e [m] (0 in contact);
    approach δ [m]; normal_force Σ p dA [N]; normal_force_vector Σ p n dA [N] (Eq. 19, only
    when element normals were given, else None); pmax [Pa]; n_contact; iterations; residual:
    complementarity residual max(|e| on C, max(−e, 0) outside) / δ.
    """

    grid: Grid
    pressure: np.ndarray
    contact: np.ndarray
    gap: np.ndarray
    approach: float
    normal_force: float
    pmax: float
    n_contact: int
    iterations: int
    residual: float
    normal_force_vector: np.ndarray | None = None


def solve_normal(grid: Grid, h, material: ContactMaterial, *, force: float | None = None,
                 approach: float | None = None, normals=None, initial=None, tol: float = TOL,
                 max_iter: int = 1000) -> NormalSolution:
    """Solve the normal contact problem with a prescribed ``force`` [N] or ``approach`` [m].

    h: undeformed distance (nx, ny) [m], positive where the surfaces are apart. normals:
    optional unit normals of the rail surface per element, shape (nx, ny, 3), used for the force
    vector of Eq. 19. initial: optional pressure (nx, ny) [Pa] to start from (warm start).
    tol: convergence on the relative change Σ|Δp| / Σp. Raises SolverError when max_iter is
    reached, InputError on bad input.
    """
    h = grid.check_field("undeformed distance h", h)
    if (force is None) == (approach is None):
        raise InputError("NORM: give exactly one of the normal force and the approach")
    if force is not None and not (np.isfinite(force) and force > 0):
        raise InputError(f"NORM: the normal force must be > 0 N, got {force!r}")
    if approach is not None and not np.isfinite(approach):
        raise InputError(f"NORM: the approach must be finite, got {approach!r}")
    if not (0 < tol < 1):
        raise InputError(f"NORM: tol must lie in (0, 1), got {tol!r}")
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64)
        if normals.shape != grid.shape + (3,) or not np.all(np.isfinite(normals)):
            raise InputError(f"NORM: normals must be a finite array of shape {grid.shape + (3,)}, "
                             f"got shape {normals.shape}")
    space = halfspace(grid, material)
    dA = grid.element_area

    u = None  # A p where known
    if initial is not None:
        p = np.clip(grid.check_field("initial pressure", initial), 0.0, None)
    else:
        p = _quadratic_start(grid, h, material, force, approach, space)
        if p is None:
            p, u = _hertzian_start(space, h, force=force, approach=approach)
    # _iterate scales its start to the force again (it must: a window holds only part of p).
    # This first scaling looks redundant but is kept: without it the start differs by one
    # rounding (p·f, f = 1 ± a few ulp), and on small grids the CG then stops an iteration
    # earlier or later — CONTACT's Carter 55 × 1 case moves by 1e-8 of Σp.
    total = p.sum() if force is not None else None
    if total == 0.0:
        p, u = np.full(grid.shape, force / (grid.size * dA)), None
        total = p.sum()
    if force is not None:
        factor = force / (total * dA)
        p *= factor
        if u is not None:
            u *= factor

    ops = _operators(space)
    w = ops.work
    if approach is not None and not np.any(p > 0.0) and np.all(h >= approach):
        w.start(h, p, None, dA, approach)
        w.u[...] = 0.0
        return _finish(ops, grid, 0, normals)

    # Contact lies where h < δ (there e = 0 needs u = δ − h > 0; elsewhere e ≥ u ≥ 0 with
    # p = 0): the problem is solved on the box of that set when it is small against the grid.
    # With the approach prescribed the box is known; with the force prescribed, δ is first
    # found to 1e-3 on the whole grid, and the box is checked against the final δ. Each pass
    # leaves p and u = A p in the work arrays of the grid (w).
    w.h[...] = h
    if approach is not None:
        window, _ = _window(w, grid, approach, 0.0, 0.0)
        it, delta = _solve_on(space, window, h, p, u, force, approach, tol, max_iter)
    else:
        window, h_min = _window(w, grid, 0.0, 0.5, 0.5)  # below halfway between min h and max h
        if window is not None:
            it, delta = _iterate(space, h, p, u, force, None, max(tol, _FIRST_PASS_TOL), max_iter)
        else:
            delta = None  # the contact may cover most of the grid: no window
        while delta is not None:
            p, u = w.p.copy(), w.u.copy()
            window, _ = _window(w, grid, delta + _DELTA_MARGIN * (delta - h_min), 0.0, 0.0)
            more, delta = _solve_on(space, window, h, p, u, force, None, tol, max_iter - it)
            it += more
            if window is None:
                break
            outside = np.ones(grid.shape, dtype=bool)
            outside[window] = False
            if not np.any((h < delta) & outside):
                break
        else:
            it, delta = _iterate(space, h, p, u, force, None, tol, max_iter)
    return _finish(ops, grid, it, normals)


#: Hertz's start (:func:`_quadratic_start`) is taken where h departs from its quadratic form
#: by at most this share of Hertz's approach over the ellipse widened by _FIT_REACH, and its
#: cross term is at most this share of 2 √(A B) (the ellipse's axes along the grid's)
_QUADRATIC_FIT_TOL = 1e-2
_FIT_REACH = 1.2


def _quadratic_start(grid: Grid, h: np.ndarray, material: ContactMaterial, force, approach, space=None):
    """Hertz's pressure [Pa] (nx, ny) as the start where h is a quadratic form about its
    minimum (CONTACT starts a Hertzian case from Hertz's solution too, its ``m_sdis``), else
    None (then :func:`_hertzian_start`). space: the grid's half-space, if at hand.

    The form q = h_0 + A x² + B y² + C x y about the minimum comes from the second
    differences of h at its lowest element (exact for a quadratic h); Hertz's ellipse for A, B
    with the force, or with the approach above the minimum, is the start when q matches h within
    _QUADRATIC_FIT_TOL of Hertz's approach over the ellipse widened by _FIT_REACH. Gaps of
    wheel and rail profiles mostly fail that test. The level-set start of :func:`_hertzian_start`
    has the ellipse of h's level sets instead (axis ratio √(B/A), not Hertz's): on CONTACT's
    tractcurv patch (a/b = 0.5) NORM took 17 iterations from this start against 22 from that
    one at 40², 9 against 16 at 160²."""
    k = int(np.argmin(h))
    i, j = divmod(k, grid.ny)
    if not (0 < i < grid.nx - 1 and 0 < j < grid.ny - 1):
        return None
    n = h[i - 1:i + 2, j - 1:j + 2].tolist()     # the 3 × 3 neighbourhood, as floats
    dx, dy = grid.dx, grid.dy
    A = (n[2][1] - 2.0 * n[1][1] + n[0][1]) / (2.0 * dx * dx)
    B = (n[1][2] - 2.0 * n[1][1] + n[1][0]) / (2.0 * dy * dy)
    C = (n[2][2] - n[2][0] - n[0][2] + n[0][0]) / (4.0 * dx * dy)
    if not (A > 0.0 and B > 0.0 and abs(C) <= _QUADRATIC_FIT_TOL * 2.0 * math.sqrt(A * B)):
        return None
    gx, gy = (n[2][1] - n[0][1]) / (2.0 * dx), (n[1][2] - n[1][0]) / (2.0 * dy)
    det = 4.0 * A * B - C * C
    sx, sy = (-2.0 * B * gx + C * gy) / det, (-2.0 * A * gy + C * gx) / det  # minimum − centre
    q_min = n[1][1] + 0.5 * (gx * sx + gy * sy)
    from railti.model.contact.normal import hertz

    try:
        if force is not None:
            hz = hertz.solve_force(A, B, force, material)
        elif approach - q_min > 0.0:
            hz = hertz.solve_approach(A, B, approach - q_min, material)
        else:
            return None
    except InputError:
        return None
    # p and the fit over the grid in one pass (norm_cg._hertz_start), x and y from the minimum
    w = _operators(halfspace(grid, material) if space is None else space).work
    w.h[...] = h
    w.hertz_in[:] = (i, j, dx, dy, sx, sy, A, B, C, q_min, hz.a, hz.b, hz.p0, _FIT_REACH ** 2)
    w.hertz_start()
    misfit, near, loaded, _ = w.hertz_out.tolist()
    if near == 0.0 or misfit > _QUADRATIC_FIT_TOL * hz.approach or loaded == 0.0:
        return None
    return w.p.copy()


def _hertzian_start(space, h: np.ndarray, *, force=None, approach=None):
    """A first pressure shaped like Hertz's: p = K √(s − h) where h < s. For a Hertzian gap
    the contact is h < s with s = h_min + (δ − h_min)/2; K makes A p best match δ − h there
    (least squares, one mat-vec). With the force prescribed, δ is unknown: from a first level,
    s is rescaled once by F ∝ (δ − h_min)^{3/2} to the force. The iteration starts from it;
    it only has to be a fair guess. Falls back to the local estimate (δ − h)/C(0) where the
    guess has no support. Returns (p [Pa], A p [m] or None where not computed)."""
    h_min = float(h.min())
    depth = approach - h_min if approach is not None else 0.5 * (float(np.median(h)) - h_min)
    p, Ap = np.zeros(h.shape), None
    for _ in range(2 if force is not None else 1):
        if not depth > 0.0:
            break
        q = np.sqrt(np.clip(h_min + 0.5 * depth - h, 0.0, None))
        inside = q > 0.0
        Aq = _displacement(space, q)
        u = Aq[inside]
        target = (h_min + depth - h)[inside]
        # (einsum, not np.dot: no BLAS threads)
        K = float(np.einsum("i,i->", u, target) / np.einsum("i,i->", u, u)) if np.any(u) else 0.0
        p, Ap = K * q, K * Aq
        if force is not None:
            total = float(p.sum() * space.grid.element_area)
            if not total > 0.0:
                break
            depth *= (force / total) ** (2.0 / 3.0)
    if approach is not None and not np.any(p > 0.0):
        p, Ap = np.clip(approach - h, 0.0, None) / space.self_influence, None
    return p, Ap


# the window is used when its box holds at most this share of the grid
_WINDOW_SHARE = 0.6
_FIRST_PASS_TOL = 1e-3     # relative pressure change of the whole-grid pass (force prescribed)
_DELTA_MARGIN = 0.05       # the box covers h < δ + 5 % of (δ − min h)


def _window(w, grid: Grid, c0: float, c1: float, c2: float):
    """(the bounding box of h < c0 + c1 min h + c2 max h widened by one element, or None when
    it is empty or would hold more than _WINDOW_SHARE of the grid; min h) for h in the work
    arrays w of the grid (norm_cg._box)."""
    w.box_in[:] = (c0, c1, c2)
    w.box()
    h_min, _, i0, i1, j0, j1 = w.box_out.tolist()
    if i1 < 0:
        return None, h_min
    rows = slice(max(int(i0) - 1, 0), min(int(i1) + 2, grid.nx))
    cols = slice(max(int(j0) - 1, 0), min(int(j1) + 2, grid.ny))
    if (rows.stop - rows.start) * (cols.stop - cols.start) > _WINDOW_SHARE * grid.size:
        return None, h_min
    return (rows, cols), h_min


def _solve_on(space, window, h, p, u, force, approach, tol, max_iter):
    """:func:`_iterate` on the window (rows, columns; zero pressure outside it) or, for None,
    on the whole grid (u: A p or None). Returns (iterations, δ) and leaves p and u = A p on
    the whole grid in the grid's work arrays."""
    if window is None:
        return _iterate(space, h, p, u, force, approach, tol, max_iter)
    part = space.part(*space.grid.part(*window).shape)
    it, delta = _iterate(part, h[window], p[window], None, force, approach, tol, max_iter)
    pw = _operators(part).work.p
    ops = _operators(space)
    w = ops.work
    w.start(h, 0.0, force, space.grid.element_area, approach)
    w.p[window] = pw
    ops.matrix.product(w.p_, w.u_)
    return it, delta


def _iterate(space, h, p, u, force, approach, tol, max_iter):
    """The bound-constrained, preconditioned CG of Polonsky & Keer on one operator, from the
    pressure p and u = A p (None: computed here); returns (iterations, δ) and leaves p and
    A p in the operator's work arrays. Raises SolverError after max_iter iterations.

    The steps between the FFT products are :mod:`railti.kernels.norm_cg`'s, on the work
    arrays of the grid's shape: the free set of the next iteration is found in the pass that
    updates p and u (δ from the sums of the trial step), except after a cut to p ≥ 0 (then u
    = A p is completed by the cut elements' influence, or computed anew when they are many);
    G = Σ g (z − shift) over the free set is Σ g z − shift Σ g."""
    from railti.kernels import norm_cg

    dA = space.grid.element_area
    total = p.sum() if force is not None else None
    if force is not None:
        if total > 0:
            factor = force / (total * dA)
            p = p * factor
            u = None if u is None else u * factor
        else:
            p, u = np.full(h.shape, force / (h.size * dA)), None
    ops = _operators(space)
    w = ops.work
    state = w.state
    w.start(h, p, force, dA, approach)
    if u is None:
        ops.matrix.product(w.p_, w.u_)
    else:
        w.u[...] = u
    w.classify()
    s = state.tolist()  # the scalars as Python floats (NumPy's scalars cost ~0.1 µs an operation)
    if s[norm_cg.N_ACTIVE] == 0:
        raise SolverError("NORM: the contact area vanished during the iteration",
                          residual=float("nan"), iterations=1)
    change, delta = np.inf, approach
    precondition, product, direction, step = ops.inverse.solve, ops.matrix.product, w.direction, w.step
    pin, z, t, r = w.pin, w.z, w.t_, w.r_
    for it in range(1, max(max_iter, 0) + 1):
        delta = s[norm_cg.DELTA]
        precondition(pin, z)
        direction()
        product(t, r)  # r = A t
        step()
        s = state.tolist()
        outcome = s[norm_cg.OUTCOME]
        if outcome == norm_cg.EXACT:  # already exact on the current contact set
            return it, delta
        if outcome == norm_cg.VANISHED:
            raise SolverError("NORM: the contact area vanished during the iteration",
                              residual=float("nan"), iterations=it + 1)
        if outcome == norm_cg.FRESH:
            product(w.p_, w.u_)
        elif outcome == norm_cg.CUT:  # u = A p: the influence of the few cut elements added
            ops.add_cut()
        total = s[norm_cg.P_SUM]
        change = s[norm_cg.CHANGE] / total if total > 0 else 0.0
        if change < tol:
            return it, delta
        if outcome != norm_cg.OK:  # FRESH or CUT
            w.classify()
            s = state.tolist()
            if s[norm_cg.N_ACTIVE] == 0:
                raise SolverError("NORM: the contact area vanished during the iteration",
                                  residual=float("nan"), iterations=it + 1)
    residual = _finish(ops, space.grid, max_iter, None).residual
    raise SolverError(f"NORM did not converge in {max_iter} iterations "
                      f"(relative change {change:.2e} > tol {tol:.1e}, "
                      f"residual {residual:.2e})", residual=change, iterations=max_iter)


class _Operators:
    """NORM's products on one half-space: A p (:class:`EvenToeplitz` on row buffers), the
    preconditioner (:class:`PeriodicInverse`), the work arrays of the grid's shape and the
    direct sum of a few cut elements' influence into u."""

    def __init__(self, space):
        from railti.kernels.convolution import EvenToeplitz, PeriodicInverse
        from railti.kernels.norm_cg import workspace

        shape = space.grid.shape
        kernel = space.kernels["nn"]
        self.matrix = EvenToeplitz(kernel, shape)
        self.inverse = PeriodicInverse(kernel, shape)
        self.work = workspace(shape[0], shape[1], self.matrix.fshape[1])
        self.add_cut = self.work.add_cut(kernel)


_OPERATORS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _operators(space) -> _Operators:
    """The :class:`_Operators` of a half-space (kept while the half-space is)."""
    ops = _OPERATORS.get(space)
    if ops is None:
        ops = _OPERATORS[space] = _Operators(space)
    return ops


def _displacement(space, p: np.ndarray) -> np.ndarray:
    """u = A p [m] (a new (nx, ny) array) for a pressure p [Pa], through the work arrays
    (not while an iteration uses them)."""
    ops = _operators(space)
    w = ops.work
    w.p[...] = p
    ops.matrix.product(w.p_, w.u_)
    return w.u.copy()


def _finish(ops, grid: Grid, iterations, normals) -> NormalSolution:
    """The solution for the pressure p and u = A p in the work arrays of ``ops``: δ the
    prescribed approach or, for a prescribed force, the mean of u + h over p > 0; the gap
    e = u + h − δ (0 in contact); the residual of :class:`NormalSolution`
    (norm_cg._finish, one pass through the work arrays)."""
    from railti.kernels import norm_cg

    w = ops.work
    w.finish()
    delta, pmax, total, worst, n = (w.state[k] for k in (norm_cg.DELTA, norm_cg.P_MAX, norm_cg.TOTAL,
                                                         norm_cg.WORST, norm_cg.N_ACTIVE))
    pressure = w.p.copy()
    vector = None
    if normals is not None:
        vector = np.einsum("ij,ijk->k", pressure, normals) * grid.element_area
    return NormalSolution(grid=grid, pressure=pressure, contact=pressure > 0.0, gap=w.g.copy(),
                          approach=float(delta), normal_force=float(total * grid.element_area),
                          pmax=float(pmax), n_contact=int(n), iterations=iterations,
                          residual=float(worst / abs(delta) if delta != 0.0 else worst),
                          normal_force_vector=vector)
