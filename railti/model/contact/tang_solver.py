"""The active-set Newton solver behind TANG (:mod:`railti.model.contact.tang`).

A tangential problem is handed over as S = W + L p on the contact area: L(p) → u the linear
influence operator of the problem [m/Pa] on stacked tractions p = (p_x, p_y) of shape
(2, nx, ny), W the slip without traction [m], the element self-influence (L_xx, L_yy) and a
preconditioner ≈ L⁻¹ on the adhesion area. Coulomb's law closes it: S = 0 and |p| ≤ μ_s p_n in
adhesion, p = −μ_k p_n S/|S| in slip.
"""

from __future__ import annotations

import numpy as np

from railti.errors import SolverError
from railti.model.contact.krylov import gmres


class Problem:
    """S = W + L p on a contact set with Coulomb friction.

    contact: bool mask (nx, ny); pressure: p_n (nx, ny) [Pa]; friction: a Friction;
    apply(p) -> u: the operator L [m/Pa] on stacked (2, nx, ny) arrays; W: (2, nx, ny) [m];
    diag = (L_xx, L_yy) of one element [m/Pa]; precond(r, adhesion) ≈ L⁻¹ r on the adhesion
    area, r stacked (2, nx, ny).
    """

    def __init__(self, contact, pressure, friction, apply, W, diag, precond):
        self.contact = contact
        self.precond = precond
        self.diag = diag
        self.friction = friction
        self.apply = apply
        self.W = np.asarray(W, dtype=np.float64)
        self.bound_s = friction.static * pressure
        self.bound_k = friction.kinetic * pressure


# GMRES tolerance of the Newton steps while the partition still changes; once it is fixed the
# tolerance is set to just reach ``tol`` in one step (the equations are nearly linear then)
_RTOL_MOVING = 0.1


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
    W = prob.W
    g = prob.bound_k
    g_safe = np.where(g > 0, g, 1.0)
    if initial is not None and initial[1].shape == shape:
        p = initial[0] * C
        slip = initial[1] & C
    else:
        # no warm start: the preconditioner's approximation of the adhesive solution, L⁻¹(−W)
        # (for steady rolling FASTSIM's strip integration of the rigid slip), slipping where
        # it exceeds the traction bound
        p = np.where(C, prob.precond(np.where(C, -W, 0.0), C), 0.0)
        slip = C & (np.hypot(p[0], p[1]) > prob.bound_s)
    theta = np.arctan2(p[1], p[0])
    p = np.where(slip, g * np.stack([np.cos(theta), np.sin(theta)]), p)
    wscale = float(np.hypot(W[0], W[1])[C].max(initial=0.0))
    inner_total, moved, res = 0, 0, np.inf
    S = None  # slip of the current tractions, when already known
    for outer in range(1, max_outer + 1):
        if S is None:
            S = W + prob.apply(p)
        adh = C & ~slip
        t = np.stack([-np.sin(theta), np.cos(theta)])
        Ft = t[0] * S[0] + t[1] * S[1]
        scale = max(wscale, float(np.hypot(S[0], S[1])[C].max(initial=0.0))) or 1.0
        res = max(float(np.hypot(S[0], S[1])[adh].max(initial=0.0)),
                  float(np.abs(Ft)[slip].max(initial=0.0))) / scale
        if outer > 1 and moved == 0 and res <= tol:
            return p, np.where(slip, S, 0.0), adh, outer - 1, inner_total, res
        # |S·p|/g²: equal to −S·p/g² at the solution; the absolute value keeps the step well
        # posed for slip elements whose slip still runs along their traction
        kappa = np.where(slip, np.abs(S[0] * p[0] + S[1] * p[1]) / (g_safe * g_safe), 0.0)
        rtol = _RTOL_MOVING if (outer == 1 or moved) else float(np.clip(0.3 * tol / res, 1e-12, _RTOL_MOVING))
        dp, dphi, its = _newton_step(prob, adh, slip, t, kappa, S, Ft, rtol)
        inner_total += its
        p = np.where(adh, p + dp, p)
        theta = np.where(slip, theta + dphi / g_safe, theta)
        p = np.where(slip, g * np.stack([np.cos(theta), np.sin(theta)]), p)
        # partition update
        S = W + prob.apply(p)
        to_slip = adh & (np.hypot(p[0], p[1]) > prob.bound_s)
        back = slip & ((S[0] * p[0] + S[1] * p[1]) > 0.0)
        moved = int(to_slip.sum() + back.sum())
        if moved:
            theta = np.where(to_slip, np.arctan2(p[1], p[0]), theta)
            slip = (slip & ~back) | to_slip
            p = np.where(to_slip, g * np.stack([np.cos(theta), np.sin(theta)]), p)
            S = None  # tractions changed since S was computed
    raise SolverError(f"TANG did not converge in {max_outer} active-set iterations "
                      f"({moved} elements changed state in the last one, residual {res:.2e})",
                      residual=res, iterations=max_outer)


def _newton_step(prob: Problem, adh, slip, t, kappa, S, Ft, rtol):
    """Solve J (δp_adh, δφ_slip) = −(S_adh, S·t_slip); δφ = g δθ is the traction step along t.
    Returns (δp (2, nx, ny), δφ (nx, ny), mat-vecs). Unknowns are gathered by index arrays."""
    shape = adh.shape
    ai, aj = np.nonzero(adh)
    si, sj = np.nonzero(slip)
    na, ns = ai.size, si.size
    ts = t[:, si, sj]  # (2, ns) slip directions
    ks = kappa[si, sj]

    def embed(v):
        q = np.zeros((2,) + shape)
        q[:, ai, aj] = v[:2 * na].reshape(2, na)
        q[:, si, sj] = ts * v[2 * na:]
        return q

    def matvec(v):
        u = prob.apply(embed(v))
        us = u[:, si, sj]
        return np.concatenate([u[:, ai, aj].ravel(), ts[0] * us[0] + ts[1] * us[1] + ks * v[2 * na:]])

    b = -np.concatenate([S[:, ai, aj].ravel(), Ft[si, sj]])
    n = 2 * na + ns
    if n == 0 or not np.any(b):
        return np.zeros((2,) + shape), np.zeros(shape), 0
    slip_diag = ts[0] * ts[0] * prob.diag[0] + ts[1] * ts[1] * prob.diag[1] + ks

    def precond(v):
        r = np.zeros((2,) + shape)
        r[:, ai, aj] = v[:2 * na].reshape(2, na)
        z = prob.precond(r, adh)
        return np.concatenate([z[:, ai, aj].ravel(), v[2 * na:] / slip_diag])

    # long restart cycles: GMRES(40) was seen to stagnate on tractcurv; the basis is capped at
    # about 100 MB for very large grids
    restart = int(np.clip(1.2e7 / n, 30, 100))
    v, its = gmres(matvec, b, precond, rtol=rtol, restart=restart, max_restarts=3)
    dp = np.zeros((2,) + shape)
    dp[:, ai, aj] = v[:2 * na].reshape(2, na)
    dphi = np.zeros(shape)
    dphi[si, sj] = v[2 * na:]
    return dp, dphi, its
