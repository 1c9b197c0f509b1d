"""The whole vehicle as the passage of a ``railti corrugation`` case (SI units): ``[campaign]
passage = "vehicle"`` and its ``[vehicle]`` table, read into a
:class:`railti.model.corrugation.vehicle_passage.VehicleSetup`.

    [campaign]
    passage = "vehicle"            # "wheelset" (default: one wheel under its primary suspension)
                                   # or the whole vehicle of railti run
    tangential = "fastsim"         # FASTSIM on every wheel (exact contact: exact_wheelsets below)
    [vehicle]
    file = "coach.toml"            # a vehicle file (default: the Manchester benchmark coach)
    time_step = 5.0e-5             # s, the run's step (≤ ~7.6e-5 s with 8 elements per bay)
    exact_wheelsets = [1]          # NORM + transient TANG on these (1 … from the front), the
                                   # grids at [campaign] element_size; FASTSIM on the others
    rail = "left"                  # the rail whose section the campaign follows (tangent track;
                                   # in a [curve] its rail = "low" | "high" says it)
    wheelset = 1                   # whose steady contact (load, patch) and force are reported
    tractive_force = 0.0           # N on the car body (a hauled load): a traction creepage
    braking_force = 0.0            # N at the rails, shared equally by the wheelsets' brake
                                   # torques (< 0: traction, a driven vehicle); the vehicle
                                   # decelerates at braking_force / mass (its d'Alembert force)
    window = 12.0                  # m, each bogie's FE track window
    [curve]                        # optional: radius, cant, rail = "low" | "high", wheelset

With the vehicle the passage's creepage, wheel load and patch are the run's (its dynamics and
steady state; [campaign] rail_bending_creepage adds the rails' bending creepage as in the
wheelset passage), so [campaign] creepage, [wheel] and [curve]'s
wheelset-model keys (model, conicity, half_gauge, creep_coefficient, vehicle) are errors
naming the key; the traffic of a passage is the vehicle's mass (``axle_mass``' default).
"""

from __future__ import annotations

from pathlib import Path

from railti.io.toml_table import Table

PASSAGES = ("wheelset", "vehicle")
_WHY = "the vehicle's passage takes it from the run (its dynamics and steady state)"


def refuse_wheelset_keys(top: Table, c: Table) -> None:
    """The keys of the wheelset passage that a vehicle passage does not use: errors naming
    them (module docstring)."""
    c.unused(("creepage",), f"is a setting of the wheelset passage: {_WHY}")
    top.unused(("wheel",), f"is the wheelset passage's wheel: {_WHY} (the masses are the vehicle file's)")
    if c.has("tangential") and c.data["tangential"] != "fastsim":
        raise c.error("tangential", "a vehicle passage runs FASTSIM on every wheel: give the wheelsets with "
                                    "exact contact as [vehicle] exact_wheelsets")


def read_vehicle_passage(top: Table, *, mu: float, element_size: float, section_length: float, run_in: float,
                         run_out: float, spacing: float, elements_per_bay: int, cell_width: float,
                         track_data: dict, base: Path | None, rail_bending: bool = True):
    """(the VehicleSetup of ``top``'s [vehicle] and [curve] tables, the Curve to report or
    None); the section's geometry and the campaign's settings as given."""
    from railti.io.toml_write import dumps_toml
    from railti.io.vehicle_file import load_vehicle
    from railti.model.corrugation.curving import RAILS as CURVE_RAILS, Curve
    from railti.model.corrugation.vehicle_passage import DEFAULT_TIME_STEP, RAILS, WINDOW, VehicleSetup
    from railti.model.vehicle.analysis import CANT_BASE, MIN_RADIUS
    from railti.model.vehicle.rigid_body import GRAVITY

    t = top.table("vehicle")
    file = t.string("file", None) if t.has("file") else None
    if file is not None and base is not None and not Path(file).is_absolute():
        file = str(base / file)
    layout = load_vehicle(file)
    n = layout.n_wheelsets
    exact = t.raw("exact_wheelsets", [])
    if (not isinstance(exact, list) or len(set(exact)) != len(exact)
            or not all(isinstance(i, int) and not isinstance(i, bool) and 1 <= i <= n for i in exact)):
        raise t.error("exact_wheelsets", f"must be a list of distinct wheelset numbers 1..{n}, got {exact!r}")
    time_step = t.number("time_step", DEFAULT_TIME_STEP, gt=1.0e-6, le=1.0e-3, why="the run's time step [s]")
    wheelset = t.integer("wheelset", 1, ge=1, le=n)
    force = t.number("tractive_force", 0.0, ge=0.0, le=5.0e5,
                     why="a drawbar force on the car body [N] (a hauled load; for braking give braking_force)")
    weight = layout.total_mass() * GRAVITY
    braking = t.number("braking_force", 0.0, ge=-0.5 * weight, le=0.5 * weight,
                       why="the brake force at the rails [N], shared by the wheelsets (< 0: traction); "
                           "at most half the vehicle's weight (a deceleration of g/2)")
    window = t.number("window", WINDOW, gt=4.0, le=100.0, why="each bogie's FE track window [m]")
    curve_t = top.table("curve")
    curve = None
    if curve_t.data:
        curve_t.unused(("model", "conicity", "half_gauge", "creep_coefficient", "vehicle"),
                       "is a setting of the wheelset passage's curving state; a vehicle passage runs the "
                       "curve itself ([vehicle] file names the vehicle)")
        radius = curve_t.number("radius")
        if not abs(radius) >= MIN_RADIUS:
            raise curve_t.error("radius", f"must be a curve radius of at least {MIN_RADIUS:g} m in magnitude "
                                          f"(> 0 turns left), got {radius:g}")
        cant = curve_t.number("cant", 0.0, ge=0.0, lt=CANT_BASE)
        side = curve_t.string("rail", "low", choices=CURVE_RAILS)
        t.unused(("rail",), "in a [curve] the followed rail is [curve] rail (\"low\" | \"high\")")
        wheelset = curve_t.integer("wheelset", wheelset, ge=1, le=n)
        low = "left" if radius > 0 else "right"            # R > 0 turns left: the left rail is the low one
        rail = low if side == "low" else ("right" if low == "left" else "left")
        curve = Curve(radius, mu=mu, cant=cant, wheelset=wheelset, rail=side, vehicle=file)
        curve_t.done()
    else:
        radius, cant = None, 0.0
        rail = t.string("rail", "left", choices=RAILS)
    t.done()
    vs = VehicleSetup(vehicle=file, time_step=time_step, exact_wheelsets=tuple(sorted(exact)), rail=rail,
                      wheelset=wheelset, tractive_force=force, braking_force=braking, rail_bending=rail_bending, track=dumps_toml({"track": track_data}),
                      elements_per_bay=elements_per_bay, mu=mu, section_length=section_length, run_in=run_in,
                      run_out=run_out, spacing=spacing, element_size=element_size, cell_width=cell_width,
                      radius=radius, cant=cant, window=window)
    return vs, curve, layout.total_mass()


def vehicle_statics(vs, speeds, material):
    """Per speed the followed wheel's steady state of the vehicle passage (the
    :class:`~railti.model.corrugation.vehicle_passage.VehicleState`; built here once per
    process and reused by the campaign's passages)."""
    from railti.model.corrugation.vehicle_passage import vehicle_state

    return [vehicle_state(vs, v, material) for v in speeds]
