"""Scenario files of ``railti run`` (TOML, SI units), parsed strictly into :class:`Scenario`.

The built-in default is ``railti/data/scenarios/default.toml``, which documents every key::

    [scenario]          name
    [vehicle]           file (a vehicle TOML; default: the built-in Manchester coach), speed [m/s]
    [track]             the track of :mod:`railti.model.track.definition` (layout, irregularities,
                        flexible, rail/pad/sleeper/ballast); the vehicle frames follow the
                        layout (the contact sees the rails straight within each patch)
    [profiles]          wheel, rail (built-in S1002 / 60E1 alias UIC60, a file, or the bare
                        name of a profile shipped with railti), rail_inclination [rad]
                        (default 0.025 = 1:40 for a built-in rail, 0 for a file)
    [wheelset]          flange_back_distance, flange_back_position, gauge_height [m]
    [contact]           normal = "hertz" | "kpec" | "analyn" (the table's patch constants
                        fitted to the fast non-Hertzian method at fit_approach [m],
                        railti.model.wheel_rail.fast_table); tangential: a batched theory of the registry
                        (railti.model.contact.tangential: "fastsim", "linear",
                        "vermeulen-johnson", "shen-hedrick-elkins"); mu (> 0);
                        fastsim_grid = [nx, ny]; lateral_range, table_step [m];
                        material G [Pa], nu (each a number or [wheel, rail]:
                        dissimilar materials); exact_wheelsets = [1, ...] (NORM +
                        transient TANG on these, numbered from the front),
                        exact_element_size [m], exact_substeps; friction_law with its
                        keys as in railti contact's [tangential] (a slip-velocity law of
                        every patch, memory_distance from step to step; instead of mu;
                        railti.model.wheel_rail.table_friction) or mu_profile = [[y_rail,
                        mu], ...] (μ across the rail profile, per strip / grid row; not with
                        [wear]), slope_reduction = [k0, alpha_inf, beta] (the modified FASTSIM's)
    [[rail_corrugation]]  wavelength, amplitude [m], phase [rad], start, length, taper [m]
                        (a section along the track), rails = ["left", "right"]
    [[wheel_out_of_round]] wheelsets = [1, 2, ...] (numbered from the front), order,
                        amplitude [m], phase [rad]
    [run]               distance [m] or duration [s], time_step [s], start [m] (track
                        distance of the car-body centre at t = 0), initial_lateral [m]
                        (a lateral offset of every wheelset at t = 0, to excite the motion;
                        |initial_lateral| < 0.01 and < [contact] lateral_range),
                        initial_state = "steady" (the steady state at t = 0, also in a
                        curve) | "rest" (at rest in the track centre on tangent track; a
                        curve is entered through a transition) (railti.model.run.start),
                        check_step (true: stop when the time step is above the limit),
                        settling_distance [m] (the summary's maxima are taken after it;
                        default 10; railti.model.run.evaluation)
    [output]            every (HDF5 rows every N steps), patch_every (pressure grids),
                        patch_grid = [nx, ny]
    [wear]              optional: the wear law and the run's wear maps (railti.io.wear_table:
                        law and its keys, every, rail_dx, rail_dy, wheel_cells, wheel_dy);
                        needs tangential = "fastsim" (exact_wheelsets: TANG's wear there)
    [temperature], [subsurface]  optional, railti wheelset's keys: the surface temperatures and the
                        subsurface maxima of every recorded patch (railti.model.run.patches);
                        need tangential = "fastsim" (exact_wheelsets: TANG's patches there)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

from railti.errors import InputError
from railti.io.toml_table import Table, parse_toml, read_toml
from railti.io.wear_table import RunWear, read_run_wear
from railti.io.wheel_rail_keys import read_geometry, read_profiles
from railti.model.contact.friction import DEFAULT_MU, MU_LIMITS, RUN_NEEDS_FRICTION
from railti.model.contact.tangential import names
from railti.model.materials import MODULUS_LIMITS

if TYPE_CHECKING:
    from railti.io.contact_case import Subsurface, Temperature
    from railti.model.profiles import Profile
    from railti.model.track.definition import Track
    from railti.model.vehicle.layout import TwoBogieLayout

DEFAULT_SCENARIO = "default.toml"


@dataclass(frozen=True)
class CorrugationSection:
    wavelength: float
    amplitude: float
    phase: float
    start: float
    length: float
    taper: float
    rails: tuple[str, ...]


@dataclass(frozen=True)
class OutOfRound:
    wheelsets: tuple[int, ...]      # 0-based indices from the front
    order: int
    amplitude: float
    phase: float


@dataclass(frozen=True)
class ContactOptions:
    normal: str = "hertz"
    tangential: str = "fastsim"
    mu: float = DEFAULT_MU
    fastsim_grid: tuple[int, int] = (20, 20)
    fit_approach: float = 5.0e-5   # m; "kpec" | "analyn": the table's patches fitted there
    lateral_range: float = 0.012
    table_step: float = 2.5e-4
    G: float = 8.2e10
    nu: float = 0.28
    G_rail: float | None = None    # dissimilar materials (G = [wheel, rail]): the rail's (None: G)
    nu_rail: float | None = None
    exact_wheelsets: tuple[int, ...] = ()   # 0-based; NORM + transient TANG on these
    exact_element_size: float = 5e-4
    exact_substeps: int = 1
    exact_friction: object = None           # friction_law of the exact wheelsets (else Coulomb mu)
    friction: object = None                 # friction_law of every patch (FrictionLaw; else Coulomb mu)
    slope_reduction: tuple[float, float, float] | None = None   # the table's FASTSIM: (k0, alpha_inf, beta)


@dataclass(frozen=True)
class RunOptions:
    time_step: float
    distance: float
    start: float
    initial_lateral: float = 0.0
    check_step: bool = True
    initial_state: str = "steady"
    settling_distance: float = 10.0


@dataclass(frozen=True)
class OutputOptions:
    every: int = 1
    patch_every: int = 100
    patch_grid: tuple[int, int] = (24, 24)


@dataclass(frozen=True)
class Scenario:
    name: str
    vehicle_layout: TwoBogieLayout
    speed: float
    track: Track
    wheel: str                        # profile names or files, as given
    rail: str
    rail_inclination: float
    wheel_profile: Profile            # resolved from ``wheel``
    rail_profile: Profile             # resolved from ``rail``, inclined by rail_inclination
    flange_back_distance: float
    flange_back_position: float
    gauge_height: float
    contact: ContactOptions
    corrugation: tuple[CorrugationSection, ...]
    out_of_round: tuple[OutOfRound, ...]
    run: RunOptions
    output: OutputOptions
    base: Path = field(default=Path("."))
    source: str = ""
    text: str = ""
    wear: "RunWear | None" = None
    temperature: "Temperature | None" = None     # [temperature]: the recorded patches' surface temperature
    subsurface: "Subsurface | None" = None       # [subsurface]: the recorded patches' subsurface maxima

    @property
    def duration(self) -> float:
        return self.run.distance / self.speed

    @property
    def n_steps(self) -> int:
        return max(int(round(self.duration / self.run.time_step)), 1)


MIN_TIME_STEP = 1.0e-7  # s: 10 million steps a simulated second
MAX_STEPS = 100_000_000  # time steps of a run: at ~3 ms a step, 1e8 steps are 3-4 days of wall time

def default_scenario_path() -> Path:
    return Path(str(resources.files("railti") / "data" / "scenarios" / DEFAULT_SCENARIO))


def load_scenario(path: str | Path | None = None) -> Scenario:
    """Read a scenario file; None reads the built-in default."""
    path = default_scenario_path() if path is None else Path(path)
    data, text = read_toml(path)
    return parse_scenario(data, str(path), path.parent, text)


def parse_scenario_text(text: str, base: Path = Path(".")) -> Scenario:
    return parse_scenario(parse_toml(text), "<string>", base, text)


def _grid(t: Table, key: str, default: tuple[int, int]) -> tuple[int, int]:
    value = t.raw(key, list(default))
    if (not isinstance(value, list) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and 4 <= v <= 400 for v in value)):
        raise t.error(key, f"must be two integers [nx, ny] in 4..400, got {value!r}")
    return int(value[0]), int(value[1])


def _unused_grid(t: Table, tangential: str, default: tuple[int, int]) -> tuple[int, int]:
    """fastsim_grid with a tangential law other than FASTSIM: refused, the default kept."""
    t.unused(("fastsim_grid",), f"is a FASTSIM setting; not used by tangential = {tangential!r}")
    return default


def _contact(t: Table, n_wheelsets: int) -> ContactOptions:
    """[contact]; ``n_wheelsets`` of the vehicle (exact_wheelsets are numbered 1 … n)."""
    d = ContactOptions()
    normal = t.string("normal", d.normal, choices=("hertz", "kpec", "analyn"))
    if normal == "hertz":
        t.unused(("fit_approach",), "is a setting of the fast normal methods (normal = \"kpec\" "
                                    "or \"analyn\"); not used by normal = \"hertz\"")
        fit_approach = d.fit_approach
    else:
        fit_approach = t.number("fit_approach", d.fit_approach, ge=5e-6, le=3e-4,
                                why="normal approach [m] at which the table's patches are fitted "
                                    "to the fast method; a static wheel load gives 20-100 µm")
    tangential = t.string("tangential", d.tangential, choices=names(batched=True))
    friction = _friction(t, tangential)
    mu = friction.static if friction is not None else \
        t.number("mu", d.mu, ge=MU_LIMITS[0], le=MU_LIMITS[1], why="friction coefficient")
    out = ContactOptions(
        normal=normal, fit_approach=fit_approach, tangential=tangential, mu=mu,
        fastsim_grid=(_grid(t, "fastsim_grid", d.fastsim_grid) if tangential == "fastsim" else
                      _unused_grid(t, tangential, d.fastsim_grid)),
        lateral_range=t.number("lateral_range", d.lateral_range, gt=0.001, le=0.015,
                               why="tabulated lateral shift of the wheelset [m]"),
        table_step=t.number("table_step", d.table_step, gt=1e-5, le=1e-3),
        **_materials(t, d),
        friction=friction, **_slope_reduction(t, tangential), **_exact(t, d, n_wheelsets, mu, friction))
    t.done()
    # after _exact, which names TANG's need for friction when there are exact wheelsets
    if not mu > 0.0:
        raise t.error("mu", f"must be > 0, got {mu:g} ({RUN_NEEDS_FRICTION})")
    if out.table_step > out.lateral_range:
        raise t.error("table_step", "must not exceed lateral_range")
    return out


def _friction(t: Table, tangential: str):
    """friction_law (CONTACT's slip-velocity laws, the keys of railti contact's [tangential],
    memory_distance included) or mu_profile (railti wheelset's: μ across the rail profile) for
    every patch: the table's FASTSIM as CONTACT's FASTSIM takes it, with the memory from step
    to step (:mod:`railti.model.wheel_rail.table_friction`), and the exact wheelsets' TANG;
    None for Coulomb mu."""
    from railti.io.contact_case import read_friction_law

    if t.has("mu_profile"):        # μ across the rail profile: per FASTSIM strip and TANG grid row
        from railti.io.wheelset_case import read_mu_profile

        return read_mu_profile(t, tangential, ("fastsim",))
    if t.string("friction_law", "coulomb") == "temperature":
        raise t.error("friction_law", "\"temperature\" is not supported by FASTSIM (as in CONTACT, whose "
                                      "input check refuses L = 6 with its FASTSIM: \"Temperature dep. friction "
                                      "not supported for FASTSIM\"), which solves the run's table patches")
    law = read_friction_law(t, "fastsim", fastsim_memory=True)
    if law is not None and tangential != "fastsim":
        raise t.error("friction_law", f"a friction law is solved by FASTSIM (tangential = \"fastsim\"); "
                                      f"the scenario uses tangential = {tangential!r}")
    return law


def _slope_reduction(t: Table, tangential: str) -> dict:
    """slope_reduction = [k0, alpha_inf, beta] of the table's FASTSIM (railti contact's key)."""
    from railti.io.contact_case import _slope_reduction as read

    return read(t, tangential)


def _materials(t: Table, d: ContactOptions) -> dict:
    """G [Pa] and nu of [contact]: each a number (both bodies) or [wheel, rail] (dissimilar
    materials: the exact wheelsets' NORM ↔ TANG outer loop; the table's Hertz and FASTSIM take
    the combined constants)."""
    out = {}
    for key, default, bounds, why in (
            ("G", d.G, dict(ge=MODULUS_LIMITS[0], le=MODULUS_LIMITS[1]),
             "shear modulus [Pa]; wheel and rail steel: 8.1e10"),
            ("nu", d.nu, dict(ge=0.0, lt=0.5), "Poisson's ratio")):
        raw = t.raw(key, default)
        if isinstance(raw, list):
            wheel, rail = (t.check_number(key, value, why=why, **bounds) for value in t.numbers(key, length=2))
            out.update({key: wheel, f"{key}_rail": rail})
        else:
            out[key] = t.check_number(key, raw, why=why, **bounds)
    return out


def _exact(t: Table, d: ContactOptions, n_wheelsets: int, mu: float, friction) -> dict:
    """exact_wheelsets = [1, ...] (numbered from the front): NORM + transient TANG on these
    wheelsets (railti.model.wheel_rail.exact_wheelsets); exact_element_size [m] of their grids and
    exact_substeps (TANG steps per time step) only together with exact_wheelsets, within the
    limits of :class:`~railti.model.wheel_rail.exact_wheelsets.ExactSettings`. mu: the friction
    coefficient already read, > 0 with exact wheelsets."""
    ws = t.raw("exact_wheelsets", [])
    if (not isinstance(ws, list)
            or not all(isinstance(i, int) and not isinstance(i, bool) and 1 <= i <= n_wheelsets for i in ws)
            or len(set(ws)) != len(ws)):
        raise t.error("exact_wheelsets", f"must be a list of distinct wheelset numbers 1..{n_wheelsets}, got {ws!r}")
    if not ws:
        t.unused(("exact_element_size", "exact_substeps"),
                 "needs exact_wheelsets (the wheelsets with exact contact)")
        return dict(exact_wheelsets=(), exact_element_size=d.exact_element_size,
                    exact_substeps=d.exact_substeps)
    # the model's limits, imported only here: the module loads the solvers (and Taichi), which
    # only a run with exact wheelsets needs
    from railti.model.wheel_rail.exact_wheelsets import ELEMENT_SIZE_LIMITS, SUBSTEPS_LIMITS
    size = t.number("exact_element_size", d.exact_element_size, ge=ELEMENT_SIZE_LIMITS[0],
                    le=ELEMENT_SIZE_LIMITS[1], why="element size of the NORM/TANG grids [m]")
    substeps = t.integer("exact_substeps", d.exact_substeps, ge=SUBSTEPS_LIMITS[0], le=SUBSTEPS_LIMITS[1])
    if not mu > 0.0:
        raise t.error("mu", "must be > 0 with exact_wheelsets (TANG needs friction)")
    return dict(exact_wheelsets=tuple(sorted(i - 1 for i in ws)), exact_element_size=size,
                exact_substeps=substeps, exact_friction=friction)


def _corrugation(t: Table) -> CorrugationSection:
    rails = t.raw("rails", ["left", "right"])
    if (not isinstance(rails, list) or not rails or any(r not in ("left", "right") for r in rails)
            or len(set(rails)) != len(rails)):
        raise t.error("rails", f"must be a list of 'left' and/or 'right', got {rails!r}")
    c = CorrugationSection(
        wavelength=t.number("wavelength", ge=1e-3, le=10.0,
                            why="corrugation wavelength [m]; rails corrugate at 20 mm … 2 m"),
        amplitude=t.number("amplitude", ge=0.0, lt=0.005, why="amplitude [m]"),
        phase=t.number("phase", 0.0),
        start=t.number("start", 0.0, ge=0.0),
        length=t.number("length", gt=0.0),
        taper=t.number("taper", 0.1, ge=0.0, why="ramp length at each end [m]"),
        rails=tuple(rails))
    t.done()
    if 2.0 * c.taper > c.length:
        raise t.error("taper", f"two tapers ({2 * c.taper:g} m) exceed the section length {c.length:g} m")
    return c


def _out_of_round(t: Table, n_wheelsets: int) -> OutOfRound:
    ws = t.raw("wheelsets", list(range(1, n_wheelsets + 1)))
    if (not isinstance(ws, list) or not ws
            or not all(isinstance(i, int) and not isinstance(i, bool) and 1 <= i <= n_wheelsets for i in ws)):
        raise t.error("wheelsets", f"must be a list of wheelset numbers 1..{n_wheelsets}, got {ws!r}")
    o = OutOfRound(wheelsets=tuple(i - 1 for i in ws), order=t.integer("order", ge=1, le=100),
                   amplitude=t.number("amplitude", ge=0.0, lt=0.005, why="radius deviation [m]"),
                   phase=t.number("phase", 0.0))
    t.done()
    return o


def _patch_fields(top: Table, contact: ContactOptions) -> tuple:
    """[temperature] and [subsurface] (``railti wheelset``'s keys: the bodies' thermal
    constants; depths = [...] or z_max and nz, k): the surface temperature and the subsurface
    maxima of every recorded patch (:mod:`railti.model.run.patches`), each None without its
    table; they need the per-element fields: [contact] tangential = "fastsim" (the exact
    wheelsets have TANG's)."""
    from railti.io.contact_case import read_subsurface, read_temperature

    out = []
    for name, key, read in (("temperature", "bulk", read_temperature),
                            ("subsurface", "depths", lambda t: read_subsurface(t, points=False))):
        if not top.has(name):
            out.append(None)
            continue
        t = top.table(name)
        if contact.tangential != "fastsim":
            raise t.error(next(iter(t.data), key),
                          f"the recorded patches' {name} needs the tractions and power of every element: "
                          f"[contact] tangential = \"fastsim\" (with or without exact_wheelsets; the "
                          f"scenario has tangential = {contact.tangential!r})")
        out.append(read(t))
    return tuple(out)


def parse_scenario(data: dict, source: str = "<scenario>", base: Path = Path("."),
                   text: str = "") -> Scenario:
    from railti.io.vehicle_file import load_vehicle
    from railti.io.profile_files import load_profile
    from railti.model.run.start import INITIAL_STATES
    from railti.io.track_file import track_from_table
    from railti.model.vehicle.layout import MAX_SPEED

    top = Table(data, "", source)
    head = top.table("scenario")
    name = head.string("name", "railti run")
    head.done()

    vt = top.table("vehicle", required=True)
    vfile = vt.string("file", None)
    if vfile is not None and not Path(vfile).is_absolute():
        vfile = str(base / vfile)
    speed = vt.number("speed", gt=0.0, le=MAX_SPEED, why="running speed [m/s]")
    vt.done()
    layout = load_vehicle(vfile)

    track = track_from_table(top.table("track", required=True), base)

    wheel, rail, inclination = read_profiles(top.table("profiles"))
    wheel_profile = load_profile(wheel, "wheel", base)
    rail_profile = load_profile(rail, "rail", base, inclination)
    ws = top.table("wheelset")
    fbd = read_geometry(ws, "flange_back_distance")
    fbp = read_geometry(ws, "flange_back_position")
    gauge_height = read_geometry(ws, "gauge_height")
    ws.done()

    contact = _contact(top.table("contact"), layout.n_wheelsets)
    corrugation_tables = top.tables("rail_corrugation")
    corrugation = tuple(_corrugation(t) for t in corrugation_tables)
    oor_tables = top.tables("wheel_out_of_round")
    oor = tuple(_out_of_round(t, layout.n_wheelsets) for t in oor_tables)

    rt = top.table("run", required=True)
    dt = rt.number("time_step", ge=MIN_TIME_STEP, le=0.01, why="time step [s]")
    if rt.has("distance") == rt.has("duration"):
        raise rt.error("distance", "give exactly one of distance [m] and duration [s]")
    distance = rt.number("distance", None, gt=0.0)
    duration = rt.number("duration", None, gt=0.0)
    distance = distance if distance is not None else duration * speed
    half_length = layout.bogie_semi_spacing + layout.wheelset_semi_spacing
    window = track.flexible.window if track.flexible.enabled else 0.0
    margin = half_length + 0.5 * window + 1.0
    start = rt.number("start", margin, ge=0.0)
    run = RunOptions(time_step=dt, distance=distance, start=start,
                     initial_lateral=rt.number("initial_lateral", 0.0, gt=-0.01, lt=0.01),
                     check_step=rt.boolean("check_step", True),
                     initial_state=rt.string("initial_state", "steady", choices=INITIAL_STATES),
                     settling_distance=rt.number("settling_distance", 10.0, ge=0.0, le=1.0e5,
                                                 why="distance [m] after which the maxima are taken"))
    rt.done()
    if not abs(run.initial_lateral) < contact.lateral_range:
        raise InputError(f"{source}: [run] initial_lateral = {run.initial_lateral:g} m lies outside "
                         f"the contact-geometry table, [contact] lateral_range = "
                         f"{contact.lateral_range:g} m: it must be smaller in magnitude (or "
                         "lateral_range larger, up to 0.015 m)")
    if start < half_length:
        raise InputError(f"{source}: [run] start: the rear wheelset would lie before the track start "
                         f"(start must be >= {half_length:g} m)")
    if start + distance + half_length > track.geometry.length:
        raise InputError(f"{source}: [run] the vehicle would run off the end of the track layout "
                         f"(start {start:g} + distance {distance:g} + half vehicle {half_length:g} m "
                         f"> layout length {track.geometry.length:g} m)")

    ot = top.table("output")
    output = OutputOptions(every=ot.integer("every", 1, ge=1), patch_every=ot.integer("patch_every", 100, ge=1),
                           patch_grid=_grid(ot, "patch_grid", (24, 24)))
    ot.done()
    wear = read_run_wear(top, base)
    if wear is not None and contact.tangential != "fastsim":
        raise top.table("wear").error("law", "the run's wear needs the slip of every element: "
                                      f"[contact] tangential = \"fastsim\" (with or without "
                                      f"exact_wheelsets; the scenario has tangential = "
                                      f"{contact.tangential!r})")
    if wear is not None and type(contact.friction).__name__ == "FrictionAcrossProfile":
        raise top.table("contact").error("mu_profile", "with [wear]: the wear recorder's FASTSIM takes one "
                                         "μ per patch, not μ per strip; not supported")
    temperature, subsurface = _patch_fields(top, contact)
    top.done()
    extent = _Extent(speed, dt, distance, start - half_length, start + distance + half_length)
    _check_extent(extent, rt, ot, output, top.table("track"), track)
    _check_surfaces(extent, corrugation_tables, corrugation, oor_tables, oor, track.geometry.length,
                    layout.rolling_radius)
    return Scenario(name=name, vehicle_layout=layout, speed=speed, track=track, wheel=wheel, rail=rail,
                    rail_inclination=inclination, wheel_profile=wheel_profile, rail_profile=rail_profile, flange_back_distance=fbd, flange_back_position=fbp,
                    gauge_height=gauge_height, contact=contact, corrugation=corrugation, out_of_round=oor,
                    run=run, output=output, base=base, source=source, text=text, wear=wear,
                    temperature=temperature, subsurface=subsurface)


@dataclass(frozen=True)
class _Extent:
    """What a run covers: speed [m/s], time step [s], distance [m] and the track distances
    [m] its wheels run over (the rear wheelset's first to the front wheelset's last)."""

    speed: float
    dt: float
    distance: float
    first: float
    last: float

    @property
    def steps(self) -> int:
        return max(int(round(self.distance / self.speed / self.dt)), 1)

    @property
    def nyquist(self) -> float:
        """Hz: the highest frequency the time step samples, 1 / (2 Δt)."""
        return 0.5 / self.dt


def _check_extent(e: _Extent, rt: Table, ot: Table, output: OutputOptions, track_t: Table,
                  track) -> None:
    """The run's size and what it runs through, before any work (InputError naming the key):
    at most MAX_STEPS steps; the output interval within the run (a longer one writes only
    step 0); every circle within MAX_UNBALANCED lateral acceleration at the speed; an irregularity
    file covering the wheels' distances (outside it the irregularities are zero); a
    synthesised spectrum's shortest wavelength above the time step's Nyquist limit."""
    from railti.model.track.geometry import MAX_UNBALANCED, unbalanced_acceleration

    if e.steps > MAX_STEPS:
        raise rt.error("time_step", f"{e.distance:g} m at {e.speed:g} m/s in steps of {e.dt:g} s are "
                                    f"{e.steps:.3g} steps; at most {MAX_STEPS:.0e} (days of wall time): "
                                    "a shorter run or a longer time step")
    if output.every > e.steps:
        raise ot.error("every", f"{output.every} is longer than the run ({e.steps} steps): only step 0 "
                                "would be written")
    geometry = track.geometry
    for k, element in enumerate(geometry.layout):
        if element.kind != "circle":
            continue
        a = unbalanced_acceleration(e.speed, element.curvature, element.cant, geometry.cant_base)
        if abs(a) > MAX_UNBALANCED:
            raise track_t.error(f"layout[{k}]", f"circle R = {1.0 / element.curvature:g} m, cant "
                                f"{element.cant:g} m at {e.speed:g} m/s: unbalanced lateral acceleration "
                                f"v²/R - g·cant/cant_base = {a:.3g} m/s², beyond ±{MAX_UNBALANCED:g} "
                                "m/s² (where a vehicle overturns; service limits are 1-2 m/s²)")
    irr_t = track_t.table("irregularities")
    for channel, signal in track.irregularities.signals.items():
        d = getattr(signal, "distance", None)
        if d is not None and (d[0] > e.first or d[-1] < e.last):
            raise irr_t.error("file", f"the {channel} samples cover {d[0]:g} … {d[-1]:g} m, the wheels "
                                      f"run over {e.first:g} … {e.last:g} m (outside the samples the "
                                      "irregularities would be zero): extend the file or move the run")
        omega = getattr(signal, "omega", None)
        if omega is not None and e.speed * omega.max() / (2.0 * math.pi) > e.nyquist:
            shortest = 2.0 * math.pi / omega.max()
            raise irr_t.error("wavelength_min", _aliased(f"a wavelength of {shortest:g} m", shortest, e))


def _aliased(what: str, wavelength: float, e: _Extent) -> str:
    """The message of a surface wave [m] the time step samples below the Nyquist limit."""
    return (f"{what} passes at {e.speed / wavelength:.4g} Hz at {e.speed:g} m/s, above the Nyquist "
            f"frequency {e.nyquist:.4g} Hz of the time step {e.dt:g} s: the run would see it as a "
            f"false, lower frequency; give [run] time_step <= {wavelength / (2.0 * e.speed):.3g} s "
            f"(about {wavelength / (20.0 * e.speed):.2g} s resolves it)")


def _check_surfaces(e: _Extent, corrugation_tables: list[Table], corrugation, oor_tables: list[Table],
                    oor, layout_length: float, rolling_radius: float) -> None:
    """Corrugation sections within the layout, their wavelength and the out-of-round orders
    within the time step's Nyquist limit (InputError naming the key): a section beyond the
    layout, or a wave sampled below Nyquist, changes nothing or the wrong thing without a
    word. (A section within the layout that a shortened run does not reach is allowed: the
    built-in scenario shortened is the common case.)"""
    for t, c in zip(corrugation_tables, corrugation):
        if c.start + c.length > layout_length:
            raise t.error("start", f"the section {c.start:g} … {c.start + c.length:g} m lies beyond the "
                                   f"end of the track layout ({layout_length:g} m)")
        if e.speed / c.wavelength > e.nyquist:
            raise t.error("wavelength", _aliased(f"the corrugation of {c.wavelength:g} m", c.wavelength, e))
    for t, o in zip(oor_tables, oor):
        wavelength = 2.0 * math.pi * rolling_radius / o.order
        if e.speed / wavelength > e.nyquist:
            raise t.error("order", _aliased(f"order {o.order} (a wave of {wavelength:g} m round the "
                                            f"{rolling_radius:g} m wheel)", wavelength, e))
