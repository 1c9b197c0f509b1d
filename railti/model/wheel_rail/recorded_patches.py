"""The per-element fields of the patches of one ``railti wheelset`` position, for its recording
and HDF5 file (:class:`~railti.model.contact.patch_fields.PatchFields`, one per patch "p1",
"p2", … in the wheel's patch order), from the theory that solved them:

* exact normal problem (NORM) with TANG: NORM's pressure, TANG's fields and the undeformed
  distance, on NORM's grid of the case's ``element_size``;
* NORM with an ellipse theory (FASTSIM, linear, …) on its equivalent ellipse: NORM's pressure
  and the gap on NORM's grid (the ellipse theory's tractions are totals, not on that grid);
* Hertz with FASTSIM: FASTSIM solved again for the patch alone on the strips the wheelset
  solve used (``element_size`` strips over ±a × ±b: the same kernel, rows and grid, so the
  tractions sum to the solve's forces), with the undeformed distance of the gap kernel
  interpolated onto that grid;
* Hertz with an analytic theory: Hertz's pressure on the same strips.

Each patch is in its wheel's own contact frame (x along the track, y across towards the
track's left: the right wheel's left-type solution mirrored back), and ``extra["offset"]``
(x, y) [m] places it in a plan view of the wheel: y = the patch's lateral position on the rail
profile (towards the track's left), so two-point contacts lie side by side.
"""

from __future__ import annotations

import numpy as np

from railti.model.contact.grid import Grid
from railti.model.contact.normal.hertz import pressure as hertz_pressure
from railti.model.contact.patch_fields import PatchFields, add_wear_rate


def position_patches(track, material, settings, wheels: dict, wear=None) -> dict[str, list[PatchFields]]:
    """{side: [PatchFields]} of one position's ``wheels`` ({side: WheelResult} of
    :func:`~railti.model.wheel_rail.forces.solve_wheelset`) solved with ``settings``
    (:class:`~railti.model.wheel_rail.forces.ContactSettings`) and ``material``; with a
    ``wear`` law (the case's ``[wear]``) each patch with slip velocities has its depth rate
    [m/s] per element as ``wear``."""
    return {side: [_patch(track, material, settings, res.pose if side == "left" else res.pose.mirrored(),
                          p, f"p{j + 1}", side, wear)
                   for j, p in enumerate(res.patches)]
            for side, res in wheels.items()}


def map_solved(wheels: dict, patches: dict[str, list[PatchFields]], fn) -> dict[str, list]:
    """{side: [fn(patch, fields) or None]} over one position's ``wheels`` ({side: WheelResult})
    and their ``patches`` (:func:`position_patches`, same order); None for a patch without the
    solved per-element fields (tractions, power density: a NORM patch without contact elements,
    or an ellipse theory's totals)."""
    return {side: [fn(p, f) if solved(f) else None for p, f in zip(wheels[side].patches, fields)]
            for side, fields in patches.items()}


def solved(f: PatchFields) -> bool:
    """Whether patch ``f`` has the solved per-element fields (tractions, state, power density)
    that its temperature and subsurface stresses need."""
    return f.px is not None and f.power_density is not None and f.state is not None


def _patch(track, material, settings, pose, p, name: str, side: str, wear=None) -> PatchFields:
    from railti.model.contact.tangential import theory_class

    title = {"exact": "TANG", "fastsim": "FASTSIM"}.get(settings.tangential, theory_class(settings.tangential).title)
    d = settings.element_size
    if p.contact is not None:                       # NORM + TANG
        f = PatchFields.of_result(name, f"NORM + {title}", p.contact, gap=p.maps.get("gap"), a=None, b=None)
    elif "pressure" in p.maps:                      # NORM + an ellipse theory
        f = PatchFields(name=name, theory=f"NORM + {title} (totals)", grid=p.grid, pressure=p.maps["pressure"],
                        gap=p.maps["gap"], normal_force=p.normal_force, fx=p.fx, fy=p.fs)
    else:                                           # Hertz
        f = _hertz(material, settings, p, name, title, d)
        f.gap = _gap_on(track, pose, p, d, f.grid)
    f.extra.update(offset=(0.0, p.y_rail), y_rail=p.y_rail, contact_angle=p.contact_angle)
    if wear is not None:
        add_wear_rate([f], wear, p.speed)
    if side == "right":
        f = f.mirrored()
        f.extra["offset"] = (0.0, -p.y_rail)
    return f


def _hertz(material, settings, p, name: str, title: str, d: float) -> PatchFields:
    """A Hertz patch's fields on ``d`` strips over ±a × ±b: FASTSIM's, or Hertz's pressure."""
    from railti.model.contact.friction import on_patch
    from railti.model.contact.problem import ContactProblem, Ellipse, Kinematics
    from railti.model.contact.tangential.fastsim_theory import strips
    from railti.model.wheel_rail.forces import creep_theory

    method = creep_theory(settings.tangential, d)
    if method.grid_result and method.geometry == "ellipse":
        res = method.solve(ContactProblem(Ellipse(p.a, p.b, p.normal_force), material,
                                          on_patch(settings.mu, p.contact_angle, p.y_rail),
                                          Kinematics(creepage=p.creepage, speed=p.speed)))
        return PatchFields.of_result(name, f"Hertz + {title}", res, a=p.a, b=p.b)
    (nx,), (ny,) = strips([p.a], [p.b], d)
    grid = Grid.centred(p.a, p.b, nx, ny)
    X, Y = grid.mesh()
    return PatchFields(name=name, theory=f"Hertz + {title} (totals)", grid=grid,
                       pressure=hertz_pressure(X, Y, p.a, p.b, p.pmax), normal_force=p.normal_force,
                       fx=p.fx, fy=p.fs, a=p.a, b=p.b)


def _gap_on(track, pose, p, d: float, grid: Grid) -> np.ndarray:
    """The undeformed distance [m] of the gap kernel's grid of patch ``p`` (elements of ``d``)
    bilinearly interpolated onto ``grid`` (the same contact-plane coordinates; the nearest
    value beyond the kernel's grid)."""
    from scipy.interpolate import RegularGridInterpolator

    from railti.model.wheel_rail.gaps import gap_grids

    (g, h, _n), = gap_grids(track, [(pose, p)], d)
    interp = RegularGridInterpolator((g.x, g.y), np.asarray(h, dtype=float), bounds_error=False, fill_value=None)
    X, Y = grid.mesh()
    xs = np.clip(X, g.x[0], g.x[-1])
    ys = np.clip(Y, g.y[0], g.y[-1])
    return np.ascontiguousarray(interp(np.stack([xs, ys], axis=-1)))
