"""The contact patches of one recorded step of ``railti run`` with their per-element fields
(:class:`~railti.model.contact.patch_fields.PatchFields`), for the recorders (Rerun, HDF5).

Computed only when a recorder asks (the steps of ``[output] patch_every`` and
``--rerun-every``), from the step's end evaluation, by the theory that set the forces:

* the table's wheels (:class:`~railti.model.wheel_rail.tabulated.TabulatedContact`): each
  patch slot in contact is solved again with its Hertz ellipse, normal force and creepages
  — with FASTSIM (the run's ``[contact] tangential = "fastsim"``, with the options the run
  uses) on ``[output] patch_grid`` nx × ny elements over ±a × ±b (element size 2a/nx ×
  2b/ny), all patches of the step in one kernel launch: with ``patch_grid = fastsim_grid``
  (the default scenario's) the same kernel, rows and grid as the run's, so the tractions sum
  to the run's patch forces; on another grid to FASTSIM's own discretisation error; with an
  analytic theory, Hertz's pressure on that grid (its forces are totals, not fields); with
  the Hertz gap of the ellipse (:func:`~railti.model.contact.normal.hertz.undeformed_distance`:
  A x² + B y² − δ of the curvatures and approach whose Hertz solution is that a, b, N);
* the exact wheelsets (:meth:`ExactContact.patch_fields
  <railti.model.wheel_rail.exact_wheelsets.ExactContact.patch_fields>`): NORM's and TANG's
  fields on their own grids, one per loaded patch.

Every patch is in its wheel's contact frame (x along the track, y towards the track's left)
and carries ``extra["offset"]`` = (0, y) [m], its place across the rail in a plan view of the
wheel (the rail-profile coordinate, towards the track's left), and ``extra["slot"]`` (the
table's patch slot, 0-based; the exact patch's index). With a ``[wear]`` table every patch
with slip velocities also has ``wear``, the law's depth rate [m/s] per element (the run's
FASTSIM grid: the wear recorder's own rates where the grids are the same).
"""

from __future__ import annotations

import numpy as np

from railti.model.contact.grid import Grid
from railti.model.contact.normal.hertz import undeformed_distance
from railti.model.contact.patch_fields import PatchFields, add_wear_rate

#: the side sign of wheel c (0 left, 1 right): the rail-profile coordinate's direction in y
_SIDE = (1.0, -1.0)


def run_patches(sim) -> list[list[PatchFields | None]]:
    """Per wheel (nc, wheelset by wheelset, left then right) its patches at the step just
    evaluated: the table's wheels one entry per patch slot (None where not in contact), the
    exact wheels one per loaded patch. Valid while the contact model holds that evaluation
    (during the observers' ``add``)."""
    contact = sim.contact
    table = getattr(contact, "tabulated", contact)
    nc = 2 * sim.nw
    out: list[list[PatchFields | None]] = [[] for _ in range(nc)]
    exact = contact.patch_fields() if hasattr(contact, "patch_fields") else {}
    g = table.patch_geometry()
    if g is not None:
        fields = _table_fields(sim, table, g, skip={2 * i + c for i, c in exact})
        for w, patches in fields.items():
            out[w] = patches
    for (i, c), patches in exact.items():
        for k, p in enumerate(patches):
            p.extra.update(offset=(0.0, _SIDE[c] * p.extra.get("y_rail", 0.0)), slot=k)
        out[2 * i + c] = list(patches)
    wear = getattr(sim.scenario, "wear", None)
    if wear is not None:
        add_wear_rate([p for w in out for p in w if p is not None and p.wear is None], wear.law, sim.vehicle.speed)
    add_temperature_subsurface(sim, out)
    return out


def add_temperature_subsurface(sim, patches: list[list[PatchFields | None]]) -> None:
    """With the scenario's [temperature] / [subsurface], each patch with solved per-element
    fields gets, in place, the surface temperatures of wheel and rail (``temperature``,
    ``extra["temperature_rail"]`` (nx, ny) [°C], ``extra["temperature_summary"]``: the
    maxima of :meth:`~railti.model.contact.temperature.SurfaceTemperature.summary`) at the
    run's speed, and the subsurface maxima below it in the wheel (``extra["subsurface"]``:
    ``railti wheelset``'s per-patch object; the peak pressure of the fatigue indices Hertz's
    p0 = 3N/(2πab) for a table patch, NORM's largest pressure for an exact one); by the models
    of ``railti wheelset`` (:mod:`railti.model.wheel_rail.patch_temperature`,
    :mod:`~railti.model.wheel_rail.patch_subsurface`). Only on the recorded steps (the
    recorders ask for the patches)."""
    temperature = getattr(sim.scenario, "temperature", None)
    subsurface = getattr(sim.scenario, "subsurface", None)
    if temperature is None and subsurface is None:
        return
    from railti.model.wheel_rail.patch_subsurface import fields_subsurface
    from railti.model.wheel_rail.patch_temperature import fields_temperature
    from railti.model.wheel_rail.recorded_patches import solved

    speed = sim.vehicle.speed
    for f in (f for wheel in patches for f in wheel if f is not None and solved(f)):
        if temperature is not None:
            f.extra["temperature_summary"] = fields_temperature(f, speed, temperature).summary()
        if subsurface is not None:
            peak = 1.5 * f.normal_force / (np.pi * f.a * f.b) if f.a and f.b else float(f.pressure.max())
            f.extra["subsurface"] = fields_subsurface(f, peak, sim.material, subsurface)


def table_grid(sim) -> tuple[int, int]:
    """(nx, ny) of the recorded table patches: ``[output] patch_grid`` (over ±a × ±b)."""
    return tuple(sim.scenario.output.patch_grid)


def _table_fields(sim, table, g: dict, skip: set[int]) -> dict[int, list[PatchFields | None]]:
    """{wheel index: [PatchFields or None per slot]} of the table's wheels (not in ``skip``)."""
    nw, _two, P = g["a"].shape
    on = g["in_contact"].copy()
    for w in skip:
        on[w // 2, w % 2] = False
    flat = np.flatnonzero(on.ravel())
    nx, ny = table_grid(sim)
    out = {w: [None] * P for w in range(2 * nw) if w not in skip}
    if not flat.size:
        return out
    pick = {k: v.reshape((-1,) + v.shape[3:])[flat] for k, v in g.items()}
    a, b, normal = pick["a"], pick["b"], pick["normal"]
    if table.tangential == "fastsim":
        grids, totals = _fastsim(sim, table, pick, flat, nx, ny)
    material = table.material
    for k, index in enumerate(flat.tolist()):
        i, c, slot = np.unravel_index(index, on.shape)
        grid = Grid.centred(float(a[k]), float(b[k]), nx, ny)
        X, Y = grid.mesh()
        gap = undeformed_distance(X, Y, float(a[k]), float(b[k]), float(normal[k]), material)
        if table.tangential == "fastsim":
            f = PatchFields(name=f"p{slot + 1}", theory="Hertz + FASTSIM", grid=grid,
                            pressure=grids.pressure[k], px=grids.px[k], py=grids.py[k], sx=grids.sx[k],
                            sy=grids.sy[k], state=grids.state[k].astype(np.int8), power_density=grids.power[k],
                            gap=gap, normal_force=float(normal[k]), fx=float(totals[k, 0]), fy=float(totals[k, 1]),
                            a=float(a[k]), b=float(b[k]))
        else:
            from railti.model.contact.normal.hertz import pressure

            p0 = 1.5 * normal[k] / (np.pi * a[k] * b[k])
            f = PatchFields(name=f"p{slot + 1}", theory=f"Hertz + {table.tangential} (totals)", grid=grid,
                            pressure=pressure(X, Y, a[k], b[k], p0), gap=gap, normal_force=float(normal[k]),
                            a=float(a[k]), b=float(b[k]))
        f.extra.update(offset=(0.0, _SIDE[c] * float(pick["y_rail"][k])), slot=int(slot),
                       y_rail=float(pick["y_rail"][k]))
        out[2 * int(i) + int(c)][int(slot)] = f
    return out


def _fastsim(sim, table, pick: dict, slots, nx: int, ny: int):
    """FASTSIM with its grids for the picked patches (at the slot indices ``slots``), with the
    run's options and friction (railti.model.wheel_rail.table_friction.recorder_grids)."""
    from railti.model.contact.tangential import theory
    from railti.model.wheel_rail.table_friction import recorder_grids

    method = theory("fastsim", grid=(nx, ny))
    totals, grids = recorder_grids(table, pick, slots, sim.vehicle.speed, grid=(nx, ny), scale=method.scale,
                                   **method._kernel_options())
    return grids, totals
