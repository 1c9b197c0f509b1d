"""Wheel–rail contact of a running vehicle from precomputed contact-geometry tables.

The :class:`TabulatedContact` is the ``ContactModel`` of :mod:`railti.model.vehicle.multibody` for real
profiles: it turns :class:`~railti.model.vehicle.multibody.WheelsetKinematics`, the rail state (design
irregularities, flexible-track deflection) and the wheel/rail surface irregularities into
:class:`~railti.model.vehicle.multibody.ContactForces`, all patches of all wheels of all wheelsets
vectorised, with the tangential problem of every patch in one batched FASTSIM launch.

Geometry (the table method of GENSYS, SIMPACK, VAMPIRE, with two-point contact).
:func:`build_table` solves the rigid contact of the wheelset without yaw over the lateral shift
y relative to the rails (:func:`railti.model.wheel_rail.conicity.geometry_functions`: both wheels
touching): roll φ_t(y), centre height z_t(y). At that configuration each wheel's rigid vertical
gap over its profile slices (:func:`railti.model.wheel_rail.search.search_contacts`) has one local
minimum per potential contact patch (tread, flange root, flange); up to :data:`N_PATCHES` of
them within :data:`GAP_WINDOW` of the touching one are tabulated per wheel, each with its
contact point, contact angle γ, rolling radius R, curvatures A, B, the Hertz constants
c_N = N/δ^{3/2}, c_a = a/δ^{1/2}, c_b = b/δ^{1/2} (Hertz scales exactly so) and its normal
separation g_k = gap_k cos γ_k at the tabulated configuration (0 for the touching patch).
With a fast non-Hertzian normal method (``build_table(normal="kpec" | "analyn")``) c_N, c_a,
c_b are fitted instead to that method on the patch's own gap grid at one approach
(:mod:`railti.model.wheel_rail.fast_table`; merged patches keep Hertz's).
The patches are followed from shift to shift (a patch keeps its slot while it exists), so the
linear interpolation of the table between shifts joins the same patch.

Look-up. At run time each wheel s (+1 left, −1 right) reads the table at its own argument
p_s = w_s + r₀ φ: its shift relative to its own rail, w_s = y − Δy_s, plus the lateral
displacement r₀ φ of its profile datum (r₀ the nominal rolling radius below the axle) by the
wheelset's roll φ. The table's nodes are at the arguments p_k = y_k + r₀ φ_t(y_k) of its
configurations. p is where the wheel's profile lies on its rail, the quantity its contact
depends on: read at the centre's shift instead, a wheel whose rail has moved relative to the
other's was linearised about a configuration whose roll differed from its own by
milliradians (in the flange the two-wheel roll grows up to 7× faster than the shift), and across the flange
slide the table's chord made the approach change by 12.9 µm per µm of the wheel's own rail's
lateral displacement (rigid kinematics: sin γ ≤ 1). Each patch k then gets its normal
approach from the small displacement of the wheel from the configuration at p_s (Δy = w_s −
y_t, Δz = z − Δz_s − z_t, Δφ = φ − φ_t, all interpolated at p_s; Δy = −r₀ Δφ; the contact
point at (0, e, −h) from the centre, e = point_y − y_t, moves by Δφ (0, h, e) + (0, Δy, Δz)):

    δ_k = s sin γ Δy − [Δz cos γ + Δφ (e cos γ − s h sin γ)] − g_k + ½ ψ² sin γ L
          + cos γ (N_irr(x_k, y_r) + R_irr(α_k)),        L ≈ R tan γ − s e (below),

with the rail height irregularity N_irr at the patch's contact point and the wheel
out-of-roundness R_irr at the wheel angle α_k = θ − π/2 + x_lead/R of the contact (θ the pitch
angle). A second patch thus starts to carry load where δ exceeds its separation g_k: the onset
is continuous. Normal force N_k = c_N δ_k^{3/2} (δ_k > 0; otherwise no force).

Yaw ψ (the table is for ψ = 0): the wheel circle through the contact, yawed, touches the
(straight) rail where its tangent lies in the rail's tangent plane, at the angle
θ_c = s ψ tan γ / (1 + s φ tan γ) from its lowest point (first order in ψ and the roll φ;
:func:`railti.model.wheel_rail.search.contact_locus` solves it exactly), so the contact point lies
x_c = s ψ L ahead of the wheelset centre, L = R tan γ / (1 + s φ tan γ) − s e (the
roll matters: L is a small difference on a flange, e.g. 0.68 − 0.71 m at 8 mm): the
yawed axle carries the wheel by −s ψ e, and the contact leads the wheel's own centre by
s ψ R tan γ (it leads the axle where R tan γ > e: flange angles above ~57° here). Minimising
the gap over θ also closes it by R tan²γ ψ²/2 while the yawed axle's narrower track
(e cos ψ) opens it by e tan γ ψ²/2: the ½ ψ² sin γ L term of δ_k (−10 µm at 10 mrad on the
S1002 flange at 11.5 mm, where L ≈ −0.3 m; negligible on the tread, sin γ ≈ 0.02).
x_c enters the creepages (the rigid slip at the shifted point), the point of the
force and the rail irregularity seen by the patch.

Where two minima of the rigid gap are separated by a low saddle (S1002 on UIC60 1:40 near the
contact-point jump at ±3.8 mm: 28 µm), their overlap regions merge at moderate loads into one
conformal, non-Hertzian region. The table keeps both patches (two Hertz lobes, continuous in
y and δ) but limits each patch's Hertz law to approaches up to its cap, :data:`CAP_FACTOR`
times its prominence (the height of its lowest saddle above it; see :func:`_prominence`),
beyond which the lobe's parabolic gap no longer describes the overlap: there its force goes
on as N = c_N c (3 δ^{1/2} − 2 c^{1/2}) (cap c; C¹ in δ, the stiffness falling as δ^{−1/2}
from the Hertz value at the cap), and its ellipse is the Hertz ellipse of that force, of the
approach δ_H = (N / c_N)^{2/3} (:func:`hertz_approach`). A minimum that disappears (folds
into its saddle, where the prominence goes to 0) thereby loses its force continuously (in
proportion to c: a continuation growing faster in δ, linear, loses it as c^{1/2}, too
steeply where c vanishes at a table node), and a wheel whose two lobes are merged keeps a
vertical stiffness (a hard cap, N = c_N min(δ, c)^{3/2}, left it none: on
S1002 / 60E1 1:40 the centred wheel's tread and flange-root minima lie within 1 µm of each
other, caps of 10–60 µm against a static approach of 60 µm, and the vehicle's static
equilibrium did not exist).

Per wheel, the forces and moments of its patches are summed, the moments transferred to the
wheel's contact point: the mean of its patches' points weighted by their vertical loads
N_k cos γ_k (the point of the patch closest to touching when lifted off).

Limitation: the contact sees the rail irregularity at its centre only (no contact filter over
the patch); the lateral and vertical shifts of the contact point by yaw (second order) are
neglected, as is the elastic interaction of two patches of one wheel.

Creepages are exact rigid kinematics at each contact point (as in
:mod:`railti.model.vehicle.linear_wheelset`): slip of the wheel material point minus the rail
surface velocity over the reference speed V, along e_x and t₂ = n × e_x, spin ω·n / V, in
the right-handed contact frame (e_x, t₂, n), n = (0, −s sin γ, cos γ).

Tangential methods: the batched theories of the registry (:data:`TANGENTIAL`, from
:mod:`railti.model.contact.tangential`), bound once when the model is built: ``"fastsim"``
(one FASTSIM launch per evaluation), ``"linear"`` (Kalker's linear theory, Eq. 28–30) and its
saturation laws. Their frictional power per patch is kept in :class:`ContactDetail`.

Evaluation (:meth:`TabulatedContact.evaluate`): the table look-up, the approaches, creepages
and contact points of all patches run as one serial Taichi launch on fixed buffers, Hertz as a
second (:mod:`railti.kernels.contact_table`; the surface irregularity providers are called
between the two), then FASTSIM and the per-wheel sums (:mod:`railti.kernels.wheel_sums`,
reading the same buffers). :meth:`TabulatedContact.evaluate_reference` is the NumPy
formulation of the same formulas, the tests' oracle (the two agree to rounding).

SI units: m, N, Pa, s, rad. Arrays indexed (wheelset, wheel) with wheel 0 left, 1 right, and
(wheelset, wheel, patch) for the per-patch arrays.
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from itertools import permutations
from typing import Callable

import numpy as np

from railti.errors import InputError, SolverError
from railti.kernels import Columns
from railti.kernels.contact_table import PATCH_ROW, TRIG
from railti.kernels.wheel_sums import OUT as WHEEL_OUT
from railti.model.contact.friction import DEFAULT_MU, Friction, FrictionAcrossProfile, FrictionLaw
from railti.model.contact.normal import hertz
from railti.model.contact.tangential import names, theory
from railti.model.materials import ContactMaterial
from railti.model.vehicle.multibody import WHEEL_SIGNS, ContactForces, WheelsetKinematics
from railti.model.wheel_rail.search import Patch, Pose, Track, search_contacts

TANGENTIAL = names(batched=True)               # the theories that solve patches in batches
N_PATCHES = 2                                  # potential contact patches per wheel
GAP_WINDOW = 3.0e-3    # m: patches are followed up to this separation (approaches stay < 1 mm)
CAP_FACTOR = 4.0       # a patch's Hertz law holds up to this multiple of its prominence (the cap)
NO_SADDLE = 1.0        # m: prominence of a minimum without a saddle to a deeper one
# m: the largest cap, 8 times a static approach, where a lobe is alone (no saddle) or its
# neighbour folds away (its cap grows without bound): interpolated between table shifts, a cap
# rising to this limit takes the lobe to its full Hertz law over a tenth of a table step
# (rising to NO_SADDLE it did so within a micrometre: a step of the force in the shift)
CAP_LIMIT = 5.0e-4
_SEARCH_STEP = 1.0e-4  # m: locus sampling of the table's contact search
_HERTZ_REF_APPROACH = 1.0e-4                   # m, only a reference for the exact scaling
_MIN_B_OVER_A = 1.0e-3  # a secondary minimum flatter than this is folding away: not tabulated
SLIDE_ANGLE = math.radians(10.0)   # a first contact turning more than this between two nodes: a slide
SLIDE_WIDTH = 2.0e-6   # m of shift: a slide is found within this
# m of the table's argument a slide is spread over: about where an elastic contact's region,
# δ ≈ 60 µm deep, moves from one side of the slide to the other (δ / (sin 70° − sin 35°) ≈
# 0.16 mm); nodes 2 µm apart at the slide (its rigid width) made a flanging wheel chatter
# between 20 and 200 kN step by step, one table step (0.25 mm of shift, 1.8 mm of argument)
# put the 35° of the root 1.5 mm onto the flank
SLIDE_SPREAD = 2.0e-4
# table columns per patch (ContactTable), and name -> column
TABLE_COLUMNS = Columns(("point_y", "point_z", "contact_angle", "rolling_radius", "y_rail", "y_wheel",
                         "A", "B", "cN", "ca", "cb", "gap", "cap", "lead"))
_C = {name: k for k, name in enumerate(TABLE_COLUMNS)}
# groups of adjacent columns of a patch row of the kernels (railti.kernels.contact_table.PATCH_ROW)
# and of its trigonometry (TRIG: −s sin γ, cos γ, s sin γ)
_AB = PATCH_ROW.span("a", "b")                   # semi-axes a, b [m]
_CREEPAGE = PATCH_ROW.span("xi", "phi")          # ξ, η, φ
_FORCES = PATCH_ROW.span("fx", "mz")             # Fx, Fy [N], Mz [N m] in the contact frame
_POINT = PATCH_ROW.span("x", "z")                # contact point [m], track frame
_N_YZ = TRIG.span("n_y", "n_z")                  # the normal n: (0, −s sin γ, cos γ)
_T2_YZ = TRIG.span("n_z", "t2_z")                # t₂ = (0, cos γ, s sin γ)
# and of a wheel's sums (railti.kernels.wheel_sums.OUT)
_WHEEL_FORCE = WHEEL_OUT.span("fx", "fz")        # [N]
_WHEEL_MOMENT = WHEEL_OUT.span("mx", "mz")       # [N m]
_WHEEL_POINT = WHEEL_OUT.span("x", "z")          # [m]


@dataclass(frozen=True)
class ContactTable:
    """Rigid contact geometry over the lateral shifts (n,) [m] (increasing, not evenly spaced:
    see :func:`build_table`): roll (n,) [rad], vertical (n,) centre height [m]; ``patches``
    (n, 2, N_PATCHES, len(TABLE_COLUMNS))
    with the per-patch columns of ``TABLE_COLUMNS`` (point_y signed in the track frame, point_z, γ,
    R [m], y_rail, y_wheel profile coordinates [m], A, B [1/m], c_N [N/m^1.5], c_a, c_b
    [m^0.5], gap g_k and cap [m] along the normal, lead R tan γ [m]); an empty slot has the
    geometry of its nearest existing patch and cap 0 (it never touches). ``first`` (n, 2) the
    slot of the touching (first-contact) patch. ``datum`` [m]: the height of the wheels'
    profile datum below the axle (the nominal rolling radius; 0 reads the table at the
    centre's shift).

    The table is read at its ``argument`` (n,) = lateral + datum · roll [m] (increasing): the
    lateral position of a wheel's profile datum relative to its rail, which a roll of the
    wheelset moves by datum · roll (module docstring, Look-up). Derived for the look-up
    (:meth:`interpolate`, the kernels): ``rows`` (n − 1, 2, 2, 4 + N_PATCHES·len(TABLE_COLUMNS))
    per interval (k, k + 1) and wheel its node row at k and its slope row towards k + 1 (per
    metre of argument): roll, vertical, lateral (the centre's shift), the patch columns flat,
    and the interval's lower argument; ``ends`` (first, last) argument [m] of the table."""

    lateral: np.ndarray
    roll: np.ndarray
    vertical: np.ndarray
    patches: np.ndarray
    first: np.ndarray
    datum: float = 0.0

    def __post_init__(self):
        n, P, m = self.lateral.size, self.patches.shape[2], len(TABLE_COLUMNS)
        if self.patches.shape != (n, 2, N_PATCHES, m):
            raise InputError(f"contact table: patches must have shape {(n, 2, N_PATCHES, m)}, got {self.patches.shape}")
        argument = self.lateral + self.datum * self.roll
        if not np.all(np.diff(argument) > 0.0):
            k = int(np.argmin(np.diff(argument)))
            raise SolverError(f"contact table: the wheels' lateral position (shift + {self.datum:g} m x roll) "
                              f"does not increase with the shift between {self.lateral[k] * 1e3:.3f} and "
                              f"{self.lateral[k + 1] * 1e3:.3f} mm (the wheelset rolls back faster than it shifts)")
        object.__setattr__(self, "argument", argument)
        # one row per (node, wheel): roll, vertical, lateral, then the patch columns; and its increment
        head = [np.repeat(v[:, None, None], 2, axis=1) for v in (self.roll, self.vertical, self.lateral)]
        node = np.concatenate(head + [self.patches.reshape(n, 2, P * m)], axis=2).reshape(2 * n, 3 + P * m)
        slope = np.zeros_like(node)         # per unit argument, towards the next node
        slope[:-2] = (node[2:] - node[:-2]) / np.repeat(np.diff(argument), 2)[:, None]
        # the interval of nodes (k, k + 1) per wheel: (n − 1, 2, 2, 4 + P m) rows [node, slope],
        # each with the interval's lower argument appended (one gather per look-up)
        rows = np.stack([node, slope], axis=1).reshape(n, 2, 2, 3 + P * m)[:-1]
        low = np.broadcast_to(argument[:-1, None, None, None], rows.shape[:3] + (1,))
        object.__setattr__(self, "rows", np.ascontiguousarray(np.concatenate([rows, low], axis=3)))
        object.__setattr__(self, "_upper", np.ascontiguousarray(argument[1:]))
        object.__setattr__(self, "ends", (float(argument[0]), float(argument[-1])))

    @property
    def wheel(self) -> np.ndarray:
        """(n, 2, len(TABLE_COLUMNS)) the columns of each wheel's first-contact patch."""
        n = self.lateral.size
        return self.patches[np.arange(n)[:, None], np.arange(2)[None, :], self.first]

    def column(self, name: str) -> np.ndarray:
        """(n, 2) column ``name`` of each wheel's first-contact patch."""
        return self.wheel[:, :, _C[name]]

    def interpolate(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows (nw, 2, 4 + P m): roll, vertical, lateral, the patch columns flat and a last
        column to ignore, interpolated at the argument p (nw, 2) clamped to the table; the
        clamped p (nw, 2))."""
        lo, hi = self.ends
        pc = np.minimum(np.maximum(p, lo), hi)
        # interval k: argument[k] < pc <= argument[k + 1] (k = 0 at the first node)
        r = self.rows[np.searchsorted(self._upper, pc), _WHEEL_INDEX]        # (nw, 2, 2, W)
        node = r[..., 0, :]
        return node + (pc - node[..., -1])[..., None] * r[..., 1, :], pc


_TABLE_CACHE: dict = {}


def hertz_approach(approach: np.ndarray, cap: np.ndarray) -> np.ndarray:
    """The Hertz approach δ_H [m] whose force c_N δ_H^{3/2} a patch carries at its rigid
    approach δ [m] (any shape) with cap c [m] (broadcast): δ below the cap, beyond it
    (c (3 δ^{1/2} − 2 c^{1/2}))^{2/3} (module docstring); 0 where the cap is 0 (an empty
    slot)."""
    beyond = approach > cap
    root_cap = np.sqrt(np.maximum(cap, 0.0))
    force = np.maximum(cap * (3.0 * np.sqrt(np.maximum(approach, 0.0)) - 2.0 * root_cap), 0.0)
    return np.where(beyond, force ** (2.0 / 3.0), approach)



def build_table(track: Track, material: ContactMaterial, lateral_range: float = 0.012,
                step: float = 2.5e-4, normal: str = "hertz",
                fit_approach: float = 5.0e-5) -> ContactTable:
    """Tabulate the rigid contact of ``track``'s wheelset over ±lateral_range every ``step``
    [m], plus a node at each shift where a wheel's first contact jumps from one patch to
    another (both touch there; roll, height and the gaps have a kink, which the linear
    interpolation then follows exactly). Where one contact slides quickly instead (S1002 on
    60E1 1:40: from the flange root, 35°, onto the flank, 70°, within 2 µm of shift near
    6.26 mm, one gap minimum throughout) the slide is spread over :data:`SLIDE_SPREAD` of the
    table's argument by a node on either side (:func:`_slides`; the nodes between are
    dropped): its rigid width, resolved, made a flanging wheel chatter, and one table step
    (1.8 mm of argument there) put the root's angle far onto the flank (with nodes every 15 µm
    there and the table read at the centre's shift, a flanging wheel's load collapsed within
    0.2 ms of a steady start as the rails' irregularities moved it by
    micrometres). Cached per (track, material, range, step, normal method) within the
    process, the profiles by their points (a few seconds each). ``normal``: "hertz", or a fast
    non-Hertzian method ("kpec" | "analyn") to which each patch's constants are fitted at
    the normal approach ``fit_approach`` [m] (:mod:`railti.model.wheel_rail.fast_table`)."""
    from railti.model.wheel_rail.conicity import geometry_functions
    from railti.model.wheel_rail.fast_table import METHODS

    if normal not in ("hertz",) + METHODS:
        raise InputError(f"contact table: normal must be one of {('hertz',) + METHODS}, got {normal!r}")
    key = (_profile_key(track.wheel), _profile_key(track.rail), track.gauge, track.gauge_height,
           track.flange_back_distance, track.flange_back_position, track.nominal_radius,
           material.G, material.nu, lateral_range, step, normal,
           fit_approach if normal != "hertz" else None)
    if key in _TABLE_CACHE:
        return _TABLE_CACHE[key][1]
    g = geometry_functions(track, lateral_range, step)
    nodes = {float(y): (float(r), float(z)) for y, r, z in zip(g.lateral, g.roll, g.vertical)}
    lobes = {y: _node_lobes(track, y, *rz) for y, rz in nodes.items()}
    for c in range(2):
        ys = sorted(lobes)
        slots = _track_slots([lobes[y][c] for y in ys])
        for k in range(len(ys) - 1):
            a, b = _first_slot(slots[k]), _first_slot(slots[k + 1])
            if a != b:
                y, roll, z = _jump(track, ys[k], ys[k + 1], slots[k][a][0][0].y_wheel,
                                   slots[k + 1][b][0][0].y_wheel, c, nodes[ys[k]][0])
                nodes[y] = (roll, z)
                lobes[y] = _node_lobes(track, y, roll, z)
    add, drop = _slides(track, lobes, nodes)
    for y in drop:
        del nodes[y], lobes[y]
    for y, roll, z, found in add:
        nodes[y] = (roll, z)
        lobes[y] = found
    ys = sorted(lobes)
    n = len(ys)
    patches = np.zeros((n, 2, N_PATCHES, len(TABLE_COLUMNS)))
    first = np.zeros((n, 2), dtype=int)
    fits = []   # (k, c, j, pose, patch) of the patches fitted to a fast normal method
    for c, sign in enumerate(WHEEL_SIGNS):
        slots = _track_slots([lobes[y][c] for y in ys])
        for k in range(n):
            for j in range(N_PATCHES):
                patches[k, c, j] = _row(*slots[k][j], sign, material)
                (lobe, exists) = slots[k][j]
                if normal != "hertz" and exists:
                    pose = Pose(ys[k], nodes[ys[k]][1], nodes[ys[k]][0], 0.0)
                    others = [o[0].y_wheel for m, (o, there) in enumerate(slots[k]) if there and m != j]
                    fits.append((k, c, j, pose if c == 0 else pose.mirrored(), lobe[0], others))
            first[k, c] = _first_slot(slots[k])
    if fits:
        from railti.model.wheel_rail.fast_table import fitted_constants

        constants = fitted_constants(track, material, normal, fit_approach,
                                     [(pose, p, others) for _k, _c, _j, pose, p, others in fits])
        for (k, c, j, *_rest), values in zip(fits, constants):
            if values is not None:
                patches[k, c, j, _C["cN"]:_C["cb"] + 1] = values
    table = ContactTable(np.array(ys), np.array([nodes[y][0] for y in ys]), np.array([nodes[y][1] for y in ys]),
                         patches, first, datum=track.nominal_radius)
    _TABLE_CACHE[key] = (track, table)
    return table


def _profile_key(profile) -> tuple:
    """A profile's identity for the table cache: its kind and points (two scenarios naming
    the same profile build their own Profile objects from the same points)."""
    digest = hashlib.sha1(np.ascontiguousarray(profile.points_y).tobytes())
    digest.update(np.ascontiguousarray(profile.points_z).tobytes())
    return profile.kind, digest.hexdigest()


def _node_lobes(track: Track, y: float, roll: float, vertical: float) -> tuple[list, list]:
    """The lobes (see :func:`_lobes`) of the left and the right wheel at one table node."""
    pose = Pose(y, vertical, roll, 0.0)
    return (_lobes(track, pose, vertical, y, "left"), _lobes(track, pose.mirrored(), vertical, y, "right"))


def _first_slot(row: list) -> int:
    """Slot of the touching (smallest gap) existing lobe of one node's slots."""
    return min((j for j in range(len(row)) if row[j][1]), key=lambda j: row[j][0][1])


def _jump(track: Track, y0: float, y1: float, yw0: float, yw1: float, c: int, roll_guess: float):
    """Shift y [m] in (y0, y1) where wheel c's first contact jumps from the patch at wheel
    coordinate yw0 to the one at yw1 (both touch), with the roll [rad] and height [m] there."""
    from scipy import optimize

    from railti.model.wheel_rail.conicity import rigid_contact

    def gaps(y: float):
        roll, z, _left, _right = rigid_contact(track, y, roll_guess)
        found = _node_lobes(track, y, roll, z)[c]
        g = []
        for yw in (yw0, yw1):
            near = min(found, key=lambda lobe: abs(lobe[0].y_wheel - yw))
            g.append(near[1] if abs(near[0].y_wheel - yw) < 0.01 else math.inf)
        return g, roll, z

    def mismatch(y: float) -> float:
        (g0, g1), _roll, _z = gaps(y)
        return float(np.clip(g0 - g1, -1.0, 1.0))

    y = optimize.brentq(mismatch, y0, y1, xtol=1e-8)
    _g, roll, z = gaps(y)
    return y, roll, z


def _slides(track: Track, lobes: dict, nodes: dict) -> tuple[list[tuple[float, float, float, tuple]], list[float]]:
    """Each fast slide of a wheel's first contact spread over :data:`SLIDE_SPREAD` of the
    table's argument: an interval of the nodes ``lobes`` (shift -> the lobes of both wheels;
    ``nodes``: shift -> (roll, height)) whose first contact stays the same gap minimum while
    its contact angle changes by more than :data:`SLIDE_ANGLE`, at least half of it within
    :data:`SLIDE_WIDTH` (S1002 on 60E1 1:40: 35° → 70° within 2 µm of shift at ±6.259 mm),
    found by bisection on the angle; a node goes at the argument SLIDE_SPREAD / 2 below and
    above it. Returns (the nodes to add:
    shift [m], roll [rad], height [m], their lobes; the shifts of the nodes between them, to
    drop)."""
    from railti.model.wheel_rail.conicity import rigid_contact

    ys = sorted(lobes)
    datum = track.nominal_radius
    add, drop = [], []
    for c in range(2):
        slots = _track_slots([lobes[y][c] for y in ys])
        for k in range(len(ys) - 1):
            j = _first_slot(slots[k])
            if j != _first_slot(slots[k + 1]):
                continue                        # a jump: its node is there already
            g0, g1 = (slots[m][j][0][0].contact_angle for m in (k, k + 1))
            if abs(g1 - g0) <= SLIDE_ANGLE:
                continue
            (a, roll_a, ga), (b, roll_b, gb) = (ys[k], nodes[ys[k]][0], g0), (ys[k + 1], nodes[ys[k + 1]][0], g1)
            while b - a > SLIDE_WIDTH:
                y = 0.5 * (a + b)
                roll, _z, left, right = rigid_contact(track, y, roll_a)
                g = (left, right)[c].contact_angle
                if (g - 0.5 * (g0 + g1)) * (g1 - g0) < 0.0:
                    a, roll_a, ga = y, roll, g
                else:
                    b, roll_b, gb = y, roll, g
            if abs(gb - ga) <= 0.5 * SLIDE_ANGLE:
                continue                        # a gradual turn, not a slide
            # the shifts at the argument ± SLIDE_SPREAD / 2 from the slide, interpolated
            # between the nodes (with the slide's bracket: the argument is steep beyond it)
            u = np.array(ys[:k + 1] + [a, b] + ys[k + 1:])
            arg = u + datum * np.array([nodes[y][0] for y in ys[:k + 1]] + [roll_a, roll_b]
                                       + [nodes[y][0] for y in ys[k + 1:]])
            mid = a + datum * roll_a
            ends = np.interp([mid - 0.5 * SLIDE_SPREAD, mid + 0.5 * SLIDE_SPREAD], arg, u)
            for y, guess in zip(ends, (roll_a, roll_b)):
                roll, z, _left, _right = rigid_contact(track, float(y), guess)
                add.append((float(y), roll, z, _node_lobes(track, float(y), roll, z)))
            drop.extend(y for y in ys if ends[0] < y < ends[1] and y not in drop)
    return add, drop


def _lobes(track: Track, pose: Pose, vertical: float, y: float, side: str) -> list[tuple[Patch, float, float]]:
    """Potential contact patches of a (left-type) wheel at ``pose``: (patch, vertical gap
    [m] at ``vertical``, prominence [m]), at most N_PATCHES, the closest first."""
    found = search_contacts(track, pose, step=_SEARCH_STEP, window=GAP_WINDOW)
    if not found:
        raise SolverError(f"contact table: no contact point on the {side} wheel at lateral shift {y * 1e3:.2f} mm")
    locus = found[0].locus
    g = np.where(np.isfinite(locus.gap), locus.gap, np.inf)
    out = []
    for p in found:
        i = int(np.clip(np.searchsorted(locus.y_w, p.y_wheel), 1, g.size - 2))
        i = i - 1 + int(np.argmin(g[i - 1:i + 2]))
        out.append((p, p.gap0 + vertical, _prominence(g, i, p.gap0)))
    out.sort(key=lambda lobe: lobe[1])
    deepest = out[0][0]
    if not (deepest.A > 0.0 and deepest.B > 0.0):
        raise SolverError(f"contact table: non-Hertzian contact (A = {deepest.A:.3g}, B = {deepest.B:.3g} 1/m) "
                          f"at lateral shift {y * 1e3:.2f} mm, {side} wheel; reduce contact.lateral_range")
    keep = [out[0]] + [lobe for lobe in out[1:] if lobe[0].B > _MIN_B_OVER_A * lobe[0].A]
    return keep[:N_PATCHES]


def _prominence(g: np.ndarray, i: int, g_min: float) -> float:
    """Prominence [m] of the gap minimum g_min at sample i of the sampled gap g (inf where the
    wheel slice has no contact): over both sides, the lowest of r · max(1, r / o), with r the
    saddle's height above this minimum and o its height above the neighbouring minimum on
    that side (the saddle the maximum towards it). For the shallower of two minima this is
    the height of their saddle above it (the depth of overlap at which their regions merge),
    which vanishes where it folds away; the deeper one's grows as r² / o, without bound where
    its neighbour folds (o → 0: the deeper minimum is then alone, NO_SADDLE), and equals the
    shallower one's where the two swap depth (o = r): the caps stay continuous through the
    swaps and the folds of the lobes. NO_SADDLE where the gap rises to the end of the locus
    on both sides."""
    best = NO_SADDLE
    n = g.size
    for d in (-1, 1):
        j = i
        while 0 <= j + d < n and g[j + d] >= g[j] and np.isfinite(g[j + d]):
            j += d
        if not (0 <= j + d < n) or not np.isfinite(g[j + d]) or j == i:
            continue                          # rises to the end, or runs off the rail: no saddle
        k = j
        while 0 <= k + d < n and g[k + d] <= g[k]:
            k += d
        rise, other = g[j] - g_min, g[j] - g[k]
        if other > 0.0:
            best = min(best, rise * max(1.0, rise / other))
    return float(best)


def _track_slots(lobes: list[list]) -> list[list]:
    """Assign the lobes of every table node to N_PATCHES slots so that a patch keeps its slot
    from node to node (matched by the nearest wheel coordinate y_w; minima do not cross).
    Returns per node per slot (lobe, exists); an empty slot takes the lobe of its nearest
    node where the slot is filled (or the node's first lobe) with exists = False."""
    n = len(lobes)
    assign: list[list] = []
    last: list = [None] * N_PATCHES          # y_w of each slot at the previous node (None: empty)
    for k in range(n):
        best, best_cost = None, math.inf
        for perm in permutations(range(N_PATCHES), len(lobes[k])):
            cost = 0.0
            for lobe, j in zip(lobes[k], perm):
                cost += abs(lobe[0].y_wheel - last[j]) if last[j] is not None else 0.05
            if cost < best_cost:
                best, best_cost = perm, cost
        row = [None] * N_PATCHES
        for lobe, j in zip(lobes[k], best):
            row[j] = lobe
        assign.append(row)
        last = [lobe[0].y_wheel if lobe is not None else None for lobe in row]
    out = []
    for k in range(n):
        row = []
        for j in range(N_PATCHES):
            if assign[k][j] is not None:
                row.append((assign[k][j], True))
                continue
            near = [m for m in sorted(range(n), key=lambda m: (abs(m - k), m)) if assign[m][j] is not None]
            row.append((assign[near[0]][j] if near else lobes[k][0], False))
        out.append(row)
    return out


def _row(lobe: tuple[Patch, float, float], exists: bool, sign: float, material: ContactMaterial) -> np.ndarray:
    """The table columns (TABLE_COLUMNS) of one patch slot."""
    p, gap, prominence = lobe
    h = hertz.solve_approach(p.A, p.B, _HERTZ_REF_APPROACH, material)
    cg = math.cos(p.contact_angle)
    cap = min(CAP_FACTOR * prominence * cg, CAP_LIMIT) if exists else 0.0
    return np.array([sign * p.point[1], p.point[2], p.contact_angle, p.rolling_radius, p.y_rail, p.y_wheel,
                     p.A, p.B, h.normal_force / _HERTZ_REF_APPROACH ** 1.5,
                     h.a / _HERTZ_REF_APPROACH ** 0.5, h.b / _HERTZ_REF_APPROACH ** 0.5,
                     max(gap, 0.0) * cg, cap, p.rolling_radius * math.tan(p.contact_angle)])


@dataclass
class RailInputs:
    """What the track contributes at each wheel (nw, 2): rail offsets dy, dz [m] (lateral,
    vertical, in the wheelset's track frame) and their rates vy, vz [m/s]; extra normal
    approach from the surfaces is computed by the contact model itself."""

    dy: np.ndarray
    dz: np.ndarray
    vy: np.ndarray
    vz: np.ndarray

    @classmethod
    def zero(cls, nw: int) -> "RailInputs":
        z = np.zeros((nw, 2))
        return cls(z, z.copy(), z.copy(), z.copy())


RailProvider = Callable[[float, WheelsetKinematics], RailInputs]
SurfaceProvider = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass
class ContactDetail:
    """The last evaluation, per wheel (nw, 2): normal force N [N] (sum over the wheel's
    patches), approach δ [m] (the equivalent approach 3N / (2 Σ_k dN_k/dδ_k) of the touching
    patches, dN_k/dδ_k = 3N_k/(2δ_k) at their Hertz approaches δ_k, so that 3N/(2δ) is the
    wheel's contact stiffness, an upper bound where a patch is beyond its cap; with one patch
    its approach; the largest patch approach, ≤ 0, when lifted off), semi-axes a, b [m], contact angle γ [rad]
    and y_rail [m] of the dominant patch (largest normal force), p0 [Pa] the largest of the
    patches, in_contact (any patch); inside (the table's argument lies within it); tangential
    (nw, 2, 3) Fx, Fy, Mz of the dominant patch in its contact frame.

    Per patch (nw, 2, N_PATCHES) where given: patch_normal [N], patch_approach [m] (Hertz approach δ_H),
    patch_p0 [Pa], patch_contact_angle [rad], patch_in_contact; patch_point (…, 3) [m] in the
    track frame, patch_creepage (…, 3) (ξ, η, φ [1/m]), patch_tangential (…, 3) Fx, Fy [N],
    Mz [N m] in the patch's contact frame; patch_power [W] the frictional power dissipated in
    each patch (the tangential theory's: FASTSIM's sum over its elements, the analytic
    theories' −V (Fx ξ + Fy η + Mz φ)) and power (nw, 2) [W] its sum over the wheel's patches;
    shift (nw, 2) [m] the lateral shift of each wheel relative to its rail, argument (nw, 2) [m]
    the table's argument it was read at (the shift plus datum · roll: its profile datum's)."""

    normal: np.ndarray
    approach: np.ndarray
    a: np.ndarray
    b: np.ndarray
    p0: np.ndarray
    contact_angle: np.ndarray
    y_rail: np.ndarray
    in_contact: np.ndarray
    inside: np.ndarray
    tangential: np.ndarray      # (nw, 2, 3) Fx, Fy, Mz in the contact frame
    patch_normal: np.ndarray | None = None
    patch_approach: np.ndarray | None = None
    patch_p0: np.ndarray | None = None
    patch_contact_angle: np.ndarray | None = None
    patch_in_contact: np.ndarray | None = None
    patch_point: np.ndarray | None = None
    patch_creepage: np.ndarray | None = None
    patch_tangential: np.ndarray | None = None
    power: np.ndarray | None = None
    patch_power: np.ndarray | None = None
    shift: np.ndarray | None = None     # (nw, 2) [m] each wheel's lateral shift relative to its rail
    argument: np.ndarray | None = None  # (nw, 2) [m] the table's argument: shift + datum · roll


@dataclass
class StageTimes:
    """Accumulated wall time [s] of the contact stages; ``fused``: of the fused RK4 stages and
    ends of steps (:mod:`railti.model.run.fused_stage`: kinematics, rails, contact and ẏ on
    fixed buffers), which evaluate the contact too (``calls`` counts them)."""

    geometry: float = 0.0
    normal: float = 0.0
    tangential: float = 0.0
    calls: int = 0
    fused: float = 0.0


def _fused_fastsim(chosen, material: ContactMaterial, friction: Friction) -> dict | None:
    """The settings of :class:`railti.kernels.table_fastsim.TableFastsim` that solve the
    patches as the theory ``chosen``'s batch does (FASTSIM on its fixed grid with Kalker's three
    flexibilities, blended or not, and its spin offset and pressure scale:
    :func:`railti.model.contact.tangential.fastsim.solve_batch`), or None for any other theory
    or option (the weighted flexibility, strips of an element size: its batch then runs in Python)."""
    o = getattr(chosen, "options", {})
    if chosen.name != "fastsim" or chosen.element_size is not None or N_PATCHES != 2 \
            or o.get("flexibility") not in ("three", "blended"):
        return None
    from railti.model.contact.tangential import kalker
    from railti.model.contact.tangential.fastsim import SPIN_OFFSETS

    table = kalker.table_at_nu(material.nu)
    return dict(ratios=table.ratios, inverse=table.inverse, lo=table.lo, hi=table.hi, G=material.G,
                mu=friction.static, grid=tuple(chosen.grid), scale=tuple(chosen.scale),
                bound=1.0 if o["traction_bound"] == "elliptic" else 0.0, offset=SPIN_OFFSETS[o["spin_offset"]],
                scaled=1.0 if o["pressure_scale"] == "grid" else 0.0,
                blend=1.0 if o["flexibility"] == "blended" else 0.0)


# [m] a wheelset's centre this far from a rail irregularity's support: its contacts (a few cm
# ahead or behind at most) are outside it (checked after the launch all the same)
SUPPORT_MARGIN = 1.0
_S3 = WHEEL_SIGNS[None, :, None]               # wheel sign s per (wheelset, wheel, patch)
_WHEEL_INDEX = np.arange(2)
_IN_BUFFERS = ("the last evaluation is in the kernels' buffers",)    # TabulatedContact._pending of a fused stage
_CROSS_A = np.array([1, 2, 0, 2, 0, 1])         # a × b = a[A] b[B] over the first three minus the last
_CROSS_B = np.array([2, 0, 1, 1, 2, 0])


def _patch_sum(x: np.ndarray) -> np.ndarray:
    """x.sum(axis=-1) of non-negative patch values (no −0.0: the sign of a zero sum is the only
    difference), as one addition for two patch slots (a reduction's call costs ≈ 3 µs)."""
    return x[..., 0] + x[..., 1] if x.shape[-1] == 2 else x.sum(axis=-1)


def _patch_max(x: np.ndarray) -> np.ndarray:
    """x.max(axis=-1) (the same numbers), as one np.maximum for two patch slots."""
    return np.maximum(x[..., 0], x[..., 1]) if x.shape[-1] == 2 else x.max(axis=-1)


class TabulatedContact:
    """The table-based contact model; see the module docstring.

    ``rails(t, kin) -> RailInputs`` gives the rail offsets and rates (None: ideal rigid rails;
    a provider with a method ``into(t, kin, dy, dz, vy, vz)`` writes the same numbers into the
    (nw, 2) arrays given instead, which :meth:`evaluate` uses);
    ``rail_irregularity(x (nw,2,P), y_rail (nw,2,P), side (nw,2,P)) -> N_irr [m]`` (x the track
    distance of the contact, kin.station + the wheelset's x + the patch's lead) and
    ``wheel_irregularity(alpha (nw,2,P), wheelset (nw,2,P), side) -> R_irr [m]`` add surface
    irregularities (None: ideal); both are elementwise, any array shape (:meth:`evaluate`
    passes views of its fixed buffers: valid during the call only). ``rail_support`` (k, 2):
    start [m] and length [m] of the track-distance intervals outside which rail_irregularity
    is zero (u = x − start with 0 < u < length inside; None: it may be non-zero anywhere): an
    evaluation whose contacts are all outside them skips the provider (the table kernels,
    FASTSIM and the sums then run as one launch). ``mu`` the friction coefficient or a
    :class:`~railti.model.contact.friction.Friction` (a slip-velocity law for FASTSIM, its
    memory over ``time_step`` [s]: :mod:`railti.model.wheel_rail.table_friction`, with
    ``slope_reduction`` (k0, α∞, β) or None; :meth:`end_step` after each time step's last
    evaluation); ``fastsim_grid`` (nx, ny).
    """

    def __init__(self, table: ContactTable, material: ContactMaterial, *, tangential: str = "fastsim",
                 mu: float = DEFAULT_MU, fastsim_grid: tuple[int, int] = (20, 20),
                 rails: RailProvider | None = None, rail_irregularity: SurfaceProvider | None = None,
                 wheel_irregularity: SurfaceProvider | None = None, rail_support: np.ndarray | None = None,
                 time_step: float | None = None, slope_reduction=None):
        if tangential not in TANGENTIAL:
            raise InputError(f"contact.tangential must be one of {TANGENTIAL}, got {tangential!r}")
        grid = tuple(int(n) for n in fastsim_grid)
        try:
            friction = Friction.of(mu)
        except InputError as exc:
            raise InputError(f"contact.mu: {exc}") from None
        self.table = table
        self.material = material
        self.tangential = tangential
        self.mu = friction.static
        self.grid = grid
        # the theory's batch for the patches in contact, bound here once (BatchSolve)
        chosen = theory(tangential, grid=grid)
        self.friction = None    # railti.model.wheel_rail.table_friction.TableFriction: a law's state
        if isinstance(friction, (FrictionLaw, FrictionAcrossProfile)) or slope_reduction is not None:
            from railti.model.wheel_rail.table_friction import TableFriction

            if chosen.name != "fastsim" or chosen.element_size is not None:
                raise InputError(f"contact.tangential = {tangential!r}: a friction law or slope reduction "
                                 "is solved by FASTSIM on its grid only")
            self.friction = TableFriction(friction, time_step=time_step, grid=grid, scale=tuple(chosen.scale),
                                           G=material.G, slope_reduction=slope_reduction, slots_per_wheel=N_PATCHES)
            self._options = chosen._kernel_options()
        else:
            self._creep = chosen.batch(material, friction)
        # FASTSIM as its batch solves it, in the kernel after the table's (None: the batch)
        self._fastsim = _fused_fastsim(chosen, material, friction)
        self._fused = None      # railti.kernels.table_fastsim.TableFastsim, built with the kernels
        # False: FASTSIM's batch in Python and the table kernels' separate launches always (the
        # reference of the one-launch kernels, which give the same numbers to the bit)
        self.fused = True
        self._power = None      # (nw, 2, P) patch power [W] of the last evaluate, built with the kernels
        self.rails = rails
        self.rail_irregularity = rail_irregularity
        self.wheel_irregularity = wheel_irregularity
        self.rail_support = None if rail_support is None else [(float(s0), float(length))
                                                               for s0, length in np.reshape(rail_support, (-1, 2))]
        self.times = StageTimes()
        self._last: ContactDetail | None = None
        self._pending: tuple | None = None
        self._index = None
        self._sums = None       # railti.kernels.wheel_sums.WheelSums, built on first use
        self._kernel = None     # railti.kernels.contact_table.TableContact, built on first use
        self._inputs = self._rails_in = self._shift_out = self._surface_in = None   # views of its buffers

    def end_step(self) -> None:
        """After a time step's last evaluation: a friction law's memory of it for the next
        step's (:meth:`railti.model.wheel_rail.table_friction.TableFriction.commit`)."""
        if self.friction is not None:
            self.friction.commit()

    def forget_friction(self) -> None:
        """A friction law's memory cleared (a run's start: steady μ)."""
        if self.friction is not None:
            self.friction.forget()

    def patch_mu(self) -> np.ndarray | None:
        """μ (nw, 2, P) of each patch slot in the last evaluation with a friction law (μ_s where
        not in contact; a copy), None with Coulomb μ (``mu``)."""
        if self.friction is None or self.friction.slip_law is None or not self.friction.memory.size:
            return None
        return self.friction.memory[1].reshape(-1, 2, N_PATCHES).copy()

    @property
    def last(self) -> ContactDetail | None:
        """The :class:`ContactDetail` of the last evaluation (built when first asked for: the
        intermediate Runge–Kutta stages never are; :meth:`evaluate` keeps it in its buffers
        until the next evaluation starts, so after an evaluation that raised it is None
        unless it was asked for before)."""
        if self._last is None and self._pending is _IN_BUFFERS:       # a fused stage's (stage_done)
            self._pending = (*self._wheel_forces(self._sums.out, self._sums.pick, self._kernel.approach > 0.0),
                             None, None, (None, None), None)
        if self._last is None and self._pending is not None:
            forces, pick, pk, approach, (shift, argument), power = self._pending
            if pk is None:          # the kernels' buffers, still those of the last evaluation
                pk, approach = self._kernel.pk.copy(), self._kernel.approach.copy()
                shift, argument = (a.copy() for a in self._shift_out)
                power = self._power.copy()
            lo, hi = self.table.ends
            self._last = self._detail(forces, pick, pk, approach, (argument >= lo) & (argument <= hi), power)
            self._last.shift, self._last.argument = shift, argument
        return self._last

    @last.setter
    def last(self, value: ContactDetail | None) -> None:
        self._last, self._pending = value, None

    def patch_geometry(self) -> dict[str, np.ndarray] | None:
        """Per patch (nw, 2, P) of the last :meth:`evaluate`, read from the kernels' buffers
        (valid until the next evaluation; copies): semi-axes a, b [m], normal [N], creepage
        (…, 3), contact_angle [rad], in_contact, y_rail and y_wheel [m] (profile coordinates),
        rolling_radius R [m], x [m] the track distance of the contact, alpha [rad] the wheel's
        material angle there — what a wear map of the rail and of the wheel needs; with a
        friction law "mu", each slot's μ (:func:`railti.model.wheel_rail.table_friction.recorder_rows`).
        None before the first evaluation."""
        g = self._kernel
        if g is None:
            return None
        R, P, m = PATCH_ROW, N_PATCHES, len(TABLE_COLUMNS)
        pk = g.pk
        rows, _pc = self.table.interpolate(self._shift_out[1])       # (nw, 2, 3 + P m + 1)
        patch_cols = rows[..., 3:3 + P * m].reshape(rows.shape[:2] + (P, m))
        x, _y_rail, alpha = (self._surface_in[k] for k in range(3))
        mu = self.patch_mu()
        return ({} if mu is None else {"mu": mu}) | dict(a=pk[..., R.a].copy(), b=pk[..., R.b].copy(), normal=pk[..., R.normal].copy(),
                    creepage=pk[..., _CREEPAGE].copy(), contact_angle=pk[..., R.contact_angle].copy(),
                    in_contact=g.approach > 0.0, y_rail=pk[..., R.y_rail].copy(),
                    y_wheel=patch_cols[..., _C["y_wheel"]].copy(),
                    rolling_radius=patch_cols[..., _C["rolling_radius"]].copy(), x=x.copy(), alpha=alpha.copy())

    @staticmethod
    def _detail(forces, pick, pk, approach, inside, power) -> ContactDetail:
        """The ContactDetail of an evaluation: its forces, the dominant patches' rows ``pick``
        (nw, 2, len(PATCH_ROW)), the patch rows ``pk`` (nw, 2, P, len(PATCH_ROW)), the Hertz
        approaches δ_H (nw, 2, P), ``inside`` (nw, 2) (the argument within the table) and the patch
        power (nw, 2, P) [W]."""
        R = PATCH_ROW
        normal, gamma = pk[..., R.normal], pk[..., R.contact_angle]
        in_contact = approach > 0.0
        depth = np.maximum(approach, 0.0)
        # equivalent approach 3N / (2 dN/dδ), dN_k/dδ_k = 3N_k / (2δ_k)
        stiff = _patch_sum(np.divide(normal, depth, out=np.zeros_like(normal), where=in_contact))
        any_on = forces.in_contact
        eq = np.where(any_on, forces.normal / np.where(any_on, stiff, 1.0), _patch_max(approach))
        a, b = pk[..., R.a], pk[..., R.b]
        p0 = (1.5 / math.pi) * normal / np.where(in_contact, a * b, 1.0)
        return ContactDetail(
            normal=forces.normal, approach=eq, a=pick[..., R.a], b=pick[..., R.b], p0=_patch_max(p0),
            contact_angle=pick[..., R.contact_angle], y_rail=pick[..., R.y_rail], in_contact=any_on,
            inside=inside, tangential=pick[..., _FORCES], patch_normal=normal, patch_approach=approach,
            patch_p0=p0, patch_contact_angle=gamma, patch_in_contact=in_contact,
            patch_point=pk[..., _POINT], patch_creepage=pk[..., _CREEPAGE], patch_tangential=pk[..., _FORCES],
            power=power.sum(axis=-1), patch_power=power)

    def evaluate(self, kin: WheelsetKinematics) -> ContactForces:
        """The contact forces of the wheelsets at ``kin`` (see the module docstring).

        The table look-up, approach, creepages and contact points run as one serial Taichi
        launch, Hertz as a second (:mod:`railti.kernels.contact_table`), the surface
        irregularity providers (if any) between the two, FASTSIM and the per-wheel sums
        (:mod:`railti.kernels.wheel_sums`) after, all on fixed buffers; with FASTSIM on its
        fixed grid (the default), FASTSIM and the sums are one launch
        (:mod:`railti.kernels.table_fastsim`: the same numbers as the batch, to the bit; the
        batch in Python where an ellipse leaves Kalker's table; the stage "tangential" then
        includes the sums). The same formulas as :meth:`evaluate_reference`, which the tests
        compare it with (equal to rounding)."""
        t0 = time.perf_counter()
        V = kin.speed
        if not V > 0.0:
            raise InputError(f"contact: the creepages need a running speed > 0 m/s, got {V:g}")
        pos = kin.position
        nw = pos.shape[0]
        if N_PATCHES != 2:          # the per-wheel sums' kernel sums two patch slots per wheel
            return self.evaluate_reference(kin)
        if self._last is None and self._pending is not None and (self._pending is _IN_BUFFERS
                                                                  or self._pending[2] is None):
            self._pending = None    # the buffers are about to change: a detail not asked for is gone
        g = self._kernel
        if g is None or g.wheels.shape[0] != nw or self._sums.pk is not g.pk:
            g = self._build_kernels(nw)
        pos_in, ang_in, om_in, va_in, station_in, dy_in, dz_in, vy_in, vz_in, head = self._inputs
        pos_in[...] = pos
        ang_in[...] = kin.angles
        om_in[...] = kin.omega
        va_in[...] = kin.velocity_abs
        station_in[...] = kin.station
        surfaces = self.rail_irregularity is not None or self.wheel_irregularity is not None
        # nothing between the table kernels: all of it in one launch
        fused = self._fused if self.fused else None
        whole = fused is not None and (not surfaces or self._clear_of_surfaces(kin))
        head[0] = V
        head[1] = 1.0 / V
        head[2] = 1.0 if surfaces and not whole else 0.0
        into = getattr(self.rails, "into", None)
        if into is not None:      # the provider writes into the buffers itself
            into(kin.time, kin, dy_in, dz_in, vy_in, vz_in)
        elif self.rails is not None:
            rails = self.rails(kin.time, kin)
            dy_in[...] = rails.dy
            dz_in[...] = rails.dz
            vy_in[...] = rails.vy
            vz_in[...] = rails.vz
        else:
            self._rails_in[...] = 0.0
        if whole:
            t1 = t2 = time.perf_counter()
            done = fused.evaluate(V)
            if surfaces and self._surfaces_touched():      # a contact in a support after all: again
                whole = False
                head[2] = 1.0
        if not whole:
            g.geometry()
            if surfaces:
                x, y_rail, alpha, irr = self._surface_in
                irr[...] = self._surface_values(x, y_rail, alpha)
            t1 = time.perf_counter()

            g.normal()
            t2 = time.perf_counter()
            done = fused is not None and fused(V)     # FASTSIM and the sums in one launch

        pk, approach = g.pk, g.approach
        in_contact = approach > 0.0
        if done:
            t3 = time.perf_counter()
            forces, pick = self._wheel_forces(self._sums.out, self._sums.pick, in_contact)
        else:
            self._tangential_in_contact(pk, in_contact, V, self._power)
            t3 = time.perf_counter()
            forces, pick = self._per_wheel(pk, approach, in_contact, g.trig)    # reads its buffers in place
        self._pending = (forces, pick, None, None, (None, None), None)     # the detail from the buffers, if asked for
        self._last = None
        self._count(t0, t1, t2, t3)
        return forces

    def stage_buffers(self, nw: int) -> tuple | None:
        """The buffers of the one-launch evaluation (:meth:`evaluate`'s ``whole`` path) for nw
        wheelsets, built if needed, in the order of :func:`railti.kernels.table_fastsim._evaluate`'s
        arguments (table, wheels, patches, pk, approach, trig, sums, pick, power, work, kalker,
        settings), and the
        view the wheels' angular velocity (nw, 3) is written to; None where that path cannot
        take this model (another theory or FASTSIM option, a friction law, wheel
        out-of-roundness, a rail irregularity without its support, :attr:`fused` off): the
        fused RK4 stage (:mod:`railti.model.run.fused_stage`) then leaves the stage to the
        general path. Valid until the kernels are rebuilt (compare ``_kernel``)."""
        from railti.kernels.table_fastsim import _evaluate

        if not self.fused or self._fastsim is None or self.friction is not None or N_PATCHES != 2 \
                or self.wheel_irregularity is not None \
                or (self.rail_irregularity is not None and self.rail_support is None):
            return None
        g = self._kernel
        if g is None or g.wheels.shape[0] != nw or self._sums.pk is not g.pk:
            g = self._build_kernels(nw)
        fused = self._fused
        if fused is None or fused._whole is None or fused._whole.kernel is not _evaluate:
            return None
        s = self._sums
        arrays = (g.table, g.wheels, g.patches, s.pk, s.approach, s.trig, s.out, s.pick, self._power, fused.work,
                  fused.kalker, fused.settings)
        return arrays, self._inputs[2]

    def stage_done(self, seconds: float) -> None:
        """Book a fused RK4 stage's evaluation (its buffers hold it): ``times`` (``fused``,
        ``calls``) and :attr:`last` (built from the buffers when asked for)."""
        self._pending, self._last = _IN_BUFFERS, None
        self.times.fused += seconds
        self.times.calls += 1

    def forces_done(self, seconds: float) -> ContactForces:
        """The ContactForces of an evaluation the fused path made in the buffers (the end of a
        step), booked as :meth:`evaluate` books its own (``times.fused``, ``calls``, :attr:`last`)."""
        forces, pick = self._wheel_forces(self._sums.out, self._sums.pick, self._kernel.approach > 0.0)
        self._pending, self._last = (forces, pick, None, None, (None, None), None), None
        self.times.fused += seconds
        self.times.calls += 1
        return forces

    def _clear_of_surfaces(self, kin: WheelsetKinematics) -> bool:
        """True when only the rail irregularity is given, with its ``rail_support``, and every
        wheelset's centre is more than :data:`SUPPORT_MARGIN` from each interval of it."""
        if self.wheel_irregularity is not None or self.rail_support is None:
            return False
        lam = kin.station + kin.position[:, 0]
        lo, hi = float(lam.min()), float(lam.max())
        return all(hi <= s0 - SUPPORT_MARGIN or lo >= s0 + length + SUPPORT_MARGIN   # False for NaN
                   for s0, length in self.rail_support)

    def _surfaces_touched(self) -> bool:
        """Whether a contact of the last launch lies inside ``rail_support`` (or is not finite),
        by the provider's own test on u = x − start."""
        x = self._surface_in[0]
        lo, hi = float(x.min()), float(x.max())
        return not all(hi - s0 <= 0.0 or lo - s0 >= length for s0, length in self.rail_support)

    def _tangential_in_contact(self, pk: np.ndarray, in_contact: np.ndarray, V: float,
                               power: np.ndarray) -> None:
        """The tangential forces (columns fx, fy, mz of ``pk``, (nw, 2, P, len(PATCH_ROW))) and
        the frictional power (``power`` (nw, 2, P) [W], zero where lifted off) of the patches in
        contact, all in one call of the theory's batch."""
        on = in_contact.reshape(-1).nonzero()[0]
        flat_power = power.reshape(-1)
        flat_power[:] = 0.0
        if on.size:
            R = PATCH_ROW
            flat = pk.reshape(-1, len(R))
            rows = flat.take(on, axis=0)
            if self.friction is None:
                totals = self._creep(rows[:, R.a], rows[:, R.b], rows[:, R.normal], rows[:, _CREEPAGE], V)
            else:
                self.friction.ensure(flat.shape[0])
                totals = self.friction.solve(on, rows, V, self.material, self._options)
            flat[on, _FORCES] = totals[:, :3]
            flat_power[on] = totals[:, 3]
        elif self.friction is not None:
            self.friction.ensure(flat_power.size)[1] = self.friction.static

    def _count(self, t0: float, t1: float, t2: float, t3: float) -> None:
        """Add one evaluation's stage times [s] to ``times``: geometry t0–t1 and from t3 on,
        normal t1–t2, tangential t2–t3."""
        tm = self.times
        tm.geometry += (t1 - t0) + (time.perf_counter() - t3)
        tm.normal += t2 - t1
        tm.tangential += t3 - t2
        tm.calls += 1

    def _build_kernels(self, nw: int):
        """The per-wheel sums (:class:`railti.kernels.wheel_sums.WheelSums`) and the table
        kernels (:class:`railti.kernels.contact_table.TableContact`) for nw wheelsets, the
        latter writing the sums' input buffers; the table's columns gathered in the kernel's
        order (the same numbers); ``_inputs`` the views the inputs are written to."""
        from railti.kernels import contact_table as kt
        from railti.kernels.wheel_sums import WheelSums

        rows, P, m = self.table.rows, N_PATCHES, len(TABLE_COLUMNS)
        # the kernel's head (roll, vertical, lateral) is the table rows' too
        cols = [0, 1, 2] + [3 + p * m + _C[name] for p in range(P) for name in kt.COLUMNS]
        self._sums = WheelSums(nw)
        self._power = np.zeros((nw, 2, N_PATCHES))
        g = kt.TableContact(rows[..., cols], self.table.argument, nw, pk=self._sums.pk,
                            approach=self._sums.approach, trig=self._sums.trig, datum=self.table.datum)
        W, w0 = kt.WHEEL, g.wheels[:, 0]
        self._inputs = (w0[:, W.span("x", "z")], w0[:, W.span("roll", "yaw")], w0[:, W.span("wx", "wz")],
                        w0[:, W.span("vx", "vz")], w0[:, W.station],
                        *(g.wheels[..., getattr(W, name)] for name in ("rail_dy", "rail_dz", "rail_vy", "rail_vz")),
                        g.wheels[0, 0, W.span("speed", "surfaces")])
        self._rails_in = g.wheels[..., W.span("rail_dy", "rail_vz")]
        self._shift_out = (g.wheels[..., W.shift], g.wheels[..., W.argument])
        self._surface_in = tuple(g.patches[getattr(kt.PATCH, name)] for name in ("x", "y_rail", "alpha", "irregularity"))
        if self._fastsim is not None:
            from railti.kernels.table_fastsim import TableFastsim

            sums = self._sums
            law = {} if self.friction is None else dict(law=self.friction.law,
                                                          memory=self.friction.ensure(nw * 2 * N_PATCHES),
                                                          strip_mu=self.friction.strip_mu)
            self._fused = TableFastsim(sums.pk, sums.approach, sums.trig, sums.out, sums.pick, self._power,
                                       contact=g, **self._fastsim, **law)
        self._kernel = g
        return g

    def _surface_values(self, x: np.ndarray, y_rail: np.ndarray, alpha: np.ndarray) -> np.ndarray:
        """N_irr + R_irr [m] (nw, 2, P) from the providers at the contacts' track distances
        x, rail profile coordinates y_rail and wheel angles alpha (nw, 2, P) (the kernel's)."""
        shape = x.shape
        if self._index is None or self._index[0].shape != shape:
            self._index = (np.broadcast_to(_S3, shape), np.broadcast_to(np.arange(shape[0])[:, None, None], shape))
        side, wheelset = self._index
        out = 0.0
        if self.rail_irregularity is not None:
            out = self.rail_irregularity(x, y_rail, side)
        if self.wheel_irregularity is not None:
            out = out + self.wheel_irregularity(alpha, wheelset, side)
        return out

    def evaluate_reference(self, kin: WheelsetKinematics) -> ContactForces:
        """:meth:`evaluate` in NumPy (the per-wheel sums by :meth:`_per_wheel_reference`):
        the tests' oracle. Updates ``times`` and ``last`` like :meth:`evaluate`."""
        t0 = time.perf_counter()
        V = kin.speed
        if not V > 0.0:
            raise InputError(f"contact: the creepages need a running speed > 0 m/s, got {V:g}")
        pos, ang = kin.position, kin.angles
        nw = pos.shape[0]
        P = N_PATCHES
        s = _S3
        rails = self.rails(kin.time, kin) if self.rails is not None else RailInputs.zero(nw)
        shift = pos[:, 1:2] - rails.dy                      # each wheel's shift from its rail
        argument = shift + self.table.datum * ang[:, 0:1]   # ... at its profile's datum
        vals, _ = self.table.interpolate(argument)
        roll_t, z_t, y_t = vals[..., 0], vals[..., 1], vals[..., 2]
        T, R = TABLE_COLUMNS, PATCH_ROW
        c = vals[..., 3:-1].reshape(nw, 2, P, len(T))
        # per patch the kernels' row (PATCH_ROW): a, b, γ, y_rail, creepage, tangential, point, N
        pk = np.empty((nw, 2, P, len(R)))
        gamma = c[..., T.contact_angle]
        pk[..., R.contact_angle] = gamma
        pk[..., R.y_rail] = c[..., T.y_rail]
        # trig (nw, 2, P, 3): −s sin γ, cos γ, s sin γ (the normal's y, z and t₂'s z)
        trig = np.empty((nw, 2, P, len(TRIG)))
        cg = np.cos(gamma, out=trig[..., TRIG.n_z])
        sg = np.sin(gamma)
        ssg = np.multiply(s, sg, out=trig[..., TRIG.t2_z])
        np.negative(ssg, out=trig[..., TRIG.n_y])
        arm = c[..., T.point_y] - y_t[..., None]            # e: contact point from the centre
        rel_z = c[..., T.point_z] - z_t[..., None]          # −h
        d_y = (shift - y_t)[..., None]
        d_z = (pos[:, 2:3] - rails.dz - z_t)[..., None]
        d_roll = (ang[:, 0:1] - roll_t)[..., None]
        psi = ang[:, 2, None, None]
        # L = R tan γ / (cos φ + s tan γ sin φ) − s e (the roll tilts the circle's tangent)
        lead = c[..., T.lead] / (1.0 + ang[:, 0, None, None] * ssg / cg) - s * arm
        x_c = (s * psi) * lead
        approach = ((0.5 * psi * psi) * sg * lead + d_y * ssg) - d_z * cg - d_roll * (arm * cg + ssg * rel_z) \
            - c[..., T.gap]
        if self.rail_irregularity is not None or self.wheel_irregularity is not None:
            approach = approach + cg * self._surfaces(kin, c, x_c)
        approach = hertz_approach(approach, c[..., T.cap])
        in_contact = approach > 0.0
        depth = np.maximum(approach, 0.0)

        # rigid slip of the wheel at each contact point relative to the rail surface, over V
        rel_z += d_roll * arm
        om, va, inv_v = kin.omega, kin.velocity_abs, 1.0 / V
        wx, wy, wz = om[:, 0, None, None], om[:, 1, None, None], om[:, 2, None, None]
        slip_y = (va[:, 1:2] - rails.vy)[..., None] + wz * x_c - wx * rel_z
        slip_z = (va[:, 2:3] - rails.vz)[..., None] + wx * arm - wy * x_c
        np.multiply(va[:, 0, None, None] + wy * rel_z - wz * arm, inv_v, out=pk[..., R.xi])
        np.multiply(slip_y * cg + slip_z * ssg, inv_v, out=pk[..., R.eta])
        np.multiply(wz * cg - wy * ssg, inv_v, out=pk[..., R.phi])
        np.add(pos[:, 0, None, None], x_c, out=pk[..., R.x])
        np.add(pos[:, 1, None, None], arm, out=pk[..., R.y])
        np.add(pos[:, 2, None, None], rel_z, out=pk[..., R.z])
        t1 = time.perf_counter()

        sqrt_d = np.sqrt(depth)
        normal = np.multiply(c[..., T.cN] * depth, sqrt_d, out=pk[..., R.normal])
        np.multiply(c[..., T.span("ca", "cb")], sqrt_d[..., None], out=pk[..., _AB])
        t2 = time.perf_counter()

        pk[..., _FORCES] = 0.0
        power = np.empty((nw, 2, P))
        self._tangential_in_contact(pk, in_contact, V, power)
        t3 = time.perf_counter()

        forces, pick = self._per_wheel_reference(pk, normal, approach, in_contact, trig)
        self._pending = (forces, pick, pk, approach, (shift, argument), power)
        self._last = None
        self._count(t0, t1, t2, t3)
        return forces

    def _surfaces(self, kin: WheelsetKinematics, c: np.ndarray, x_c: np.ndarray) -> np.ndarray:
        """Vertical surface irregularity N_irr + R_irr [m] at each patch (nw, 2, P)."""
        shape = x_c.shape
        if self._index is None or self._index[0].shape != shape:
            self._index = (np.broadcast_to(_S3, shape), np.broadcast_to(np.arange(shape[0])[:, None, None], shape))
        side, wheelset = self._index
        out = 0.0
        if self.rail_irregularity is not None:
            out = self.rail_irregularity((kin.station + kin.position[:, 0])[:, None, None] + x_c,
                                         c[..., TABLE_COLUMNS.y_rail], side)
        if self.wheel_irregularity is not None:
            alpha = (kin.angles[:, 1] - 0.5 * math.pi)[:, None, None] + x_c / c[..., TABLE_COLUMNS.rolling_radius]
            out = out + self.wheel_irregularity(alpha, wheelset, side)
        return out

    def _per_wheel(self, pk, approach, in_contact, trig) -> tuple[ContactForces, np.ndarray]:
        """:meth:`_per_wheel_reference` in one Taichi launch
        (:mod:`railti.kernels.wheel_sums`; the same formulas, the tests compare the two). The arrays returned are views of one fresh copy per call.
        In :meth:`evaluate` the arrays given are the sums' own input buffers (written by the
        table kernels), copied onto themselves."""
        nw = pk.shape[0]
        if N_PATCHES != 2:          # the kernel sums two patch slots per wheel
            return self._per_wheel_reference(pk, pk[..., PATCH_ROW.normal], approach, in_contact, trig)
        if self._sums is None or self._sums.pk.shape[0] != nw:
            from railti.kernels.wheel_sums import WheelSums

            self._sums = WheelSums(nw)
        out, pick = self._sums(pk, approach, trig)
        return self._wheel_forces(out, pick, in_contact)

    @staticmethod
    def _wheel_forces(out, pick, in_contact) -> tuple[ContactForces, np.ndarray]:
        """ContactForces and the dominant patches' rows of the sums' buffers ``out``
        (nw, 2, len(WHEEL_OUT)) and ``pick`` (nw, 2, len(PATCH_ROW)) (views of one fresh copy of
        each); in_contact (nw, 2, P)."""
        out, pick = out.copy(), pick.copy()
        return ContactForces(force=out[..., _WHEEL_FORCE], moment=out[..., _WHEEL_MOMENT],
                             point=out[..., _WHEEL_POINT], normal=out[..., WHEEL_OUT.normal],
                             creepage=pick[..., _CREEPAGE], in_contact=in_contact[..., 0] | in_contact[..., 1]), pick

    @staticmethod
    def _per_wheel_reference(pk, normal, approach, in_contact, trig) -> tuple[ContactForces, np.ndarray]:
        """Sum the two patches of each wheel: ContactForces at the wheel's contact point (the
        patches' points weighted by their vertical loads N cos γ; the dominant patch's when
        lifted off), and the dominant patch's row of ``pk`` (nw, 2, len(PATCH_ROW)) (largest normal force,
        or largest approach when lifted off). ``trig`` (nw, 2, 2, 3): −s sin γ, cos γ, s sin γ.
        ``normal`` (nw, 2, 2) the patches' normal forces (``pk[..., PATCH_ROW.normal]``). The
        NumPy formulation of :meth:`_per_wheel` (its tests' oracle)."""
        tang, point = pk[..., _FORCES], pk[..., _POINT]
        key = np.where(in_contact, normal, approach - 1.0)
        second = key[..., 1] > key[..., 0]                   # patch 1 dominant
        pick = np.where(second[..., None], pk[:, :, 1], pk[:, :, 0])
        # patch force F_x e_x + F_y t₂ + N n, t₂ = (0, cos γ, s sin γ), n = (0, −s sin γ, cos γ)
        force = np.empty(point.shape)
        force[..., 0] = tang[..., 0]
        n_yz = normal[..., None] * trig[..., _N_YZ]
        np.add(tang[..., 1, None] * trig[..., _T2_YZ], n_yz, out=force[..., 1:3])
        weight = n_yz[..., 1]                                # vertical load N cos γ of each patch
        w1 = weight[..., 1]
        wsum = weight[..., 0] + w1
        # reference point p0 + t (p1 − p0); the moments of the patch forces about it sum to
        # (p1 − p0) × [(1 − t) F1 − t F0]
        t = np.divide(w1, wsum, out=second.astype(float), where=wsum > 0.0)[..., None]
        p0 = point[:, :, 0]
        d = point[:, :, 1] - p0
        f1 = force[:, :, 1]
        total_force = force[:, :, 0] + f1
        g = f1 - t * total_force
        cross = d[..., _CROSS_A] * g[..., _CROSS_B]          # d × g = cross[:3] − cross[3:]
        moment = cross[..., :3] - cross[..., 3:]
        # plus the patches' spin moments Mz n: (0, −Σ Mz s sin γ, Σ Mz cos γ)
        mz = tang[..., 2, None] * trig[..., _N_YZ]
        moment[..., 1:3] += mz[:, :, 0] + mz[:, :, 1]
        d *= t
        d += p0
        return ContactForces(force=total_force, moment=moment, point=d, normal=normal[..., 0] + normal[..., 1],
                             creepage=pick[..., _CREEPAGE], in_contact=in_contact[..., 0] | in_contact[..., 1]), pick
