"""Exact contact (NORM + transient TANG) on chosen wheelsets of a ``railti run`` (paper §5.1.2, §5.2.4).

:class:`ExactContact` wraps the :class:`~railti.model.wheel_rail.tabulated.TabulatedContact` of the
run (Hertz + FASTSIM or linear creep for every wheel) and replaces its forces on the chosen
wheelsets by those of Kalker's exact theory.

Exact evaluation (once per time step, at the step end, :meth:`ExactContact.evaluate_step`),
per wheel of an exact wheelset, solved as a left-type wheel (the right wheel mirrored, as in
:mod:`railti.model.wheel_rail.forces`):

1. pose: the wheelset's lateral position and height relative to that wheel's own rail
   (design irregularities and flexible-track deflection, ``y − Δy_s``, ``z − Δz_s``, as the
   table does), its roll and its yaw (the table ignores yaw);
2. contact search and patches of :mod:`railti.model.wheel_rail.search` (``ContactSearch``, all
   wheels in one launch; ``combine``: two-point contact gives two patches, or one combined
   grid when they lie closer than ``combine_distance``);
3. undeformed distance on one potential-contact grid per patch (gap kernel, one launch for
   all patches), including the rail corrugation at the patch's track position and the wheel
   out-of-roundness at the wheel's pitch angle (the same providers the table uses). The grid
   has square elements of ``element_size``, is centred on the patch's reference point and
   keeps its shape from step to step (the influence kernels are cached per shape); it grows by
   30 % when the contact area reaches its edge;
4. NORM with the approach given by the state (vertical position prescribed, no load
   iteration), warm-started from the previous step's pressure;
5. rigid creepages at the wheel point of the reference point (relative to the rail surface
   velocity) and transient TANG (Eq. 47) over the step, warm-started from, and with the B
   influence of, the previous step's tractions (shifted onto the new grid when the patch
   moves over the profile): ``substeps`` steps of rolling distance V·Δt/substeps each. At the
   first step of a run the tractions start from the steady-state solution, then marched by
   transient steps until the forces settle, so the run starts in steady rolling. For
   dissimilar materials (K ≠ 0) each TANG solve is CONTACT's NORM ↔ TANG outer loop
   (:func:`_coupled`): NORM then sees the tractions' normal displacement, TANG the pressure's.

A wheel whose search finds no penetration carries no force and is flagged (``in_contact``
False). TANG is the registry's "exact" theory (:mod:`railti.model.contact.tangential`), each
patch's problem a :class:`~railti.model.contact.problem.ContactProblem` on NORM's solution;
its result (:class:`~railti.model.contact.problem.ContactResult`, with the per-element
fields) is ``PatchState.tangential``, and ``ContactDetail.power`` of an exact wheel is TANG's
frictional power summed over its patches (its ``patch_*`` fields stay the table's). NORM or TANG failing to converge raises :class:`~railti.errors.SolverError` naming
the step, the wheel and the residual.

Coupling (a staggered scheme, first order in Δt for the exact part). Inside the RK4 stages of a
step the exact wheels get the tabulated forces plus the correction ΔF = F_exact − F_table,
ΔM (about the table's contact point) from the last exact evaluation, held constant over the
step; a wheel that was lifted off in the exact evaluation, or is lifted off in the table at the
stage, carries no force. At the step end the exact forces themselves are returned: they load
the rails and are the next step's first RK4 stage. Evaluating the exact problem at every RK4
stage would cost four times as much (and TANG's transient state would have to be rewound per
stage); the held correction is what fits the real-time budget.

Accuracy of the discretisation (S1002 / UIC60, wheelset 1 of the Manchester coach at the
default scenario's static equilibrium, steady TANG, measured by benchmarks/bench_run.py):
against 0.2 mm elements, 0.5 mm gives N +0.03 %, F_x +1.4 %, F_y +1.4 % (left) / +3.1 % (right
wheel, smaller patch); 1 mm gives N +0.11 %, F_y +3.9 % / +8.9 %. Hertz (the table) lies within
2 % of NORM in N on the tread. Transient TANG converges to a steady state that
depends on the rolling distance per step dq (Kalker's backward difference in time): at
dq = 3 mm (30 m/s, 1e-4 s) F_x is 11 % and F_y 3.5 % above the 0.2 mm steady solution in partial
slip, at dq = 1 mm (``substeps = 3``) 2.5 % and 1 %, at dq = 0.5 mm 0.5 % and 0.3 %.

SI units; arrays indexed (wheelset, wheel) with wheel 0 left, 1 right, as in
:mod:`railti.model.wheel_rail.tabulated`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from railti.errors import InputError, SolverError
from railti.model.contact.friction import DEFAULT_MU, Friction, FrictionAcrossProfile, on_patch
from railti.model.contact.normal import norm
from railti.model.contact.problem import ContactProblem, ContactResult, Kinematics, Surface
from railti.model.contact.tangential import theory
from railti.model.contact.creepage import rigid_creepage
from railti.model.contact.grid import Grid
from railti.model.materials import ContactMaterial
from railti.model.wheel_rail.surfaces import profile_table, stack_profile_tables, stack_rail_irregularities
from railti.model.wheel_rail.tabulated import RailInputs, StageTimes, TabulatedContact
from railti.model.vehicle.multibody import ContactForces, WheelsetKinematics
from railti.model.wheel_rail.search import (ContactSearch, Patch, Pose, Track, slice_points, combine,
                                     kernel_row)
from railti.model.wheel_rail.gaps import checked_gap

MIRROR = np.array([1.0, -1.0, 1.0])          # a vector under y -> -y
MIRROR_AXIAL = np.array([-1.0, 1.0, -1.0])   # a moment (pseudo-vector) under y -> -y
_WHEEL_TABLE = 8192                          # samples of R_irr over one revolution
_MATCH_DISTANCE = 3e-3                       # m: a patch continues one of the last step within this
_GROW = 1.3                                  # grid growth when the contact reaches its edge
_SETTLE_STEPS = 40                           # transient steps at most to settle the first step
_SETTLE_TOL = 1e-3                           # relative force change that ends the settling
# solver tolerances of a time-stepping run (the solvers' defaults, 1e-10 and 1e-8, are for
# single cases): changing them to these moved the forces of wheelset 1 over 80 steps of the
# default scenario by < 0.07 N (of 70 kN normal, ~1 kN creep forces; 1e-7 / 1e-5: < 0.01 N)
# and cut the time of NORM + TANG by 40 % (1e-7 / 1e-5: 30 %)
_NORM_TOL = 1e-6      # relative change of the pressure
_TANG_TOL = 1e-4      # slip in adhesion relative to the largest slip
_TANG = theory("exact", tol=_TANG_TOL)      # TANG, the registry's "exact" theory


#: the element sizes [m] and TANG substeps per time step a run accepts: checked by
#: :class:`ExactSettings` and, under their key names, by the scenario reader
#: (:mod:`railti.io.scenario_file`, ``exact_element_size``, ``exact_substeps``)
ELEMENT_SIZE_LIMITS = (1e-4, 2e-3)
SUBSTEPS_LIMITS = (1, 20)


@dataclass(frozen=True)
class ExactSettings:
    """wheelsets: 0-based indices of the exact wheelsets; element_size [m] of the NORM/TANG
    grids (within ELEMENT_SIZE_LIMITS); substeps: TANG steps per time step (within
    SUBSTEPS_LIMITS); mu: friction coefficient or a
    :class:`~railti.model.contact.friction.FrictionLaw` (a slip-velocity law: TANG's outer
    loop, its memory carried from step to step); combine_distance [m] (CONTACT's D_COMB, as in
    :class:`~railti.model.wheel_rail.forces.ContactSettings`)."""

    wheelsets: tuple[int, ...]
    element_size: float = 5e-4
    substeps: int = 1
    mu: "float | Friction" = DEFAULT_MU
    combine_distance: float = 4e-3

    def __post_init__(self):
        if not self.wheelsets:
            raise InputError("exact contact: give at least one wheelset")
        lo, hi = ELEMENT_SIZE_LIMITS
        if not (math.isfinite(self.element_size) and lo <= self.element_size <= hi):
            raise InputError(f"exact contact: element_size must lie in [{lo:g}, {hi:g}] m, got {self.element_size!r}")
        lo, hi = SUBSTEPS_LIMITS
        if not (isinstance(self.substeps, int) and lo <= self.substeps <= hi):
            raise InputError(f"exact contact: substeps must be an integer in {lo}..{hi}, got {self.substeps!r}")
        Friction.of(self.mu, positive="exact contact: TANG")


@dataclass
class PatchState:
    """One exact patch after a step: its grid (coordinates relative to the reference point:
    x along the track, y the tangent coordinate), the reference point (y_rail [m] rail profile
    coordinate, x_ref [m] along the track from the wheelset centre), the rail profile
    coordinate y_r0 of the grid's y edge, cos γ, NORM's solution and TANG's result (a
    ContactResult: forces, power, the per-element fields; in the left-type contact frame),
    creepage (ξ, η, φ) over the speed V [m/s] (the run's reference
    speed, or the rolling speed at the point);
    force (3,) and moment (3,) about ``point`` (3,) in the left-type track frame of the pose;
    y_wheel [m] the wheel profile coordinate and rolling_radius [m] at the reference point
    (where a wheel wear map puts the patch)."""

    grid: Grid
    y_rail: float
    x_ref: float
    y_r0: float
    cos_gamma: float
    contact_angle: float
    normal: norm.NormalSolution | None = None
    tangential: ContactResult | None = None
    creepage: np.ndarray = field(default_factory=lambda: np.zeros(3))
    speed: float = 0.0
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    moment: np.ndarray = field(default_factory=lambda: np.zeros(3))
    point: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gap: np.ndarray | None = None
    previous: "PatchState | None" = field(default=None, repr=False)   # the last step's, for warm starts
    y_wheel: float = 0.0
    rolling_radius: float = 0.0

    @property
    def normal_force(self) -> float:
        return 0.0 if self.normal is None else self.normal.normal_force


@dataclass
class WheelExact:
    """An exact wheel after a step: its patches, force (3,) of the rail on the wheel and
    moment (3,) about ``point`` (3,) in the wheelset's track frame (relative to its origin,
    right wheel mirrored back), creepage (3,) in the table's convention, in_contact; station
    [m] the track distance of the wheelset centre and pitch [rad] its rotation angle at the
    step (a patch lies at station + x_ref along the track, at the wheel's material angle
    pitch − π/2 + x_ref/R: the table's convention)."""

    patches: list[PatchState]
    force: np.ndarray
    moment: np.ndarray
    point: np.ndarray
    creepage: np.ndarray
    in_contact: bool
    station: float = 0.0
    pitch: float = 0.0


# -- surfaces of one wheel and one rail for the gap kernel ---------------------------------------

class _RailSamples:
    """The rail of one wheel for :func:`railti.model.wheel_rail.surfaces.kernel_tables`: its profile and
    the irregularity N_irr from the run's provider at track distance λ0 + x [m]."""

    def __init__(self, profile, provider, lam0: float, side: float):
        self.profile, self.provider, self.lam0, self.side = profile, provider, lam0, side

    def table(self, x0: float, x1: float, y0: float, y1: float, step: float):
        if self.provider is None:
            return np.zeros((2, 2)), np.array([x0, 1.0, 0.0, y0, 1.0, 0.0])
        mx = max(int(math.ceil((x1 - x0) / step)) + 1, 2)
        my = max(int(math.ceil((y1 - y0) / step)) + 1, 2)
        xs, ys = np.linspace(x0, x1, mx), np.linspace(y0, y1, my)
        X, Y = np.meshgrid(xs, ys, indexing="ij")
        values = self.provider(self.lam0 + X, Y, np.full(X.shape, self.side))
        return values, np.array([x0, xs[1] - xs[0], mx, y0, ys[1] - ys[0], my])


class _WheelSamples:
    """The wheel of one wheel for the gap kernel: profile and R_irr(α) in the non-rotating
    wheelset frame, R_irr_material(α + pitch) from the run's provider (the table's convention:
    the material angle at the lowest point is pitch − π/2)."""

    def __init__(self, profile, provider, pitch: float, wheelset: int, side: float):
        self.profile, self.provider = profile, provider
        self.pitch, self.wheelset, self.side = pitch, wheelset, side

    def table(self, n: int = _WHEEL_TABLE) -> np.ndarray:
        if self.provider is None:
            return np.zeros((n, 2))
        alpha = 2.0 * math.pi * np.arange(n) / n + self.pitch
        h = 1e-6

        def f(a):
            return self.provider(a, np.full(a.shape, self.wheelset), np.full(a.shape, self.side))

        return np.stack([f(alpha), (f(alpha + h) - f(alpha - h)) / (2 * h)], axis=-1)


# -- grids --------------------------------------------------------------------------------------

def required_shape(p: Patch, d: float) -> tuple[int, int, float]:
    """Elements (nx, ny) a patch needs and the tangent coordinate s_c [m] of its centre: the
    extent of :func:`railti.model.wheel_rail.gaps.patch_grid` (x over ±1.25 √(2Rδ) + 2d, y over
    the penetrated interval widened by 30 % and 3 elements each side)."""
    half_x = 1.25 * math.sqrt(2.0 * p.rolling_radius * max(p.penetration, 1e-9)) + 2 * d
    width = p.interval[1] - p.interval[0]
    lo = (p.interval[0] - p.y_wheel) - 0.15 * width - 3 * d
    hi = (p.interval[1] - p.y_wheel) + 0.15 * width + 3 * d
    c = math.cos(p.contact_angle)
    return max(int(math.ceil(2 * half_x / d)), 4), max(int(math.ceil((hi - lo) / (c * d))), 4), 0.5 * (lo + hi) / c


def centred_grid(nx: int, ny: int, d: float, s_c: float) -> Grid:
    """nx × ny elements of d × d centred on x = 0, s = s_c (coordinates from the reference point)."""
    return Grid(-0.5 * nx * d, s_c - 0.5 * ny * d, d, d, int(nx), int(ny))


def shift_onto(values: np.ndarray, old: PatchState, grid: Grid, x_ref: float, y_r0: float,
               cos_gamma: float, order: int = 1) -> np.ndarray:
    """A field (nx, ny) of the old patch state on the new grid (same element size): element
    (i, j) of the new grid lies at (i + di, j + dj) of the old one, with di, dj from the moves
    of the grid's corner along the track and over the rail profile (bilinear, or a copy when
    they are whole numbers: the same lattice); zero outside."""
    from scipy.ndimage import map_coordinates

    d = grid.dx
    di = ((x_ref + grid.x0) - (old.x_ref + old.grid.x0)) / d
    dj = (y_r0 - old.y_r0) / (cos_gamma * d)
    ki, kj = round(di), round(dj)
    if ki == 0 and kj == 0 and abs(di) < 1e-6 and abs(dj) < 1e-6 and values.shape == grid.shape:
        return values.astype(float)                     # the same elements (a new array)
    if abs(di - ki) < 1e-6 and abs(dj - kj) < 1e-6:     # the same lattice: copy element by element
        out = np.zeros(grid.shape, dtype=float)
        src = values.astype(float)
        i0, i1 = max(0, -ki), min(grid.nx, src.shape[0] - ki)
        j0, j1 = max(0, -kj), min(grid.ny, src.shape[1] - kj)
        if i1 > i0 and j1 > j0:
            out[i0:i1, j0:j1] = src[i0 + ki:i1 + ki, j0 + kj:j1 + kj]
        return out
    I, J = np.meshgrid(np.arange(grid.nx) + di, np.arange(grid.ny) + dj, indexing="ij")
    return map_coordinates(values.astype(float), [I, J], order=order, mode="constant", cval=0.0)


def _on_edge(mask: np.ndarray) -> bool:
    return bool(mask[0].any() or mask[-1].any() or mask[:, 0].any() or mask[:, -1].any())


# -- one exact evaluation -------------------------------------------------------------------------

@dataclass
class WheelJob:
    """One wheel to solve: left-type pose and velocities (track frame of the pose: mirrored for
    the right wheel), its wheel and rail surfaces, the previous patch states, names."""

    pose: Pose
    velocity: np.ndarray
    omega: np.ndarray
    wheel: object
    rail: object
    previous: list[PatchState]
    name: str
    speed: float = 0.0       # reference speed V [m/s] of the creepages (0: the rolling speed at the point)


def solve_exact_wheels(track: Track, material: ContactMaterial, jobs: list[WheelJob],
                       settings: ExactSettings, *, mode: str, dt: float = 0.0,
                       times=(), label: str = "") -> list[list[PatchState]]:
    """Exact contact of every wheel in ``jobs`` (one gap launch for all patches).

    mode: "steady" (steady TANG), "transient" (``settings.substeps`` transient steps over dt
    [s] from each patch's previous state; a new patch starts without traction) or "settle"
    (steady, then transient steps of dt/substeps until the forces change by < 0.1 %).
    Returns per wheel its patch states (left-type frame of its pose). ``times``: StageTimes
    to add the geometry / normal / tangential seconds to; ``label`` prefixes errors.
    """
    t0 = time.perf_counter()
    d = settings.element_size
    plans = []  # (job index, patch, state)
    search = ContactSearch(track, [job.pose for job in jobs])  # all wheels in one launch
    for w, (job, candidates) in enumerate(zip(jobs, search.candidates)):
        for p in combine(track, job.pose, candidates, job.pose.vertical, settings.combine_distance):
            plans.append((w, p, _plan(p, job.previous, d)))
    _gaps(track, jobs, plans, d, label)
    t1 = time.perf_counter()
    for w, p, st in plans:
        _normal(track, jobs[w], p, st, material, d, label)
    t2 = time.perf_counter()
    for w, p, st in plans:
        if st.normal.n_contact:
            _tangential(track, jobs[w], p, st, material, settings, mode, dt, label)
    t3 = time.perf_counter()
    for tm in times:
        tm.geometry += t1 - t0
        tm.normal += t2 - t1
        tm.tangential += t3 - t2
    out: list[list[PatchState]] = [[] for _ in jobs]
    for w, _p, st in plans:
        out[w].append(st)
    return out


def _plan(p: Patch, previous: list[PatchState], d: float) -> PatchState:
    """The grid of a patch. A patch that continues one of the last step (reference points
    closer than _MATCH_DISTANCE on the rail) keeps that grid's shape and its lattice of
    elements on the rail (the grid's corner fixed along the track from the wheelset centre
    and on the rail profile), so that the last tractions map element to element; the lattice
    moves by whole elements when the patch no longer fits, and the shape grows (required + 15 %)
    when it is too small. A new patch gets the required shape + 15 %, centred on it."""
    nx_req, ny_req, s_c = required_shape(p, d)
    c = math.cos(p.contact_angle)
    x_ref = float(p.point[0])
    match = None
    if previous:
        best = min(previous, key=lambda q: abs(q.y_rail - p.y_rail))
        if abs(best.y_rail - p.y_rail) < _MATCH_DISTANCE:
            match = best
    if match is not None and match.grid.nx >= nx_req and match.grid.ny >= ny_req:
        nx, ny = match.grid.nx, match.grid.ny
    else:
        nx, ny = int(math.ceil(1.15 * nx_req)), int(math.ceil(1.15 * ny_req))
        if match is not None:
            nx, ny = max(nx, match.grid.nx), max(ny, match.grid.ny)
    ideal = centred_grid(nx, ny, d, s_c)
    x_corner, y_r0 = x_ref + ideal.x0, p.y_rail + ideal.y0 * c        # of the centred grid
    if match is not None:
        old_x, old_y = match.x_ref + match.grid.x0, match.y_r0
        kept = Grid(old_x - x_ref, (old_y - p.y_rail) / c, d, d, nx, ny)
        fits = (kept.x0 <= -0.5 * nx_req * d and kept.x0 + nx * d >= 0.5 * nx_req * d
                and kept.y0 <= s_c - 0.5 * ny_req * d and kept.y0 + ny * d >= s_c + 0.5 * ny_req * d)
        if fits:
            x_corner, y_r0 = old_x, old_y
        else:   # whole elements of the old lattice
            x_corner = old_x + round((x_corner - old_x) / d) * d
            y_r0 = old_y + round((y_r0 - old_y) / (c * d)) * c * d
    grid = Grid(x_corner - x_ref, (y_r0 - p.y_rail) / c, d, d, nx, ny)
    st = PatchState(grid=grid, y_rail=p.y_rail, x_ref=x_ref, y_r0=y_r0, cos_gamma=c,
                    contact_angle=p.contact_angle, y_wheel=p.y_wheel, rolling_radius=p.rolling_radius)
    st.previous = match
    return st


def _gaps(track: Track, jobs: list[WheelJob], plans, d: float, label: str = "") -> None:
    """Undeformed distance h (nx, ny) [m] of every planned patch in one gap-kernel launch;
    wheel and rail table w are those of job w."""
    from railti.kernels.gap import gap_patches

    if not plans:
        return
    rows, boxes = [], [[np.inf, -np.inf, np.inf, -np.inf] for _ in jobs]
    for w, p, st in plans:
        g, c = st.grid, st.cos_gamma
        x0 = st.x_ref + g.x0
        rows.append(kernel_row(track, jobs[w].pose, (x0, g.dx, st.y_r0, g.dy * c, g.nx, g.ny), w, w))
        b = boxes[w]
        boxes[w] = [min(b[0], x0), max(b[1], x0 + g.nx * g.dx), min(b[2], st.y_r0),
                    max(b[3], st.y_r0 + g.ny * g.dy * c)]
    boxes = [tuple(b) + (0.5 * d,) if np.isfinite(b[0]) else (0.0, 1.0, 0.0, 1.0, 0.5 * d) for b in boxes]
    tables = _tables(jobs, boxes)
    for (w, _p, st), (h, _normal, _partner, iters) in zip(plans, gap_patches(np.stack(rows), tables)):
        st.gap = checked_gap(h, iters, f"{label}exact contact, wheel {jobs[w].name}, gap kernel")


def _tables(jobs: list[WheelJob], boxes) -> tuple:
    """The gap kernel's tables, table k being job k's: the wheel and rail profile tables (each
    profile's built once), this step's wheel irregularity and rail irregularity over box k
    (x0, x1, y0, y1, step) [m]."""
    wheel_tab, wheel_meta = _stacked_profiles([j.wheel.profile for j in jobs])
    rail_tab, rail_meta = _stacked_profiles([j.rail.profile for j in jobs])
    rail_irr, rail_irr_meta = stack_rail_irregularities([j.rail.table(*box) for j, box in zip(jobs, boxes)])
    return (wheel_tab, wheel_meta, np.stack([j.wheel.table() for j in jobs]), rail_tab, rail_meta,
            rail_irr, rail_irr_meta)


_STACKED: dict = {}     # id of a list of profiles -> (the profiles, their stacked tables)


def _stacked_profiles(profiles: list) -> tuple[np.ndarray, np.ndarray]:
    """:func:`stack_profile_tables` of the profiles' :func:`profile_table`, kept for the
    last few lists of profiles (a run passes the same ones every step; not to be written)."""
    key = tuple(id(p) for p in profiles)
    hit = _STACKED.get(key)
    if hit is None or any(a is not b for a, b in zip(hit[0], profiles)):
        tables = stack_profile_tables([profile_table(p) for p in profiles])
        if len(_STACKED) >= 8:
            _STACKED.pop(next(iter(_STACKED)))
        hit = _STACKED[key] = (tuple(profiles), tables)
    return hit[1]


def _normal(track, job: WheelJob, p: Patch, st: PatchState, material, d: float, label: str) -> None:
    """NORM with the approach of the state (h already includes it), warm-started from the
    previous pressure; the grid grows while the contact area touches its edge."""
    for _attempt in range(4):
        initial = None
        prev = st.previous
        if prev is not None and prev.normal is not None:
            initial = shift_onto(prev.normal.pressure, prev, st.grid, st.x_ref, st.y_r0, st.cos_gamma)
            if not np.any(initial > 0):
                initial = None
        try:
            sol = norm.solve_normal(st.grid, st.gap, material, approach=0.0, initial=initial, tol=_NORM_TOL)
        except SolverError as exc:
            raise SolverError(f"{label}exact contact, wheel {job.name}: {exc}", residual=exc.residual,
                              iterations=exc.iterations) from exc
        if not _on_edge(sol.contact):
            st.normal = sol
            return
        nx, ny = int(math.ceil(_GROW * st.grid.nx)), int(math.ceil(_GROW * st.grid.ny))
        s_c = st.grid.y0 + 0.5 * st.grid.ny * d
        st.grid = centred_grid(nx, ny, d, s_c)
        st.y_r0 = st.y_rail + st.grid.y0 * st.cos_gamma
        _gaps(track, [job], [(0, p, st)], d, label)
    raise SolverError(f"{label}exact contact, wheel {job.name}: the contact area still reaches the edge of a "
                      f"{st.grid.nx} x {st.grid.ny} grid after growing it three times", residual=float("nan"))


def _tangential(track, job: WheelJob, p: Patch, st: PatchState, material, settings: ExactSettings,
                mode: str, dt: float, label: str) -> None:
    """Creepages at the wheel point of the reference point and TANG; patch force and moment."""
    point, _ = slice_points(track, job.pose, np.array([p.y_wheel]), np.array([p.theta]))
    centre = np.array([0.0, job.pose.lateral, job.pose.vertical])
    frame = p.frame
    creep, speed = rigid_creepage(point[0], centre, job.velocity, job.omega, *frame)
    if not speed > 0:
        raise InputError(f"{label}exact contact, wheel {job.name}: rolling speed {speed:g} m/s at the contact")
    # over the reference speed: the rolling distance per step V·dt is then the same every step
    # (the B influence kernels stay cached); the rigid slip per step c·V·dt is unchanged
    reference = job.speed if job.speed else float(speed)
    st.creepage, st.speed = np.asarray(creep, dtype=float) * (float(speed) / reference), reference
    normal = st.normal
    if isinstance(settings.mu, FrictionAcrossProfile):   # μ across the rail profile: this patch's rows
        settings = replace(settings, mu=on_patch(settings.mu, st.contact_angle, st.y_rail))
    try:
        if mode == "transient":
            previous = _previous_traction(st, settings.mu)
            for _ in range(settings.substeps):
                normal, res = _coupled(st, normal, material, lambda n, _w: _tang_step(
                    n, material, settings, st, dt / settings.substeps, previous), start=previous)
                previous = res.solution
        else:
            normal, res = _coupled(st, normal, material, lambda n, w: _TANG.solve(ContactProblem(
                Surface.solved(n), material, settings.mu, Kinematics(creepage=st.creepage, speed=st.speed, warm=w))))
            if mode == "settle":
                normal, res = _settle(normal, material, settings, st, res, dt / settings.substeps)
    except SolverError as exc:
        raise SolverError(f"{label}exact contact, wheel {job.name}: {exc}", residual=exc.residual,
                          iterations=exc.iterations) from exc
    st.normal = normal
    st.tangential = res
    st.point = np.asarray(p.point, dtype=float).copy()
    st.force = np.array([res.fx, res.fy, normal.normal_force]) @ frame
    st.moment = res.mz * frame[2]          # about the contact normal


def _tang_step(normal, material, settings: ExactSettings, st: PatchState, dt_sub: float, previous) -> ContactResult:
    """One transient TANG step of ``dt_sub`` [s] from the ``previous`` tractions (a TANG
    solution on the same grid, or None)."""
    return _TANG.solve(ContactProblem(Surface.solved(normal), material, settings.mu, Kinematics(
        creepage=st.creepage, speed=st.speed, problem="transient", dt=dt_sub, previous=previous)))


def _previous_traction(st: PatchState, friction=None):
    """The previous step's traction of the patch on its new grid (None for a new patch);
    with a friction law (``friction``) its μ per element too (the memory), μ_s where the
    material enters the grid."""
    prev = st.previous
    if prev is None or prev.tangential is None:
        return None
    t = prev.tangential.solution
    move = dict(old=prev, grid=st.grid, x_ref=st.x_ref, y_r0=st.y_r0, cos_gamma=st.cos_gamma)
    zero = np.zeros(st.grid.shape)
    adhesion = shift_onto(t.adhesion.astype(float), order=0, **move) > 0.5
    slip = shift_onto(t.slip.astype(float), order=0, **move) > 0.5
    mu = t.mu if getattr(friction, "law", None) is not None else None   # a profile's μ: fixed, not carried
    if mu is not None:   # a friction law's memory: material entering the grid is fresh (μ_s)
        fresh = Friction.of(friction).law.cold
        mu = shift_onto(mu - fresh, **move) + fresh
    return replace(t, grid=st.grid, px=shift_onto(t.px, **move), py=shift_onto(t.py, **move),
                   sx=zero, sy=zero, adhesion=adhesion, slip=slip, mu=mu)


def _settle(normal, material, settings, st, sol: ContactResult, dt_sub: float):
    """Transient steps from a steady solution until the forces change by < _SETTLE_TOL:
    (NORM's solution, TANG's result) of the last (NORM's changes with K ≠ 0)."""
    scale = max(Friction.of(settings.mu).static * normal.normal_force, 1e-9)
    for _ in range(_SETTLE_STEPS):
        previous = sol.solution
        normal, nxt = _coupled(st, normal, material,
                               lambda n, _w: _tang_step(n, material, settings, st, dt_sub, previous), start=previous)
        change = math.hypot(nxt.fx - sol.fx, nxt.fy - sol.fy) / scale
        sol = nxt
        if change < _SETTLE_TOL:
            break
    return normal, sol


def _coupled(st: PatchState, normal, material: ContactMaterial, solve, start=None) -> tuple:
    """(NORM's solution, TANG's result) of one tangential solve ``solve(normal, warm) ->
    ContactResult`` (warm: the last pass's TANG solution or None) on the patch ``st``: for
    dissimilar materials (K ≠ 0) CONTACT's outer loop NORM ↔ TANG (approach prescribed: the
    gap holds it) from ``normal``, to CONTACT's tolerance and MAXOUT
    (:func:`~railti.model.contact.tangential.tang_coupled.solve_coupled`); with ``start``
    (the tractions of the step before on this grid: a TANG solution) the loop starts from
    them and ``normal``'s pressure (CONTACT's IESTIM: the first pass is compared with them, so
    one pass may do); K = 0: ``normal`` and one solve."""
    if material.K == 0.0:
        return normal, solve(normal, None)
    from railti.model.contact.tangential.tang_coupled import solve_coupled

    last = []

    def tangential(n, warm):
        last.append(solve(n, warm))
        return last[-1].solution

    if start is None:
        c = solve_coupled(st.grid, st.gap, material, tangential, approach=0.0, first=normal, normal_tol=_NORM_TOL)
    else:
        c = solve_coupled(st.grid, st.gap, material, tangential, approach=0.0, normal_tol=_NORM_TOL,
                          start=(normal.pressure, start.px, start.py))
    return c.normal, replace(last[-1], outer_iterations=c.outer_iterations)


# -- the contact model of the run ---------------------------------------------------------------

def loaded_patches(patches: list[PatchState]) -> tuple[list[PatchState], PatchState | None]:
    """The patches that carry load (NORM found contact) and the main one among them (the
    largest normal force; None when no patch carries load)."""
    live = [p for p in patches if p.normal is not None and p.normal.n_contact > 0]
    return live, (max(live, key=lambda p: p.normal_force) if live else None)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (np.cross's arithmetic without its ~20 µs of argument handling)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def wheel_total(patches: list[PatchState], side: int, dy: float, dz: float, x: float) -> tuple:
    """(force, moment about the point, point, in_contact) of one wheel in the wheelset's track
    frame from its patches (left-type, right wheel mirrored back), the rails' offsets dy, dz [m]
    added to the point and x [m] the wheelset's position along the frame. The point is the
    normal-force weighted mean of the patch points; the moment collects each patch's moment
    and the moment of its force about that point."""
    live, _main = loaded_patches(patches)
    if not live:
        return np.zeros(3), np.zeros(3), np.zeros(3), False
    weights = np.array([p.normal_force for p in live])
    point = np.sum([w * p.point for w, p in zip(weights, live)], axis=0) / np.sum(weights)
    force = np.sum([p.force for p in live], axis=0)
    moment = np.sum([p.moment + _cross(p.point - point, p.force) for p in live], axis=0)
    if side == 1:
        force, moment, point = force * MIRROR, moment * MIRROR_AXIAL, point * MIRROR
    return force, moment, point + np.array([x, dy, dz]), True


class ExactContact:
    """The run's contact model with exact contact on ``settings.wheelsets`` (module docstring).

    ``tabulated``: the run's :class:`TabulatedContact` (its rails and surface providers are
    used for the exact wheels too); ``track``: the wheel/rail pair; ``dt`` [s] the time step;
    ``wheel_names`` (2 nw,) for messages. The public interface is that of TabulatedContact
    (``evaluate``, ``last``, ``times``, ``table``) plus :meth:`evaluate_step`.
    """

    def __init__(self, tabulated: TabulatedContact, track: Track, settings: ExactSettings, dt: float,
                 wheel_names: list[str]):
        if not dt > 0:
            raise InputError(f"exact contact: time step must be > 0 s, got {dt!r}")
        self.tabulated = tabulated
        self.table = tabulated.table
        self.material = tabulated.material
        self.track = track
        self.settings = settings
        self.dt = float(dt)
        self.wheel_names = list(wheel_names)
        self.reset()

    # the stage times are the table's (exact stages added to them)
    @property
    def times(self):
        return self.tabulated.times

    @times.setter
    def times(self, value) -> None:
        self.tabulated.times = value

    @property
    def last(self):
        return self._last if self._last is not None else self.tabulated.last

    def reset(self) -> None:
        """Forget the traction history and the correction (a run starts afresh)."""
        self.state: dict[tuple[int, int], list[PatchState]] = {}
        self.exact: dict[tuple[int, int], WheelExact] = {}
        self.correction: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self.lifted: dict[tuple[int, int], bool] = {}
        self.exact_times = StageTimes()
        self._last = None

    def evaluate(self, kin: WheelsetKinematics) -> ContactForces:
        """Stage forces: the table's, with the held correction on the exact wheels."""
        self._last = None
        f = self.tabulated.evaluate(kin)
        for (i, c), (dF, dM) in self.correction.items():
            if i >= f.force.shape[0]:
                continue
            if self.lifted.get((i, c)) or not f.in_contact[i, c]:
                f.force[i, c] = 0.0
                f.moment[i, c] = 0.0
            else:
                f.force[i, c] += dF
                f.moment[i, c] += dM
        return f

    def evaluate_step(self, kin: WheelsetKinematics, step: int) -> ContactForces:
        """End-of-step forces: the exact ones on the exact wheels (they load the rails and are
        the next first RK4 stage), the table's elsewhere; updates the held correction. Step 0
        resets the traction history and starts each patch in (settled) steady rolling."""
        if step == 0:
            self.reset()
        f = self.tabulated.evaluate(kin)
        detail = self.tabulated.last
        rails = self.tabulated.rails(kin.time, kin) if self.tabulated.rails is not None \
            else RailInputs.zero(kin.position.shape[0])
        keys = [(i, c) for i in self.settings.wheelsets if i < kin.position.shape[0] for c in (0, 1)]
        jobs = [self._job(kin, rails, i, c) for i, c in keys]
        label = f"step {step} (t = {kin.time:.6g} s): "
        solved = solve_exact_wheels(self.track, self.material, jobs, self.settings,
                                    mode="settle" if step == 0 else "transient", dt=self.dt,
                                    times=(self.tabulated.times, self.exact_times), label=label)
        self.exact_times.calls += 1
        normal, a, b, p0 = (detail.normal.copy(), detail.a.copy(), detail.b.copy(), detail.p0.copy())
        gamma, y_rail, in_contact = detail.contact_angle.copy(), detail.y_rail.copy(), detail.in_contact.copy()
        tangential, approach = detail.tangential.copy(), detail.approach.copy()
        power = detail.power.copy()
        for (i, c), patches in zip(keys, solved):
            for p in patches:
                p.previous = None    # only the last step is kept
            self.state[(i, c)] = patches
            force, moment, point, touching = wheel_total(patches, c, float(rails.dy[i, c]),
                                                         float(rails.dz[i, c]), float(kin.position[i, 0]))
            creep = self._creepage(patches, c, kin.speed, f.creepage[i, c])
            self.exact[(i, c)] = WheelExact(patches, force, moment, point, creep, touching,
                                            station=float(kin.station[i] + kin.position[i, 0]),
                                            pitch=float(kin.angles[i, 1]))
            # correction about the table's contact point
            dM = moment + _cross(point - f.point[i, c], force) - f.moment[i, c]
            self.correction[(i, c)] = (force - f.force[i, c], dM)
            self.lifted[(i, c)] = not touching
            f.force[i, c], f.moment[i, c], f.point[i, c] = force, moment, point if touching else f.point[i, c]
            f.creepage[i, c], f.in_contact[i, c] = creep, touching
            live, main = loaded_patches(patches)
            normal[i, c] = sum(p.normal_force for p in live)
            f.normal[i, c] = normal[i, c]
            in_contact[i, c] = touching
            power[i, c] = sum(p.tangential.frictional_power for p in live if p.tangential is not None)
            if main is not None:
                ellipse = Surface.solved(main.normal).equivalent_ellipse()
                a[i, c], b[i, c] = ellipse.a, ellipse.b
                p0[i, c] = max(p.normal.pmax for p in live)
                gamma[i, c], y_rail[i, c] = main.contact_angle, main.y_rail
                t = main.tangential
                tangential[i, c] = (t.fx, t.fy, t.mz) if t is not None else 0.0
            else:
                a[i, c] = b[i, c] = p0[i, c] = 0.0
                tangential[i, c] = 0.0
        self._last = replace(detail, normal=normal, approach=approach, a=a, b=b, p0=p0, contact_angle=gamma,
                             y_rail=y_rail, in_contact=in_contact, tangential=tangential, power=power)
        return f

    def _job(self, kin: WheelsetKinematics, rails: RailInputs, i: int, c: int) -> WheelJob:
        """The left-type problem of wheel c of wheelset i (see the module docstring)."""
        pose = Pose(float(kin.position[i, 1] - rails.dy[i, c]), float(kin.position[i, 2] - rails.dz[i, c]),
                    float(kin.angles[i, 0]), float(kin.angles[i, 2]))
        velocity = kin.velocity_abs[i] - np.array([0.0, rails.vy[i, c], rails.vz[i, c]])
        omega = kin.omega[i].copy()
        if c == 1:
            pose, velocity, omega = pose.mirrored(), velocity * MIRROR, omega * MIRROR_AXIAL
        side = 1.0 if c == 0 else -1.0
        tab = self.tabulated
        lam0 = float(kin.station[i] + kin.position[i, 0])
        wheel = _WheelSamples(self.track.wheel, tab.wheel_irregularity, float(kin.angles[i, 1]), i, side)
        rail = _RailSamples(self.track.rail, tab.rail_irregularity, lam0, side)
        return WheelJob(pose=pose, velocity=velocity, omega=omega, wheel=wheel, rail=rail,
                        previous=self.state.get((i, c), []), name=self.wheel_names[2 * i + c],
                        speed=float(kin.speed))

    def patch_fields(self) -> dict[tuple[int, int], list]:
        """The per-element fields of the last exact evaluation: {(wheelset, wheel): [one
        :class:`~railti.model.contact.patch_fields.PatchFields` per patch that carries load]}
        (wheel 0 left, 1 right), each on its NORM/TANG grid of ``element_size`` elements (x
        along the track, y the tangent coordinate, from the patch's reference point [m]; the
        right wheel's mirrored back into its own contact frame), with NORM's pressure, TANG's
        tractions, slip velocity, adhesion/slip state and power density and the undeformed
        distance; named "p1", "p2", … in the order the contact search found them. Empty before
        the first :meth:`evaluate_step`. Built on each call (a few array copies per patch)."""
        from railti.model.contact.patch_fields import PatchFields

        out = {}
        for (i, c), wheel in self.exact.items():
            fields = []
            for k, st in enumerate(wheel.patches):
                if st.normal is None or not st.normal.n_contact or st.tangential is None:
                    continue
                f = PatchFields.of_result(f"p{k + 1}", "NORM + TANG", st.tangential, gap=st.gap,
                                          a=None, b=None)
                f.extra.update(y_rail=st.y_rail, contact_angle=st.contact_angle,
                               element_size=self.settings.element_size)
                fields.append(f.mirrored() if c == 1 else f)
            out[(i, c)] = fields
        return out

    @staticmethod
    def _creepage(patches: list[PatchState], c: int, V: float, fallback: np.ndarray) -> np.ndarray:
        """Creepage of the main patch over the reference speed V in the table's convention
        (the mirrored right wheel's η and φ change sign); the table's where lifted off."""
        _live, main = loaded_patches(patches)
        if main is None:
            return fallback
        creep = main.creepage * main.speed / V      # main.speed is V already in a run
        return creep * (np.array([1.0, -1.0, -1.0]) if c == 1 else 1.0)
