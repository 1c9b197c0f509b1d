"""The coupled vehicle–track–contact simulation of ``railti run`` (paper §3.2, §5, §6).

Coupling scheme (staggered, first order in the coupling). Per time step [t, t + Δt]:

1. the flexible rails' displacement, velocity and acceleration are sampled at every wheel;
2. the vehicle advances by one classic RK4 step with the wheel–rail contact
   (:class:`~railti.model.wheel_rail.tabulated.TabulatedContact`) evaluated inside f at every
   stage; the rails enter each stage through Newmark's predictor u_r + τ v_r + τ² a_r / 4
   (τ the time since t), plus the design and surface irregularities at the stage's own
   positions. The first stage reuses the forces of step 3 of the previous step, which differ
   from a fresh evaluation only by the rails' Newmark correction;
3. the contact forces at t + Δt (vehicle state after the step, rails predicted at t + Δt)
   load the rails, and each track window (one per bogie) advances by one Newmark step
   (:meth:`~railti.model.track.dynamics.TrackModel.step`, loads at the end of the step)
   and then follows the vehicle (``advance_to``). Where a wheel's interface loop gain is
   high (flange contact: :mod:`railti.model.run.coupling`), the forces of those wheels are
   solved with the rails' own answer to them instead (Newton, the rails' step redone by
   linearity; ``[track.flexible] coupling = "implicit"``, the default) and the contact is
   evaluated again on the corrected rails: those forces are recorded and start the next step.

The vehicle and the contact are integrated with fourth order; the rail seen by the contact
is the predictor, not the corrected Newmark state, so the coupling is first order in Δt.
The rails' elastic velocity is left out of the creepages (their displacement enters the
geometry and the normal approach): the lateral creep damping f₂₂/V ≈ 3e5 N s/m acting on the
≈ 9 kg rail mass of one FE element would make the explicit coupling unstable unless
Δt < 2 m_e V / f₂₂ ≈ 6e-5 s. This is a deviation from the paper's fully coupled model, to
keep in mind for rail-dominated lateral dynamics. The design irregularities' rates
V dΔy/dλ are in the creepages.

Exact contact on chosen wheelsets ([contact] exact_wheelsets; :mod:`railti.model.wheel_rail.exact_wheelsets`):
NORM with the approach of the state and transient TANG from the previous step's tractions are
solved once per step, in step 3 (their forces load the rails and are the next step's first
stage); inside the RK4 stages those wheels get the table's forces plus the correction
F_exact − F_table of the last step's end, held over the step. This staggering is first order
in Δt for the exact part (the table's dependence on the state inside the step stays fourth
order). The static equilibrium and the step-size limits are those of the table.

Step-size limits, checked at the start of a run (InputError naming the limit):

* the vehicle with its contact (wheel–rail Hertz springs, creep damping of the wheelset
  spin, stiff primary springs): RK4 stability of f linearised at the initial state
  (:func:`railti.model.integrators.check_step`);
* the staggered wheel–rail coupling on a flexible track: the contact spring k_c = dN/dδ =
  3N/(2δ) at twice the static wheel load acts explicitly on the rail mass of one FE element
  m_e = ρA·L_e. For a mass on a spring whose force is computed from the predicted position
  x + Δt v + Δt² a / 4 and applied as the end load of a Newmark (average acceleration)
  step, the map is stable (spectral radius 1, no numerical damping) for ω Δt ≤ 2 =
  :data:`STAGGERED_LIMIT` (ω² = k_c/m_e, computed by :func:`staggered_limit`); a linear
  extrapolation x + Δt v, or the lagged x, would be unstable at every step size. For the
  default track (4 elements per bay) this gives Δt ≤ 1.3e-4 s (with a 10 % margin).

And during the run (:class:`~railti.model.run.coupling.Interface`): with the staggered
coupling, a wheel whose interface loop gain exceeds 1 stops the run (SolverError naming the
wheel, the gain and a step size); in any coupling, a wheel that lifts off repeatedly within a
few steps (a contact bouncing at the step rate) stops it likewise.

A wheel that lifts off carries no force and is flagged. A wheelset whose shift relative to
its rail leaves the contact table, or a state that stops being finite, stops the run with a
:class:`~railti.errors.SolverError` naming the step, the wheel and the value; everything
recorded until then stays in the outputs.

Wall time is split by stage: geometry (table look-up and creepages; with exact contact also
its contact search and gap grids), normal (Hertz; NORM), tangential (FASTSIM; TANG), vehicle (the rest of the RK4 stages), track (rail sampling, loads and
Newmark steps) and output (the observer's ``add``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from railti.errors import InputError, SolverError
from railti.model.integrators import check_step, rk4_step
from railti.model.run.patches import run_patches
from railti.model.track.irregularities import IRREGULARITY_SPACING
from railti.model.materials import ContactMaterial, Material
from railti.model.run.coupling import RAIL_OF_WHEEL, Interface
from railti.model.run.fused_stage import FusedStage, fused_rhs
from railti.model.run.evaluation import flange_angle, nadal_limit, y_over_q
from railti.model.run.observer import Observer, as_observer
from railti.model.vehicle.reference_frame import CircularPath, GeometryPath
from railti.model.wheel_rail.surfaces import Corrugation, RailSurface
from railti.model.track.dynamics import PointLoads
from railti.model.wheel_rail.tabulated import TABLE_COLUMNS, RailInputs, TabulatedContact, build_table
from railti.model.vehicle.multibody import WHEEL_SIGNS, WHEELS_LEFT_FIRST, ContactForces, WheelsetKinematics

_Y_WHEEL = TABLE_COLUMNS.index("y_wheel")
_SIDES = np.arange(2)[None, :]
DYNAMIC_LOAD_FACTOR = 2.0    # the coupling limit is checked for wheel loads up to 2× those of y0
STATIC_PASSES = 5            # rails and vehicle solved in turn at most this often at the start
STATIC_TOL = 1e-4            # ... until the wheel loads change by less than this (relative)


def staggered_limit() -> float:
    """Largest ω Δt for which the staggered coupling of a mass m on a spring k is stable:
    the spring force from Newmark's predictor of the position at the end of the step,
    x + Δt v + Δt² a / 4, applied as the end load of a Newmark average-acceleration step.
    Spectral radius of the 3×3 map of (x, v, a), edge found by bisection."""
    def radius(z: float) -> float:
        # units ω = 1, dt = z: a1 = −(x + dt v + dt² a / 4); v1 = v + dt/2 (a + a1);
        # x1 = x + dt v + dt²/4 (a + a1); rows of the map (x, v, a) -> (x1, v1, a1)
        dt = z
        M = np.zeros((3, 3))
        a1 = -np.array([1.0, dt, 0.25 * dt * dt])
        v1 = np.array([0.0, 1.0, 0.5 * dt]) + 0.5 * dt * a1
        x1 = np.array([1.0, dt, 0.25 * dt * dt]) + 0.25 * dt * dt * a1
        M[0], M[1], M[2] = x1, v1, a1
        return float(np.max(np.abs(np.linalg.eigvals(M))))

    lo, hi = 1e-3, 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if radius(mid) <= 1.0 + 1e-7:
            lo = mid
        else:
            hi = mid
    return lo


STAGGERED_LIMIT = staggered_limit()


@dataclass
class StepRecord:
    """What the observer receives after each step (wheels ordered wheelset by wheelset,
    left then right; nc = 2 · wheelsets): time [s], step, y the vehicle state, force (nc, 3)
    [N] of the rail on the wheel in the track frame, creepage (nc, 3), point (nc, 3) [m]
    (track frame of the wheelset, relative to its origin), station (nc,) [m] track distance,
    normal, a, b, p0 (nc,), in_contact (nc,), rail (nc, 2) rail displacement at the contact
    (vertical, lateral) [m]; patch_power (nc, P) [W] the frictional power of each patch slot
    of the wheel (the tangential theory's; None where the contact model gives none); distance
    [m] the car-body centre's track distance; :meth:`profile`, :meth:`suspension` and
    :meth:`patches` are computed when first asked for (they cost 20–200 µs; the patches about
    1 ms)."""

    step: int
    time: float
    y: np.ndarray
    force: np.ndarray
    creepage: np.ndarray
    point: np.ndarray
    station: np.ndarray
    normal: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p0: np.ndarray
    in_contact: np.ndarray
    rail: np.ndarray
    patch_power: np.ndarray | None = None
    distance: float = 0.0                  # track distance of the car-body centre [m]
    _profile: object = field(default=None, repr=False)
    _suspension: object = field(default=None, repr=False)
    _patches: object = field(default=None, repr=False)
    _y_over_q: object = field(default=None, repr=False)

    def y_over_q(self) -> np.ndarray:
        """(nc,) Y/Q of each wheel (:func:`~railti.model.run.evaluation.y_over_q` of ``force``),
        computed on the first call (the summary and every recorder read it)."""
        if self._y_over_q is None:
            self._y_over_q = y_over_q(self.force)
        return self._y_over_q

    def patches(self) -> list:
        """Per wheel its contact patches with their per-element fields at this step
        (:func:`railti.model.run.patches.run_patches`), computed on the first call: call it
        from the observer's ``add`` (it reads the contact model's last evaluation)."""
        if callable(self._patches):
            self._patches = self._patches()
        return self._patches

    def profile(self) -> np.ndarray:
        """(nc, 2) [m] the dominant patch's lateral position on the wheel and on the rail
        profile (profile coordinates: y towards the field side, 0 at the wheel's taping line
        and the rail's top), computed on the first call."""
        if callable(self._profile):
            self._profile = self._profile()
        return self._profile

    def suspension(self):
        """The suspension's state at this step (:meth:`Vehicle.suspension_state
        <railti.model.vehicle.multibody.Vehicle.suspension_state>`: bushing deflections (m, 3)
        [m], forces (m, 3) [N], damper elongations, tensions (d,)), computed on the first call."""
        if callable(self._suspension):
            self._suspension = self._suspension()
        return self._suspension

    def position(self) -> np.ndarray:
        """Contact positions (nc, 3) [m]: track distance, lateral, vertical (a new array)."""
        p = self.point.copy()
        p[:, 0] = self.station
        return p


@dataclass
class RunSummary:
    """Outcome of a run. Y/Q is positive when the rail pushes the wheel towards the track
    centre (flange-climbing sense)."""

    steps: int
    simulated_time: float
    distance: float
    wall_time: float
    max_y_over_q: float
    max_y_over_q_wheel: str
    nadal_limit: float
    max_pressure: float
    lift_off: bool
    lift_off_steps: int
    derailment: bool
    stages: dict = field(default_factory=dict)
    error: str | None = None
    start: str = ""          # how the state at t = 0 was found (railti.model.run.start)
    evaluation: object = None  # railti.model.run.evaluation.Evaluation (the maxima after settling)

    @property
    def wall_per_simulated_second(self) -> float:
        """Wall time per simulated second [s/s] of the time loop (set-up not included)."""
        return self.wall_time / self.simulated_time if self.simulated_time > 0 else float("inf")

    def as_dict(self) -> dict:
        return {"steps": self.steps, "simulated_time_s": self.simulated_time, "distance_m": self.distance,
                "wall_time_s": self.wall_time, "wall_time_per_simulated_second": self.wall_per_simulated_second,
                "evaluation": self.evaluation.as_dict() if self.evaluation is not None else None,
                "max_y_over_q": self.max_y_over_q, "max_y_over_q_wheel": self.max_y_over_q_wheel,
                "nadal_limit": self.nadal_limit, "max_pressure_pa": self.max_pressure,
                "lift_off": self.lift_off, "lift_off_steps": self.lift_off_steps,
                "derailment": self.derailment, "wall_time_by_stage_s": self.stages, "error": self.error,
                "start": self.start}


def _wheel_track(scenario):
    from railti.model.wheel_rail.search import Track as WheelRailTrack

    lay = scenario.vehicle_layout
    return WheelRailTrack(wheel=scenario.wheel_profile, rail=scenario.rail_profile,
                          gauge=scenario.track.geometry.nominal_gauge, gauge_height=scenario.gauge_height,
                          flange_back_distance=scenario.flange_back_distance,
                          flange_back_position=scenario.flange_back_position,
                          nominal_radius=lay.rolling_radius)


def vehicle_path(track):
    """The vehicle frames' path: exact constant curvature for a tangent or a single circle,
    otherwise the general layout (:class:`~railti.model.vehicle.reference_frame.GeometryPath`)."""
    layout = track.geometry.layout
    first = layout[0]
    if all(e.kind == "tangent" for e in layout) and not track.geometry.vertical[0].gradient:
        return CircularPath()
    if len(layout) == 1 and first.kind == "circle" and len(track.geometry.vertical) == 1 \
            and not track.geometry.vertical[0].gradient:
        return CircularPath(first.curvature, math.asin(first.cant / track.geometry.cant_base))
    return GeometryPath(track.geometry)


class RailState:
    """The rails as the contact sees them: design irregularities (static) plus the flexible
    track's displacement sampled at the start of each step and carried over the step by
    Newmark's predictor (see the module docstring). Called as the contact model's ``rails`` provider."""

    def __init__(self, track, gauge: float, tracks=None, groups=None,
                 rail_origin: float = 0.75, spacing: float = IRREGULARITY_SPACING):
        self.track = track
        self.half_gauge = 0.5 * gauge
        self.irregular = bool(track.irregularities.signals)
        if self.irregular:
            # sampled once: dy, dz of [left, right] every ``spacing`` m and their slopes
            self._spacing = spacing
            self._grid = np.arange(0.0, track.geometry.length + spacing, spacing)
            dy, dz = self._irregular(self._grid)
            self._samples = np.concatenate([dy, dz], axis=1)                 # (n, 4)
            self._slopes = np.gradient(self._samples, spacing, axis=0)
            # per interval k: (values and slopes at k, at k + 1) in one row (n − 1, 2, 8)
            both = np.concatenate([self._samples, self._slopes], axis=1)
            self._pairs = np.ascontiguousarray(np.stack([both[:-1], both[1:]], axis=1))
            self._last_u = self._grid.size - 1.000001
        self.tracks = tracks or []
        self.groups = groups
        self.rail_origin = rail_origin
        self.t0 = 0.0
        self.static = False    # True: no irregularity rates (the start: the bodies move with the rails)
        self.disp = None       # (nw, 2, 2): (vertical, lateral) of the rail top per wheel
        self.vel = None
        self.acc = None
        self.seconds = 0.0

    def lam(self, kin: WheelsetKinematics) -> np.ndarray:
        """Track distance (nw,) [m] of the wheelsets' centres."""
        return kin.station + kin.position[:, 0]

    def _irregular(self, lam: np.ndarray):
        y, z = self.track.rail_offsets(lam)           # (n, 2) [right, left]
        dy = y[:, ::-1] - np.array([self.half_gauge, -self.half_gauge])
        return dy, z[:, ::-1]                           # columns [left, right]

    def sample(self, t: float, lam: np.ndarray) -> None:
        """Sample the flexible rails at the wheelsets' distances lam (nw,) at time t."""
        if not self.tracks:
            return
        t0 = time.perf_counter()
        nw = lam.size
        out = np.zeros((3, nw, 2, 2))     # displacement, velocity, acceleration
        head_height = self.track.params.rail.head_height
        for model, (idx, rails, wheels) in zip(self.tracks, self.group_index()):
            # the group's rails are valid indices by construction: only the positions are checked
            x = model.local_positions(lam[wheels >> 1])                    # = lam[idx].repeat(2)
            top = model.rail_top_unchecked(rails, x, head_height)
            out[:, idx] = top.reshape(3, idx.size, 2, 2)
        self.t0, self.disp, self.vel, self.acc = t, out[0], out[1], out[2]
        self.seconds += time.perf_counter() - t0

    def group_index(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per track window: its wheelsets (indices (k,)), the rails under their wheels (2k,),
        left wheel first, and those wheels' indices among all 2 nw wheels (2k,); computed once
        per set of windows."""
        cached = getattr(self, "_group_index_cache", None)
        if cached is None or cached[0] is not self.groups:
            groups = np.asarray(self.groups)
            table = []
            for g in range(len(self.tracks)):
                idx = np.flatnonzero(groups == g)
                table.append((idx, np.array(RAIL_OF_WHEEL * idx.size), (2 * idx[:, None] + _SIDES).ravel()))
            cached = self._group_index_cache = (self.groups, table)
        return cached[1]

    def scale_irregularities(self, factor: float) -> None:
        """The design irregularities times ``factor`` from now on (1: as designed), for the
        start's continuation from ideal track (:mod:`railti.model.run.start`)."""
        if self.irregular:
            if not hasattr(self, "_pairs_designed"):
                self._pairs_designed = self._pairs
            self._pairs = self._pairs_designed if factor == 1.0 else self._pairs_designed * factor

    def into(self, t: float, kin: WheelsetKinematics, dy: np.ndarray, dz: np.ndarray, vy: np.ndarray,
             vz: np.ndarray) -> None:
        """:meth:`__call__` written into the arrays dy, dz, vy, vz (nw, 2) (the contact kernel's
        inputs: no RailInputs and no copies on the per-stage path); the same operations."""
        if self.irregular:
            u = (kin.station + kin.position[:, 0]) / self._spacing
            np.maximum(u, 0.0, out=u)
            np.minimum(u, self._last_u, out=u)
            k = u.astype(int)
            w = (u - k)[:, None]
            pair = self._pairs.take(k, axis=0)                        # (nw, 2, 8) at nodes k and k + 1
            values = pair[:, 0] * (1.0 - w)
            values += pair[:, 1] * w
            dy[...] = values[:, 0:2]
            dz[...] = values[:, 2:4]
            if self.static:
                vy[...] = 0.0
                vz[...] = 0.0
            else:
                np.multiply(kin.speed, values[:, 4:6], out=vy)
                np.multiply(kin.speed, values[:, 6:8], out=vz)
        else:
            for a in (dy, dz, vy, vz):
                a[...] = 0.0
        if self.disp is not None:
            tau = t - self.t0
            d = self.disp + tau * self.vel
            d += 0.25 * tau * tau * self.acc
            dz += d[..., 0]
            dy += d[..., 1]

    def __call__(self, t: float, kin: WheelsetKinematics) -> RailInputs:
        nw = kin.position.shape[0]
        zero = np.zeros((nw, 2))
        dy = dz = vy = vz = zero
        if self.irregular:
            u = np.minimum(np.maximum(self.lam(kin) / self._spacing, 0.0), self._last_u)
            k = u.astype(int)
            w = (u - k)[:, None]
            pair = self._pairs.take(k, axis=0)                        # (nw, 2, 8) at nodes k and k + 1
            values = pair[:, 0] * (1.0 - w) + pair[:, 1] * w
            dy, dz = values[:, 0:2], values[:, 2:4]
            if not self.static:
                rates = kin.speed * values[:, 4:8]
                vy, vz = rates[:, 0:2], rates[:, 2:4]
        if self.disp is not None:
            tau = t - self.t0
            d = self.disp + tau * self.vel + 0.25 * tau * tau * self.acc
            dz, dy = dz + d[..., 0], dy + d[..., 1]
        return RailInputs(dy, dz, vy, vz)


class SurfaceIrregularities:
    """Rail corrugation sections (cosine-tapered along the track) and wheel out-of-roundness,
    as the contact model's ``rail_irregularity`` and ``wheel_irregularity`` providers."""

    def __init__(self, scenario, rail_profile):
        self.sections = []
        for c in scenario.corrugation:
            surface = RailSurface(rail_profile, [Corrugation(c.wavelength, c.amplitude, c.phase)])
            sides = np.array([1.0 if "left" in c.rails else 0.0, 1.0 if "right" in c.rails else 0.0])
            self.sections.append((surface, c.start, c.length, c.taper, sides))
        self.oor = scenario.out_of_round

    def rail(self, x: np.ndarray, y_rail: np.ndarray, side: np.ndarray) -> np.ndarray:
        lam = x
        out = np.zeros_like(x)
        for surface, s0, length, taper, sides in self.sections:
            u = lam - s0
            inside = (u > 0.0) & (u < length)
            if not np.any(inside):
                continue
            w = np.ones_like(u)
            if taper > 0:
                ramp = np.minimum(u, length - u) / taper
                w = np.where(ramp < 1.0, 0.5 * (1.0 - np.cos(math.pi * np.clip(ramp, 0.0, 1.0))), 1.0)
            value = surface.irregularity(u, y_rail)[0]
            out += np.where(inside, w * value, 0.0) * sides[(side < 0).astype(int)]
        return out

    def rail_support(self) -> np.ndarray:
        """(k, 2): start [m] and length [m] of each corrugated section; :meth:`rail` is zero
        outside them (the contact model's ``rail_support``)."""
        return np.array([(s0, length) for _, s0, length, _, _ in self.sections], dtype=float).reshape(-1, 2)

    def wheel(self, alpha: np.ndarray, wheelset: np.ndarray, side: np.ndarray) -> np.ndarray:
        out = np.zeros_like(alpha)
        for o in self.oor:
            on = np.isin(wheelset, o.wheelsets)
            out += np.where(on, o.amplitude * np.cos(o.order * alpha + o.phase), 0.0)
        return out


class Simulation:
    """A scenario ready to run; see the module docstring for the scheme.

    ``scenario``: :class:`railti.io.scenario_file.Scenario`. Building it tabulates the contact
    geometry (a few seconds, cached per process) and assembles the track windows.
    """

    def __init__(self, scenario):
        t0 = time.perf_counter()
        self.scenario = scenario
        c = scenario.contact
        self.material = ContactMaterial.of(Material.from_G_nu(c.G, c.nu), Material.from_G_nu(
            c.G if c.G_rail is None else c.G_rail, c.nu if c.nu_rail is None else c.nu_rail))
        self.wheel_track = _wheel_track(scenario)
        self.table = build_table(self.wheel_track, self.material, c.lateral_range, c.table_step,
                                 c.normal, c.fit_approach)
        self.vehicle = scenario.vehicle_layout.build(speed=scenario.speed, path=vehicle_path(scenario.track),
                                                     start=scenario.run.start)
        self.nw = self.vehicle.wheelsets.size
        self.wheel_names = [f"{self.vehicle.specs[i].name}_{side}" for i in self.vehicle.wheelsets
                            for side in WHEELS_LEFT_FIRST]
        self.start = scenario.run.start
        self.dt = scenario.run.time_step
        self.tracks, self.groups = self._track_windows()
        self.rails = RailState(scenario.track, scenario.track.geometry.nominal_gauge,
                               self.tracks, self.groups, self.wheel_track.rail_origin)
        surfaces = SurfaceIrregularities(scenario, self.wheel_track.rail)
        self.contact = TabulatedContact(
            self.table, self.material, tangential=c.tangential, mu=c.friction or c.mu, fastsim_grid=c.fastsim_grid,
            time_step=self.dt, slope_reduction=c.slope_reduction,
            rails=self.rails, rail_irregularity=surfaces.rail if surfaces.sections else None,
            wheel_irregularity=surfaces.wheel if surfaces.oor else None, rail_support=surfaces.rail_support())
        if c.exact_wheelsets:
            from railti.model.wheel_rail.exact_wheelsets import ExactContact, ExactSettings

            if max(c.exact_wheelsets) >= self.nw:
                raise InputError(f"[contact] exact_wheelsets: wheelset {max(c.exact_wheelsets) + 1} does not exist "
                                 f"(the vehicle has {self.nw})")
            settings = ExactSettings(wheelsets=c.exact_wheelsets, element_size=c.exact_element_size,
                                     substeps=c.exact_substeps, mu=c.exact_friction or c.mu)
            self.contact = ExactContact(self.contact, self.wheel_track, settings, self.dt, self.wheel_names)
        # the implicit wheel–rail coupling (railti.model.run.coupling) needs the table contact's
        # end-of-step forces to be re-evaluable: not with exact contact on a wheelset
        self.implicit_coupling = scenario.track.flexible.coupling == "implicit" and not c.exact_wheelsets
        self.interface = None          # the last run's railti.model.run.coupling.Interface
        # False: the track's loads, Newmark steps and rail sampling by the reference path always
        # (TrackModel.step, RailState.sample), not by one launch (railti.model.run.track_step)
        self.fused_track = True
        self._fused_track = None
        self.fused_stages = True       # False: the RK4 stages by the general path (railti.model.run.fused_stage)
        self._flange_angle = flange_angle(scenario.wheel_profile)
        self._y_wheel = np.ascontiguousarray(self.table.patches[..., _Y_WHEEL])    # (n, 2, P) [m]
        self._build_seconds = self.setup_seconds = time.perf_counter() - t0
        self.start_log = None          # railti.model.run.start.StartLog of the last initial_state
        self.static_wheel_load = None  # (nc,) [N] Q0: on ideal level tangent track (the start's stage 1)
        self.step_limit: dict = {}

    # -- set-up -------------------------------------------------------------------------
    def _track_windows(self):
        """One moving FE window per bogie (wheelsets grouped by their parent body)."""
        track = self.scenario.track
        if not track.flexible.enabled:
            return [], None
        parents = list(self.vehicle.parents)
        keys = sorted(set(parents), key=parents.index)
        groups = [keys.index(p) for p in parents]
        design_x = self.vehicle.design[self.vehicle.wheelsets, 0]
        tracks = []
        for g in range(len(keys)):
            centre = self.start + float(np.mean(design_x[np.array(groups) == g]))
            tracks.append(track.dynamics(centre))
        half = max(np.ptp(design_x[np.array(groups) == g]) for g in range(len(keys))) / 2
        if half + track.flexible.absorbing_length + 0.6 > 0.5 * tracks[0].mesh.length:
            raise InputError(f"[track.flexible] window {track.flexible.window:g} m is too short for the "
                             f"bogie: need > {2 * (half + track.flexible.absorbing_length + 0.6):.1f} m "
                             "(wheelsets must stay clear of the absorbing ends)")
        return tracks, groups

    def fused_track_step(self):
        """The :class:`~railti.model.run.track_step.FusedTrack` of this run's windows, or None
        where the reference path takes the track's steps (``fused_track`` False, or
        :func:`~railti.model.run.track_step.unsupported`)."""
        from railti.model.run.track_step import FusedTrack, unsupported

        if not self.fused_track or unsupported(self) is not None:
            return None
        if self._fused_track is None:
            self._fused_track = FusedTrack(self)
        return self._fused_track

    def _group_centres(self, t: float) -> list[float]:
        """Track distance [m] of each window's wheelsets' mean design position at time t."""
        cached = getattr(self, "_group_offsets", None)
        if cached is None or cached[0] is not self.groups:
            x = self.vehicle.design[self.vehicle.wheelsets, 0]
            g = np.array(self.groups)
            cached = self._group_offsets = (self.groups, [float(np.mean(x[g == k])) for k in range(len(self.tracks))])
        base = self.start + self.vehicle.speed * t
        return [base + offset for offset in cached[1]]

    def _rail_load_terms(self, kin: WheelsetKinematics, forces: ContactForces):
        """(λ (nw,) [m], force on the rails (nw, 2, 3) [N], moment_x (nw, 2) [N m], loaded (nw, 2))."""
        f = -forces.force                                        # (nw, 2, 3) on the rails
        axis_y = WHEEL_SIGNS * self.wheel_track.rail_origin      # each rail's roll axis [m]
        if self.rails.disp is not None:
            axis_y = axis_y + self.rails.disp[..., 1]
        head_height = self.scenario.track.params.rail.head_height
        moment = (forces.point[..., 1] - axis_y) * f[..., 2] - head_height * f[..., 1]
        return self.rails.lam(kin), f, moment, f.any(axis=-1)

    def rail_loads(self, kin: WheelsetKinematics, forces: ContactForces) -> list[list]:
        """Loads on the rails of each track window: (rail, λ, −force, moment_x) per loaded
        wheel, the force (3,) [N] and λ, moment_x [m], [N m] as Python floats."""
        loads = [[] for _ in self.tracks]
        lam, f, moment, loaded = self._rail_load_terms(kin, forces)
        moment, loaded, lam, force = moment.tolist(), loaded.tolist(), lam.tolist(), f.tolist()
        for i in range(self.nw):
            group = loads[self.groups[i]]
            for c, rail in enumerate(WHEELS_LEFT_FIRST):
                if loaded[i][c]:
                    group.append((rail, lam[i], force[i][c], moment[i][c]))
        return loads

    def rail_point_loads(self, kin: WheelsetKinematics, forces: ContactForces) -> list[PointLoads]:
        """:meth:`rail_loads` as arrays, one :class:`~railti.model.track.dynamics.PointLoads`
        per track window (the same loads in the same order: the time loop's form)."""
        lam, f, moment, loaded = self._rail_load_terms(kin, forces)
        loaded = loaded.reshape(-1)
        f, moment, lam = f.reshape(-1, 3), moment.reshape(-1), lam.repeat(2)
        out = []
        for _, rails, wheels in self.rails.group_index():
            on = loaded[wheels]
            sel = wheels[on]
            coeff = np.empty((sel.size, 4))
            coeff[:, :3] = f[sel]
            coeff[:, 3] = moment[sel]
            out.append(PointLoads(rails[on], lam[sel], coeff))
        return out

    def initial_state(self) -> np.ndarray:
        """The vehicle's state at t = 0 as ``[run] initial_state`` says
        (:mod:`railti.model.run.start`: the steady state on the (deflected) track, or at rest
        in the track centre), then the wheelsets shifted by ``initial_lateral``
        (:meth:`~railti.model.run.start.VehicleStart.displaced`). On a flexible
        track: the state on rigid rails gives the loads, the rails take their static deflection
        under them and the vehicle its state on the deflected rails, repeated until the wheel
        loads change by less than :data:`STATIC_TOL` (of the largest) from one pass to the
        next (two or three passes; once for a start at rest). Its wall time is added to
        ``setup_seconds``, its stages are in ``start_log``."""
        from railti.model.run.start import VehicleStart

        veh = self.vehicle
        self._reset_contact()
        t_start = time.perf_counter()
        if self.tracks:                        # fresh, undeformed windows (also after a run)
            self.tracks, self.groups = self._track_windows()
            self.rails.tracks, self.rails.groups = self.tracks, self.groups
        self.rails.disp = self.rails.vel = self.rails.acc = None
        self.rails.static = True
        start = VehicleStart(self, self.scenario.run.initial_state)
        y = start.rigid()
        before = np.zeros((self.nw, 2, 2))       # the rails' deflection the state y stands on
        for _ in range(STATIC_PASSES if self.tracks else 0):
            kin = veh.wheelset_kinematics(0.0, y)
            forces = self.contact.evaluate(kin)
            loads_before = forces.normal
            loads = self.rail_loads(kin, forces)
            for model, ld in zip(self.tracks, loads):
                model.static(ld)
            self.rails.sample(0.0, self.rails.lam(kin))
            self.rails.vel[:] = 0.0
            self.rails.acc[:] = 0.0
            y = start.deflected(y, before, self.rails.disp.copy())
            before = self.rails.disp.copy()
            after = self.contact.evaluate(veh.wheelset_kinematics(0.0, y)).normal
            if start.mode == "rest" or np.max(np.abs(after - loads_before)) < STATIC_TOL * np.max(loads_before):
                break
        self.static_wheel_load = start.static_loads
        y = start.displaced(y, self.scenario.run.initial_lateral)
        self.rails.static = False
        y = start.moving_with_rails(y)
        self.start_log = start.log
        self._track_start = [(m.state.copy(), m.origin, m.time) for m in self.tracks]
        self._rails_start = (self.rails.t0, self.rails.disp, self.rails.vel, self.rails.acc)
        self.setup_seconds = self._build_seconds + (time.perf_counter() - t_start)
        return y

    def evaluation_settings(self):
        """The :class:`~railti.model.run.evaluation.EvaluationSettings` of this run: Q0 from the
        start's static equilibrium on ideal tangent track (equal shares of the weight when the
        run was given its initial state), the wheel profile's flange angle, [contact] mu,
        [run] settling_distance."""
        from railti.model.run.evaluation import EvaluationSettings

        veh = self.vehicle
        q0 = self.static_loads()
        bogies = sorted({p for p in veh.parents if p >= 0})
        susp = veh.suspension
        return EvaluationSettings(
            wheel_names=list(self.wheel_names), wheelset_names=[veh.specs[i].name for i in veh.wheelsets],
            static_wheel_load=[float(v) for v in np.ravel(q0)], mu=float(self.scenario.contact.mu),
            flange_angle=flange_angle(self.scenario.wheel_profile),
            settling_distance=float(self.scenario.run.settling_distance), car_body_row=6 * veh.car_body,
            bogie_x=[float(veh.design[b, 0] - veh.design[veh.car_body, 0]) for b in bogies],
            wheelset_rows=[6 * int(i) for i in veh.wheelsets],
            bushing_names=[e.name for e in susp.bushings], damper_names=[e.name for e in susp.dampers])

    def static_loads(self) -> np.ndarray:
        """Q0 (nc,) [N]: the wheel loads of the start's static equilibrium on ideal level
        tangent track, or equal shares of the weight before a start (or without one)."""
        if self.static_wheel_load is not None:
            return self.static_wheel_load
        veh = self.vehicle
        return np.full(2 * self.nw, veh.total_mass() * -float(veh.bodies.gravity[2]) / (2 * self.nw))

    def curvature_table(self) -> np.ndarray:
        """(2, n): track distances [m] and the layout's curvature [1/m] there, every 0.25 m
        and at every element's ends (curvature is piecewise linear in distance: linear
        interpolation in the table is exact), for the assessment's curves."""
        geometry = self.scenario.track.geometry
        ends = np.concatenate([[0.0], np.cumsum([e.length for e in geometry.layout])])
        s = np.unique(np.concatenate([np.arange(0.0, geometry.length, 0.25), ends]))
        return np.stack([s, geometry.curvature(s)])

    def evaluate(self, series: dict):
        """The assessment (:func:`railti.model.run.evaluation.evaluate`) of ``series``
        recorded in this run."""
        from railti.model.run.evaluation import evaluate

        table = self.curvature_table()
        curvature = np.interp(series["vehicle/distance"], table[0], table[1])
        return evaluate(series, self.evaluation_settings(), curvature)

    def _restore_start(self) -> None:
        """Rails back to their state after :meth:`initial_state` (a run can be repeated)."""
        for model, (x, origin, t) in zip(self.tracks, getattr(self, "_track_start", ())):
            model.state = x
            model.origin, model.time = origin, t
        if hasattr(self, "_rails_start"):
            r = self.rails
            r.t0, r.disp, r.vel, r.acc = self._rails_start

    def check_step(self, y0: np.ndarray) -> dict:
        """Both step-size limits (module docstring); InputError when dt is above either."""
        veh, dt = self.vehicle, self.dt
        f = veh.rhs(self.contact)
        scale = np.maximum(np.abs(y0), 1e-3)
        limit_vehicle = check_step(f, 0.0, y0, dt, names=veh.state_names(), scale=scale)
        limit = {"vehicle_rk4_s": limit_vehicle}
        if self.tracks:
            self.contact.evaluate(veh.wheelset_kinematics(0.0, y0))
            d = self.contact.last
            # k_c = dN/dδ = 3N/(2δ) ∝ N^(1/3), taken at twice the wheel load of y0 (dynamic loads)
            k_static = np.where(d.in_contact, 1.5 * d.normal / np.maximum(d.approach, 1e-12), 0.0)
            k_c = float(np.max(k_static)) * DYNAMIC_LOAD_FACTOR ** (1.0 / 3.0)
            rail = self.scenario.track.params.rail
            m_e = rail.mass_per_length * self.tracks[0].mesh.element_length
            omega = math.sqrt(k_c / m_e)
            limit["coupling_s"] = STAGGERED_LIMIT / omega
            if dt > 0.9 * limit["coupling_s"]:   # 10 % margin: the limit is neutral stability
                raise InputError(
                    f"time step {dt:.3g} s is above the limit of the staggered wheel–rail coupling: contact "
                    f"stiffness {k_c:.3g} N/m on the rail mass of one FE element ({m_e:.3g} kg) gives "
                    f"ω = {omega:.4g} rad/s; use time_step <= {0.9 * limit['coupling_s']:.3g} s "
                    "(or fewer elements_per_bay)")
        self.step_limit = limit
        return limit

    # -- time loop ----------------------------------------------------------------------
    def run(self, observer: Observer | Callable[[StepRecord], None] | None = None,
            progress: Callable[[int, int, float], None] | None = None,
            y0: np.ndarray | None = None, n_steps: int | None = None) -> RunSummary:
        """Run the scenario. ``observer``: an :class:`~railti.model.run.observer.Observer`
        (opened first, ``add(record)`` after every step and for step 0, closed at the end; see
        there) or a plain function of the record. ``progress(step, n_steps, wall_seconds)``
        after every step. A SolverError stops the run; the summary then carries it in ``error``
        (the observer has seen every step completed, and is closed as not completed) and in
        ``self.error``, for the caller to raise."""
        observer = as_observer(observer)
        observer.open(self)
        completed = False
        try:
            summary = self._run(observer, progress, y0, n_steps)
            completed = summary.error is None
        finally:
            observer.close(completed)
        return summary

    def _run(self, observer: Observer, progress, y0, n_steps) -> RunSummary:
        veh, dt = self.vehicle, self.dt
        n_steps = self.scenario.n_steps if n_steps is None else int(n_steps)
        self._reset_contact()
        y = self.initial_state() if y0 is None else np.array(y0, dtype=float)
        self._restore_start()
        if self.scenario.run.check_step:
            self.check_step(y)
        contact, rails = self.contact, self.rails
        contact.times = type(contact.times)()
        rails.seconds = 0.0
        # the RK4 stages as four bound launches each where the fused path takes the model (the same numbers)
        f = (self.fused_stages and fused_rhs(self)) or veh.rhs(contact)
        interface = self.interface = Interface(self, implicit=self.implicit_coupling)
        fused = self.fused_track_step()
        from railti.model.run.collector import EvaluationCollector

        stats = _Stats(self.wheel_names, nadal_limit(self.scenario.contact.mu, self._flange_angle))
        collector = EvaluationCollector(self, n_steps)
        stats.collector = collector
        wall0 = time.perf_counter()
        t_vehicle = t_track = t_output = 0.0
        t = 0.0
        kin = veh.wheelset_kinematics(t, y)
        rails.sample(t, rails.lam(kin))
        forces = self._end_of_step(kin, 0)
        t_output += self._observe(observer, stats, 0, t, y, kin, forces)
        error = None
        k = 0
        try:
            self._check_table(0, t, contact)
            end_step = self._table_contact().end_step
            for k in range(1, n_steps + 1):
                end_step()          # a friction law's memory of the last step's contact
                c0 = _contact_seconds(contact)
                a = time.perf_counter()
                with np.errstate(over="ignore", invalid="ignore"):
                    # k1 from the contact forces of the end of the last step (vehicle state
                    # y, rails predicted to t): the same forces that loaded the rails
                    y = rk4_step(f, t, y, dt, veh.derivative(t, y, forces))
                t = k * dt
                if not np.all(np.isfinite(y)):
                    raise SolverError(f"step {k} (t = {t:.6g} s): the vehicle state is not finite; "
                                      "the time step is probably above the stability limit", iterations=k)
                kin, forces = self._end_of_step_at(t, y, k, f)
                b = time.perf_counter()
                t_vehicle += (b - a) - (_contact_seconds(contact) - c0)
                self._check_table(k, t, contact)
                if self.tracks:
                    s0, c1 = rails.seconds, _contact_seconds(contact)
                    sampled = fused is not None and fused.step(kin, forces)
                    if not sampled:
                        for model, loads in zip(self.tracks, self.rail_point_loads(kin, forces)):
                            model.step(dt, loads)
                    corrected = interface.after_track_step(k, t, kin, forces, fused.bound if sampled else None)
                    for model, centre in zip(self.tracks, self._group_centres(t)):
                        if model.advance_to(centre):
                            sampled = False
                    if sampled and corrected is None:
                        fused.publish(t)
                    else:
                        rails.sample(t, rails.lam(kin))
                    if corrected is not None:      # the contact on the rails of the corrected step
                        forces = corrected
                        self._check_table(k, t, contact)
                    t_track += time.perf_counter() - b - (rails.seconds - s0) - (_contact_seconds(contact) - c1)
                interface.check_bounce(k, t, contact.last.in_contact)
                t_output += self._observe(observer, stats, k, t, y, kin, forces)
                if progress is not None:
                    progress(k, n_steps, time.perf_counter() - wall0)
        except SolverError as exc:
            error = exc
            k = max(k - 1, 0)      # the failed step was not recorded (step 0 always is)
        e0 = time.perf_counter()
        evaluation = self.evaluate(collector.series())
        t_evaluation = time.perf_counter() - e0
        wall = time.perf_counter() - wall0
        ct = contact.times
        stages = {"geometry": ct.geometry, "normal": ct.normal, "tangential": ct.tangential, "stages": ct.fused,
                  "vehicle": t_vehicle, "track": t_track + rails.seconds, "output": t_output,
                  "evaluation": t_evaluation}
        summary = stats.summary(k, k * dt, k * dt * veh.speed, wall, stages)
        summary.evaluation = evaluation
        if y0 is None and self.start_log is not None:
            summary.start = f"{self.scenario.run.initial_state}: {self.start_log.describe()}"
        if error is not None:
            summary.error = str(error)
            self.error = error
        return summary

    def _reset_contact(self) -> None:
        """Exact contact: no correction or traction history from an earlier run (the static
        equilibrium and the step-size check are those of the tabulated contact)."""
        reset = getattr(self.contact, "reset", None)
        if reset is not None:
            reset()
        self._table_contact().forget_friction()

    def _table_contact(self) -> TabulatedContact:
        """The tabulated contact (the exact contact model's, where there is one)."""
        return getattr(self.contact, "tabulated", self.contact)

    def _end_of_step(self, kin: WheelsetKinematics, k: int) -> ContactForces:
        """The contact forces at the end of step k (k = 0: the initial state): the exact
        contact model's once-per-step evaluation where there is one, else the table's."""
        evaluate_step = getattr(self.contact, "evaluate_step", None)
        return self.contact.evaluate(kin) if evaluate_step is None else evaluate_step(kin, k)

    def _end_of_step_at(self, t: float, y: np.ndarray, k: int, f) -> tuple[WheelsetKinematics, ContactForces]:
        """(the wheelsets' kinematics at (t, y), :meth:`_end_of_step` of them); by the fused
        stages' launches where ``f`` is theirs (railti.model.run.fused_stage: the same numbers)."""
        if isinstance(f, FusedStage):
            return f.end_of_step(t, y)
        kin = self.vehicle.wheelset_kinematics(t, y)
        return kin, self._end_of_step(kin, k)

    def _check_table(self, k: int, t: float, contact: TabulatedContact) -> None:
        d = contact.last
        if not np.all(d.inside):
            i = int(np.flatnonzero(~d.inside.ravel())[0])
            raise SolverError(f"step {k} (t = {t:.6g} s): wheel {self.wheel_names[i]} left the contact-geometry "
                              f"table (lateral shift beyond ±{self.table.lateral[-1] * 1e3:.1f} mm relative to "
                              "its rail): flange climbing or derailment; the run stops here", iterations=k)

    def _observe(self, observer, stats, k, t, y, kin, forces) -> float:
        a = time.perf_counter()
        d = self.contact.last
        nc = 2 * self.nw
        rail = np.zeros((self.nw, 2, 2))
        if self.rails.disp is not None:
            rail = self.rails.disp
        record = StepRecord(
            step=k, time=t, y=y, force=forces.force.reshape(nc, 3), creepage=forces.creepage.reshape(nc, 3),
            point=forces.point.reshape(nc, 3), station=np.repeat(self.rails.lam(kin), 2),
            normal=d.normal.reshape(nc), a=d.a.reshape(nc), b=d.b.reshape(nc), p0=d.p0.reshape(nc),
            in_contact=d.in_contact.reshape(nc), rail=rail.reshape(nc, 2),
            patch_power=None if d.patch_power is None else d.patch_power.reshape(nc, -1),
            distance=float(self.vehicle.stations(t)[self.vehicle.car_body]), _profile=lambda: self._profile_positions(d),
            _suspension=lambda: self.vehicle.suspension_state(t, y), _patches=lambda: run_patches(self))
        stats.add(record)
        stats.collector.add(record)
        observer.add(record)
        return time.perf_counter() - a


    def _profile_positions(self, d) -> np.ndarray:
        """(nc, 2) [m] the dominant patch's lateral position on the wheel profile (the
        table's y_wheel of that patch interpolated at the wheel's table argument) and on the rail
        profile (y_rail); NaN where the detail has no shift (an exact-contact wheel's)."""
        nc = 2 * self.nw
        if d.argument is None or d.patch_normal is None:
            return np.full((nc, 2), np.nan)
        lateral, y_wheel = self.table.argument, self._y_wheel
        s = np.minimum(np.maximum(d.argument, lateral[0]), lateral[-1])
        k = np.minimum(np.searchsorted(lateral, s), lateral.size - 1)
        k = np.maximum(k, 1)
        w = (s - lateral[k - 1]) / (lateral[k] - lateral[k - 1])
        p = np.argmax(d.patch_normal, axis=-1)
        side = _SIDES[:, :s.shape[1]] if s.ndim == 2 else 0
        v0, v1 = y_wheel[k - 1, side, p], y_wheel[k, side, p]
        out = np.empty((nc, 2))
        out[:, 0] = (v0 + w * (v1 - v0)).reshape(nc)
        out[:, 1] = d.y_rail.reshape(nc)
        return out


def _contact_seconds(contact: TabulatedContact) -> float:
    t = contact.times
    return t.geometry + t.normal + t.tangential + t.fused


class _Stats:
    def __init__(self, names, nadal):
        self.names = names
        self.nadal = nadal
        self.max_yq = -np.inf
        self.max_yq_wheel = ""
        self.max_p = 0.0
        self.lift_steps = 0

    def add(self, r: StepRecord) -> None:
        yq = r.y_over_q()
        i = int(np.argmax(yq))
        if yq[i] > self.max_yq:
            self.max_yq, self.max_yq_wheel = float(yq[i]), self.names[i]
        self.max_p = max(self.max_p, float(np.max(r.p0)))
        if not np.all(r.in_contact):
            self.lift_steps += 1

    def summary(self, steps, t, distance, wall, stages) -> RunSummary:
        return RunSummary(steps=steps, simulated_time=t, distance=distance, wall_time=wall,
                          max_y_over_q=self.max_yq, max_y_over_q_wheel=self.max_yq_wheel,
                          nadal_limit=self.nadal, max_pressure=self.max_p, lift_off=self.lift_steps > 0,
                          lift_off_steps=self.lift_steps, derailment=self.max_yq > self.nadal, stages=stages)
