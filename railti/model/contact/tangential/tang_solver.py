"""The active-set Newton solver behind TANG (:mod:`railti.model.contact.tangential.tang`).

A tangential problem is handed over as S = W + L p on the contact area: L the linear
influence operator of the problem [m/Pa] on stacked tractions p = (p_x, p_y) of shape
(2, nx, ny) (a :class:`~railti.kernels.tang_operators.BlockToeplitz`), W the slip without traction [m]
and a preconditioner ≈ L⁻¹ (a :class:`~railti.kernels.tang_operators.PeriodicBlockInverse`, for steady
rolling followed by the strip sums that invert the difference along x). Coulomb's law closes
it: S = 0 and |p| ≤ μ_s p_n in adhesion, p = −μ_k p_n S/|S| in slip.

The iteration works on the values of the contact elements only (arrays (2, nc) in the order
of the flat grid index); mat-vecs scatter them into the FFT buffer and gather them back.
"""

from __future__ import annotations

import numpy as np

from railti.errors import SolverError
from railti.kernels.tang_operators import (
    BlockToeplitz,
    PeriodicBlockInverse,
    strip_sum_from_leading_edge,
)
from railti.model.contact.tangential.krylov import gmres


class Problem:
    """S = W + L p on a contact set with Coulomb friction.

    contact: bool mask (nx, ny); pressure: p_n (nx, ny) [Pa]; friction: a Friction;
    operator: L [m/Pa] (BlockToeplitz); W: (2, nx, ny) [m]; inverse: ≈ A⁻¹ on the periodic grid
    (PeriodicBlockInverse); transport: steady rolling, L ≈ A·D with D the backward difference
    along x (the preconditioner adds the strip sums D⁻¹); coupling: (L_xx, L_yy) at offset −dx
    (the leading neighbour), used with ``transport``; mu_field: optional μ per element (nx, ny)
    [-] in place of the friction's (μ_s = μ_k = mu_field: a law varying over the patch).
    """

    def __init__(self, contact, pressure, friction, operator: BlockToeplitz, W,
                 inverse: PeriodicBlockInverse, transport: bool = False,
                 coupling: tuple[float, float] = (0.0, 0.0), mu_field=None):
        self.contact = contact
        self.friction = friction
        self.operator = operator
        self.inverse = inverse
        self.transport = bool(transport)
        self.coupling = coupling
        self.W = np.asarray(W, dtype=np.float64)
        if mu_field is None:
            self.bound_s = friction.static * pressure
            self.bound_k = friction.kinetic * pressure
        else:
            self.bound_s = self.bound_k = mu_field * pressure

    def precondition(self, r: np.ndarray, mask: np.ndarray) -> np.ndarray:
        """≈ L⁻¹ r on the area ``mask`` for stacked fields r (2, nx, ny); a new array."""
        z = self.inverse.solve(r)
        return strip_sum_from_leading_edge(z, mask) if self.transport else z.copy()


# GMRES tolerance of the Newton steps while the partition still changes; once it is fixed the
# tolerance is set to just reach ``tol`` in one step (the equations are nearly linear then)
_RTOL_MOVING = 0.1
_RTOL_FIRST_CALM = 1e-2  # (12 Hertzian and transient cases: 6 % fewer mat-vecs than none)


def solve_active_set(prob: Problem, initial=None, tol: float = 1e-8, max_outer: int = 100):
    """Active-set Newton iteration; returns (p, S, adhesion, outer, inner, residual) with the
    tractions p and slips S stacked (2, nx, ny) (S zero in adhesion).

    initial: None or (p (2, nx, ny), slip mask (nx, ny)) of an earlier solution (warm start).
    Unknowns: the traction (p_x, p_y) of each adhesion element and the angle θ of the traction
    of each slip element (|p| = g = μ_k p_n there). Equations: S = 0 in adhesion, S·t = 0 in
    slip (t = (−sin θ, cos θ): the slip is parallel to the traction). Each Newton step is one
    linear solve on FFT mat-vecs; in slip the derivative of S·t by θ adds −S·p/g, which keeps
    the step well posed (and the Jacobian symmetric when L is). After each step elements with
    |p| > μ_s p_n enter the slip area, slip elements whose slip runs along their traction
    return to adhesion.
    """
    C = prob.contact
    shape = C.shape
    cells = np.flatnonzero(C)
    index = prob.operator.index(cells)  # (2, nc) buffer positions of the contact elements
    prob.operator.clear()  # all mat-vecs below write these positions only
    W = prob.W.reshape(2, -1)[:, cells]
    g = prob.bound_k.reshape(-1)[cells]
    bound_s = prob.bound_s.reshape(-1)[cells]
    g_safe = np.where(g > 0, g, 1.0)
    if initial is not None and initial[1].shape == shape:
        p = initial[0].reshape(2, -1)[:, cells].astype(np.float64)
        slip = initial[1].reshape(-1)[cells].copy()
    else:
        # no warm start: the preconditioner's approximation of the adhesive solution, L⁻¹(−W)
        # (for steady rolling FASTSIM's strip integration of the rigid slip), slipping where
        # it exceeds the traction bound
        p = prob.precondition(np.where(C, -prob.W, 0.0), C).reshape(2, -1)[:, cells]
        slip = np.hypot(p[0], p[1]) > bound_s
    theta = np.arctan2(p[1], p[0])
    cos_t, sin_t = np.cos(theta), np.sin(theta)  # of the slip elements' traction angles
    p = np.where(slip, g * np.stack([cos_t, sin_t]), p)
    wscale = float(np.hypot(W[0], W[1]).max(initial=0.0))
    g2 = g_safe * g_safe
    inner_total, moved, res = 0, 0, np.inf
    calm = 0
    S = W + prob.operator.apply_at(p, index, clear=False)  # slip of the current tractions
    sp = S[0] * p[0] + S[1] * p[1]
    for outer in range(1, max_outer + 1):
        Ft = cos_t * S[1] - sin_t * S[0]     # (cos_t, sin_t valid on the slip elements)
        Snorm = np.hypot(S[0], S[1])
        scale = max(wscale, float(Snorm.max(initial=0.0))) or 1.0
        res = float(np.where(slip, np.abs(Ft), Snorm).max(initial=0.0)) / scale
        if outer > 1 and moved == 0 and res <= tol:
            return _fields(prob, cells, p, slip, S, outer - 1, inner_total, res)
        if outer == 1 or moved:
            rtol, calm = _RTOL_MOVING, 0
        else:
            # partition unchanged: the tolerance that reaches ``tol`` in this step, but no
            # lower than _RTOL_FIRST_CALM in the first such step (an element that still
            # changes state then costs a step of two decades, not of the full ones)
            calm += 1
            goal = 0.3 * tol / res
            rtol = min(max(max(goal, _RTOL_FIRST_CALM) if calm == 1 else goal, 1e-12), _RTOL_MOVING)
        a, s = np.flatnonzero(~slip), np.flatnonzero(slip)
        # |S·p|/g² on the slip elements: equal to −S·p/g² at the solution; the absolute value
        # keeps the step well posed for slip elements whose slip still runs along their traction
        kappa = np.abs(sp[s]) / g2[s]
        v, its = _newton_step(prob, cells, index, a, s, -sin_t[s], cos_t[s], kappa, S, Ft, rtol)
        inner_total += its
        na = a.size
        p = p.copy()
        p[:, a] += v[:2 * na].reshape(2, na)
        theta[s] += v[2 * na:] / g_safe[s]
        # partition update: adhesion elements beyond the bound slip, their traction cut to
        # the bound along its direction; the slip of these tractions (still valid in the
        # next step: returning elements keep their traction, no second mat-vec) tells which
        # slip elements (of before this step) slip along their traction and return
        out = a[np.hypot(p[0, a], p[1, a]) > bound_s[a]]
        theta[out] = np.arctan2(p[1, out], p[0, out])
        now = slip.copy()
        now[out] = True
        k = np.flatnonzero(now)
        th, gk = theta[k], g[k]
        c, sn = np.cos(th), np.sin(th)
        cos_t[k], sin_t[k] = c, sn
        p[0, k] = gk * c
        p[1, k] = gk * sn
        S = W + prob.operator.apply_at(p, index, clear=False)
        sp = S[0] * p[0] + S[1] * p[1]
        # along its traction by more than the tolerance: a slip of round-off size (a zero
        # shift increment from a converged state, S = 0 exactly) would flip elements at the
        # bound between the states for ever, each flip as valid as the other
        back = slip & (sp > tol * scale * g)
        moved = out.size + int(np.count_nonzero(back))
        slip = now & ~back
    raise SolverError(f"TANG did not converge in {max_outer} active-set iterations "
                      f"({moved} elements changed state in the last one, residual {res:.2e})",
                      residual=res, iterations=max_outer)


def _fields(prob: Problem, cells, p, slip, S, outer, inner, res):
    """(p, S, adhesion, outer, inner, residual) on the grid from the contact elements' values."""
    shape = prob.contact.shape
    pf = np.zeros((2,) + shape)
    Sf = np.zeros((2,) + shape)
    pf.reshape(2, -1)[:, cells] = p
    Sf.reshape(2, -1)[:, cells] = np.where(slip, S, 0.0)
    adh = np.zeros(shape, dtype=bool)
    adh.reshape(-1)[cells] = ~slip
    return pf, Sf, adh, outer, inner, res


def _newton_step(prob: Problem, cells, index, a, s, ts0, ts1, ks, S, Ft, rtol):
    """Solve J (δp_adh, δφ_slip) = −(S_adh, S·t_slip); δφ = g δθ is the traction step along t.
    a, s: positions (among the contact elements) of the adhesion and slip elements; ts0, ts1
    (ns,): the slip elements' directions t; ks (ns,): their κ = |S·p|/g². Returns (v, mat-vecs)
    with v = (δp_x of the adhesion elements, δp_y of them, δφ of the slip elements)."""
    na, ns = a.size, s.size
    n = 2 * na + ns
    b = np.empty(n)
    np.take(S[0], a, out=b[:na])
    np.take(S[1], a, out=b[na:2 * na])
    np.take(Ft, s, out=b[2 * na:])
    np.negative(b, out=b)
    if n == 0 or not np.any(b):
        return np.zeros(n), 0
    op = prob.operator
    # buffer positions of the mat-vec's traction values: x and y of adhesion, x and y of slip
    where = np.concatenate([index[0, a], index[1, a], index[0, s], index[1, s]])
    values = np.empty(2 * na + 2 * ns)
    vx, vy = values[2 * na:2 * na + ns], values[2 * na + ns:]
    work = np.empty(ns)

    def matvec(v):
        values[:2 * na] = v[:2 * na]
        vs = v[2 * na:]
        np.multiply(ts0, vs, out=vx)
        np.multiply(ts1, vs, out=vy)
        u = op.apply_at(values, where, clear=False)  # where: the contact positions (a new array)
        us = u[2 * na:n]                 # t · (u_x, u_y) + κ v on the slip elements
        np.multiply(ts0, us, out=us)
        np.multiply(ts1, u[n:], out=work)
        us += work
        np.multiply(ks, vs, out=work)
        us += work
        return u[:n]

    slip_diag = ts0 * ts0 * op.centre[0] + ts1 * ts1 * op.centre[1] + ks
    shape = prob.contact.shape
    residual = np.zeros((2,) + shape)
    flat = residual.reshape(2, -1)
    adh_cells = cells[a]

    if prob.transport:
        strips = prob.inverse.strips
        strips.prepare_cells(adh_cells, cells[s], slip_diag, ts0, ts1, prob.transport, prob.coupling)

        def precond(v):
            flat[0, adh_cells] = v[:na]
            flat[1, adh_cells] = v[na:2 * na]
            prob.inverse.solve(residual)  # into prob.inverse.out, the strips' input
            return strips(v[2 * na:])
    else:
        # without transport the strip part only reads the periodic inverse at the adhesion
        # elements and divides the slip residuals by their diagonals (StripPreconditioner's
        # arithmetic, without its launch: ~25 µs on the busy machine, 20 times a step)
        z = prob.inverse.out.reshape(2, -1)
        pre = np.empty(n)

        pre_adh = pre[:2 * na].reshape(2, na)

        def precond(v):
            flat[:, adh_cells] = v[:2 * na].reshape(2, na)
            prob.inverse.solve(residual)  # into prob.inverse.out
            np.take(z, adh_cells, axis=1, out=pre_adh)
            np.divide(v[2 * na:], slip_diag, out=pre[2 * na:])
            return pre

    # long restart cycles: GMRES(40) was seen to stagnate on tractcurv; the basis is capped at
    # about 100 MB for very large grids
    restart = min(max(int(1.2e7 / n), 30), 100)
    return gmres(matvec, b, precond, rtol=rtol, restart=restart, max_restarts=3)
