"""A corrugation passage of the whole vehicle: ``railti run``'s Simulation over the section.

With ``[campaign] passage = "vehicle"`` one passage is the run's vehicle — the vehicle file's
car body, bogies and wheelsets with their primary and secondary suspensions
(:mod:`railti.model.vehicle`) — at the passage's speed on the run's moving-window FE track
(:mod:`railti.model.track.dynamics`: both rails on discrete pads, sleepers and ballast, with
the campaign's [track] parameters and elements per bay), with the run's contact: S1002 on
60E1 at 1:40 from the contact-geometry table, Hertz + FASTSIM on every wheel, NORM + transient
TANG on the ``exact_wheelsets`` (:mod:`railti.model.wheel_rail.exact_wheelsets`). It is
railti's own :class:`~railti.model.run.simulation.Simulation`, built from a scenario
(:func:`scenario_of`), not a second vehicle model:

* the layout: tangent track, or the circle of ``[curve]`` (radius, cant), long enough for the
  run; the section starts on a sleeper, the vehicle's front wheelset ``run_in`` before it at
  t = 0 and the run ends when its rear wheelset is ``run_out`` past it;
* the start: the run's steady state (``initial_state = "steady"``: on tangent track, or
  steady curving in the circle, on the deflected track), computed once per speed and reused
  by every passage (the roughness lies ahead of every wheel at the start);
* the roughness: the campaign's running line r(x) of the section, through the contact filter
  (``contact_filter = "patch"``: Remington's filter over the followed wheel's static patch ±a,
  as the wheelset passage's force sees it; "none": r itself), as the run's rail irregularity
  N_irr of both rails (laterally uniform; the campaign's one rail stands for both, as in the
  wheelset passage) — the table's wheels see it at their contact points, the exact wheelsets'
  NORM under their patches;
* the wear: the run's wear recorder (:class:`railti.model.run.wear.WearRecorder`, every step,
  its rail maps in cells of the campaign's element size along and cell width across)
  deposits the wear of every wheel on each rail, and the followed rail's map (``rail``) is
  collected onto the campaign's map over the section, volume by volume (:func:`collect`).
  The map's band covers every patch of the followed wheel in the steady state (S1002 on 60E1
  at 1:40, centred: the dominant tread patch at y ≈ −7.5 mm, 2b ≈ 18 mm, and a second one
  towards the gauge corner at ≈ −19 mm, where the spin wears most — two thirds of the rail's
  wear on tangent track), widened by ``band_margin`` for the patches' lateral travel
  (:func:`band_of`); the running line (the roughness the wheels see) stays under the
  dominant patch, contact_y.

What varies over the passage: whatever the run computes per step — every wheel's creepages
(ξ, η, φ) from its wheelset's motion (lateral, yaw and spin: curving, hunting, the response
to the roughness), its normal force, patch and contact point — and, as in the wheelset
passage, the rail head's longitudinal velocity in bending in ξ (``rail_bending_creepage``,
default on: :mod:`railti.model.corrugation.rail_bending`; the run itself leaves the rails'
elastic velocity out of its creepages, :mod:`railti.model.run.simulation`). The speed is
held (the frames move at V). Braking or traction: ``braking_force`` F_b [N] at the rails (> 0
braking, < 0 a driven vehicle) puts the brake torque −F_b·r/n on each of the n wheelsets and
balances it by the vehicle's deceleration F_b/M as its d'Alembert force on every body;
``tractive_force`` F_d is a drawbar force on the car body (a hauled load) with the traction
torque F_d·r/n on each wheelset (:mod:`railti.model.corrugation.braking`: the run's vehicle is
then a :class:`~railti.model.corrugation.braking.LoadedVehicle`, whose start continues the
steady state in the force from the unloaded one: the run's start from the design position
failed at 40 kN and above).

The passage's static contact (:class:`~railti.model.corrugation.passage.PassageContact`) is
the followed wheel's — the ``wheelset`` (1: the leading one) on the followed rail — in the
steady state: its vertical load Q and the curvatures of its dominant patch's Hertz ellipse;
its force trace is the passage's ``force``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railti.errors import SolverError
from railti.model.corrugation.passage import PassageContact, PassageModel, PassageResult, patch_filter

RAILS = ("left", "right")
#: s: the default time step, 1.35 mm of travel at 27 m/s, 18 steps a period at 1.07 kHz; the
#: run's coupling limit with 8 elements per bay is ≈ 7.6e-5 s (Simulation.check_step)
DEFAULT_TIME_STEP = 5.0e-5
WINDOW = 12.0          # m: each bogie's FE track window (the run's default scenario's)
_END = 1.0             # m of layout beyond the rear window at the end


@dataclass(frozen=True)
class VehicleSetup:
    """A whole-vehicle passage (SI): ``vehicle`` file (None: the Manchester coach), the run's
    ``time_step`` [s], ``exact_wheelsets`` (numbered 1 … from the front), the followed
    ``rail`` ("left" | "right") and ``wheelset`` (1 …: whose static contact and force trace
    the passage reports), ``tractive_force`` [N] on the car body, ``braking_force`` [N] at the
    rails (< 0: traction), ``rail_bending`` the rails' bending creepage in the creepages, ``track`` the TOML text of
    the campaign's [track] tables, ``elements_per_bay``, ``mu``, ``fastsim_grid``; the curve
    (``radius`` [m], None: tangent; ``cant`` [m]); the section (``section_length``,
    ``run_in``, ``run_out`` [m]), the sleeper ``spacing`` [m], the ``element_size`` [m] (the
    wear maps' cells along, the exact wheelsets' grids) and ``cell_width`` [m] across."""

    vehicle: str | None
    time_step: float
    exact_wheelsets: tuple[int, ...]
    rail: str
    wheelset: int
    tractive_force: float
    track: str
    elements_per_bay: int
    mu: float
    section_length: float
    run_in: float
    run_out: float
    spacing: float
    element_size: float
    cell_width: float
    braking_force: float = 0.0
    rail_bending: bool = True
    radius: float | None = None
    cant: float = 0.0
    window: float = WINDOW
    fastsim_grid: tuple[int, int] = (20, 20)


def scenario_of(vs: VehicleSetup, speed: float):
    """(the ``railti run`` Scenario of ``vs`` at ``speed`` [m/s], the section's start on the
    track [m]): the module docstring's layout, start and contact."""
    import tomllib

    from railti.io.scenario_file import parse_scenario
    from railti.io.toml_write import dumps_toml
    from railti.io.vehicle_file import load_vehicle

    layout = load_vehicle(vs.vehicle)
    half = layout.bogie_semi_spacing + layout.wheelset_semi_spacing
    margin = half + 0.5 * vs.window + 1.0                    # the run's default start
    start_section = math.ceil((margin + half + vs.run_in) / vs.spacing) * vs.spacing
    start = start_section - vs.run_in - half
    distance = vs.run_in + vs.section_length + vs.run_out + 2.0 * half
    length = start + distance + half + 0.5 * vs.window + _END
    element = ({"type": "tangent", "length": length} if vs.radius is None else
               {"type": "circle", "radius": vs.radius, "cant": vs.cant, "length": length})
    track = tomllib.loads(vs.track).get("track", {})
    contact = {"mu": vs.mu, "fastsim_grid": list(vs.fastsim_grid)}
    if vs.exact_wheelsets:
        contact.update(exact_wheelsets=list(vs.exact_wheelsets), exact_element_size=vs.element_size)
    data = {"scenario": {"name": "railti corrugation: a vehicle passage"},
            "vehicle": {"speed": float(speed), **({} if vs.vehicle is None else {"file": vs.vehicle})},
            "track": {**track, "layout": [element],
                      "flexible": {"enabled": True, "window": vs.window, "elements_per_bay": vs.elements_per_bay}},
            "contact": contact,
            "run": {"distance": distance, "time_step": vs.time_step, "start": start, "initial_state": "steady"}}
    scenario = parse_scenario(data, "[campaign] passage = \"vehicle\"", text=dumps_toml(data))
    return scenario, start_section


def simulation_of(vs: VehicleSetup, scenario):
    """The run's Simulation of ``scenario`` (:func:`scenario_of`); its vehicle a
    :class:`~railti.model.corrugation.braking.LoadedVehicle` under ``vs``'s braking and
    drawbar forces, its wheelset kinematics with the rails' bending creepage
    (:class:`~railti.model.corrugation.rail_bending.RailBending`) unless ``vs.rail_bending``
    is False."""
    from railti.model.corrugation.braking import LoadedVehicle
    from railti.model.corrugation.rail_bending import RailBending
    from railti.model.run.simulation import Simulation, vehicle_path

    sim = Simulation(scenario)
    vehicle = scenario.vehicle_layout.build(speed=scenario.speed, path=vehicle_path(scenario.track),
                                            start=scenario.run.start, vehicle_type=LoadedVehicle)
    vehicle.load(vs.braking_force, vs.tractive_force)
    vehicle.start_contact = sim.contact
    if vs.rail_bending:
        vehicle.rail_bending = RailBending(sim, scenario.track.params.rail.head_height)
    sim.vehicle = vehicle
    return sim


class SectionRoughness:
    """The run's rail irregularity provider of the section: N_irr(x) [m] = the line given on
    the section's cell centres ``cells`` (nx,) [m, local], zero outside, on both rails
    (``rail_irregularity(x, y_rail, side)`` of :class:`~railti.model.wheel_rail.tabulated
    .TabulatedContact`, x the track distance [m]); ``start`` [m] the section's start."""

    def __init__(self, start: float, length: float, cells: np.ndarray):
        self.start, self.length = float(start), float(length)
        self.cells = np.asarray(cells, float)
        self.line = np.zeros_like(self.cells)

    def __call__(self, x, y_rail, side) -> np.ndarray:
        return np.interp(np.asarray(x) - self.start, self.cells, self.line, left=0.0, right=0.0)

    @property
    def support(self) -> np.ndarray:
        """(1, 2): start and length [m] of the track outside which the provider is zero."""
        return np.array([[self.start, self.length]])


@dataclass
class VehicleState:
    """A speed's Simulation ready to run: ``sim``, its steady state ``y0``, the section's
    ``start`` [m] on the track, the ``roughness`` provider, the followed wheel's index
    ``wheel`` among the run's wheels, its static ``contact`` and its steady ``creepage``
    (ξ, η, φ), lateral force ``Y`` [N], wheelset offset ``y`` [m] and ``yaw`` [rad], Hertz
    semi-axes ``a``, ``b`` [m], patch normal force ``N`` [N] and position ``y_rail`` [m] on the
    rail profile; ``extents`` ((y₀, y₁), …) [m] of each of the followed wheel's patches in
    contact across the rail profile (y_rail ∓ b: where their wear lands)."""

    sim: object
    y0: np.ndarray
    start: float
    roughness: SectionRoughness
    wheel: int
    contact: PassageContact
    creepage: tuple[float, float, float]
    Y: float
    y: float
    yaw: float
    a: float
    b: float
    N: float
    y_rail: float
    extents: tuple = ()


_STATES: dict = {}      # (VehicleSetup, speed) → VehicleState; the last few kept
_KEEP = 4


def vehicle_state(vs: VehicleSetup, speed: float, material) -> VehicleState:
    """The :class:`VehicleState` of ``vs`` at ``speed`` [m/s] (built once per process: the
    contact table, the track windows and the steady start take tens of seconds);
    ``material`` the campaign's, for the patch's curvatures. SolverError when the run has no
    steady state."""
    from railti.model.contact.normal.hertz import curvatures_from_axes

    key = (vs, float(speed))
    if key in _STATES:
        return _STATES[key]
    scenario, start = scenario_of(vs, speed)
    sim = simulation_of(vs, scenario)
    cells = (np.arange(int(round(vs.section_length / vs.element_size))) + 0.5) * vs.element_size
    rough = SectionRoughness(start, vs.section_length, cells)
    table = getattr(sim.contact, "tabulated", sim.contact)        # ExactContact wraps the table's
    table.rail_irregularity, table.rail_support = rough, [(rough.start, rough.length)]
    try:
        y0 = sim.initial_state()
    except SolverError as exc:
        raise SolverError(f"[campaign] passage = \"vehicle\" at {speed:g} m/s: {exc}") from None
    forces = sim.contact.evaluate(sim.vehicle.wheelset_kinematics(0.0, y0))
    d = sim.contact.last
    k, side = vs.wheelset - 1, RAILS.index(vs.rail)
    dominant = int(np.argmax(d.patch_normal[k, side]))
    Q, N = float(forces.force[k, side, 2]), float(d.patch_normal[k, side, dominant])
    a, b = float(d.a[k, side]), float(d.b[k, side])
    if not (Q > 0.0 and N > 0.0):
        raise SolverError(f"[campaign] passage = \"vehicle\" at {speed:g} m/s: the {vs.rail} wheel of wheelset "
                          f"{vs.wheelset} carries no load in the steady state")
    g = table.patch_geometry()
    on = g["in_contact"][k, side]
    extents = tuple((float(y - h), float(y + h)) for y, h in zip(g["y_rail"][k, side][on], g["b"][k, side][on]))
    q, _, _ = sim.vehicle.split(y0)
    body = sim.vehicle.wheelsets[k]
    state = VehicleState(sim, y0, start, rough, 2 * k + side,
                         PassageContact(Q, *curvatures_from_axes(a, b, N, material)),
                         tuple(float(c) for c in d.patch_creepage[k, side, dominant]),
                         float(forces.force[k, side, 1]), float(q[body, 1]), float(q[body, 5]), a, b, N,
                         float(d.y_rail[k, side]), extents)
    while len(_STATES) >= _KEEP:
        _STATES.pop(next(iter(_STATES)))
    _STATES[key] = state
    return state


class _Trace:
    """An observer of the run: the followed wheel's contact position (track distance) [m],
    normal force [N] and creepage (ξ, η, φ) after every step."""

    def __init__(self, wheel: int):
        self.wheel = wheel
        self.x: list[float] = []
        self.force: list[float] = []
        self.creepage: list[np.ndarray] = []

    def open(self, sim) -> None:
        self.x.clear()
        self.force.clear()
        self.creepage.clear()

    def add(self, record) -> None:
        self.x.append(float(record.station[self.wheel]))
        self.force.append(float(record.normal[self.wheel]))
        self.creepage.append(record.creepage[self.wheel].copy())

    def close(self, completed: bool) -> None:
        pass


def band_of(states, margin: float) -> tuple[float, float]:
    """(y₀, y₁) [m] across the rail profile covering the patches' ``extents`` of every
    :class:`VehicleState` in ``states``, widened by ``margin`` [m] on both sides."""
    lo = min(y0 for st in states for y0, _ in st.extents)
    hi = max(y1 for st in states for _, y1 in st.extents)
    return lo - margin, hi + margin


def _cumulative_at(values: np.ndarray, x0: float, dx: float, edges: np.ndarray) -> np.ndarray:
    """The running sum along axis 0 of the cells' contents ``values`` (n, m) (cell k covers
    [x0 + k dx, x0 + (k + 1) dx], its content spread evenly) at the positions ``edges`` (M,):
    (M, m); 0 before the first cell, the total after the last."""
    C = np.concatenate([np.zeros((1,) + values.shape[1:]), np.cumsum(values, axis=0)])
    u = np.clip((np.asarray(edges, float) - x0) / dx, 0.0, values.shape[0])
    k = np.minimum(u.astype(np.intp), values.shape[0] - 1)
    w = (u - k)[:, None]
    return C[k] + (C[k + 1] - C[k]) * w


def collect(source, target, offset: float) -> float:
    """Add the worn volume of the rail map ``source`` (a :class:`~railti.model.wear.maps
    .RailWearMap`, x along the track) to the rail map ``target`` (x local: track distance −
    ``offset`` [m]) cell by cell: the volume of each target cell is what the source's cells
    hold within it, each source cell's volume spread evenly over it (conservative: the target
    holds the source's volume within its extent). The y coordinates are the same profile
    coordinate. Returns the volume added [m³]."""
    volume = source.depth * source.cell_area[None, :]
    nx, ny = target.depth.shape
    x_edges = offset + target.u0 + target.du * np.arange(nx + 1)
    along = np.diff(_cumulative_at(volume, source.u0, source.du, x_edges), axis=0)       # (nx, ny_src)
    y_edges = target.y0 + target.dy * np.arange(ny + 1)
    across = np.diff(_cumulative_at(along.T, source.y0, source.dy, y_edges), axis=0).T   # (nx, ny)
    target.depth += across / target.cell_area[None, :]
    return float(across.sum())


class VehiclePassageModel(PassageModel):
    """:class:`~railti.model.corrugation.passage.PassageModel`'s interface for the whole
    vehicle (module docstring): ``setup.vehicle`` a :class:`VehicleSetup`."""

    def state(self, speed: float) -> VehicleState:
        return vehicle_state(self.setup.vehicle, speed, self.setup.material)

    def run(self, speed: float, roughness: np.ndarray, wear_map, creepage=None,
            contact: PassageContact | None = None) -> PassageResult:
        """One vehicle passage at ``speed`` [m/s] over ``roughness`` (nx,) [m] on the map's cell
        centres (zero outside the section); the followed rail's wear is added to ``wear_map``
        (x local to the section). ``creepage`` and ``contact`` are the run's own here (its
        dynamics and steady state): given ones are ignored."""
        from railti.io.wear_table import RunWear
        from railti.model.run.observer import Observers
        from railti.model.run.patches import run_patches
        from railti.model.run.wear import WearRecorder

        s, vs = self.setup, self.setup.vehicle
        state = self.state(speed)
        r = np.asarray(roughness, float)
        state.roughness.line = patch_filter(wear_map.x, r, state.a) if s.contact_filter == "patch" else r
        recorder = WearRecorder(RunWear(s.law, every=1, rail_dx=vs.element_size, rail_dy=vs.cell_width))
        trace = _Trace(state.wheel)
        summary = state.sim.run(Observers([recorder, trace]), y0=state.y0)
        if summary.error is not None:
            raise SolverError(f"[campaign] passage = \"vehicle\" at {speed:g} m/s: {summary.error}")
        side = RAILS.index(vs.rail)
        #: the run's map of the followed rail over the whole run (x the track distance)
        self.last_rail_map = recorder.rails[side] if recorder.rails else None
        deposited = collect(self.last_rail_map, wear_map, state.start) if recorder.rails else 0.0
        #: the followed wheel's patches at the run's last step (PatchFields: NORM + TANG on an
        #: exact wheelset, Hertz + FASTSIM re-solved on its grid on the table's), for --rerun
        self.last_contact = [p for p in run_patches(state.sim)[state.wheel] if p is not None] or None
        return PassageResult(wear_map.depth, np.array(trace.x) - state.start, np.array(trace.force),
                             float(recorder.worn["rail"][side]), deposited, np.array(trace.creepage))
