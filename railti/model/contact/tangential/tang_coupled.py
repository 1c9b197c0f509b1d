"""Dissimilar materials (K ≠ 0) with full normal–tangential coupling: CONTACT's Panagiotopoulos
process (m_scontc.f90 panprc), NORM and TANG in turn, each with the other's tractions fixed.

NORM sees the normal displacement of the tangential tractions, e = h − δ + A_nn p + A_nt q (it
is solved with the undeformed distance h + A_nt q); TANG sees the pressure's tangential
displacement A_tn p (already in TANG's right-hand side, :mod:`~railti.model.contact.tangential.tang`).
Without the outer loop (one pass, Johnson's approximation) the tractions do not act on the
pressure. The loop stops when CONTACT's criterion holds,

    |P_k − P_{k−1}| ≤ 5 · tol · |P_k|,

with P = (p_n, p_x, p_y) of pass k and |·| the root mean square over the grid (gf3_rms); the
first pass is compared with the start (no tractions unless an estimate is given), so without
an estimate at least two passes are made. For
K = 0 the first pass is the answer (CONTACT sets MAXOUT = 1 there), unchanged to the bit;
max_outer = 1 asks for that one pass with K ≠ 0 too (Johnson's approximation, CONTACT's
MAXOUT = 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from railti.errors import InputError, SolverError
from railti.model.contact.grid import Grid
from railti.model.contact.halfspace import halfspace
from railti.model.contact.normal.norm import NormalSolution, solve_normal
from railti.model.materials import ContactMaterial

#: default tolerance of the outer loop: CONTACT's EPS of its examples (bentall.inp, spence35.inp)
OUTER_TOL = 1e-6
#: default and bounds of the number of passes (CONTACT's MAXOUT: 10 by default for K ≠ 0)
MAX_OUTER = 10
MAX_OUTER_LIMIT = 100


@dataclass(frozen=True)
class CoupledSolution:
    """NORM and TANG after the outer loop. normal, tangential: the last pass's solutions;
    outer_iterations: the passes made (1 for K = 0 or max_outer = 1); difference: the last
    |P_k − P_{k−1}| / |P_k| (rms, see the module docstring; None after one pass)."""

    normal: NormalSolution
    tangential: object
    outer_iterations: int
    difference: float | None


def check_outer(max_outer: int, tol: float) -> None:
    """InputError unless 1 ≤ max_outer ≤ :data:`MAX_OUTER_LIMIT` and 0 < tol < 1."""
    if isinstance(max_outer, bool) or not isinstance(max_outer, (int, np.integer)) \
            or not 1 <= max_outer <= MAX_OUTER_LIMIT:
        raise InputError(f"outer loop: max_outer must be an integer in [1, {MAX_OUTER_LIMIT}], got {max_outer!r}")
    if not 0.0 < tol < 1.0:
        raise InputError(f"outer loop: tol must lie in (0, 1), got {tol!r}")


def solve_coupled(grid: Grid, h, material: ContactMaterial, tangential: Callable, *,
                  force: float | None = None, approach: float | None = None, normals=None,
                  first: NormalSolution | None = None, start=None, max_outer: int = MAX_OUTER,
                  tol: float = OUTER_TOL, normal_tol: float | None = None) -> CoupledSolution:
    """NORM (force [N] or approach [m] prescribed, undeformed distance h (nx, ny) [m]) and the
    tangential problem ``tangential(normal, previous) -> TangentialSolution`` (previous: the
    last pass's solution or None, for a warm start) in turn until the tractions settle;
    first: NORM's solution of (h, force / approach) where already known (the first pass's);
    start: an estimate (p_n, p_x, p_y) of the tractions (each (nx, ny) [Pa], e.g. the previous
    load step's, CONTACT's IESTIM = 1): the first pass's NORM then sees A_nt of its (p_x, p_y)
    and the first pass is compared with it (one pass may then do). K ≠ 0 only. normal_tol:
    NORM's own tolerance (None: its default).
    Raises SolverError when ``max_outer`` passes do not meet the criterion (K ≠ 0)."""
    check_outer(max_outer, tol)
    coupled = material.K != 0.0
    h = grid.check_field("undeformed distance h", h)
    norm_options = {} if normal_tol is None else {"tol": normal_tol}
    space = halfspace(grid, material)
    previous = np.zeros((3,) + grid.shape)
    normal = first
    if start is not None and coupled and first is None:
        previous = np.stack([grid.check_field(f"start {name}", v) for name, v in zip(("p_n", "p_x", "p_y"), start)])
        normal = solve_normal(grid, h + space.normal_from_tangential(previous[1], previous[2]), material,
                              force=force, approach=approach, normals=normals, initial=previous[0],
                              **norm_options)
    if normal is None:
        normal = solve_normal(grid, h, material, force=force, approach=approach, normals=normals, **norm_options)
    sol = tangential(normal, None)
    if not coupled or max_outer == 1:  # (max_outer = 1: Johnson's approximation)
        return CoupledSolution(normal, sol, 1, None)
    difference = np.inf
    for passes in range(1, max_outer + 1):
        if passes > 1:
            un = space.normal_from_tangential(sol.px, sol.py)
            normal = solve_normal(grid, h + un, material, force=force, approach=approach,
                                  normals=normals, initial=normal.pressure, **norm_options)
            sol = tangential(normal, sol)
        current = np.stack([normal.pressure, sol.px, sol.py])
        size = _rms(current)
        difference = _rms(current - previous) / size if size > 0.0 else 0.0
        if difference <= 5.0 * tol:
            return CoupledSolution(normal, sol, passes, difference)
        previous = current
    raise SolverError(f"dissimilar materials: the outer loop (NORM ↔ TANG) did not converge in "
                      f"max_outer = {max_outer} passes (|Pk − Pk−1| / |Pk| = {difference:.2e} > "
                      f"5·tol = {5.0 * tol:.1e})", residual=difference, iterations=max_outer)


def _rms(a: np.ndarray) -> float:
    return float(np.sqrt(np.sum(a * a) / a.size))
