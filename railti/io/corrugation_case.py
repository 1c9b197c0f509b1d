"""The TOML case of ``railti corrugation`` (SI units), read into a
:class:`railti.model.corrugation.campaign.CorrugationCase`.

    [campaign]
    updates = 6                    # roughness updates
    speeds = [27.0]                # m/s; a mix of speeds with ...
    weights = [1.0]                # ... their shares of the traffic (normalised)
    max_depth_increment = 2.0e-8   # m: the largest change of N_irr per update
    max_passages = 1000000         # per update at most
    tangential = "fastsim"         # FASTSIM on the Hertzian patch, or "exact" (NORM + transient TANG)
    element_size = 5.0e-4          # m: the patch's elements, the step V·dt and the map's cells
    cutoff_wavelength = 2.0e-3     # m: the low-pass of the roughness increment (0: none)
    creepage = [0.002, 0.0, 0.0]   # ξ, η [-], φ [1/m] (DESIGN.md §3: the wheel's slip over V;
                                   # the rail's force on the wheel is against it): braking
                                   # (ξ > 0: Fx < 0, against the travel) or traction (ξ < 0)
    mu = 0.3
    rail_bending_creepage = true   # the rail head's longitudinal velocity in bending adds to ξ
    contact_filter = "patch"       # the roughness the wheel's force sees: "patch" (default) the
                                   # mean over the static patch ±a weighted by the Hertz pressure
                                   # (Remington's contact filter), "none" r at the contact point.
                                   # "patch" by default: a real patch of length 2a cannot follow
                                   # roughness shorter than it, while the point contact drives the
                                   # force (and so a spurious, speed-independent growth at about
                                   # the patch length) with all of it

    tonnage_mgt = 5.0              # optional: end the campaign after this traffic [MGT, 10⁶
                                   # gross tonnes] (updates then bounds it; 100000 by default)
    axle_mass = 16310.0            # kg per axle passage (default: 2 × the wheel's masses)

    passage = "wheelset"           # or "vehicle": the whole vehicle of railti run
                                   # (railti.io.corrugation_vehicle: [vehicle], its keys)

    [curve]                        # optional: each speed's creepage, wheel load and (profiles)
                                   # patch curvatures from a steady curving state
    radius = 300.0                 # m (> 0 turns left, |R| >= 50 m)
    cant = 0.15                    # m over 1.5 m, in [0, 1.5)
    wheelset = 1                   # of the vehicle, 1 … n from the front
    rail = "low"                   # the wheel on the "low" (inner) or "high" rail
    model = "profiles"             # railti run's steady curving (S1002 / 60E1, flange contact,
                                   # [campaign] mu), or "linear": coned wheels, no flange, with
    conicity = 0.1                 # ... its conicity,
    half_gauge = 0.75              # ... half the contact-point distance [m] and
    creep_coefficient = 1.0e7      # ... Kalker's f11 = f22 [N] (railti.model.corrugation.curving)
    vehicle = "coach.toml"         # a vehicle file (default: the Manchester benchmark coach)
    # no [campaign] creepage with a [curve]: the creepage is the curve's, per speed; every
    # speed's unbalanced lateral acceleration v²/R − g·cant/1.5 m within ±4.9 m/s²

    [section]
    bays = 3                       # sleeper bays of the rail section (its length: bays · spacing)
    margin_bays = 6                # FE track on each side (with the absorbing end layers)
    elements_per_bay = 8           # rail beam elements per bay (even)
    run_in = 0.6                   # m rolled before the section
    cell_width = 1.0e-3            # m: the wear map's cells across the head ...
    band_half_width = 8.0e-3       # m: ... over ± this of the contact line
    contact_y = 0.0                # m: the contact line on the rail profile (0: its crown)
    band_margin = 2.0e-3           # m, passage = "vehicle" only: without band_half_width and
                                   # contact_y the map covers every patch of the followed wheel
                                   # in the steady state (y_rail ± b), widened by this
    taper_length = 0.1             # m: the roughness fades in/out over the section's ends
    absorbing_length = 1.44        # m of graded dashpots at each end (default: 40 % of the margin)
    absorbing_damping = 4.0e5      # N s/m per metre at the very ends

    [roughness]                    # the initial N_irr(x), laterally uniform
    source = "spectrum"            # "spectrum" | "psd" | "file" | "none"
    spectrum = "iso3095"           # or wavelengths = [m], levels = [dB re 1 µm]
    offset = 0.0                   # dB added to every level
    seed = 1
    # psd: wavenumbers = [rad/m], psd = [m²/(rad/m)]; file: file = "x_height.csv" (x [m],
    # height [m], header row), interpolated on the section from its start

    [wheel]                        # one wheel of the wheelset (both rails are loaded alike)
    unsprung_mass = 900.0          # kg (half the wheelset)
    sprung_mass = 7255.0           # kg (its share of bogie and car body): Q = 80 kN
    primary_stiffness = 1.2e6      # N/m
    primary_damping = 1.0e4        # N s/m
    radius = 0.46                  # m, rolling radius
    rail_crown_radius = 0.3        # m, the rail head's transverse radius at the contact

    [track.rail] [track.pad] [track.sleeper] [track.ballast]   # optional track parameters
    [wear]                         # the wear law (railti.io.wear_table)

An unknown key or section is an InputError naming it.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from railti.errors import InputError, SolverError
from railti.io.corrugation_vehicle import PASSAGES, read_vehicle_passage, refuse_wheelset_keys, vehicle_statics
from railti.io.input_text import read_input_text
from railti.io.profile_files import uic60_contact
from railti.io.toml_table import Table
from railti.io.track_file import track_params_from_table
from railti.io.wear_table import read_wear
from railti.model.contact.friction import Friction
from railti.model.contact.tangential import theory, theory_class
from railti.model.corrugation.campaign import CorrugationCase
from railti.model.corrugation.passage import CONTACT_FILTERS, PassageContact, PassageSetup
from railti.model.corrugation.roughness import from_band_levels, from_psd
from railti.model.corrugation.spectrum import ISO3095_LIMIT, band_centres, usable_bands
from railti.model.corrugation.wheel import WheelParams
from railti.model.materials import ContactMaterial

SOURCES = ("spectrum", "psd", "file", "none")
#: the most updates a campaign runs (the bound of ``updates``; its default with a tonnage)
MAX_UPDATES = 100000
#: m rolled past the section's end
RUN_OUT = 0.05
#: the theories a campaign runs: FASTSIM on the Hertzian ellipse, or the exact transient
#: contact (NORM + TANG on a grid moving with the patch, registry name "exact")
THEORIES = ("fastsim", "exact")


def corrugation_case_from_table(top: Table, base: Path | None = None) -> CorrugationCase:
    """The campaign of a parsed case file (module docstring); ``base``: the folder relative
    file names start from."""
    c = top.table("campaign")
    sec = top.table("section")
    wheel_t = top.table("wheel")
    track_t = top.table("track")
    track_data = dict(track_t.data)
    params = track_params_from_table(track_t)
    track_t.done()
    passage = c.string("passage", "wheelset", choices=PASSAGES)
    if passage == "vehicle":
        refuse_wheelset_keys(top, c)
    elif top.has("vehicle"):
        raise top.error("vehicle", 'a [vehicle] table is the whole-vehicle passage: it needs [campaign] passage = "vehicle"')

    speeds = c.numbers("speeds", (27.0,))
    if not speeds or any(v <= 0 or v > 150 for v in speeds):
        raise c.error("speeds", f"must be a non-empty list of speeds in (0, 150] m/s, got {list(speeds)}")
    weights = c.numbers("weights", (1.0,) * len(speeds), length=len(speeds))
    if any(w < 0 for w in weights) or sum(weights) <= 0:
        raise c.error("weights", "must be >= 0 with a positive sum")
    tangential = c.string("tangential", "fastsim", choices=THEORIES)
    element_size = c.number("element_size", 5.0e-4, ge=1.0e-4, le=5.0e-3,
                            why="the patch's element and the map's cell [m]; 0.5 mm is the default")
    curve_t = top.table("curve")
    mu = c.number("mu", 0.3, gt=0.0, le=1.0)
    if curve_t.data and c.has("creepage"):
        raise c.error("creepage", "a [curve] sets each speed's creepage: give either creepage or [curve]")
    curve = _curve(curve_t, speeds, mu, base) if curve_t.data and passage == "wheelset" else None
    creepage = c.numbers("creepage", (0.002, 0.0, 0.0), length=3)
    if abs(creepage[0]) > 0.1 or abs(creepage[1]) > 0.1 or abs(creepage[2]) > 10.0:
        raise c.error("creepage", f"ξ and η must lie within ±0.1 and φ within ±10 1/m, got {list(creepage)}")
    bending = c.boolean("rail_bending_creepage", True)
    contact_filter = c.string("contact_filter", "patch", choices=CONTACT_FILTERS)
    tonnage = c.number("tonnage_mgt", None, gt=0.0, le=1000.0,
                       why="the traffic that ends the campaign [MGT, 10⁶ gross tonnes]")
    updates = c.integer("updates", 6 if tonnage is None else MAX_UPDATES, ge=1, le=MAX_UPDATES)
    bound = c.number("max_depth_increment", 2.0e-8, gt=0.0, le=1.0e-4,
                     why="the largest change of the roughness per update [m]")
    max_passages = c.integer("max_passages", 1000000, ge=1)
    cutoff = c.number("cutoff_wavelength", 4.0 * element_size, ge=0.0, le=0.01)

    bays = sec.integer("bays", 3, ge=1, le=50)
    margin = sec.integer("margin_bays", 6, ge=2, le=100)
    epb = sec.integer("elements_per_bay", 8, ge=2, le=64)
    if epb % 2:
        raise sec.error("elements_per_bay", f"must be even (a node over each sleeper), got {epb}")
    spacing = params.sleeper.spacing
    run_in = sec.number("run_in", spacing, ge=0.0, le=margin * spacing * 0.5)
    absorbing = sec.number("absorbing_length", 0.4 * margin * spacing, ge=0.0, lt=margin * spacing,
                           why="the end layers must lie in the margins")
    if run_in + absorbing > margin * spacing:
        raise sec.error("run_in", f"the run-in ({run_in:g} m) reaches into the absorbing end layer "
                                  f"({absorbing:g} m) of the {margin * spacing:g} m margin")
    damping = sec.number("absorbing_damping", 4.0e5, ge=0.0)
    cell_width = sec.number("cell_width", 1.0e-3, gt=0.0, le=0.01)
    half_width = sec.number("band_half_width", 8.0e-3, gt=0.0, le=0.03)
    contact_y = sec.number("contact_y", 0.0, ge=-0.03, le=0.03)
    taper_length = sec.number("taper_length", 0.1, ge=0.0)
    length = bays * spacing
    if 2 * taper_length >= length:
        raise sec.error("taper_length", f"the two end tapers must be shorter than the section ({length:g} m)")

    wheel = WheelParams(
        wheel_t.number("unsprung_mass", 900.0, gt=0.0, le=1.0e4),
        wheel_t.number("sprung_mass", 7255.0, ge=0.0, le=1.0e5),
        wheel_t.number("primary_stiffness", 1.2e6, gt=0.0, le=1.0e9),
        wheel_t.number("primary_damping", 1.0e4, ge=0.0, le=1.0e7))
    radius = wheel_t.number("radius", 0.46, gt=0.1, le=1.5)
    crown = wheel_t.number("rail_crown_radius", 0.3, gt=0.01, le=10.0)
    wheel_t.done()
    vehicle = statics = band = None
    material = ContactMaterial.steel()
    mass = 2.0 * (wheel.unsprung_mass + wheel.sprung_mass)
    if passage == "vehicle":
        vehicle, curve_report, mass = read_vehicle_passage(
            top, mu=mu, element_size=element_size, section_length=bays * spacing, run_in=run_in, run_out=RUN_OUT,
            spacing=spacing, elements_per_bay=epb, cell_width=cell_width, track_data=track_data, base=base,
            rail_bending=bending)
    axle_mass = c.number("axle_mass", mass, gt=1000.0, le=1.0e6,
                         why="the mass of one passage [kg] (default: 2 × the wheel's masses, one axle; the "
                             "vehicle's mass with passage = \"vehicle\")")
    target = None if tonnage is None else max(1, math.ceil(tonnage * 1.0e9 / axle_mass))

    law = read_wear(top, base)
    if law is None:
        raise top.error("wear", "a campaign needs a [wear] table (its wear law)")
    cells = int(round(length / element_size))
    x = (np.arange(cells) + 0.5) * element_size
    initial = _roughness(top.table("roughness"), x, base)
    profile = uic60_contact()
    if vehicle is not None:          # the run's steady state per speed: its wheel, patch and rail profile
        from railti.model.corrugation.vehicle_passage import band_of

        statics = vehicle_statics(vehicle, speeds, material)
        profile = statics[0].sim.wheel_track.rail
        if not sec.has("contact_y"):
            contact_y = statics[0].y_rail
        margin = sec.number("band_margin", 2.0e-3, ge=0.0, le=0.02,
                            why="the band beyond the followed wheel's patches [m] (their lateral travel)")
        if not (sec.has("band_half_width") or sec.has("contact_y")):
            band = band_of(statics, margin)
    own = {key: choices[0] for key, choices in theory_class(tangential).case_options.items()}
    method = theory(tangential, element_size=element_size if tangential == "fastsim" else None, **own)
    setup = PassageSetup(
        track_params=params, bays=bays + 2 * margin, elements_per_bay=epb,
        absorbing_length=absorbing, absorbing_damping=damping, section_start=margin * spacing,
        section_length=length, run_in=run_in, run_out=RUN_OUT, wheel=wheel,
        curvature_A=0.5 / radius, curvature_B=0.5 / crown, material=material,
        friction=Friction.of(mu), creepage=tuple(creepage), theory=method, law=law,
        element_size=element_size, contact_y=contact_y,
        head_height=params.rail.head_height if bending else 0.0, contact_filter=contact_filter, vehicle=vehicle)
    c.done()
    sec.done()
    top.done()
    if statics is not None:
        curve = None if curve_report is None else (curve_report, [_curving_of(st, v) for st, v in zip(statics, speeds)])
    return CorrugationCase(
        setup=setup, speeds=tuple(speeds), weights=tuple(weights), updates=updates,
        max_depth_increment=bound, max_passages=max_passages, cell_length=element_size,
        cell_width=cell_width, band_half_width=half_width, profile=profile,
        initial=initial, taper_length=taper_length, cutoff_wavelength=cutoff,
        bands=usable_bands(length, element_size, band_centres()),
        creepages=(tuple(st.creepage for st in statics) if statics is not None else
                   None if curve is None else tuple(state.creepage for state in curve[1])),
        contacts=(tuple(st.contact for st in statics) if statics is not None else
                  None if curve is None else tuple(curving_contact(state, setup) for state in curve[1])),
        curve=None if curve is None else curve[0], curving=() if curve is None else tuple(curve[1]),
        target_passages=target, axle_mass=axle_mass, band=band)


def _curving_of(state, speed: float):
    """The CurvingState of a vehicle passage's steady state (what a curve reports)."""
    from railti.model.corrugation.curving import CurvingState

    return CurvingState(float(speed), state.creepage, state.contact.load, state.Y, state.y, state.yaw,
                        state.a, state.b, state.N)


def curving_contact(state, setup: PassageSetup) -> PassageContact:
    """The passage's static contact of a steady curving state (:mod:`railti.model.corrugation
    .curving`): its vertical wheel load Q, and the curvatures of its dominant patch's Hertz
    ellipse (a, b under the patch's normal force N) where the model has patches; the setup's
    curvatures otherwise (the linear model)."""
    from railti.model.contact.normal.hertz import curvatures_from_axes

    if state.a is None:
        return PassageContact(state.Q, setup.curvature_A, setup.curvature_B)
    return PassageContact(state.Q, *curvatures_from_axes(state.a, state.b, state.N, setup.material))


def _curve(t: Table, speeds, mu: float, base: Path | None):
    """(the Curve of a [curve] table, its steady curving state per speed)."""
    from railti.model.corrugation.curving import MODELS, RAILS, Curve, curving_states
    from railti.model.track.geometry import MAX_UNBALANCED, unbalanced_acceleration
    from railti.model.vehicle.analysis import CANT_BASE, MIN_RADIUS

    radius = t.number("radius")
    if not (math.isfinite(radius) and abs(radius) >= MIN_RADIUS):
        raise t.error("radius", f"must be a finite curve radius of at least {MIN_RADIUS:g} m in magnitude "
                                f"(> 0 turns left), got {radius:g}")
    cant = t.number("cant", 0.0, ge=0.0, lt=CANT_BASE)
    vehicle = t.string("vehicle", None) if t.has("vehicle") else None
    if vehicle is not None and base is not None and not Path(vehicle).is_absolute():
        vehicle = str(base / vehicle)
    from railti.io.vehicle_file import load_vehicle

    layout = load_vehicle(vehicle)
    model = t.string("model", "profiles", choices=MODELS)
    wheelset = t.integer("wheelset", 1, ge=1, le=layout.n_wheelsets)
    rail = t.string("rail", "low", choices=RAILS)
    if model == "linear":
        linear = dict(conicity=t.number("conicity", 0.1, ge=0.0, le=0.5),
                      half_gauge=t.number("half_gauge", 0.75, ge=0.1, le=2.0),
                      creep=t.number("creep_coefficient", 1.0e7, ge=1.0e5, le=1.0e9,
                                     why="Kalker's f11 = f22 of the vehicle's linear contact [N]"))
    else:
        t.unused(("conicity", "half_gauge", "creep_coefficient"), 'is a setting of model = "linear" only')
        linear = {}
    curve = Curve(radius, model=model, mu=mu, cant=cant, wheelset=wheelset, rail=rail, vehicle=vehicle, **linear)
    t.done()
    for v in speeds:
        a = unbalanced_acceleration(v, 1.0 / radius, cant, CANT_BASE)
        if abs(a) > MAX_UNBALANCED:
            raise t.error("radius", f"at {v:g} m/s the unbalanced lateral acceleration v²/R − g·cant/"
                                    f"{CANT_BASE:g} m is {a:.2f} m/s², beyond ±{MAX_UNBALANCED:g} m/s²")
    try:
        return curve, curving_states(curve, speeds)
    except SolverError as exc:
        message = str(exc)
        if not message.startswith("[curve]"):
            message = f"[curve] radius {radius:g} m, cant {cant:g} m: no steady curving state ({message})"
        raise SolverError(message) from None


def _roughness(t: Table, x: np.ndarray, base: Path | None) -> np.ndarray:
    source = t.string("source", "spectrum", choices=SOURCES)
    if source == "none":
        t.done()
        return np.zeros_like(x)
    if source == "file":
        path = Path(t.string("file"))
        if base is not None and not path.is_absolute():
            path = base / path
        t.done()
        return _read_record(path, x)
    seed = t.integer("seed", 1, ge=0)
    if source == "psd":
        k = np.array(t.numbers("wavenumbers"))
        S = np.array(t.numbers("psd"))
        if k.size != S.size:
            raise t.error("psd", f"must have as many values as wavenumbers ({k.size}), got {S.size}")
        t.done()
        return from_psd(x, k, S, seed=seed)
    offset = t.number("offset", 0.0, ge=-60.0, le=60.0)
    if t.has("wavelengths") or t.has("levels"):
        t.unused(("spectrum",), "give either spectrum or wavelengths and levels")
        wavelengths = np.array(t.numbers("wavelengths"))
        levels = np.array(t.numbers("levels", length=len(wavelengths)))
        if np.any(wavelengths <= 0):
            raise t.error("wavelengths", "must be > 0 m")
    else:
        t.string("spectrum", "iso3095", choices=("iso3095",))
        wavelengths = np.array(list(ISO3095_LIMIT))
        levels = np.array(list(ISO3095_LIMIT.values()))
    t.done()
    # exact band centres of the nominal wavelengths given
    centres = 10.0 ** (-np.round(-10.0 * np.log10(wavelengths)) / 10.0)
    return from_band_levels(x, centres, levels + offset, seed=seed, length=x.size * (x[1] - x[0]))


def _read_record(path: Path, x: np.ndarray) -> np.ndarray:
    """A measured record: two columns x [m], height [m] after a header row."""
    text = read_input_text(path, "roughness file")
    rows = list(csv.reader(io.StringIO(text.replace("\t", ","))))
    try:
        data = np.array([[float(v) for v in row[:2]] for row in rows[1:] if row], dtype=float)
    except (ValueError, IndexError):
        raise InputError(f"{path}: needs a header row and two numeric columns x [m], height [m]") from None
    if data.ndim != 2 or data.shape[0] < 4 or np.any(np.diff(data[:, 0]) <= 0) or not np.all(np.isfinite(data)):
        raise InputError(f"{path}: needs >= 4 rows of increasing x [m] and finite heights [m]")
    return np.interp(x, data[:, 0] - data[0, 0], data[:, 1], left=0.0, right=0.0)
