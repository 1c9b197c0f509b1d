"""A sequence of load stages of one ``railti contact`` case ([[stage]], CONTACT's sequence of
problems in one input file, e.g. its ``spence35``: Spence's frictional compression in 35 load
steps): each stage a shift problem on one grid at its own normal force and rigid shift, from
the tractions of the stage before (CONTACT's P = 0 with IESTIM = 1: the previous tractions
also start the stage's first NORM); the first from the unloaded state (CONTACT's P = 2).

Each stage is NORM and TANG's shift (:func:`~railti.model.contact.tangential.tang.solve_shift`,
its slip S = w + A(p − p_previous), with dissimilar materials the pressure's change since
the last stage acting on the tangential slip) through the NORM ↔ TANG outer loop of
dissimilar materials (:func:`~railti.model.contact.tangential.tang_coupled.solve_coupled`,
the case's ``max_outer`` and ``outer_tol``; K = 0: one pass). The grid: the case's explicit
grid, or nx × ny over ±scale of the last stage's Hertz ellipse (the largest patch when the
load grows).
"""

from __future__ import annotations

import numpy as np

from railti.model.contact.friction import Friction
from railti.model.contact.problem import ContactResult


def solve_stages(case) -> tuple[ContactResult, list[dict]]:
    """The last stage's result (a ContactResult of method "exact", with the last stage's Hertz
    ellipse a, b, p0 beside it; shift problems: no slip velocity, no power) and one summary
    per stage (JSON-ready, SI): ``stage`` (from 1), ``force``, ``shift``, ``approach``,
    ``pmax``, ``fx``, ``fy``, ``n_contact``, ``n_adhesion``, ``n_slip`` and, for K ≠ 0,
    ``outer_iterations``."""
    from railti.model.contact.single import case_surface, solve_hertz
    from railti.model.contact.tangential.tang import solve_shift
    from railti.model.contact.tangential.tang_coupled import MAX_OUTER, OUTER_TOL, solve_coupled

    t, material = case.tangential, case.material
    friction = t.friction or Friction.of(t.mu)
    h = solve_hertz(case)                       # the last stage's (case.normal_force)
    surface = case_surface(case, h)
    grid, gap = surface.grid, surface.gap
    outer = dict(max_outer=MAX_OUTER if t.max_outer is None else t.max_outer,
                 tol=OUTER_TOL if t.outer_tol is None else t.outer_tol)
    previous, pressure, summaries, c = None, np.zeros(grid.shape), [], None
    for k, stage in enumerate(case.stages, start=1):
        def tangential(normal, last_pass, previous=previous, pressure=pressure, shift=stage.shift):
            return solve_shift(normal, material, friction, shift, previous=previous,
                               previous_pressure=pressure, initial=last_pass)

        start = None if previous is None else (pressure, previous.px, previous.py)
        c = solve_coupled(grid, gap, material, tangential, force=stage.force, start=start, **outer)
        sol, normal = c.tangential, c.normal
        summaries.append({"stage": k, "force": stage.force, "shift": list(stage.shift),
                          "approach": normal.approach, "pmax": normal.pmax, "fx": sol.fx, "fy": sol.fy,
                          "n_contact": normal.n_contact, "n_adhesion": sol.n_adhesion, "n_slip": sol.n_slip,
                          **({"outer_iterations": c.outer_iterations} if material.K != 0.0 else {})})
        previous, pressure = sol, normal.pressure
    normal, sol = c.normal, c.tangential
    result = ContactResult(
        method="exact", normal_force=normal.normal_force, fx=sol.fx, fy=sol.fy, mz=sol.mz,
        frictional_power=0.0, creepage=(0.0, 0.0, 0.0), shift=tuple(sol.shift or case.stages[-1].shift),
        approach=normal.approach, pmax=normal.pmax, a=h.a, b=h.b, p0=h.p0, n_contact=normal.n_contact,
        n_adhesion=sol.n_adhesion, n_slip=sol.n_slip, grid=grid, solution=sol,
        outer_iterations=c.outer_iterations if material.K != 0.0 else None,
        fields=lambda: dict(pressure=normal.pressure, px=sol.px, py=sol.py,
                            state=normal.contact.astype("int8") + sol.slip.astype("int8")))
    return result, summaries
