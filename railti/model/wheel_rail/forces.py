"""Contact forces of a wheelset on track (paper §5, §5.3): per wheel, the patches found by
:mod:`railti.model.wheel_rail.search`, their normal problem (Hertz or NORM on the gap grid of
:mod:`railti.kernels.gap`), their tangential problem (FASTSIM, or TANG with the reference
point's spin or the rigid spin varying over the patch; TANG applies CONTACT's dq/6 offset of
the spin term, :data:`railti.model.contact.tangential.tang.SPIN_OFFSET`), and the total force of the rail
on the wheel in the track frame.

With a prescribed vertical force the vertical position of each wheel is found for its own
load with the roll angle as given (as CONTACT does for the Manchester benchmark): the
vertical force of the patches, Σ (N cosγ + F_s sinγ), equals the load, iterated with the
tangential forces. With Hertz + FASTSIM that whole iteration runs in one launch for all wheels
(:mod:`railti.model.wheel_rail.compiled_forces`); the Python form here is its reference and the exact
solvers' iteration.

Contact points (:func:`railti.model.wheel_rail.search.reference_point`): both the exact and the
Hertz path work on CONTACT's reference point and contact angle (squared-overlap weighted),
so the two report the same geometry. (The load centre of the rigid overlap, rule "load",
would suit a Hertz ellipse on a wide, lop-sided overlap better — 0.66 mm from CONTACT's point
on the centred Manchester wheelset, ≤ 0.17 mm at its other positions — but gives a contact
angle further from the deepest point's than the contact table of railti.model.wheel_rail.tabulated
uses.)

Cant (superelevation): positions and forces are in the track frame, which the cant rolls by
φ about the track centreline (DESIGN.md §3, :mod:`railti.model.track.geometry`: φ > 0 raises
the left rail). The rails do not move in that frame; what the cant changes is the direction
of gravity, e_v = (0, sin φ, cos φ) in track coordinates. A prescribed vertical force acts
along e_v: the wheel moves along the track z axis (the lateral position is held, as
prescribed) until the gravity component of the rail's force, Σ (N cos(γ+φ) + F_s sin(γ+φ))
for the left wheel (φ → −φ for the right one, solved as a mirrored left wheel), equals the
load. ``WheelResult.force_level`` is the force in the level frame (y horizontal to the left,
z up along −g).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from railti.errors import InputError, SolverError
from railti.model.wheel_rail import compiled_forces
from railti.model.contact.friction import (DEFAULT_MU, Friction, FrictionAcrossProfile, FrictionAcrossRail, FrictionLaw,
                                          on_patch)
from railti.model.contact.problem import ContactProblem, Kinematics, Surface
from railti.model.contact.tangential import THEORIES, TangentialTheory, theory, theory_class
from railti.model.contact.normal import hertz
from railti.model.materials import ContactMaterial
from railti.model.wheel_rail.gaps import gap_grids
from railti.model.wheel_rail.surfaces import RailSurface, WheelSurface
from railti.model.wheel_rail.search import (MAX_PENETRATION, ContactSearch, Motion, Patch, Pose, Track,
                                     hertz_stiffness, solve_vertical,
                                     wheelset_velocities)

NORMAL_METHODS = ("hertz", "exact", "kpec", "analyn")
# the normal methods on the gap grid of each patch: NORM, and the fast non-Hertzian KPEC
# and ANALYN (railti.model.contact.normal.kpec, .analyn), which carry FASTSIM on their grid
GRID_NORMALS = ("exact", "kpec", "analyn")
TANGENTIAL_METHODS = tuple(THEORIES)     # the registered theories; a grid theory needs NORM
SPIN_MODES = ("uniform", "local")
# solves of the normal + tangential problem at most, for a prescribed vertical load (Hertz +
# FASTSIM are cheap; a flange in partial slip with a large tangential share needs ~10)
_VERTICAL_ITERATIONS = {"hertz": 12, "exact": 5, "kpec": 5, "analyn": 5}
_LOAD_TOL = 1e-4           # relative error of the vertical force that ends the iteration
MAX_CANT = 0.2             # rad (11°; real tracks stay below ~0.12 rad, 180 mm on 1.5 m)


@dataclass(frozen=True)
class ContactSettings:
    """normal: "hertz" | "exact" (NORM) | "kpec" | "analyn" (the fast non-Hertzian methods on
    the gap grid); tangential: a registered theory (TANGENTIAL_METHODS: the ellipse theories
    on Hertz patches or on NORM's equivalent ellipse — FASTSIM with KPEC or ANALYN marches
    on their grid pressure, :mod:`railti.model.contact.tangential.strip_march` — "exact" TANG
    on the grid's pressure); mu [-] or a :class:`~railti.model.contact.friction.FrictionLaw`
    with a slip-velocity law (FASTSIM: μ at each patch's rigid slip velocity, as CONTACT's
    FASTSIM; TANG: per element, its outer loop) or a
    :class:`~railti.model.contact.friction.FrictionAcrossRail` (μ per patch at its contact
    angle); element_size [m]
    of the potential contact grids (NORM/TANG) and of the FASTSIM strips; spin (TANG only):
    "uniform" (the reference point's spin over the whole patch, CONTACT's planar contact) or
    "local" (the rigid spin of each element from its own rail normal); combine_distance [m]:
    with the exact normal solver, patches whose penetrated intervals lie closer than this
    share one potential contact grid (their elastic interaction counts), as CONTACT's D_COMB;
    Hertz patches are combined only where they overlap."""

    normal: str = "hertz"
    tangential: str = "fastsim"
    mu: float = DEFAULT_MU
    element_size: float = 2.0e-4
    spin: str = "uniform"
    combine_distance: float = 4.0e-3

    def __post_init__(self):
        if self.normal not in NORMAL_METHODS:
            raise InputError(f"contact.normal must be one of {NORMAL_METHODS}, got {self.normal!r}")
        if self.tangential not in TANGENTIAL_METHODS:
            raise InputError(f"contact.tangential must be one of {TANGENTIAL_METHODS}, "
                             f"got {self.tangential!r}")
        if theory_class(self.tangential).geometry == "grid" and self.normal not in GRID_NORMALS:
            raise InputError(f"contact.tangential = \"{self.tangential}\" "
                             f"({THEORIES[self.tangential].title}) needs normal = \"exact\" "
                             f"(NORM), \"kpec\" or \"analyn\" (a normal method on the gap grid)")
        if self.spin not in SPIN_MODES:
            raise InputError(f"contact.spin must be one of {SPIN_MODES}, got {self.spin!r}")
        try:
            Friction.of(self.mu)
        except InputError as exc:
            raise InputError(f"contact.mu: {exc}") from None
        if not (math.isfinite(self.combine_distance) and self.combine_distance >= 0):
            raise InputError(f"contact.combine_distance must be >= 0 m, got "
                             f"{self.combine_distance!r}")
        if not (math.isfinite(self.element_size) and self.element_size > 0):
            raise InputError(f"contact.element_size must be > 0 m, got {self.element_size!r}")


@dataclass
class WheelResult:
    """One wheel: its patches (in the wheel's left-type contact frames), the force of the rail
    on the wheel in the track frame [N] and the vertical position used [m]; force_level the
    force in the level frame of a canted track (y horizontal, z along the true vertical);
    clearance [m]: for a wheel without contact (lifted off the rail at a prescribed vertical
    position) its smallest rigid gap to the rail, else None; pitch_rate [rad/s]: the one
    solved for a prescribed longitudinal force
    (:mod:`railti.model.wheel_rail.prescribed_force`), else None."""

    side: str
    patches: list[Patch]
    force_track: np.ndarray
    vertical: float
    pose: Pose = field(default_factory=Pose)
    force_level: np.ndarray | None = None
    clearance: float | None = None
    pitch_rate: float | None = None   # rad/s, solved for a prescribed longitudinal force


def solve_wheel(track: Track, material: ContactMaterial, pose: Pose, motion: Motion, side: str,
                settings: ContactSettings, vertical_force: float | None = None,
                wheel_surface: WheelSurface | None = None,
                rail_surface: RailSurface | None = None, cant: float = 0.0) -> WheelResult:
    """Contact of one wheel ("left" or "right"); see :func:`solve_wheelset`."""
    return solve_wheelset(track, material, pose, motion, settings, vertical_force, (side,),
                          wheel_surface, rail_surface, cant)[side]


def solve_wheelset(track: Track, material: ContactMaterial, pose: Pose, motion: Motion,
                   settings: ContactSettings, vertical_force: float | None = None,
                   wheels: tuple[str, ...] = ("left", "right"),
                   wheel_surface: WheelSurface | None = None,
                   rail_surface: RailSurface | None = None,
                   cant: float = 0.0, compiled: bool = True) -> dict[str, WheelResult]:
    """Contact of the wheels of one wheelset position. With ``vertical_force`` [N per wheel]
    each wheel's vertical position is solved for its own load (roll as given); otherwise
    ``pose.vertical`` is used. ``cant`` [rad]: roll φ of the track frame (positive raises the
    left rail), which turns the direction of the vertical force (module docstring). All
    patches of all wheels share one gap-kernel launch (exact normal); with the Hertz normal
    solver the whole load iteration of all wheels is one launch
    (:mod:`railti.model.wheel_rail.compiled_forces`, FASTSIM) unless ``compiled`` is False (the
    Python iteration, its reference) or another tangential theory is chosen (the Python
    iteration with that theory's batch)."""
    for side in wheels:
        if side not in ("left", "right"):
            raise InputError(f"wheel side must be 'left' or 'right', got {side!r}")
    if len(set(wheels)) != len(wheels):
        raise InputError(f"each wheel is solved once: got {wheels!r}")
    if not (math.isfinite(motion.speed) and motion.speed > 0):
        raise InputError(f"speed must be > 0 m/s, got {motion.speed!r}")
    if vertical_force is not None and not (math.isfinite(vertical_force) and vertical_force > 0):
        raise InputError(f"vertical_force must be > 0 N, got {vertical_force!r}")
    if not (math.isfinite(cant) and abs(cant) <= MAX_CANT):
        raise InputError(f"cant angle must lie within ±{MAX_CANT} rad, got {cant!r}")
    state = {}
    search = ContactSearch(track, [pose if side == "left" else pose.mirrored()
                                   for side in wheels])
    for side, pose_m, candidates in zip(wheels, search.poses, search.candidates):
        motion_m = motion if side == "left" else motion.mirrored()
        if not candidates and vertical_force is not None:
            raise SolverError(f"{side} wheel at lateral {pose.lateral:g} m, yaw {pose.yaw:g} rad: "
                              "no contact point between wheel and rail profiles, the load cannot "
                              "be carried (wheel off the rail head?)")
        for p in candidates:
            hertz_stiffness(p, material)
        state[side] = dict(pose=pose_m, motion=motion_m, candidates=candidates,
                           vertical=pose_m.vertical, tangential_vertical=0.0, patches=[],
                           tilt=cant if side == "left" else -cant)
        if vertical_force is None:
            _check_penetration(side, pose_m.vertical, candidates)
    if settings.normal == "hertz" and compiled and settings.tangential == compiled_forces.TANGENTIAL \
            and not isinstance(settings.mu, (FrictionLaw, FrictionAcrossRail, FrictionAcrossProfile)):   # the compiled one: one μ
        solved = compiled_forces.solve(
            search, material, settings.mu, settings.element_size,
            [state[side]["motion"] for side in wheels], [state[side]["tilt"] for side in wheels],
            [state[side]["vertical"] for side in wheels], vertical_force,
            _VERTICAL_ITERATIONS["hertz"], _LOAD_TOL, list(wheels))
        for side, (patches, vertical) in zip(wheels, solved):
            state[side]["patches"], state[side]["vertical"] = patches, vertical
    else:
        _load_iteration(track, material, settings, vertical_force, search, state,
                        wheel_surface, rail_surface)
    out = {}
    for side, st in state.items():
        force = sum((p.force_track() for p in st["patches"]), np.zeros(3))
        if side == "right":
            force = force * np.array([1.0, -1.0, 1.0])
        clearance = None
        if not st["patches"] and st["candidates"]:
            clearance = min(p.gap0 for p in st["candidates"]) + st["vertical"]
        out[side] = WheelResult(side=side, patches=st["patches"], force_track=force,
                                vertical=st["vertical"],
                                pose=pose.at_vertical(st["vertical"]),
                                force_level=level_frame(force, cant), clearance=clearance)
    return out


def _check_penetration(side: str, vertical: float, candidates: list[Patch]) -> None:
    """InputError if a wheel at the prescribed ``vertical`` position [m] overlaps the rail by
    more than :data:`MAX_PENETRATION` (the rigid overlap of a candidate patch is
    −(gap0 + vertical)); checked before any patch is solved."""
    if not candidates:
        return
    depth = max(-(p.gap0 + vertical) for p in candidates)
    if depth > MAX_PENETRATION:
        raise InputError(
            f"{side} wheel: the prescribed vertical = {vertical:g} m pushes the wheel "
            f"{depth * 1e3:.1f} mm into the rail (rigid overlap); at most "
            f"{MAX_PENETRATION * 1e3:g} mm is allowed: raise vertical by at least "
            f"{depth - MAX_PENETRATION:.4g} m, or give vertical_force instead")


def _load_iteration(track: Track, material: ContactMaterial, settings: ContactSettings,
                    vertical_force: float | None, search: ContactSearch, state: dict,
                    wheel_surface: WheelSurface | None, rail_surface: RailSurface | None) -> None:
    """The solves of :func:`solve_wheelset` in Python (all methods; the compiled Hertz +
    FASTSIM iteration's reference): each wheel's ``state`` gets its patches and vertical
    position."""
    wheels = list(state)
    exact = settings.normal in GRID_NORMALS     # solved on the gap grids
    iterations = (_VERTICAL_ITERATIONS[settings.normal] + int(exact)) \
        if vertical_force is not None else 1
    store: dict = {}  # exact solver: per wheel its grids and solutions (reused, warm starts)
    pending = list(state)  # wheels whose load is not met yet
    for it in range(iterations):
        jobs = []  # (pose, motion, patch, normal-force target) of every patch of every wheel
        fresh = [side for side in pending if side not in store]  # new geometry (the exact
        for side in fresh:                                       # solver reuses its first)
            st = state[side]
            if vertical_force is not None:
                st["vertical"] = solve_vertical(st["candidates"], vertical_force, material,
                                                st["tangential_vertical"], st["tilt"])
            st["here"] = st["pose"].at_vertical(st["vertical"])
        if fresh:  # the patches of all wheels in one launch
            found = search.patches([state[side]["vertical"] for side in wheels],
                                   [state[side]["motion"] for side in wheels],
                                   settings.combine_distance
                                   if settings.normal == "exact" else 0.0)
            for side, patches in zip(wheels, found):
                if side in fresh:
                    state[side]["patches"] = patches
        for side in pending:
            st = state[side]
            targets = _normal_targets(st["patches"], material, vertical_force,
                                      st["tangential_vertical"], st["tilt"])
            jobs += [(st["here"], st["motion"], p, N, side)
                     for p, N in zip(st["patches"], targets)]
        if exact and it == 0 and vertical_force is not None:
            # a cheap first estimate of the tangential forces' vertical share (Hertz +
            # FASTSIM), so that usually one exact solve meets the load
            _estimate(jobs, material, settings)
        elif not exact:
            for _pose, _motion, p, N, _side in jobs:
                _hertz(p, material, N)
            # slopes dF_s/dN for the first load step (Newton instead of a fixed-fraction guess)
            _creep([job[2] for job in jobs], material, settings,
                   slopes=it == 0 and vertical_force is not None)
        else:
            loads = None if vertical_force is None else {
                side: (vertical_force, state[side]["tangential_vertical"], state[side]["tilt"])
                for side in pending}
            _exact(track, jobs, material, settings, wheel_surface, rail_surface, loads, store)
        if vertical_force is None:
            break
        for side in pending:
            _next_tangential_share(state[side], vertical_force, estimate=exact and it == 0)
        if it > 0 or not exact:
            pending = [side for side in pending
                       if abs(_vertical_force(state[side]["patches"], state[side]["tilt"])
                              - vertical_force) > _LOAD_TOL * vertical_force]
        if not pending:
            break
    if vertical_force is not None and pending:
        worst = max(abs(_vertical_force(state[side]["patches"], state[side]["tilt"])
                        - vertical_force) for side in pending)
        raise SolverError(f"vertical load iteration ({settings.normal} normal solver): the "
                          f"{'/'.join(pending)} wheel's vertical force misses {vertical_force:g} N "
                          f"by {worst:.3g} N after {iterations} solves (tolerance "
                          f"{_LOAD_TOL * vertical_force:.3g} N)")


def _next_tangential_share(st: dict, load: float, estimate: bool) -> None:
    """Update a wheel's assumed vertical share T of its tangential forces for the next solve.

    A solve made with T returns T' = Σ F_s sinγ; the load is met when T' = T. First step: a
    Newton step on r(T) = T' − T where FASTSIM gave the slopes dF_s/dN (``Patch.fs_slope``),
    else T as the same fraction ρ = T'/Σ N cosγ of the normal forces' share (nearly invariant
    where the patch slips: Σ N cosγ = load / (1 + ρ)); then secant steps on r, which also
    converge where the tangential force is not proportional to the load (partial slip,
    flanges with a large tangential share)."""
    patches, tilt = st["patches"], st["tilt"]
    normal_part = sum(p.normal_force * math.cos(p.contact_angle + tilt) for p in patches)
    t_out = sum(p.fs * math.sin(p.contact_angle + tilt) for p in patches)
    t_in = st["tangential_vertical"]
    history = st.setdefault("history", [])
    if not estimate:
        history.append((t_in, t_out - t_in))
    if len(history) >= 2 and history[-1][1] != history[-2][1]:
        (t0, r0), (t1, r1) = history[-2], history[-1]
        st["tangential_vertical"] = t1 - r1 * (t1 - t0) / (r1 - r0)
    elif patches and all(p.fs_slope is not None and p.penetration > 0 for p in patches) \
            and load > t_in:
        # Newton: a larger T lowers the load left to the normal forces; with Hertz patches
        # N_i ∝ d_i^(3/2) on one vertical position u (d_i = u − offset_i), so
        # dN_i/dT = w_i du/dT, w_i = 3N_i / (2 d_i), du/dT = −1 / Σ w_j cos(γ_j + φ)
        # (one patch: dN/dT = −1/cos(γ + φ); of two, the deeper takes a smaller share of the
        # change than of the load)
        w = [1.5 * p.normal_force / p.penetration for p in patches]
        du = -1.0 / sum(wi * math.cos(p.contact_angle + tilt) for wi, p in zip(w, patches))
        d_out = sum(p.fs_slope * wi * du * math.sin(p.contact_angle + tilt)
                    for wi, p in zip(w, patches))
        st["tangential_vertical"] = t_in - (t_out - t_in) / (d_out - 1.0)
    elif normal_part > 0:
        rho = t_out / normal_part
        st["tangential_vertical"] = load * rho / (1.0 + rho)


def _vertical_force(patches: list[Patch], tilt: float = 0.0) -> float:
    """Σ (N cos(γ+φ) + F_s sin(γ+φ)) [N]: the force of the rail on the (left-type) wheel along
    the true vertical of a track canted by φ (``tilt``, rad)."""
    return sum(p.normal_force * math.cos(p.contact_angle + tilt)
               + p.fs * math.sin(p.contact_angle + tilt) for p in patches)


def level_frame(force_track: np.ndarray, cant: float) -> np.ndarray:
    """A track-frame vector [N] in the level frame of a track canted by ``cant`` [rad]
    (rotation by φ about x: y_t = cosφ e_h + sinφ e_v, z_t = −sinφ e_h + cosφ e_v)."""
    c, s = math.cos(cant), math.sin(cant)
    fx, fy, fz = force_track
    return np.array([fx, c * fy - s * fz, s * fy + c * fz])


def _estimate(jobs, material: ContactMaterial, settings: ContactSettings) -> None:
    """Hertz and the settings' ellipse theory (FASTSIM for a grid theory) on the Hertzian
    patches of ``jobs`` (others keep zero tangential force)."""
    hertzian = []
    for _pose, _motion, p, N, _side in jobs:
        if p.A > 0 and p.B > 0:
            _hertz(p, material, N)
            hertzian.append(p)
    estimate = settings.tangential if THEORIES[settings.tangential].geometry == "ellipse" else "fastsim"
    if isinstance(settings.mu, FrictionLaw):   # FASTSIM's estimate takes the law without memory
        from dataclasses import replace

        from railti.model.contact.tangential.fastsim_friction import without_memory

        settings = replace(settings, mu=without_memory(settings.mu))
    _creep(hertzian, material, settings, slopes=True, method=creep_theory(estimate, settings.element_size))


def _normal_targets(patches, material, vertical_force, tangential_vertical, tilt=0.0):
    """Normal force per patch for a prescribed vertical force: the Hertz shares at the rigid
    overlap, rescaled so that Σ N cos(γ+φ) + Σ F_s sin(γ+φ) equals the load exactly (φ the
    ``tilt`` of gravity, the cant). None per patch (use the rigid overlap as it is) without a
    prescribed force or for a non-Hertzian patch."""
    if vertical_force is None:
        return [None] * len(patches)
    shares = []
    for p in patches:
        if not (p.A > 0 and p.B > 0):
            return [None] * len(patches)
        shares.append(hertz_stiffness(p, material)
                      * (p.penetration * math.cos(p.contact_angle)) ** 1.5)
    carried = sum(N * math.cos(p.contact_angle + tilt) for N, p in zip(shares, patches))
    scale = (vertical_force - tangential_vertical) / carried
    return [N * scale for N in shares]


def _hertz(p: Patch, material: ContactMaterial, target: float | None) -> None:
    """Equivalent Hertz ellipse of a patch: its normal force ``target`` [N], or (None) the
    force of its rigid overlap. The ellipse of fixed curvatures scales as a, b ∝ N^(1/3),
    δ ∝ N^(2/3): one solution at 1 N per patch (kept on the patch) gives all."""
    if not (p.A > 0 and p.B > 0):
        raise InputError(f"patch at wheel y = {p.y_wheel * 1e3:.2f} mm is not Hertzian "
                         f"(B = {p.B:.3g} 1/m); use contact.normal = \"exact\"")
    if p.hertz_unit is None:
        unit = hertz.solve_force(p.A, p.B, 1.0, material)
        p.hertz_unit = (unit.a, unit.b, unit.approach)
    a1, b1, d1 = p.hertz_unit
    N = (p.penetration * math.cos(p.contact_angle) / d1) ** 1.5 if target is None else target
    if not N > 0:
        raise InputError(f"Hertz: the normal force must be > 0 N, got {N!r}")
    scale = N ** (1.0 / 3.0)
    p.normal_force, p.a, p.b = float(N), a1 * scale, b1 * scale
    p.pmax = 3.0 * p.normal_force / (2.0 * math.pi * p.a * p.b)


_THEORIES: dict = {}   # (name, element size) -> its theory, set up once
_BATCHES: dict = {}    # (id of the theory, id of the material, mu) -> (material, its bound batch)


def creep_theory(name: str, element_size: float) -> TangentialTheory:
    """The tangential theory ``name`` of a wheelset solve: grids of ``element_size`` [m] (the
    FASTSIM strips of every patch; TANG works on NORM's grid)."""
    key = (name, element_size)
    if key not in _THEORIES:
        _THEORIES[key] = theory(name, element_size=element_size)
    return _THEORIES[key]


def _creep(patches: list[Patch], material: ContactMaterial, settings: ContactSettings,
           slopes: bool = False, method: TangentialTheory | None = None) -> None:
    """The tangential forces of the given Hertzian patches (all wheels) in one batch of the
    settings' theory (``method`` instead, if given): FASTSIM on strips of the element size on
    each patch. ``slopes``: also each patch at a 0.1 % larger load (its Hertz ellipse scaled
    by (1.001)^(1/3), the same grid and creepages) in the same batch, for ``Patch.fs_slope``."""
    if not patches:
        return
    if isinstance(settings.mu, FrictionAcrossRail):   # one batch per μ of the patches' angles
        from dataclasses import replace

        groups: dict[float, list[Patch]] = {}
        for p in patches:
            groups.setdefault(settings.mu.at(p.contact_angle).static, []).append(p)
        for mu, group in groups.items():
            _creep(group, material, replace(settings, mu=mu), slopes, method)
        return
    if isinstance(settings.mu, FrictionAcrossProfile):   # μ per strip: each patch its own profile
        from dataclasses import replace

        for p in patches:
            _creep([p], material, replace(settings, mu=settings.mu.at_patch(p.y_rail, p.contact_angle)), slopes,
                   method)
        return
    method = creep_theory(settings.tangential, settings.element_size) if method is None else method
    if isinstance(settings.mu, FrictionLaw) and settings.mu.profile is not None:   # a patch's own: not cached
        solve = _one_by_one(method, material, settings.mu)
    else:
        key = (id(method), id(material), settings.mu)
        solve = _BATCHES.get(key)
        if solve is None or solve[0] is not material:
            solve = _BATCHES[key] = (material, method.batch(material, settings.mu) if method.batched
                                     else _one_by_one(method, material, settings.mu))
        solve = solve[1]
    scales = (1.0, 1.0 + compiled_forces.SLOPE_STEP) if slopes else (1.0,)
    grow = [f ** (1.0 / 3.0) for f in scales]
    totals = solve([p.a * g for g in grow for p in patches], [p.b * g for g in grow for p in patches],
                   [p.normal_force * f for f in scales for p in patches],
                   np.array([p.creepage for _f in scales for p in patches]),
                   [p.speed for _f in scales for p in patches],
                   grid_a=[p.a for p in patches] * len(scales),        # one grid per patch
                   grid_b=[p.b for p in patches] * len(scales))
    if slopes:
        for p, base, more in zip(patches, totals[:len(patches)], totals[len(patches):]):
            p.fs_slope = float(more[1] - base[1]) / (compiled_forces.SLOPE_STEP * p.normal_force)
    for p, (fx, fy, mz, _power, n_con, n_adh) in zip(patches, totals):
        p.fx, p.fs, p.mn = float(fx), float(fy), float(mz)
        # element counts on the case's element size, as CONTACT counts them
        p.n_contact, p.n_adhesion = int(round(n_con)), int(round(n_adh))


def _one_by_one(method: TangentialTheory, material: ContactMaterial, friction):
    """A :class:`~railti.model.contact.tangential.base.BatchSolve` of an ellipse theory that
    solves one patch per call (FASTRIP): each patch on its own (a wheelset position has a
    few), the element counts on the theory's element size as FASTSIM's batch counts them."""
    from railti.model.contact.problem import Ellipse

    d = method.element_size

    def solve(a, b, normal_force, creepage, speed, grid_a=None, grid_b=None):
        speed = np.broadcast_to(np.asarray(speed, dtype=float), (len(a),))
        out = np.zeros((len(a), 6))
        for k, (ak, bk, N, c, V) in enumerate(zip(a, b, normal_force, np.asarray(creepage), speed)):
            res = method.solve(ContactProblem(Ellipse(float(ak), float(bk), float(N)), material, friction,
                                              Kinematics(creepage=tuple(float(v) for v in c), speed=float(V))))
            cell = 1.0 if d is None or res.grid is None else res.grid.element_area / d ** 2
            out[k] = (res.fx, res.fy, res.mz, res.frictional_power, res.n_contact * cell, res.n_adhesion * cell)
        return out

    return solve


# -- exact contact: NORM, TANG on the gap grids ---------------------------------------------------

def _exact(track, jobs, material, settings, wheel_surface, rail_surface, loads=None,
           store: dict | None = None) -> None:
    """NORM (and TANG or FASTSIM) on the gap grid of every patch in ``jobs``.

    ``loads``: per wheel (jobs' 5th item) the prescribed vertical force, the tangential
    forces' vertical share and the tilt of gravity (cant, left-type), or None. A wheel with
    one patch gets its normal force directly; with several (two-point contact) the patches
    share one rigid vertical shift Δz (approach Δz cosγ_i on patch i), found by a secant
    iteration on the wheel's vertical force — the load split then follows from the exact
    pressures, not from the Hertz estimate.

    ``store`` (optional, updated in place): per wheel its grids, gaps and solutions. A wheel
    found there is solved again on the same grids (no gap kernel; its patches' geometry is
    that of the stored solve: only the load changed) with NORM, TANG and the shift Δz started
    from the stored solution."""
    if not jobs:
        return
    store = {} if store is None else store
    wheels: dict = {}
    for k, job in enumerate(jobs):
        wheels.setdefault(job[4], []).append(k)
    new = [k for k, job in enumerate(jobs) if job[4] not in store]
    grids = dict(zip(new, gap_grids(track, [(jobs[k][0], jobs[k][2]) for k in new],
                                    settings.element_size, wheel_surface, rail_surface)
                     if new else []))
    for wheel, members in wheels.items():
        prev = store.get(wheel)
        if prev is not None:
            grids.update(zip(members, prev["grids"]))
        warm = prev["normal"] if prev is not None else [None] * len(members)
        load = loads.get(wheel) if loads else None
        if load is None or len(members) == 1:
            sols = [_norm(grids[k], material, jobs[k][3], w, settings.normal)
                    for k, w in zip(members, warm)]
            shift = None
        else:
            sols, shift = _shared_shift([jobs[k][2] for k in members],
                                        [grids[k] for k in members], material, load, warm,
                                        prev["shift"] if prev is not None else None,
                                        settings.normal)
        old_t = prev["tangential"] if prev is not None else [None] * len(members)
        tangential = [_tangential(track, jobs[k], grids[k], sol, material, settings, t)
                      for k, sol, t in zip(members, sols, old_t)]
        store[wheel] = dict(grids=[grids[k] for k in members], normal=sols,
                            tangential=tangential, shift=shift)


def _grid_normal(name: str):
    """The solve_normal of a grid normal method (:data:`GRID_NORMALS`): NORM, KPEC or
    ANALYN (one signature: grid, h, material, force= | approach=, initial=)."""
    from railti.model.contact.normal import analyn, kpec, norm

    return {"exact": norm, "kpec": kpec, "analyn": analyn}[name].solve_normal


def _norm(grid_h_n, material, force, warm, normal="exact"):
    """The grid normal method ``normal`` on one patch's grid: force prescribed [N], or (None)
    at its rigid overlap."""
    solve_normal = _grid_normal(normal)
    grid, h, _n = grid_h_n
    initial = None if warm is None else warm.pressure
    if force is not None:
        return solve_normal(grid, h, material, force=force, initial=initial)
    return solve_normal(grid, h, material, approach=0.0, initial=initial)


def _shared_shift(patches, grids, material, load, warm, previous, normal="exact"):
    """The grid normal method ``normal`` (NORM) on the patches of one wheel sharing one
    vertical shift Δz [m] that makes the
    wheel carry ``load`` = (vertical force, tangential share, tilt): Newton's first step from
    the Hertz stiffness of the patches (dN/dδ = 1.5 N/δ, or the stored secant slope), then
    secant steps; each NORM solve starts from the latest pressure. ``previous``: the stored
    (Δz, slope) to start from. Returns (solutions, (Δz, slope))."""
    solve_normal = _grid_normal(normal)
    force, extra, tilt = load
    cos = [math.cos(p.contact_angle) for p in patches]
    lever = [math.cos(p.contact_angle + tilt) for p in patches]

    def solve_at(dz, start):
        out = [solve_normal(g, h, material, approach=dz * c,
                            initial=None if w is None else w.pressure)
               for (g, h, _n), c, w in zip(grids, cos, start)]
        return out, sum(s.normal_force * l for s, l in zip(out, lever)) + extra - force

    z0, slope = (0.0, None) if previous is None else previous
    s0, r0 = solve_at(z0, warm)
    if abs(r0) <= _LOAD_TOL * force:
        return s0, (z0, slope)
    if slope is None:  # Hertz: N ∝ δ^1.5 with δ the patch's normal approach
        slope = sum(1.5 * s.normal_force * c * l / max((p.penetration + z0) * c, 1e-9)
                    for s, p, c, l in zip(s0, patches, cos, lever))
        slope = slope if slope > 0 else force / 1e-5
    z1 = z0 - r0 / slope
    s1, r1 = solve_at(z1, s0)
    for _ in range(12):
        if abs(r1) <= _LOAD_TOL * force or r1 == r0:
            break
        slope = (r1 - r0) / (z1 - z0)
        z0, r0, s0 = z1, r1, s1
        z1 = z1 - r1 / slope
        s1, r1 = solve_at(z1, s0)
    else:
        raise SolverError(f"exact normal problem: the vertical shift shared by {len(patches)} "
                          f"patches did not meet the {force:g} N load (residual {r1:.3g} N)")
    if r1 != r0:
        slope = (r1 - r0) / (z1 - z0)
    return s1, (z1, slope)


def _tangential(track, job, grid_h_n, sol, material, settings, warm):
    """Fill one patch's results from its NORM solution ``sol``; its tangential problem by
    TANG (started from ``warm``, a stored solution on the same grid) or by FASTSIM on the
    equivalent ellipse (strips of the element size). Returns the TANG solution (None for FASTSIM or no contact)."""
    pose, motion, p, _N, _wheel = job
    grid, h, normals = grid_h_n
    p.normal_force, p.pmax, p.n_contact = sol.normal_force, sol.pmax, sol.n_contact
    p.grid = grid
    p.maps = {"gap": h, "pressure": sol.pressure}
    if sol.n_contact == 0:
        p.fx = p.fs = p.mn = 0.0
        p.n_adhesion = 0
        return None
    method = creep_theory(settings.tangential, settings.element_size)
    if settings.normal != "exact" and settings.tangential == "fastsim":
        _strip_fastsim(p, grid, sol, material, settings)
        return None
    surface = Surface.solved(sol)
    if method.geometry == "ellipse":      # on the equivalent ellipse, strips of the element size
        ellipse = surface.equivalent_ellipse()
        p.a, p.b = ellipse.a, ellipse.b
        _creep([p], material, settings)
        p.n_contact = sol.n_contact       # NORM's contact elements
        return None
    # "local": rigid spin per element from the local rail normal (Eq. 24, 27);
    # "uniform": the spin of the reference point over the patch, as CONTACT does (its
    # planar contact, D = 2: creepages at the reference point, m_wr_rigslip.f90
    # wr_creep_cref); TANG adds CONTACT's dq/6 offset of the spin term (tang.SPIN_OFFSET)
    spin = None
    if settings.spin == "local":
        _velocity, omega = wheelset_velocities(track, pose, motion)
        spin = (normals @ omega) / p.speed
    res = method.solve(ContactProblem(surface, material, on_patch(settings.mu, p.contact_angle, p.y_rail),
                                      Kinematics(creepage=p.creepage, speed=p.speed,
                                                 spin_field=spin, warm=warm)))
    p.fx, p.fs, p.mn, p.n_adhesion = res.fx, res.fy, res.mz, res.n_adhesion
    p.maps.update(px=res.px, py=res.py)
    p.contact = res
    return res.solution


def _strip_fastsim(p: Patch, grid, sol, material: ContactMaterial, settings: ContactSettings) -> None:
    """FASTSIM on the grid pressure of a KPEC or ANALYN patch (CONTACT's FASTSIM after its
    BOUND = 5, 6): forces, counts, the equivalent ellipse (a, b) of its flexibilities, the
    traction maps and a ContactResult with the per-element fields (wear reads them)."""
    from railti.model.contact.problem import ContactResult
    from railti.model.contact.tangential import strip_march
    from railti.model.contact.tangential.fastsim_theory import grid_fields

    from railti.model.contact.tangential import fastsim_friction

    friction = fastsim_friction.check(on_patch(settings.mu, p.contact_angle, p.y_rail))
    if isinstance(friction, FrictionLaw) and friction.law is None:   # mu_profile: μ per strip (grid column)
        mu = friction.profile.columns(grid.y)
    else:
        mu = float(np.reshape(fastsim_friction.patch_mu(friction, p.creepage, p.speed)[0], -1)[0])
    f = strip_march.solve(grid, sol.pressure, p.creepage, mu, p.speed, material.G, material.nu)
    p.fx, p.fs, p.mn, p.n_adhesion = f.fx, f.fy, f.mz, f.n_adhesion
    p.a, p.b = f.a, f.b
    p.maps.update(px=f.px, py=f.py)
    fields = grid_fields(f)
    p.contact = ContactResult(method="fastsim", normal_force=sol.normal_force, fx=f.fx, fy=f.fy,
                              mz=f.mz, frictional_power=f.frictional_power,
                              creepage=tuple(p.creepage), approach=sol.approach, pmax=sol.pmax,
                              a=f.a, b=f.b, n_contact=f.n_contact, n_adhesion=f.n_adhesion,
                              n_slip=f.n_slip, grid=grid, solution=f, fields=lambda: fields)
