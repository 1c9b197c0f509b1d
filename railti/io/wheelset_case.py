"""The TOML case of ``railti wheelset`` (and ``railti conicity``): a wheelset on a straight
track, one or more positions. All values SI; unknown keys and sections are errors.

    [material]    G or E, and nu (both bodies)
    [profiles]    wheel, rail: built-in name (S1002; 60E1 alias UIC60), a profile file
                  (relative to the case file) or the bare name of a profile shipped with
                  railti (e.g. MBench_UIC60_v3.prr); rail_inclination [rad] (default 1:40 =
                  0.025 for a built-in rail, 0 for a file: taken as it is)
    [track]       gauge, gauge_height [m]; cant [m] (superelevation: height of the left rail
                  above the right, negative raises the right rail) over cant_base [m] (rail
                  centre distance, default 1.5: sin φ = cant / cant_base), or cant_angle φ
                  [rad] (positive raises the left rail); default 0. Positions and forces are
                  in the track frame, which the cant rolls about the track centreline
                  (DESIGN.md §3); vertical_force then acts along the true vertical.
    [wheelset]    flange_back_distance, flange_back_position, nominal_radius [m]
    [contact]     normal = "hertz" | "exact" (NORM) | "kpec" | "analyn" (the fast
                  non-Hertzian methods on the gap grid, FASTSIM on their pressure);
                  tangential: a theory of the registry
                  (railti.model.contact.tangential: "fastsim", "exact" = TANG with a
                  grid normal only, "linear", "vermeulen-johnson", "shen-hedrick-elkins"); mu,
                  or (FASTSIM, TANG) friction_law = "linear" | "rational" | "exponential" with
                  mu_kinetic, f1, slip_half1 [m/s], optional f2, slip_half2 and (TANG only)
                  memory_distance [m], memory_velocity [m/s] (the keys of ``railti contact``'s
                  [tangential], CONTACT's slip-velocity laws: FASTSIM takes μ at each patch's
                  rigid slip velocity, TANG per element); or mu_by_angle = [[contact
                  angle [rad], mu], ...] (Coulomb μ per patch at its contact angle, positive
                  towards the track centre: e.g. a lubricated gauge face); or mu_profile =
                  [[y_rail [m], mu], ...] (Coulomb μ across the rail profile within each
                  patch: FASTSIM per strip, TANG per grid row); or (TANG, with
                  [temperature]) friction_law = "temperature";
                  element_size [m]; spin = "uniform" | "local" (TANG: the reference point's
                  spin over the patch, or each element's own); combine_distance [m]
                  (exact normal: patches closer than this share one grid)
    [temperature] (optional) the bodies' thermal constants as in ``railti contact``: bulk
                  [°C], conductivity, density, heat_capacity, each a number or [wheel, rail];
                  the surface temperature of every patch (tangential "fastsim" or "exact")
    [subsurface]  (optional) the subsurface stresses below every patch, as in ``railti
                  contact`` at the element centres: depths [m] or z_max [m] and nz; k [Pa]
                  (the fatigue indices); same theories as [temperature]
    [[position]]  lateral [m] (+ to the left), yaw, roll [rad]; vertical_force [N per wheel]
                  or vertical [m] (centre height above the rail tops); speed [m/s];
                  pitch_rate [rad/s] (default V/r0) or longitudinal_force [N] (the total
                  force of the rails on the solved wheels along the track, the pitch rate
                  solved for: CONTACT's F1 = 1); lateral_velocity [m/s], yaw_rate,
                  roll_rate [rad/s]; wheels = ["left", "right"]
    [conicity]    (``railti conicity`` only) amplitudes [m] (a non-empty list, each within the
                  tabulated range), lateral_range [m] (< 0.03), step [m] (1e-5 … 1e-3, at
                  least lateral_range / 1000)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from railti.errors import InputError
from railti.io.contact_case import (Subsurface, Temperature, read_friction_law, read_material, read_subsurface,
                                     read_temperature)
from railti.io.toml_table import Table, parse_toml, read_toml
from railti.io.wear_table import read_wear
from railti.io.wheel_rail_keys import read_geometry, read_profiles
from railti.model.contact.friction import DEFAULT_MU, MU_LIMITS
from railti.model.contact.tangential import THEORIES, names
from railti.model.materials import ContactMaterial
from railti.model.wheel_rail.forces import NORMAL_METHODS
from railti.model.wear import WearLaw


@dataclass(frozen=True)
class PositionCase:
    lateral: float
    yaw: float
    roll: float
    vertical_force: float | None
    vertical: float | None
    speed: float
    pitch_rate: float | None
    lateral_velocity: float
    yaw_rate: float
    roll_rate: float
    wheels: tuple[str, ...]
    longitudinal_force: float | None = None    # N, instead of pitch_rate


@dataclass(frozen=True)
class ConicityCase:
    amplitudes: tuple[float, ...]
    lateral_range: float
    step: float


@dataclass(frozen=True)
class WheelsetCase:
    material: ContactMaterial
    wheel: str
    rail: str
    rail_inclination: float
    gauge: float
    gauge_height: float
    cant_angle: float
    flange_back_distance: float
    flange_back_position: float
    nominal_radius: float
    normal: str
    tangential: str
    mu: float
    element_size: float
    spin: str
    combine_distance: float
    positions: tuple[PositionCase, ...]
    conicity: ConicityCase
    base: Path = field(default=Path("."))
    source: str = ""
    text: str = ""
    wear: "WearLaw | None" = None
    friction: "Friction | None" = None    # friction_law or mu_by_angle (else Coulomb mu)
    temperature: Temperature | None = None
    subsurface: Subsurface | None = None

    def track(self):
        """The :class:`railti.model.wheel_rail.search.Track` of this case (profiles loaded)."""
        from railti.io.profile_files import load_profile
        from railti.model.wheel_rail.search import Track

        wheel = load_profile(self.wheel, "wheel", self.base)
        rail = load_profile(self.rail, "rail", self.base, self.rail_inclination)
        return Track(wheel=wheel, rail=rail, gauge=self.gauge, gauge_height=self.gauge_height,
                     flange_back_distance=self.flange_back_distance,
                     flange_back_position=self.flange_back_position,
                     nominal_radius=self.nominal_radius)

    def settings(self):
        from railti.model.wheel_rail.forces import ContactSettings

        return ContactSettings(normal=self.normal, tangential=self.tangential,
                               mu=self.mu if self.friction is None else self.friction,
                               element_size=self.element_size, spin=self.spin,
                               combine_distance=self.combine_distance)


def _friction(t: Table, tangential: str):
    """[contact]'s friction_law (a slip-velocity law for FASTSIM or TANG), mu_by_angle (Coulomb
    μ per patch at its contact angle), mu_profile (Coulomb μ across the rail profile within
    each patch), friction_law = "temperature" for TANG (its bodies from [temperature]:
    :func:`_heat_bodies`) or None (Coulomb mu)."""
    if t.has("mu_by_angle"):
        return _mu_by_angle(t)
    if t.has("mu_profile"):
        return _mu_profile(t, tangential)
    if t.string("friction_law", "coulomb") == "temperature" and tangential != "exact":
        raise t.error("friction_law", "\"temperature\" is solved by TANG (tangential = \"exact\"); "
                                      "FASTSIM has none, as CONTACT's input check refuses L = 6 with its "
                                      "FASTSIM (\"Temperature dep. friction not supported for FASTSIM\"); "
                                      f"the case uses tangential = {tangential!r}")
    return read_friction_law(t, tangential)


def _heat_bodies(t: Table, friction, temperature: "Temperature | None"):
    """``friction`` with a temperature law given [temperature]'s bodies (their surface
    temperature sets μ, CONTACT's L = 6); other friction as it is."""
    from dataclasses import replace

    from railti.model.contact.friction import FrictionLaw, TemperatureLaw

    law = getattr(friction, "law", None)
    if not isinstance(law, TemperatureLaw):
        return friction
    if temperature is None:
        raise t.error("friction_law", "\"temperature\" needs a [temperature] table (the bodies' thermal "
                                      "constants; an empty one takes steel at 20 °C)")
    return FrictionLaw.make(replace(law, wheel=temperature.wheel, rail=temperature.rail))


def _mu_table(t: Table, key: str, others: tuple[str, ...], what: str, bounds: tuple[float, float]):
    """The pairs [[x, mu], ...] of ``key`` (x ``what`` within ``bounds``, strictly increasing;
    each mu a friction coefficient), not with any of the keys ``others``: (x, mu) lists."""
    for other in others:
        if t.has(other):
            raise t.error(other, f"with {key} (μ across the rail profile): give one of them")
    table = t.raw(key)
    if not isinstance(table, list) or not table or not all(isinstance(r, list) and len(r) == 2 for r in table):
        raise t.error(key, f"must be a list of pairs [{what}, mu], got {table!r}")
    x = [t.check_number(key, r[0], ge=bounds[0], le=bounds[1], why=what) for r in table]
    mu = [t.check_number(key, r[1], gt=MU_LIMITS[0], le=MU_LIMITS[1], why="friction coefficient") for r in table]
    if any(b <= a for a, b in zip(x, x[1:])):
        raise t.error(key, f"the values of {what} must be strictly increasing")
    return x, mu


def read_mu_profile(t: Table, tangential: str, where: tuple[str, ...]):
    """mu_profile = [[y_rail [m], mu], ...]: Coulomb μ across the rail profile within each
    patch, per FASTSIM strip and TANG grid row
    (:class:`~railti.model.contact.friction.FrictionAcrossProfile`; also the scenario's);
    not with a friction_law, mu or mu_by_angle; ``where`` the tangential theories that take it."""
    from railti.model.contact.friction import FrictionAcrossProfile

    y, mu = _mu_table(t, "mu_profile", ("friction_law", "mu", "mu_by_angle"), "rail profile coordinate y_rail [m]",
                      (-0.2, 0.2))
    if tangential not in where:
        raise t.error("mu_profile", f"μ per strip or grid row is solved by tangential = "
                                    f"{' or '.join(map(repr, where))}; the case uses {tangential!r}")
    return FrictionAcrossProfile.make(y, mu)


def _mu_profile(t: Table, tangential: str):
    """[contact] mu_profile of ``railti wheelset``: FASTSIM's strips, TANG's grid rows."""
    return read_mu_profile(t, tangential, ("fastsim", "exact"))


def _mu_by_angle(t: Table):
    """mu_by_angle = [[contact angle [rad], mu], ...]: Coulomb μ across the rail profile
    (:class:`~railti.model.contact.friction.FrictionAcrossRail`), not with a friction_law or mu."""
    from railti.model.contact.friction import FrictionAcrossRail

    angles, mu = _mu_table(t, "mu_by_angle", ("friction_law", "mu", "mu_profile"), "contact angle [rad]", (-1.6, 1.6))
    return FrictionAcrossRail.make(angles, mu)


def _material(t: Table) -> ContactMaterial:
    m = read_material(t, nu=0.28, G=8.2e10)
    t.done()
    return ContactMaterial.of(m, m)


def _cant_angle(t: Table) -> float:
    """φ [rad] from ``cant`` [m] over ``cant_base`` [m] or from ``cant_angle``; 0 if neither."""
    from railti.model.wheel_rail.forces import MAX_CANT

    if t.has("cant") and t.has("cant_angle"):
        raise t.error("cant", "give cant [m] or cant_angle [rad], not both")
    if t.has("cant_angle"):
        if t.has("cant_base"):
            raise t.error("cant_base", "applies to cant [m] only, not to cant_angle")
        return t.number("cant_angle", gt=-MAX_CANT, lt=MAX_CANT,
                        why=f"a track canted by more than {MAX_CANT} rad (11°) is not a railway")
    base = t.number("cant_base", 1.5, gt=0.5, lt=2.5, why="distance of the rail centres [m]")
    cant = t.number("cant", 0.0, why="height of the left rail above the right [m]")
    limit = base * math.sin(MAX_CANT)
    if not abs(cant) < limit:
        raise t.error("cant", f"must lie within ±{limit:.3g} m (±{MAX_CANT} rad over "
                              f"cant_base {base:g} m), got {cant!r}")
    return math.asin(cant / base)


def _position(t: Table, nominal_radius: float) -> PositionCase:
    has_force, has_z = t.has("vertical_force"), t.has("vertical")
    if has_force == has_z:
        raise t.error("vertical_force", "give exactly one of vertical_force [N] and vertical [m]")
    wheels = t.raw("wheels", ["left", "right"])
    if (not isinstance(wheels, list) or not wheels
            or any(w not in ("left", "right") for w in wheels) or len(set(wheels)) != len(wheels)):
        raise t.error("wheels", f"must be a list of 'left' and/or 'right', got {wheels!r}")
    speed = t.number("speed", 2.0, gt=0.0)
    if t.has("longitudinal_force") and t.has("pitch_rate"):
        raise t.error("longitudinal_force", "give pitch_rate [rad/s] or longitudinal_force [N] (the pitch "
                                            "rate then solved for), not both")
    pos = PositionCase(
        lateral=t.number("lateral", 0.0, gt=-0.05, lt=0.05, why="wheelset shift within ±50 mm"),
        yaw=t.number("yaw", 0.0, gt=-0.2, lt=0.2, why="small angle"),
        roll=t.number("roll", 0.0, gt=-0.2, lt=0.2, why="small angle"),
        vertical_force=t.number("vertical_force", None, gt=0.0),
        vertical=t.number("vertical", None, gt=0.0, why="the axle is above the rails"),
        speed=speed, pitch_rate=t.number("pitch_rate", None),
        lateral_velocity=t.number("lateral_velocity", 0.0),
        yaw_rate=t.number("yaw_rate", 0.0), roll_rate=t.number("roll_rate", 0.0),
        wheels=tuple(wheels),
        longitudinal_force=t.number("longitudinal_force", None, ge=-1e7, le=1e7,
                                    why="total longitudinal force [N] of the rails on the wheels"))
    t.done()
    return pos


MIN_CONICITY_STEP = 1e-5       # m
MAX_CONICITY_HALF_STEPS = 1000  # lateral_range / step: at most 2001 positions (~13 ms each)


def _conicity(t: Table) -> ConicityCase:
    """[conicity]: lateral_range in (0, 0.03) m, step in [1e-5, 1e-3] m with
    lateral_range / step <= 1000 (the table has 2·round(lateral_range/step) + 1 positions, each
    a rigid-contact solve of ~13 ms), amplitudes a non-empty list within (0, the tabulated
    range round(lateral_range/step)·step]."""
    lateral_range = t.number("lateral_range", 0.010, gt=0.0, lt=0.03,
                             why="half-width [m] of the tabulated lateral shifts")
    step = t.number("step", 1e-4, ge=MIN_CONICITY_STEP, le=1e-3,
                    why="lateral step [m] of the contact-geometry table")
    if step > lateral_range:
        raise t.error("step", f"{step:g} m must not exceed lateral_range = {lateral_range:g} m")
    if lateral_range / step > MAX_CONICITY_HALF_STEPS:
        raise t.error("step", f"{step:g} m over lateral_range = {lateral_range:g} m gives "
                              f"{2 * round(lateral_range / step) + 1} lateral positions; at most "
                              f"{2 * MAX_CONICITY_HALF_STEPS + 1} (step >= lateral_range / "
                              f"{MAX_CONICITY_HALF_STEPS} = {lateral_range / MAX_CONICITY_HALF_STEPS:g} m)")
    amplitudes = t.numbers("amplitudes", (0.001, 0.002, 0.003, 0.004, 0.005, 0.006, 0.008))
    if not amplitudes:
        raise t.error("amplitudes", "must list at least one amplitude [m], e.g. [0.003]")
    if any(a <= 0 for a in amplitudes):
        raise t.error("amplitudes", f"must all be > 0 m, got {list(amplitudes)}")
    extent = round(lateral_range / step) * step  # the table's last lateral shift
    too_big = [a for a in amplitudes if a > extent * (1 + 1e-12)]
    if too_big:
        if math.isclose(extent, lateral_range, rel_tol=1e-12):
            what = f"lateral_range = {lateral_range:g} m"
        else:
            what = (f"the table's last lateral shift {extent:g} m (lateral_range = "
                    f"{lateral_range:g} m in steps of {step:g} m)")
        raise t.error("amplitudes", f"amplitude {too_big[0]:g} m exceeds {what}: give a larger "
                                    "lateral_range (< 0.03 m) or smaller amplitudes")
    t.done()
    return ConicityCase(amplitudes=tuple(amplitudes), lateral_range=lateral_range, step=step)


#: what each optional table of the patches' fields needs the per-element fields for
PER_ELEMENT = {"temperature": ("bulk", "the surface temperature needs the frictional power of every element"),
               "subsurface": ("depths", "the subsurface stresses need the pressure and tractions of every element")}


def _per_element(top: Table, name: str, normal: str, tangential: str, read):
    """The table ``name`` (:data:`PER_ELEMENT`: [temperature], [subsurface]) read by ``read``,
    or None without it; it needs a tangential theory solved on the patch's elements (FASTSIM
    on Hertz, KPEC or ANALYN patches; TANG)."""
    if not top.has(name):
        return None
    t = top.table(name)
    if not THEORIES[tangential].grid_result or (normal == "exact" and tangential == "fastsim"):
        key, why = PER_ELEMENT[name]
        raise t.error(key, f"{why}: tangential = \"fastsim\" (with normal \"hertz\", \"kpec\" or "
                           f"\"analyn\") or \"exact\"; the case has normal = {normal!r}, tangential = {tangential!r}")
    return read(t)


def parse_wheelset_case(data: dict, source: str = "", base: Path = Path("."),
                        text: str = "") -> WheelsetCase:
    top = Table(data, "", source)
    material = _material(top.table("material"))
    wheel, rail, inclination = read_profiles(top.table("profiles"))
    track = top.table("track")
    gauge = read_geometry(track, "gauge")
    gauge_height = read_geometry(track, "gauge_height")
    cant_angle = _cant_angle(track)
    track.done()
    ws = top.table("wheelset")
    fbd = read_geometry(ws, "flange_back_distance")
    fbp = read_geometry(ws, "flange_back_position")
    r0 = read_geometry(ws, "nominal_radius")
    ws.done()
    contact = top.table("contact")
    normal = contact.string("normal", "hertz", choices=NORMAL_METHODS)
    tangential = contact.string("tangential", "fastsim", choices=tuple(THEORIES))
    friction = _friction(contact, tangential)
    mu = contact.number("mu", DEFAULT_MU, ge=MU_LIMITS[0], le=MU_LIMITS[1]) if friction is None else friction.static
    element = contact.number("element_size", 2.0e-4, ge=1e-5, le=5e-3,
                             why="element size [m] of the FASTSIM strips and exact grids: "
                                 "finer than 10 µm gives millions of elements per patch")
    spin_theories = names(geometry="grid")        # the theories solved on the grid (TANG)
    if tangential in spin_theories:
        spin = contact.string("spin", "uniform", choices=("uniform", "local"))
    else:
        contact.unused(("spin",), f"is a setting of the grid theories ({', '.join(spin_theories)}: "
                                  f"TANG); not used by tangential = {tangential!r}")
        spin = "uniform"
    if normal == "exact":
        combine_distance = contact.number("combine_distance", 4.0e-3, ge=0.0, le=0.05)
    else:
        contact.unused(("combine_distance",), f"is a setting of normal = \"exact\" (patches "
                                              f"sharing one grid); not used by normal = {normal!r}")
        combine_distance = 4.0e-3
    contact.done()
    positions = tuple(_position(t, r0) for t in top.tables("position"))
    conicity = _conicity(top.table("conicity"))
    wear = read_wear(top, base)
    if wear is not None and not THEORIES[tangential].grid_result:
        raise top.table("wear").error("law", "wear needs the slip of every element: tangential = "
                                      f"{' or '.join(map(repr, names(grid_result=True)))}, the case "
                                      f"has {tangential!r}")
    temperature = _per_element(top, "temperature", normal, tangential, read_temperature)
    friction = _heat_bodies(contact, friction, temperature)
    subsurface = _per_element(top, "subsurface", normal, tangential,
                              lambda t: read_subsurface(t, points=False))
    top.done()
    case = WheelsetCase(material=material, wheel=wheel, rail=rail, rail_inclination=inclination,
                        gauge=gauge, gauge_height=gauge_height, cant_angle=cant_angle,
                        flange_back_distance=fbd,
                        flange_back_position=fbp, nominal_radius=r0, normal=normal,
                        tangential=tangential, mu=mu, element_size=element,
                        spin=spin, combine_distance=combine_distance, positions=positions, conicity=conicity, base=base, source=source,
                        text=text, wear=wear, friction=friction, temperature=temperature,
                        subsurface=subsurface)
    case.settings()  # method combinations checked here, with their own message
    return case


def load_wheelset_case(path: str | Path | None) -> WheelsetCase:
    """Read a case file; None reads the built-in default (Manchester benchmark A-2.2)."""
    if path is None:
        from importlib import resources

        path = Path(str(resources.files("railti") / "data" / "wheelset_mbench_a22.toml"))
    path = Path(path)
    data, text = read_toml(path)
    return parse_wheelset_case(data, str(path), path.parent, text)


def parse_wheelset_text(text: str, base: Path = Path(".")) -> WheelsetCase:
    return parse_wheelset_case(parse_toml(text), "<string>", base, text)


__all__ = ["WheelsetCase", "PositionCase", "ConicityCase", "load_wheelset_case",
           "parse_wheelset_case", "parse_wheelset_text", "InputError"]
