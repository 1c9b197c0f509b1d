"""One contact problem of a ``railti contact`` case (CONTACT's single-problem mode): the Hertz
normal problem of the case's geometry, then the case's tangential method from the registry
(:data:`railti.model.contact.tangential.THEORIES`) — on that ellipse, or, for a grid theory
(TANG, method "exact"), on the case's grid of nx × ny elements over ±scale·(a, b) with the
quadratic gap and NORM at the case's force or approach (CONTACT's IPOTCN < 0 grids); a line
contact ([geometry] type "line") on nx × 1 elements over ±scale·a of Hertz's line contact,
the strip as long as the line (CONTACT's 2-D mode, MY = 1). Works
on a :class:`railti.io.contact_case.ContactCase`-like object (material, geometry, grid,
normal_force / approach, tangential).
"""

from __future__ import annotations

from railti.model.contact.friction import Friction
from railti.model.contact.normal import hertz
from railti.model.contact.problem import ContactProblem, ContactResult, Ellipse, Kinematics
from railti.model.contact.tangential import TangentialTheory, theory, theory_class
from railti.model.contact.tangential.base import solved


def solve_hertz(case) -> hertz.HertzSolution:
    """The Hertz normal problem of a case (curvatures or ellipse; force or approach)."""
    g, material = case.geometry, case.material
    if g.kind == "line":
        from railti.model.contact.normal.hertz_line import solve_line

        return solve_line(g.A, g.length, case.normal_force, material)
    if g.kind == "quadratic":
        B = g.B if g.B is not None else hertz.curvature_B_from_ratio(g.A, g.a_over_b)
        if case.normal_force is not None:
            return hertz.solve_force(g.A, B, case.normal_force, material)
        return hertz.solve_approach(g.A, B, case.approach, material)
    force = case.normal_force
    if force is None:
        force = hertz.normal_force_from_axes_and_approach(g.a, g.b, case.approach, material)
    A, B = hertz.curvatures_from_axes(g.a, g.b, force, material)
    return hertz.solve_force(A, B, force, material)


def case_theory(case) -> TangentialTheory:
    """The case's tangential method with its grid and its own options."""
    t = case.tangential
    own = {key: getattr(t, key) for key in theory_class(t.method).case_options}
    if t.method == "exact":  # the outer loop of dissimilar materials
        own.update(max_outer=t.max_outer, outer_tol=t.outer_tol)
    if t.method == "fastsim":  # the modified FASTSIM's slope reduction
        own.update(slope_reduction=t.slope_reduction)
    return theory(t.method, grid=(case.grid.nx, case.grid.ny), scale=tuple(case.grid.scale), **own)


def case_surface(case, h: hertz.HertzSolution):
    """The case's grid with its quadratic gap (a :class:`~railti.model.contact.problem.Surface`
    to be solved with the case's force or approach): nx × ny over ±scale·(a, b) of the Hertz
    ellipse ``h``, or the explicit grid of [grid] x0, y0, dx, dy, or for a line contact nx × 1
    over ±scale_x·a, the strip the line's length."""
    if case.geometry.kind == "line":
        from railti.model.contact.grid import Grid
        from railti.model.contact.problem import Surface

        half = case.grid.scale[0] * h.a
        grid = Grid(-half, -h.b, 2.0 * half / case.grid.nx, 2.0 * h.b, case.grid.nx, 1)
        return Surface(grid, grid.quadratic_gap(h.A, 0.0), force=case.normal_force)
    if case.grid.explicit:                       # CONTACT's XL, YL, DX, DY
        from railti.model.contact.grid import Grid
        from railti.model.contact.problem import Surface

        g = case.grid
        grid = Grid(g.x0, g.y0, g.dx, g.dy, g.nx, g.ny)
        return Surface(grid, grid.quadratic_gap(h.A, h.B), force=case.normal_force, approach=case.approach)
    return Ellipse.of(h).surface(case.grid.nx, case.grid.ny, tuple(case.grid.scale),
                                 force=case.normal_force, approach=case.approach)


def case_problem(case, h: hertz.HertzSolution, method: TangentialTheory) -> ContactProblem:
    """The ContactProblem of a case whose Hertz solution is ``h``, in the geometry ``method``
    works on."""
    t = case.tangential
    ellipse = Ellipse.of(h)
    geometry = ellipse
    if method.geometry == "grid":
        geometry = case_surface(case, h)
    kinematics = Kinematics(creepage=tuple(t.creepage), speed=t.speed, problem=t.problem,
                            shift=getattr(t, "shift", None), fx=getattr(t, "fx", None),
                            fy=getattr(t, "fy", None), chi=getattr(t, "chi", 0.0))
    return ContactProblem(geometry, case.material, t.friction or Friction.of(t.mu), kinematics)


def solve_case(case) -> ContactResult:
    """Solve the normal and (if asked) the tangential problem of a contact case. The result
    reports the case's Hertz ellipse (a, b, p0) whatever the method."""
    h = solve_hertz(case)
    t = case.tangential
    if t.problem == "none" and t.method == "exact":
        return solve_norm_case(case, h)
    if t.problem == "none":
        return ContactResult(method="hertz", normal_force=h.normal_force, approach=h.approach,
                             a=h.a, b=h.b, p0=h.p0, pmax=h.p0, creepage=tuple(t.creepage))
    method = case_theory(case)
    result = method.solve(case_problem(case, h, method))
    result.a, result.b, result.p0 = h.a, h.b, h.p0
    return result


def solve_norm_case(case, h: hertz.HertzSolution) -> ContactResult:
    """The normal problem alone by NORM on the case's grid (nx × ny elements over ±scale·(a, b)
    of the Hertz ellipse ``h``, the quadratic gap, the case's force or approach): pressure,
    approach, pmax and the elements in contact; the Hertz ellipse reported beside it."""
    normal = solved(case_surface(case, h), case.material).normal
    return ContactResult(method="exact", normal_force=normal.normal_force, approach=normal.approach,
                         a=h.a, b=h.b, p0=h.p0, pmax=normal.pmax, n_contact=normal.n_contact,
                         creepage=tuple(case.tangential.creepage), grid=normal.grid, solution=normal,
                         fields=lambda: dict(pressure=normal.pressure))


def hertz_pressure(case, result: ContactResult):
    """(grid, pressure (nx, ny) [Pa]): the Hertz pressure p0 √(1 − x²/a² − y²/b²) of the
    case's ellipse sampled at the element centres of the case's grid over ±scale·(a, b)."""
    import numpy as np

    from railti.model.contact.grid import Grid

    sx, sy = case.grid.scale
    grid = Grid.centred(sx * result.a, sy * result.b, case.grid.nx, case.grid.ny)
    x, y = np.meshgrid(grid.x / result.a, grid.y / result.b, indexing="ij")
    return grid, result.p0 * np.sqrt(np.maximum(0.0, 1.0 - x * x - y * y))


def solve_subsurface(case, result: ContactResult):
    """The subsurface field of a case's result (its [subsurface] depths) in body 1, the wheel:
    under the grid method's pressure and tractions, or under the Hertz pressure (problem
    "none"); at the element centres, or at the points x × y of [subsurface]. Returns a :class:`~railti.model.contact.subsurface.SubsurfaceField`."""
    from railti.model.contact.subsurface import point_stresses, subsurface_stresses

    if result.grid is not None and result.pressure is not None:
        grid, p, px, py = result.grid, result.pressure, result.px, result.py
    else:
        (grid, p), px, py = hertz_pressure(case, result), None, None
    wheel, sub = case.material.wheel, case.subsurface
    if sub.x is not None:
        return point_stresses(grid, p, px, py, wheel.G, wheel.nu, sub.x, sub.y, sub.depths)
    return subsurface_stresses(grid, p, px, py, wheel.G, wheel.nu, sub.depths)


def subsurface_summary(case, result: ContactResult, field) -> dict:
    """The "subsurface" object of ``railti contact --json`` (SI): the field's maxima
    (:attr:`SubsurfaceField.maxima`) and, with k, the fatigue indicators
    (:func:`railti.model.contact.fatigue.fatigue_indicators`)."""
    from railti.model.contact.fatigue import fatigue_indicators

    out = {"depths": list(field.z), **field.maxima}
    if case.subsurface.k is not None:
        out["fatigue"] = fatigue_indicators(float(result.fx), float(result.fy), float(result.normal_force),
                                            float(result.a), float(result.b), float(result.p0),
                                            case.subsurface.k, out["max_shear"])
    return out


def solve_temperature(case, result: ContactResult):
    """The surface temperatures of a case's steady-rolling grid result (its [temperature]):
    a :class:`~railti.model.contact.temperature.SurfaceTemperature`."""
    from railti.model.contact.temperature import surface_temperature

    t = case.temperature
    return surface_temperature(result.grid, result.power_density, result.state > 0, case.tangential.speed,
                               t.wheel, t.rail)
