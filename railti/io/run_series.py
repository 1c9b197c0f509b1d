"""The time series of a run (``railti run``): names, shapes, units, axes and how each is read
from the model's :class:`~railti.model.run.simulation.StepRecord`, defined once for every
output format that writes them (the HDF5 file of :mod:`railti.io.hdf5_run`; a CSV or NetCDF
writer would read the same schema).

Series (nc = 2 × wheelsets wheels, ordered wheelset by wheelset, left then right; n6 = 6 ×
bodies; the time axis comes first and is not listed; its dimension is ``time`` unless said):

    distance                 ()           m            the car body's track distance (a coordinate)
    vehicle/q                (n6,)        m, rad       positions and angles of each body
    vehicle/qd               (n6,)        m/s, rad/s   their rates
    contact/force            (nc, 3)      N            of the rail on the wheel, track frame
    contact/creepage         (nc, 3)      1, 1, 1/m    xi, eta, phi
    contact/position         (nc, 3)      m            track distance, lateral, vertical
    contact/normal           (nc,)        N
    contact/y_over_q         (nc,)        1
    contact/max_pressure     (nc,)        Pa           Hertz p0
    contact/semi_axes        (nc, 2)      m            a, b
    contact/in_contact       (nc,)        1 (int8)
    contact/frictional_power (nc, P)      W            per patch slot of each wheel (P = 2)
    contact/patch/<field>    (nt, P, nx, ny)      the table's wheels' patches (dimension patch_time, nt
                                                 table wheels, P slots): pressure, traction_x, _y [Pa],
                                                 slip_x, _y [m/s], state, power_density [W/m2]
                                                 (FASTSIM's fields on its grid; pressure alone for an
                                                 analytic theory), gap [m] (the ellipse's Hertz gap),
                                                 with [wear] wear_rate [m/s], with [temperature]
                                                 temperature, temperature_rail [degC]: :func:`patch_series`
    contact/patch/x, .../y   (nt, P, nx), (nt, P, ny) m  their element centres in the contact plane (coordinates)
    contact/patch/in_contact, offset_y, normal_force, fx, fy  (nt, P)   per patch slot
    contact/patch/max_*, ... (nt, P)      with [temperature] / [subsurface]: the maxima of ``railti
                                          wheelset``'s /patch (railti.io.hdf5_patch.maxima_variables)
    contact/exact_patch/...  the exact wheelsets' NORM/TANG patches, ragged (:mod:`railti.io.hdf5_exact_patches`)
    rail/deflection          (nc, 2)      m            vertical, lateral
    contact/static_load      (nc,)        N            Q0 of each wheel (sample_time; the same in every row)
    contact/profile_position (nc, 2)      m            on the wheel, on the rail profile (sample_time)
    suspension/deflection    (nb, 3)      m            each bushing, in its A body's axes (sample_time)
    suspension/force         (nb, 3)      N            on its A body, in A's axes (sample_time)
    suspension/damper_force  (nd,)        N            line dampers' tensions, when there are any (sample_time)

A row of the ``time`` series is written every ``[output] every`` steps, a row of the
``patch_time`` series every ``[output] patch_every`` steps and a row of the ``sample_time``
series (the suspension, the contact positions on the profiles, Q0) every ``SAMPLED_EVERY`` (10)
steps (:mod:`railti.model.run.collector`); only those rows, no padding. Each axis is named
(``Series.axes``) and has coordinate values where it has names (``Series.coords``: wheel,
bushing and damper names, components), so the HDF5 writer can lay the file out as netCDF-4
(xarray) reads it. Root attributes for the assessment (:mod:`railti.model.run.evaluation`,
``railti show``): ``evaluation_settings`` (JSON) and ``track_curvature`` (2, n) distance [m]
and curvature [1/m].
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Series:
    """One quantity recorded every step (or every ``every`` steps, see ``RunWriter``).

    name: HDF5 path (``"contact/force"``); shape: shape of one step, e.g. (8, 3);
    units: unit string; axes: names of the non-time axes (netCDF dimensions; one name means one
    axis within a group: same length, same coordinates); coords: optional {axis name: 1-D
    coordinate values}; time: the name of its time axis (series recorded at other steps than
    the others have their own, e.g. "patch_time"); coordinate: True for a coordinate of the
    series on its time axis rather than a data variable (in the root group: of every group;
    in a group: of that group's series); long_name: what it is, for readers.
    """

    name: str
    shape: tuple[int, ...]
    units: str
    axes: tuple[str, ...] = ()
    coords: dict = field(default_factory=dict)
    dtype: str = "f8"
    time: str = "time"
    coordinate: bool = False
    long_name: str = ""


# What each series and axis means, written beside the data (root attributes of the HDF5 file).
DESCRIPTIONS = {
    "vehicle_q": "positions and angles (roll, pitch, yaw) of each body in its own track frame",
    "vehicle_qd": "velocities: CoG velocity relative to the track frame and angular velocity in body axes",
    "contact_force_frame": "track frame of each wheelset: x forward, y left, z up; force of the rail on the wheel",
    "contact_creepage_components": "xi, eta, phi (Kalker; contact frame e_x, n x e_x, n)",
    "contact_position_components": "track distance, lateral, vertical",
    "contact_y_over_q": "lateral force pushing the wheel towards the track centre over the vertical force",
    "contact_patch": "the table's wheels' contact patches at the steps of patch_time, per patch slot: the fields of "
                     "the run's theory (Hertz + FASTSIM on its grid over [-a, a] x [-b, b]) with their element "
                     "centres contact/patch/x, y in the contact plane (x rolling, y towards the track's left), "
                     "zero where a slot is not in contact (in_contact 0)",
    "contact_exact_patch": "the exact wheelsets' NORM/TANG patches at the steps of patch_time, one record per "
                           "loaded patch (contiguous ragged arrays: element_count elements per record, C order "
                           "of its nx x ny grid)",
    "rail_deflection_components": "vertical, lateral of the rail top at the contact",
    "contact_frictional_power": "frictional power dissipated in each patch slot of a wheel (the tangential theory's)",
    "contact_static_load": "Q0: the wheel loads of the static equilibrium on ideal level tangent track "
                           "(the start's first stage)",
    "distance": "track distance of the car-body centre's frame (the distance axis of the assessment)",
    "contact_profile_position": "lateral profile coordinate of the dominant patch on the wheel (0 at the taping "
                                "line) and on the rail (0 at the top), positive towards the field side",
    "suspension_deflection": "deflection of each bushing (B relative to A) in A's axes",
    "suspension_force": "force of each bushing on its body A in A's axes (elastic and viscous)",
}


class RunSchema:
    """The series of one simulation (``sim``: :class:`~railti.model.run.simulation.Simulation`)
    with their values per step; see the module docstring.

    ``series``: the :class:`Series` in file order; ``attrs``: the run's description (scenario
    name, time step [s], :data:`DESCRIPTIONS`; wheel and state names are the coordinates
    ``wheel``, ``dof``, ``dof_rate``); ``cadence``: the steps between two rows of each time axis;
    :meth:`row` the values of one step."""

    def __init__(self, sim):
        # imported here, not above: writers that only need Series do not load the model
        from railti.model.run.collector import SAMPLED_EVERY
        from railti.model.wheel_rail.tabulated import N_PATCHES

        veh, sc = sim.vehicle, sim.scenario
        nc, n6 = 2 * sim.nw, 6 * veh.n
        #: steps between two rows of each time axis
        self.cadence = {"time": sc.output.every, "patch_time": sc.output.patch_every,
                        "sample_time": SAMPLED_EVERY}
        names = veh.state_names()
        wheel = {"wheel": list(sim.wheel_names)}

        susp = veh.suspension
        nb, nd = len(susp.bushings), len(susp.dampers)
        sample = dict(time="sample_time")
        bushing = {"bushing": [e.name for e in susp.bushings], "axis": ["x", "y", "z"]}

        def suspension(k):
            return lambda r: r.suspension()[k]

        spec = [
            (Series("distance", (), "m", coordinate=True, long_name="track distance of the car body"),
             lambda r: r.distance),
            (Series("vehicle/q", (n6,), "m, rad", ("dof",), {"dof": names[:n6]}), lambda r: r.y[:n6]),
            (Series("vehicle/qd", (n6,), "m/s, rad/s", ("dof_rate",), {"dof_rate": names[n6:2 * n6]}),
             lambda r: r.y[n6:2 * n6]),
            (Series("contact/force", (nc, 3), "N", ("wheel", "direction"), {**wheel, "direction": ["x", "y", "z"]}),
             lambda r: r.force),
            (Series("contact/creepage", (nc, 3), "1, 1, 1/m", ("wheel", "creepage_component"),
                    {**wheel, "creepage_component": ["xi", "eta", "phi"]}), lambda r: r.creepage),
            (Series("contact/position", (nc, 3), "m", ("wheel", "position_component"),
                    {**wheel, "position_component": ["distance", "lateral", "vertical"]}), lambda r: r.position()),
            (Series("contact/normal", (nc,), "N", ("wheel",), wheel), lambda r: r.normal),
            (Series("contact/y_over_q", (nc,), "1", ("wheel",), wheel), lambda r: r.y_over_q()),
            (Series("contact/max_pressure", (nc,), "Pa", ("wheel",), wheel), lambda r: r.p0),
            (Series("contact/semi_axes", (nc, 2), "m", ("wheel", "semi_axis"), {**wheel, "semi_axis": ["a", "b"]}),
             lambda r: np.array((r.a, r.b)).T),
            (Series("contact/in_contact", (nc,), "1", ("wheel",), wheel, dtype="i1"),
             lambda r: r.in_contact.astype(np.int8)),
            (Series("contact/frictional_power", (nc, N_PATCHES), "W", ("wheel", "patch_slot"),
                    {**wheel, "patch_slot": np.arange(1, N_PATCHES + 1)}),
             lambda r: np.zeros((nc, N_PATCHES)) if r.patch_power is None else r.patch_power),
            (Series("rail/deflection", (nc, 2), "m", ("wheel", "component"),
                    {**wheel, "component": ["vertical", "lateral"]}), lambda r: r.rail),
            (Series("contact/static_load", (nc,), "N", ("wheel",), wheel, long_name="Q0", **sample),
             lambda r: sim.static_loads()),
            (Series("contact/profile_position", (nc, 2), "m", ("wheel", "profile"),
                    {**wheel, "profile": ["wheel", "rail"]}, **sample), lambda r: r.profile()),
            (Series("suspension/deflection", (nb, 3), "m", ("bushing", "axis"), bushing, **sample),
             suspension(0)),
            (Series("suspension/force", (nb, 3), "N", ("bushing", "axis"), bushing, **sample), suspension(1)),
        ]
        spec += patch_series(sim)
        if nd:
            spec.append((Series("suspension/damper_force", (nd,), "N", ("damper",),
                                {"damper": [e.name for e in susp.dampers]}, **sample), suspension(3)))
        self.series = [s for s, _ in spec]
        self._values = [(s.name, s.time, value) for s, value in spec]
        #: {time axis: [(series name, its value from a record), ...]} in file order
        self.columns = {axis: [(name, value) for name, a, value in self._values if a == axis]
                        for axis in self.cadence}
        self.attrs = {
            "scenario": sc.name,
            "time_step": sim.dt,
            "evaluation_settings": json.dumps(sim.evaluation_settings().as_dict()),
            "track_curvature": sim.curvature_table(),
            **DESCRIPTIONS,
        }

    def due(self, step: int) -> list[str]:
        """The time axes with a row at ``step`` (``cadence``)."""
        return [axis for axis, every in self.cadence.items() if step % every == 0]

    def row(self, record) -> dict[str, np.ndarray] | None:
        """{series name: its value (own copy) at this step} for the series whose time axis has
        a row at this step (``cadence``), or None when none has."""
        due = self.due(record.step)
        if not due:
            return None
        return {name: np.array(value(record)) for axis in due for name, value in self.columns[axis]}


#: the per-element fields of the table's patches in the HDF5 file: (name, PatchFields field, units, dtype)
PATCH_FIELDS = (("pressure", "pressure", "Pa", "f8"), ("traction_x", "px", "Pa", "f8"),
                ("traction_y", "py", "Pa", "f8"), ("slip_x", "sx", "m/s", "f8"), ("slip_y", "sy", "m/s", "f8"),
                ("state", "state", "1 (0 exterior, 1 adhesion, 2 slip)", "i1"),
                ("power_density", "power_density", "W/m2", "f8"))
#: the Hertz gap of each table patch (any tangential theory) and, with [wear], the wear rate
PATCH_GAP, PATCH_WEAR = ("gap", "gap", "m", "f8"), ("wear_rate", "wear", "m/s", "f8")
#: with [temperature] the wheel's and the rail's surface temperature (the rail's in PatchFields.extra)
PATCH_TEMPERATURE = (("temperature", "temperature", "degC", "f8"),
                     ("temperature_rail", "temperature_rail", "degC", "f8"))
_EXTRA = {"temperature_rail"}


def table_wheels(sim) -> list[int]:
    """The wheels (indices of ``sim.wheel_names``) whose contact the table solves."""
    exact = {2 * i + c for i in sim.scenario.contact.exact_wheelsets for c in (0, 1)}
    return [w for w in range(2 * sim.nw) if w not in exact]


def patch_series(sim) -> list[tuple[Series, object]]:
    """The ``contact/patch/*`` series of the table's wheels (dimension ``patch_time``): per
    wheel and patch slot the fields of :func:`railti.model.run.patches.run_patches` on its
    grid (nx, ny) = :func:`railti.model.run.patches.table_grid`, their element centres x, y
    [m] (coordinates varying per row: the ellipse's), in_contact, the patch's lateral place
    ``offset_y`` [m] and its normal_force, fx, fy [N]; none when every wheelset is exact."""
    from railti.model.run.patches import table_grid
    from railti.model.wheel_rail.tabulated import N_PATCHES

    wheels = table_wheels(sim)
    if not wheels:
        return []
    nt, P = len(wheels), N_PATCHES
    nx, ny = table_grid(sim)
    tangential = getattr(sim.contact, "tabulated", sim.contact).tangential
    fields = (PATCH_FIELDS if tangential == "fastsim" else PATCH_FIELDS[:1]) + (PATCH_GAP,)
    if tangential == "fastsim" and getattr(sim.scenario, "wear", None) is not None:
        fields += (PATCH_WEAR,)
    if tangential == "fastsim" and getattr(sim.scenario, "temperature", None) is not None:
        fields += PATCH_TEMPERATURE
    coords = {"wheel": [sim.wheel_names[w] for w in wheels], "patch_slot": np.arange(1, P + 1)}
    maxima = patch_maxima_variables(sim)
    rows = _DenseRows(wheels, P, nx, ny, [f for _, f, _, _ in fields], [name for name, _ in maxima])
    axes, time = ("wheel", "patch_slot"), dict(time="patch_time")
    spec = [(Series(f"contact/patch/{name}", (nt, P, nx, ny), units, (*axes, "patch_x", "patch_y"), coords,
                    dtype=dtype, **time), rows.getter(field)) for name, field, units, dtype in fields]
    spec += [
        (Series("contact/patch/x", (nt, P, nx), "m", (*axes, "patch_x"), coords, coordinate=True,
                long_name="element centres along the rolling direction, from the patch's reference point", **time),
         rows.getter("x")),
        (Series("contact/patch/y", (nt, P, ny), "m", (*axes, "patch_y"), coords, coordinate=True,
                long_name="element centres across the patch (towards the track's left)", **time), rows.getter("y")),
        (Series("contact/patch/in_contact", (nt, P), "1", axes, coords, dtype="i1", **time), rows.getter("in_contact")),
        (Series("contact/patch/offset_y", (nt, P), "m", axes, coords,
                long_name="lateral place of the patch across the rail (rail-profile coordinate, towards the "
                          "track's left)", **time), rows.getter("offset_y")),
        (Series("contact/patch/normal_force", (nt, P), "N", axes, coords, **time), rows.getter("normal_force")),
        (Series("contact/patch/fx", (nt, P), "N", axes, coords, long_name="creep force along x, contact frame",
                **time), rows.getter("fx")),
        (Series("contact/patch/fy", (nt, P), "N", axes, coords, long_name="creep force along y, contact frame",
                **time), rows.getter("fy")),
    ]
    spec += [(Series(f"contact/patch/{name}", (nt, P), units, axes, coords, **time), rows.getter(name))
             for name, units in maxima]
    return spec


def patch_maxima_variables(sim) -> list[tuple[str, str]]:
    """(variable, units) of the patch maxima of the scenario's [temperature] / [subsurface]."""
    from railti.io.hdf5_patch import maxima_variables

    sc = sim.scenario
    subsurface = getattr(sc, "subsurface", None)
    return maxima_variables(getattr(sc, "temperature", None) is not None, subsurface is not None,
                            subsurface is not None and subsurface.k is not None)


class _DenseRows:
    """The table wheels' patches of one record as dense arrays (built once per record)."""

    def __init__(self, wheels: list[int], P: int, nx: int, ny: int, fields: list[str], maxima=()):
        self.wheels, self.P, self.nx, self.ny, self.fields = wheels, P, nx, ny, fields
        self.maxima = list(maxima)      # per-patch maxima variables (hdf5_patch.patch_maxima), NaN if absent
        self._record = None
        self._arrays: dict[str, np.ndarray] = {}

    def getter(self, name: str):
        return lambda r: self.arrays(r)[name]

    def arrays(self, record) -> dict[str, np.ndarray]:
        if record is self._record:
            return self._arrays
        nt, P, nx, ny = len(self.wheels), self.P, self.nx, self.ny
        out = {f: np.zeros((nt, P, nx, ny), dtype=np.int8 if f == "state" else float) for f in self.fields}
        out.update(x=np.zeros((nt, P, nx)), y=np.zeros((nt, P, ny)), in_contact=np.zeros((nt, P), dtype=np.int8),
                   offset_y=np.zeros((nt, P)), normal_force=np.zeros((nt, P)), fx=np.zeros((nt, P)),
                   fy=np.zeros((nt, P)))
        out.update({name: np.full((nt, P), np.nan) for name in self.maxima})
        patches = record.patches()
        for k, w in enumerate(self.wheels):
            for slot, p in enumerate(patches[w][:P]):
                if p is None:
                    continue
                for f in self.fields:
                    out[f][k, slot] = p.extra[f] if f in _EXTRA else getattr(p, f)
                if self.maxima:
                    from railti.io.hdf5_patch import patch_maxima

                    for name, value in patch_maxima(p).items():
                        if name in out:
                            out[name][k, slot] = value
                out["x"][k, slot], out["y"][k, slot] = p.grid.x, p.grid.y
                out["in_contact"][k, slot] = 1
                out["offset_y"][k, slot] = p.extra.get("offset", (0.0, 0.0))[1]
                out["normal_force"][k, slot], out["fx"][k, slot], out["fy"][k, slot] = p.normal_force, p.fx, p.fy
        self._record, self._arrays = record, out
        return out
