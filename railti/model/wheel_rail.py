"""A wheelset on a straight track: contact search, contact patches, creepages, forces.

Frames (DESIGN.md §3): track frame x along the track, y to the left, z up. Each rail has its
profile origin at (0, ±Y_rail, 0) with Y_rail = gauge/2 − y_gauge (y_gauge < 0 the gauge point
of the rail profile at gauge height below its top). The wheelset centre is at
(0, lateral, vertical), rotated by C = R_z(yaw)·R_x(roll); the left wheel's taping line lies
at wheelset y = b = flange_back_distance/2 − flange_back_position, its profile point
(y_w, z_w) at radius R = r0 + z_w on the circle of wheelset y = b + y_w (paper Eq. 6).

The right wheel is solved as the mirror image of a left wheel (lateral, roll and yaw and their
rates change sign), as CONTACT does; its patch quantities are those of that mirror problem, so
for both wheels the patch y axis points to the field side. ``force_track`` is mirrored back.

Contact search (rigid, no deformation): for every wheel profile slice y_w the circle point
closest to the rail along the vertical is found (the "contact locus": where the wheel's
circumferential tangent lies in the rail's tangent plane); the vertical gap g(y_w) over the
slices has one local minimum per potential contact (tread, flange root, flange: two-point
contact). The vertical position follows from the wheel load (Hertz per patch), patches whose
penetrated intervals touch are combined, each gets CONTACT's reference point and contact angle
(squared-overlap weighted, :func:`reference_point`) and an equivalent Hertz ellipse from the
principal curvatures at its deepest point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
from scipy import optimize

from railti.errors import InputError, SolverError
from railti.model.contact import hertz
from railti.model.contact.creepage import rigid_creepage
from railti.model.materials import ContactMaterial
from railti.model.profiles import Profile

SIDES = ("left", "right")


@dataclass(frozen=True)
class Track:
    """Wheel/rail pair geometry. Lengths in m, angles in rad; profiles already inclined."""

    wheel: Profile
    rail: Profile
    gauge: float = 1.435
    gauge_height: float = 0.014
    flange_back_distance: float = 1.360
    flange_back_position: float = -0.070
    nominal_radius: float = 0.460

    def __post_init__(self):
        for name in ("gauge", "gauge_height", "flange_back_distance", "nominal_radius"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name} must be > 0, got {getattr(self, name)!r}")

    @cached_property
    def rail_origin(self) -> float:
        """Lateral position Y_rail [m] of the left rail's profile origin in the track frame."""
        return 0.5 * self.gauge - self.rail.gauge_point(self.gauge_height)

    @cached_property
    def taping_line(self) -> float:
        """Lateral position b [m] of the left wheel's taping line in the wheelset frame."""
        return 0.5 * self.flange_back_distance - self.flange_back_position


@dataclass(frozen=True)
class Pose:
    """Wheelset position in the track frame: lateral [m], vertical [m] (centre height above
    the rail origins), roll, yaw [rad]."""

    lateral: float = 0.0
    vertical: float = 0.0
    roll: float = 0.0
    yaw: float = 0.0

    def mirrored(self) -> "Pose":
        return Pose(-self.lateral, self.vertical, -self.roll, -self.yaw)

    def rotation(self) -> np.ndarray:
        """C_WR = R_z(yaw) R_x(roll), wheelset → track frame."""
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        Rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
        Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        return Rz @ Rx


@dataclass(frozen=True)
class Motion:
    """Wheelset velocities in the track frame: speed [m/s] along x, lateral and vertical
    velocity [m/s], roll and yaw rate [rad/s], pitch rate [rad/s] about the axle (None: free
    rolling V/r0)."""

    speed: float = 2.0
    pitch_rate: float | None = None
    lateral_velocity: float = 0.0
    vertical_velocity: float = 0.0
    roll_rate: float = 0.0
    yaw_rate: float = 0.0

    def mirrored(self) -> "Motion":
        return replace(self, lateral_velocity=-self.lateral_velocity, roll_rate=-self.roll_rate,
                       yaw_rate=-self.yaw_rate)


@dataclass
class Locus:
    """Contact locus of one (left-type) wheel at vertical = 0: per wheel slice y_w (n,):
    vertical gap g [m], contact point x, y (track frame) [m], rail profile coordinate y_r."""

    y_w: np.ndarray
    gap: np.ndarray
    x: np.ndarray
    y: np.ndarray
    y_r: np.ndarray
    theta: np.ndarray


@dataclass
class Patch:
    """One contact patch of a wheel, in its (left-type) contact frame: x rolling, y in the
    tangent plane towards the field side, z the normal out of the rail. SI units.

    Contact point (the reference point, :func:`reference_point`; the deepest point of the rigid
    overlap until :func:`combine` moves it): y_rail, y_wheel in profile coordinates [m], point
    (3,) in the track frame of the left-type problem, theta its angle from the wheel's lowest
    point; contact_angle of the normal from the vertical (positive towards the track centre;
    after :func:`combine` the overlap-weighted mean rail inclination, CONTACT's DELTCP);
    rolling_radius [m]. From the deepest point: A, B [1/m] the curvatures of the undeformed
    distance, gap0 its vertical gap at vertical = 0, stiffness its Hertz K [N/m^1.5].
    interval: the penetrated wheel slices; penetration: the vertical overlap [m]; creepage
    (ξ, η, φ [1/m]) and rolling speed [m/s]; results filled in by the solvers: normal_force,
    fx, fs [N], mn [N m], pmax [Pa], Hertz (or equivalent) semi-axes a, b [m], element counts;
    for the exact solver its grid and maps (gap, pressure, px, py). locus: the sampled locus.
    """

    y_wheel: float
    y_rail: float
    point: np.ndarray
    contact_angle: float
    rolling_radius: float
    A: float
    B: float
    gap0: float
    theta: float = 0.0
    interval: tuple[float, float] = (0.0, 0.0)
    penetration: float = 0.0
    creepage: np.ndarray = field(default_factory=lambda: np.zeros(3))
    speed: float = 0.0
    normal_force: float = 0.0
    fx: float = 0.0
    fs: float = 0.0
    mn: float = 0.0
    pmax: float = 0.0
    a: float = 0.0
    b: float = 0.0
    n_contact: int = 0
    n_adhesion: int = 0
    grid: object = None
    maps: dict = field(default_factory=dict)
    locus: "Locus | None" = None
    stiffness: float | None = None

    @property
    def frame(self) -> np.ndarray:
        """Rows t_x, t_y, n of the contact frame in the (left-type) track frame."""
        c, s = math.cos(self.contact_angle), math.sin(self.contact_angle)
        return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])

    def force_track(self) -> np.ndarray:
        """Force of the rail on the wheel in the (left-type) track frame [N]."""
        return np.array([self.fx, self.fs, self.normal_force]) @ self.frame


# -- contact locus -------------------------------------------------------------------------

def _slice_points(track: Track, pose: Pose, y_w: np.ndarray, theta: np.ndarray):
    """Wheel points (x, y, z) at slice y_w and angle θ from the lowest point (α = θ − π/2)."""
    C = pose.rotation()
    R = track.nominal_radius + track.wheel.z(y_w)
    y_d = track.taping_line + y_w
    local = np.stack([R * np.sin(theta), y_d, -R * np.cos(theta)], axis=-1)
    centre = np.array([0.0, pose.lateral, pose.vertical])
    return local @ C.T + centre, R


def contact_locus(track: Track, pose: Pose, y_w: np.ndarray) -> Locus:
    """The contact locus of a left-type wheel for the slices y_w [m] (vertical taken as 0).

    For each slice, the angle θ from the lowest point that minimises the vertical gap
    G(θ) = p_z(θ) − N(p_y(θ)) makes G'(θ) = p_z' − N'(p_y) p_y' vanish, with
    p' = C·R(cosθ, 0, sinθ), p'' = C·R(−sinθ, 0, cosθ) and N the rail height. Solved by
    Newton's method on G' (G'' = p_z'' − N'' p_y'² − N' p_y''), steps limited to 0.1 rad:
    a yawed flange contact leads the axle by r tanγ tanψ, θ up to ~0.2 rad. Slices without a
    converged minimum (against a face too steep to carry contact) get a NaN gap: no contact.
    """
    y_w = np.asarray(y_w, dtype=float)
    pose0 = replace(pose, vertical=0.0)
    C = pose0.rotation()
    Y_rail = track.rail_origin
    theta = np.zeros_like(y_w)
    converged = np.zeros(y_w.shape, dtype=bool)
    active = np.arange(y_w.size)  # iterate only the slices still moving
    for _ in range(30):
        p, R = _slice_points(track, pose0, y_w[active], theta[active])
        y = p[..., 1] - Y_rail
        n1, n2 = -track.rail.z(y, 1), -track.rail.z(y, 2)  # N', N''
        c, s = np.cos(theta[active]), np.sin(theta[active])
        dz, dy = R * (C[2, 0] * c + C[2, 2] * s), R * (C[1, 0] * c + C[1, 2] * s)
        ddz, ddy = R * (-C[2, 0] * s + C[2, 2] * c), R * (-C[1, 0] * s + C[1, 2] * c)
        g1 = dz - n1 * dy
        g2 = ddz - n2 * dy * dy - n1 * ddy
        ok = np.isfinite(g1) & np.isfinite(g2)  # NaN: the slice is off the rail
        newton = -g1 / np.where(g2 > 0, g2, 1.0)
        # where G'' <= 0 (not yet near a minimum) the fixed-point step of tanθ = ...
        fixed = np.arctan2(-(C[2, 0] - n1 * C[1, 0]), C[2, 2] - n1 * C[1, 2]) - theta[active]
        step = np.clip(np.where(g2 > 0, newton, fixed), -0.1, 0.1)
        small = ok & (g2 > 0) & (np.abs(step) < 1e-12)
        theta[active] = np.where(ok, theta[active] + step, theta[active])
        converged[active[small]] = True
        active = active[ok & ~small]
        if active.size == 0:
            break
    p, R = _slice_points(track, pose0, y_w, theta)
    y_r = p[..., 1] - Y_rail
    gap = np.where(converged, p[..., 2] + track.rail.z(y_r), np.nan)
    return Locus(y_w=y_w, gap=gap, x=p[..., 0], y=p[..., 1], y_r=y_r, theta=theta)


def search_contacts(track: Track, pose: Pose, step: float = 5.0e-5,
                    window: float = 1.0e-3) -> list[Patch]:
    """Potential contact points of a left-type wheel: local minima of the vertical gap within
    ``window`` [m] of the deepest one; ``gap0`` at vertical = 0.

    The locus is sampled every ``step`` over the wheel profile (kept on the patches for the
    interval and reference-point steps); each minimum is refined by two parabolic fits, the
    second on a 1 µm stencil (location to ~1e-9 m).
    """
    lo, hi = track.wheel.y_range
    y_w = np.arange(lo + step, hi - step, step)
    locus = contact_locus(track, pose, y_w)
    g = np.where(np.isfinite(locus.gap), locus.gap, np.inf)
    if not np.any(np.isfinite(g)):
        raise InputError("no wheel slice lies above the rail: check lateral position and gauge")
    interior = (g[1:-1] <= g[:-2]) & (g[1:-1] < g[2:])
    minima = np.flatnonzero(interior) + 1
    g_min = float(np.min(g))
    patches = []
    for k in minima:
        if g[k] > g_min + window:
            continue
        y = _parabola_min(y_w[k], step, g[k - 1], g[k], g[k + 1])
        stencil = np.array([y - 1e-6, y, y + 1e-6])
        gs = contact_locus(track, pose, stencil).gap
        if np.all(np.isfinite(gs)):
            y = _parabola_min(y, 1e-6, *gs)
        patch = _patch_at(track, pose, float(y))
        if not (np.isfinite(patch.gap0) and patch.A > 0):
            continue  # a minimum at the edge of the usable locus (next to a cut face)
        patch.locus = locus
        patches.append(patch)
    return patches


def _parabola_min(y: float, h: float, g0: float, g1: float, g2: float) -> float:
    """Abscissa of the vertex of the parabola through (y − h, g0), (y, g1), (y + h, g2)."""
    curv = g0 - 2.0 * g1 + g2
    if not (np.isfinite(curv) and curv > 0):
        return y
    return y + 0.5 * h * (g0 - g2) / curv


def _patch_at(track: Track, pose: Pose, y_w: float) -> Patch:
    loc = contact_locus(track, pose, np.array([y_w]))
    y_r = float(loc.y_r[0])
    rail_slope = float(track.rail.z(y_r, 1))
    gamma = math.atan(-rail_slope)
    R = track.nominal_radius + float(track.wheel.z(y_w))
    kr = float(track.rail.curvature(y_r))
    kw = float(track.wheel.curvature(y_w))
    return Patch(y_wheel=y_w, y_rail=y_r,
                 point=np.array([loc.x[0], loc.y[0], -float(track.rail.z(y_r))]),
                 contact_angle=gamma, rolling_radius=R,
                 A=0.5 * math.cos(gamma) / R, B=0.5 * (kr - kw), gap0=float(loc.gap[0]),
                 theta=float(loc.theta[0]))


def penetrated_interval(patch: Patch, vertical: float) -> tuple[float, float]:
    """Wheel-slice interval [m] around the patch where the rigid gap at ``vertical`` < 0, from
    the sampled locus, its ends interpolated linearly between samples."""
    y = patch.locus.y_w
    g = np.where(np.isfinite(patch.locus.gap), patch.locus.gap + vertical, np.inf)
    k = int(np.clip(np.searchsorted(y, patch.y_wheel), 1, y.size - 2))
    if g[k] >= 0.0 and g[k - 1] < g[k]:
        k -= 1
    if g[k] >= 0.0:
        return patch.y_wheel, patch.y_wheel
    left = k
    while left > 0 and g[left - 1] < 0.0:
        left -= 1
    right = k
    while right < y.size - 1 and g[right + 1] < 0.0:
        right += 1

    def cross(i_in: int, i_out: int) -> float:
        if not (0 <= i_out < y.size) or not np.isfinite(g[i_out]):
            return float(y[i_in])
        t = g[i_in] / (g[i_in] - g[i_out])
        return float(y[i_in] + t * (y[i_out] - y[i_in]))

    return min(cross(left, left - 1), patch.y_wheel), max(cross(right, right + 1), patch.y_wheel)


# -- vertical load and the Hertz solution ---------------------------------------------------

def hertz_stiffness(p: Patch, material: ContactMaterial) -> float:
    """K [N/m^1.5] of the patch's Hertz contact, N = K δ^(3/2) (δ the normal approach).

    For fixed curvatures A, B the Hertz ellipse keeps its shape, so one solution at a reference
    approach gives K for all. A non-Hertzian patch (B <= 0, conformal: a flange root) gets the
    stiffness of a slender ellipse B = A/10, used only to share the load between patches and
    to place the wheel vertically before the exact normal problem."""
    if p.stiffness is None:  # computed once per patch (copies made by replace() keep it)
        B = p.B if (p.A > 0 and p.B > 0) else 0.1 * p.A
        ref = 1e-5
        p.stiffness = hertz.solve_approach(p.A, B, ref, material).normal_force / ref ** 1.5
    return p.stiffness


def solve_vertical(patches: list[Patch], load: float, material: ContactMaterial,
                   tangential_vertical: float = 0.0) -> float:
    """Vertical position [m] at which the Hertz patches carry the vertical ``load`` [N].

    The vertical force of the patches is Σ N cosγ plus ``tangential_vertical``, the vertical
    share Σ F_s sinγ of their lateral tangential forces (from a previous tangential solution),
    with N = K (depth cosγ)^(3/2) per patch (:func:`hertz_stiffness`)."""
    if not load > 0:
        raise InputError(f"vertical_force must be > 0 N, got {load!r}")
    gap0 = np.array([p.gap0 for p in patches])
    cos = np.cos([p.contact_angle for p in patches])
    K = np.array([hertz_stiffness(p, material) for p in patches])

    def residual(vertical: float) -> float:
        depth = np.clip(-(gap0 + vertical), 0.0, None)
        return float(np.sum(K * (depth * cos) ** 1.5 * cos)) + tangential_vertical - load

    top = -float(np.min(gap0))
    low = top - 1e-4
    while residual(low) < 0.0:
        low -= 1e-4
        if low < top - 0.02:
            raise SolverError(f"vertical load {load:g} N needs more than 20 mm penetration")
    return optimize.brentq(residual, low, top, xtol=1e-14, rtol=1e-14)


def combine(track: Track, pose: Pose, patches: list[Patch], vertical: float,
            distance: float = 0.0) -> list[Patch]:
    """Keep the patches that penetrate at ``vertical``; merge those whose penetrated slice
    intervals overlap or lie less than ``distance`` [m] apart (CONTACT's D_COMB; the deeper one
    keeps its Hertz data), then move each patch's contact point and contact angle to its
    reference point (:func:`reference_point`)."""
    active = [p for p in patches if p.gap0 + vertical < 0.0]
    for p in active:
        p.interval = penetrated_interval(p, vertical)
    active.sort(key=lambda p: p.interval[0])
    merged: list[Patch] = []
    for p in active:
        if merged and p.interval[0] <= merged[-1].interval[1] + distance:
            q = merged[-1]
            keep = p if p.gap0 < q.gap0 else q
            keep.interval = (min(p.interval[0], q.interval[0]), max(p.interval[1], q.interval[1]))
            merged[-1] = keep
        else:
            merged.append(p)
    for p in merged:
        p.penetration = -(p.gap0 + vertical)
        y_ref, angle = reference_point(track, p, vertical)
        ref = _patch_at(track, pose, y_ref)
        p.y_wheel, p.y_rail, p.point, p.theta = ref.y_wheel, ref.y_rail, ref.point, ref.theta
        p.contact_angle, p.rolling_radius = angle, ref.rolling_radius
    return merged


def reference_point(track: Track, patch: Patch, vertical: float) -> tuple[float, float]:
    """(wheel slice y_w [m], contact angle [rad]) of a patch's contact reference point, as
    CONTACT defines it: the centre of gravity of the rigid interpenetration weighted with the
    squared overlap, and the same-weighted mean of the rail inclination over the patch.

    A slice with vertical overlap d(y) against a wheel circle of radius R overlaps where
    d − x²/2R > 0, and ∫ (d − x²/2R)² dx = (16/15) d^(5/2) √(2R): so each sampled slice of
    the patch's interval weighs d^(5/2) (R varies by < 1 % over a patch; CONTACT uses one
    curvature per patch too). The angle is the weighted mean of atan(−N'(y_r)) over the same
    slices: for a Hertzian (symmetric) overlap both are those of the deepest point; for a wide,
    lop-sided overlap (the centred S1002/UIC60 wheelset, two minima merged into one 17 mm wide
    patch) they follow the bulk of the overlap. Source: CONTACT (E. Vollebregt, Apache-2.0),
    ``m_wr_locatecp.f90``, ``compute_wgt_center_1d`` (squared-gap weighting, its default) and
    ``set_cpatch_reference`` (weighted angle); the Manchester benchmark A-2.2 reference points
    follow from it to a few µm (tests/test_wheelset.py).
    """
    locus = patch.locus
    lo, hi = patch.interval
    inside = (locus.y_w >= lo) & (locus.y_w <= hi) & np.isfinite(locus.gap)
    depth = np.clip(-(locus.gap[inside] + vertical), 0.0, None)
    weight = depth ** 2.5
    if np.count_nonzero(weight) < 3:
        return patch.y_wheel, patch.contact_angle
    total = np.sum(weight)
    inclination = np.arctan(-track.rail.z(locus.y_r[inside], 1))
    return (float(np.sum(locus.y_w[inside] * weight) / total),
            float(np.sum(inclination * weight) / total))


# -- kinematics -----------------------------------------------------------------------------

def wheelset_velocities(track: Track, pose: Pose, motion: Motion) -> tuple[np.ndarray, np.ndarray]:
    """(velocity, ω) of the wheelset in the track frame; the spin Ω is about the axle."""
    omega_pitch = motion.speed / track.nominal_radius if motion.pitch_rate is None \
        else motion.pitch_rate
    axle = pose.rotation()[:, 1]
    omega = np.array([motion.roll_rate, 0.0, motion.yaw_rate]) + omega_pitch * axle
    velocity = np.array([motion.speed, motion.lateral_velocity, motion.vertical_velocity])
    return velocity, omega


def patch_creepage(track: Track, pose: Pose, motion: Motion, patch: Patch) -> None:
    """Rigid creepages (ξ, η, φ) and rolling speed at the patch's contact point (Eq. 23–27)."""
    velocity, omega = wheelset_velocities(track, pose, motion)
    point, _ = _slice_points(track, pose, np.array([patch.y_wheel]),
                             np.array([patch.theta]))
    t_x, t_y, n = patch.frame
    creep, speed = rigid_creepage(point[0], np.array([0.0, pose.lateral, pose.vertical]),
                                  velocity, omega, t_x, t_y, n)
    patch.creepage, patch.speed = creep, float(speed)


# -- gap grids (kernel rows) ----------------------------------------------------------------

def kernel_row(track: Track, pose: Pose, grid: tuple[float, float, float, float, int, int],
               wheel_table: int = 0, rail_table: int = 0, tol: float = 1e-11,
               max_iter: int = 30) -> np.ndarray:
    """One parameter row of :mod:`railti.kernels.gap` for a left-type wheel at ``pose``.

    grid = (x0, dx, y0, dy, nx, ny): rail coordinates for h_r, (α0, dα, y_w0, dy) for h_w.
    tol [m]: Newton residual; 1e-11 m (1e-6 of a 10 µm overlap) usually takes one step.
    """
    from railti.kernels.gap import N_PARAMS

    row = np.zeros(N_PARAMS)
    row[0:9] = pose.rotation().ravel()
    row[9:12] = (0.0, pose.lateral - track.rail_origin, pose.vertical)
    row[12], row[13] = track.taping_line, track.nominal_radius
    row[14:20] = grid
    row[20], row[21], row[22], row[23] = wheel_table, rail_table, tol, max_iter
    return row
