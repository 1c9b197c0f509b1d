"""TANG: the tangential contact problem of Kalker's exact theory (paper §5.2.4, Eq. 47).

On the contact area C found by NORM, the tangential traction p_t = (p_x, p_y) [Pa] and the
slip S (per step, [m]) satisfy, element by element,

    S = W + A p_t(t) − B p_t(t − dt)                                         (paper Eq. 47 · dt)
    adhesion:  S = 0,              |p_t| ≤ μ_s p_n
    slip:      p_t = −μ_k p_n S/|S|

with A the influence of the current tractions and B that of the previous step, evaluated at the
position the material occupied then (x + dq, dq = V dt the rolling distance per step). Three
problems share this form:

* shift (Cattaneo, transient without rolling): W = rigid shift, B = A, previous traction given;
* steady rolling: W = (ξ − φ y, η + φ (x + dq/6))·dq (CONTACT's offset of the spin term,
  :data:`SPIN_OFFSET`, also in transient rolling), p_t(t − dt) = p_t(t), so the operator is A − B;
  with dq = dx (CONTACT's "DQ = DX" of its steady Gauss–Seidel solver) this is the backward
  difference of the traction along x;
* transient rolling: one step of size dq from a previous state.

Solver: an active-set Newton method in the spirit of Kalker's TANG and of Zhao, Vollebregt &
Oosterlee (2015). Unknowns are the tractions of the adhesion elements and the traction angles
of the slip elements; each Newton step is one GMRES solve on FFT mat-vecs, preconditioned by
the inverse FFT spectrum of A (and, for steady rolling, the strip sum that inverts the
difference along x, FASTSIM's idea, and on the slip elements a forward substitution along
the strips with the leading neighbour's influence); between steps elements whose traction
exceeds the bound move to slip and slip elements whose slip runs along their traction return
to adhesion (:mod:`railti.model.contact.tangential.tang_solver`).
Johnson's approximation: tangential tractions do not feed back into the normal problem.

Sign convention (DESIGN.md §3): tractions and forces are those of the rail on the wheel; a
positive creepage gives a negative force, as in CONTACT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from railti.errors import InputError
from railti.kernels.tang_operators import BlockToeplitz, PeriodicBlockInverse
from railti.model.contact.friction import Friction, FrictionLaw
from railti.model.contact.grid import Grid
from railti.model.contact.halfspace import halfspace
from railti.model.contact.normal.norm import NormalSolution
from railti.model.contact.tangential.prescribed import solve_for
from railti.model.contact.tangential.tang_direction import (check_chi, flip, mirror_creepage,
                                                            mirror_normal, mirror_tangential)
from railti.model.contact.tangential.tang_friction import solve_law
from railti.model.contact.tangential.tang_solver import Problem, solve_active_set
from railti.model.materials import ContactMaterial


@dataclass(frozen=True)
class TangentialSolution:
    """Solution of TANG (SI; arrays (nx, ny)).

    px, py: tractions [Pa]; sx, sy: slip per step [m] (shift, transient) — for steady rolling
    the relative slip velocity S/dq [-]; adhesion, slip: bool masks; fx, fy [N], mz [N m]
    (about the grid origin); frictional_power [W] (≥ 0, dissipated; needs the rolling speed,
    0 for shift problems); n_adhesion, n_slip; iterations: outer active-set iterations;
    linear_iterations: total inner GMRES iterations (mat-vecs; both on the solve's own grid:
    the coarse-grid start of a cold steady solve is not counted); creepage (ξ, η, φ) or shift
    (wx, wy) as solved for or given; residual: max |S| in adhesion relative to the largest |S|.
    mu: the friction coefficient per element (nx, ny) of the bound μ·p_n when it varies (a
    :class:`~railti.model.contact.friction.FrictionLaw`; outside the contact area the value the
    material carries, relaxing towards μ_s: the memory's state), else None; friction_iterations: the
    outer iterations over that bound (1 for a profile, 0 for Coulomb).
    """

    grid: Grid
    px: np.ndarray
    py: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    adhesion: np.ndarray
    slip: np.ndarray
    fx: float
    fy: float
    mz: float
    frictional_power: float
    n_adhesion: int
    n_slip: int
    iterations: int
    linear_iterations: int
    residual: float
    creepage: tuple[float, float, float] | None = None
    shift: tuple[float, float] | None = None
    mu: np.ndarray | None = None
    friction_iterations: int = 0

    @property
    def traction(self) -> np.ndarray:
        """|p_t| [Pa], shape (nx, ny)."""
        return np.hypot(self.px, self.py)


#: default tolerance on the slip residual (max |S| in adhesion, |S·t| in slip, relative to the
#: largest slip). 1e-6 would leave forces within ~1e-7 μFn with 20 % fewer GMRES iterations, but
#: the CONTACT reference tests ask for symmetry to 1e-9 Fn and inverted creepages to 1e-8
TOL = 1e-8


# -- problem set-up ---------------------------------------------------------------------------

def _check(normal: NormalSolution, material: ContactMaterial):
    if not isinstance(normal, NormalSolution):
        raise InputError("TANG needs the NormalSolution of NORM on the same grid")
    if normal.n_contact == 0:
        raise InputError("TANG: the normal problem has no contact area")


@lru_cache(maxsize=16)
def _mesh(grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """grid.mesh() of a grid, kept (read-only): a run's patches keep their grid for many steps."""
    X, Y = grid.mesh()
    X.flags.writeable = Y.flags.writeable = False
    return X, Y


def _result(normal, px, py, Sx, Sy, adh, outer, inner, residual, *, speed=None, dq=None,
            creepage=None, shift=None, mu=None, friction_iterations=0) -> TangentialSolution:
    grid = normal.grid
    dA = grid.element_area
    X, Y = _mesh(grid)
    slip = normal.contact & ~adh
    if dq is not None:  # steady rolling: relative slip velocity
        Sx, Sy = Sx / dq, Sy / dq
    power = 0.0
    if speed is not None and dq is not None:
        power = -float(np.sum(px * Sx + py * Sy)) * dA * speed
    return TangentialSolution(
        grid=grid, px=px, py=py, sx=Sx, sy=Sy, adhesion=adh.copy(), slip=slip,
        fx=float(px.sum() * dA), fy=float(py.sum() * dA),
        mz=float(np.sum(X * py - Y * px) * dA), frictional_power=power,
        n_adhesion=int(adh.sum()), n_slip=int(slip.sum()), iterations=outer,
        linear_iterations=inner, residual=residual, creepage=creepage, shift=shift, mu=mu,
        friction_iterations=friction_iterations)


# -- the window of a solve --------------------------------------------------------------------

# the problem is cut to the bounding box of the contact area when that box holds at most this
# share of the grid (FFTs of a quarter of the size; a smaller gain does not pay for the
# operators of a new window shape)
_WINDOW_SHARE = 0.6
_MARGIN = 0.1  # the box widened by this share of its size each side (and >= 1 element)


@dataclass(frozen=True)
class _Window:
    """Rows si and columns sj of the grid that hold the problem, and their sub-grid."""

    si: slice
    sj: slice
    grid: Grid

    @classmethod
    def around(cls, grid: Grid, mask: np.ndarray) -> "_Window":
        box = grid.box(mask, (0, 0))
        if box is None:
            return cls(slice(0, grid.nx), slice(0, grid.ny), grid)
        nx, ny = box[0].stop - box[0].start, box[1].stop - box[1].start   # the tight box
        if nx * ny > _WINDOW_SHARE * grid.size:
            return cls(slice(0, grid.nx), slice(0, grid.ny), grid)
        si, sj = grid.box(mask, (max(int(_MARGIN * nx), 1), max(int(_MARGIN * ny), 1)))
        return cls(si, sj, grid.part(si, sj))

    def cut(self, a: np.ndarray) -> np.ndarray:
        """The window of a field (..., nx, ny)."""
        return a[..., self.si, self.sj]

    def embed(self, a: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
        """A window field (..., wx, wy) back on the grid, zero outside."""
        out = np.zeros(a.shape[:-2] + shape, dtype=a.dtype)
        out[..., self.si, self.sj] = a
        return out

    def state(self, previous, shape: tuple[int, int]):
        """(p, slip) of a previous TangentialSolution on a grid of ``shape`` cut to the window
        (warm start); None without one, or when it lies on a grid of another shape."""
        if previous is None or previous.px.shape != shape:
            return None
        return np.stack([self.cut(previous.px), self.cut(previous.py)]), self.cut(previous.slip)


def _solve(normal: NormalSolution, window: _Window, friction, operators, W, initial, tol,
           start=None, mu_field=None):
    """The active-set solve on the window; operators = (L, inverse, transport, coupling) of
    :class:`Problem`; start: (p, slip) on the window to begin from without ``initial``;
    mu_field: μ per element on the window (see :class:`Problem`).
    Returns (px, py, Sx, Sy, adhesion, outer, inner, residual) on the full grid."""
    prob = Problem(window.cut(normal.contact), window.cut(normal.pressure), friction,
                   operators[0], W, *operators[1:], mu_field=mu_field)
    shape = normal.grid.shape
    state = window.state(initial, shape)
    if state is None and start is not None:
        state = start() if callable(start) else start
    p, S, adh, outer, inner, res = solve_active_set(prob, state, tol)
    p, S = window.embed(p, shape), window.embed(S, shape)
    return p[0], p[1], S[0], S[1], window.embed(adh, shape), outer, inner, res


def _solve_any(normal: NormalSolution, window: _Window, friction, operators, W, initial, tol,
               start=None, *, dt=None, steady=False, dq=0.0, previous=None, law=None):
    """:func:`_solve` for any friction: a :class:`FrictionLaw` through the outer iteration of
    :mod:`~railti.model.contact.tangential.tang_friction` (dt [s] the time of a step, steady:
    memory along x, previous: the state whose μ the memory starts from, law: the keywords
    law_tol / max_iterations of :func:`~railti.model.contact.tangential.tang_friction.solve_law`). Returns (out, extra)
    with extra the mu / friction_iterations keywords of :func:`_result`."""
    if not isinstance(friction, FrictionLaw):
        return _solve(normal, window, friction, operators, W, initial, tol, start), {}

    def run(mu, state):
        begin = start if state is None else (window.cut(state[0]), window.cut(state[1]))
        return _solve(normal, window, friction, operators, W, initial if state is None else None,
                      tol, begin, mu_field=window.cut(mu))

    law = dict(law or {})
    first = law.pop("start", "previous")
    s0 = None  # the first estimate of the slip velocity (CONTACT's INISLP, module tang_friction)
    start_state = initial if initial is not None and initial.px.shape == normal.grid.shape else None
    if first == "above" and dt:
        s0 = np.full(normal.grid.shape, dq / dt)
    elif first == "previous" and start_state is not None and dt:
        per_step = dq if steady else 1.0  # steady solutions hold S/dq, transient ones S
        s0 = np.hypot(start_state.sx, start_state.sy) * per_step / dt
    elif first not in ("previous", "below", "above"):
        raise InputError(f"TANG: law start must be 'previous', 'below' or 'above', got {first!r}")
    out, mu, its = solve_law(friction, normal.grid, normal.contact, run, dt=dt, steady=steady,
                             previous_mu=getattr(previous, "mu", None), dq=dq, s0=s0, **law)
    return out, {"mu": mu, "friction_iterations": its}


_TT = ("xx", "xy", "yy")


@lru_cache(maxsize=32)
def _steady_operator(grid: Grid, material: ContactMaterial, dq: float):
    """(operators of :class:`Problem`, from_normal) of steady rolling: L = A − B(dq) with the
    difference kernels, the periodic inverse of A and the strip sums (L ≈ A D with D the
    backward difference along x: L⁻¹ ≈ D⁻¹ A⁻¹); from_normal(p_n) = (A − B)_tn p_n stacked
    (2, nx, ny). Grids of one shape share one entry: pass it with its corner at the origin."""
    from railti.kernels.convolution import FFTConvolution

    A = halfspace(grid, material)
    B = halfspace(grid, material, (dq, 0.0))
    diff = {c: A.kernels[c] - B.kernels[c] for c in _TT}
    L = BlockToeplitz(*(diff[c] for c in _TT), grid.shape)
    inverse = PeriodicBlockInverse(*(A.kernels[c] for c in _TT), grid.shape)
    # the leading neighbour's influence (offset −dx along x)
    coupling = tuple(float(diff[c][grid.nx - 2, grid.ny - 1]) if grid.nx > 1 else 0.0
                     for c in ("xx", "yy"))
    tn = {c: A.kernels[c] - B.kernels[c] for c in A.kernels if c in ("xn", "yn")}
    tn_conv = FFTConvolution(tn, grid.shape) if tn else None

    def from_normal(pn):
        if tn_conv is None:
            return np.zeros((2,) + grid.shape)
        P = tn_conv.spectrum(pn)
        return np.stack([tn_conv.apply_spectrum("xn", P), tn_conv.apply_spectrum("yn", P)])

    return (L, inverse, True, coupling), from_normal


@lru_cache(maxsize=32)
def _tangential_operator(grid: Grid, material: ContactMaterial):
    """Operators of :class:`Problem` for shift and transient problems (L = A_tt, no strip
    sums), cached per grid shape (corner at the origin)."""
    A = halfspace(grid, material)
    kernels = [A.kernels[c] for c in _TT]
    return BlockToeplitz(*kernels, grid.shape), PeriodicBlockInverse(*kernels, grid.shape), False, (0.0, 0.0)


@lru_cache(maxsize=32)
def _previous_operator(grid: Grid, material: ContactMaterial, dq: float) -> BlockToeplitz:
    """B_tt of transient rolling (the influence at x + dq) as a :class:`BlockToeplitz` on a
    grid of one shape (corner at the origin): B p(t − dt) by the split FFTs of the Newton
    steps' mat-vecs."""
    B = halfspace(grid, material, (dq, 0.0))
    return BlockToeplitz(*(B.kernels[c] for c in _TT), grid.shape)


#: CONTACT's offset of the spin term in rolling problems, in units of the rolling step dq:
#: the lateral rigid slip is η + φ (x + dq/6) (m_sdis.f90 set_tang_rhs: hs1%vy =
#: cphi (x − spinxo + cos(chi) dq facphi) + ceta, facphi = 1/6, "offset 1/6 dq used in rolling
#: problems", kincns_init). O(dq): it vanishes as the grid is refined, and matters where the
#: spin dominates (the centred Manchester wheelset, spin only: 3 % of FS at dq = 0.2 mm).
SPIN_OFFSET = 1.0 / 6.0


def _rigid_slip(grid: Grid, creepage, spin_field=None, dq: float = 0.0, window=None) -> np.ndarray:
    """(ξ − φ y, η + φ (x + dq·SPIN_OFFSET)) per element [-], stacked (2, nx, ny); dq the
    rolling step [m] (0: no offset); spin_field (nx, ny) [1/m] overrides a uniform φ;
    window: a :class:`_Window` of the grid to return only its part (2, wx, wy)."""
    xi, eta, phi = creepage
    X, Y = _mesh(grid)
    phi_f = phi if spin_field is None else grid.check_field("spin_field", spin_field)
    if window is not None:
        X, Y = window.cut(X), window.cut(Y)
        if spin_field is not None:
            phi_f = window.cut(phi_f)
    return np.stack([xi - phi_f * Y, eta + phi_f * (X + dq * SPIN_OFFSET)])


def _check_creepage(creepage):
    try:
        values = tuple(float(c) for c in creepage)
    except (TypeError, ValueError):
        raise InputError(f"TANG: creepage must be (xi, eta, phi), got {creepage!r}") from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise InputError(f"TANG: creepage must be three finite numbers (xi, eta, phi [1/m]), got {creepage!r}")
    return values


#: a cold steady solve on a window of at least this many elements each way starts from the
#: solution of the same problem on the grid of 2 × 2 elements (to :data:`_COARSE_TOL`), which
#: places most of the slip area: the Newton steps of the partition search run where they are
#: cheap (Hertz, ξ = 1e-3: 64² 8 → 6 fine steps, 128² 12 → 7; at 48² the coarse solve costs
#: about what it saves, below it more); only with μ_s = μ_k (a unique solution)
_COARSE_MIN = 40
_COARSE_TOL = 1e-3  # (1e-2 to 1e-4 gave the same fine steps)


def _coarse_start(grid: Grid, contact, pressure, material, friction, creepage, spin_field, dq):
    """(p (2, nx, ny), slip (nx, ny)) on ``grid`` (a window, corner in place) from steady
    rolling on its coarse grid of 2 × 2 elements (pressure averaged over each block, rolling
    step 2·dq), each coarse element's state copied to its elements; recursive while the
    coarse grid is large enough."""
    nx, ny = grid.shape
    cx, cy = (nx + 1) // 2, (ny + 1) // 2

    def coarse(a):  # block means of the last two axes, zero-padded to even counts
        pad = np.zeros(a.shape[:-2] + (2 * cx, 2 * cy))
        pad[..., :nx, :ny] = a
        return pad.reshape(a.shape[:-2] + (cx, 2, cy, 2)).mean(axis=(-3, -1))

    cgrid = Grid(grid.x0, grid.y0, 2 * grid.dx, 2 * grid.dy, cx, cy)
    cp = coarse(np.where(contact, pressure, 0.0))
    ccontact = cp > 0.0
    cdq = 2.0 * dq
    operators, from_normal = _steady_operator(cgrid.at_origin(), material, cdq)
    spin = None if spin_field is None else coarse(spin_field)
    W = _rigid_slip(cgrid, creepage, spin, cdq) * cdq + from_normal(cp)
    start = None
    if min(cx, cy) >= _COARSE_MIN:
        start = _coarse_start(cgrid, ccontact, cp, material, friction, creepage, spin, cdq)
    prob = Problem(ccontact, cp, friction, operators[0], W, *operators[1:])
    p, _S, adh, _outer, _inner, _res = solve_active_set(prob, start, _COARSE_TOL)
    fine = (slice(0, nx), slice(0, ny))
    p = np.repeat(np.repeat(p, 2, axis=1), 2, axis=2)[(slice(None),) + fine]
    slip = np.repeat(np.repeat(ccontact & ~adh, 2, axis=0), 2, axis=1)[fine]
    # (the coarse slip mask copied: recomputing it from the copied tractions and the fine
    # bounds took 2–3 fine Newton steps more on Hertzian cases)
    return np.where(contact, p, 0.0), slip & contact


def solve_steady(normal: NormalSolution, material: ContactMaterial, mu, creepage, *,
                 speed: float = 1.0, dq: float | None = None, spin_field=None, initial=None,
                 tol: float = TOL, law: dict | None = None, chi: float = 0.0) -> TangentialSolution:
    """Steady rolling with creepages ``creepage`` = (ξ, η, φ) [-, -, 1/m] given.

    normal: NORM solution on the grid; mu: friction coefficient or :class:`Friction`; speed:
    rolling speed V [m/s] (only scales the frictional power); dq: rolling distance per step of
    the discretisation [m], default the element length dx as in CONTACT; spin_field: optional
    spin per element (nx, ny) [1/m] where the geometry makes it vary; initial: a previous
    solution to start from (warm start); tol: see :data:`TOL`. The solve runs on the bounding
    box of the contact area (tractions vanish outside it). mu may be a
    :class:`~railti.model.contact.friction.FrictionLaw` (μ per column, or with the slip
    velocity |S|·V/dq: then ``speed`` matters); law: its outer loop's law_tol /
    max_iterations (:mod:`~railti.model.contact.tangential.tang_friction`). chi: the rolling
    direction [°], 0 or 180 (:mod:`~railti.model.contact.tangential.tang_direction`).
    """
    _check(normal, material)
    if check_chi(chi):
        mirrored = mirror_normal(normal)
        sol = solve_steady(mirrored, material, mu, mirror_creepage(_check_creepage(creepage)),
                           speed=speed, dq=dq, spin_field=flip(spin_field, -1.0),
                           initial=mirror_tangential(initial, mirrored.grid), tol=tol, law=law)
        return mirror_tangential(sol, normal.grid)
    friction = Friction.of(mu, positive="TANG")
    creepage = _check_creepage(creepage)
    grid = normal.grid
    dq = grid.dx if dq is None else float(dq)
    if not (dq > 0 and speed > 0):
        raise InputError(f"TANG: dq and speed must be > 0, got dq={dq!r}, speed={speed!r}")
    window = _Window.around(grid, normal.contact)
    operators, from_normal = _steady_operator(window.grid.at_origin(), material, dq)
    W = _rigid_slip(grid, creepage, spin_field, dq, window) * dq \
        + from_normal(window.cut(normal.pressure))
    start = None
    # with μ_s > μ_k the problem has more than one solution (which one is reached depends on
    # the path): no coarse start there, the solution stays that of the plain start
    if min(window.grid.shape) >= _COARSE_MIN and friction.static == friction.kinetic \
            and not isinstance(friction, FrictionLaw):
        def start():
            return _coarse_start(window.grid, window.cut(normal.contact), window.cut(normal.pressure),
                                 material, friction, creepage,
                                 None if spin_field is None else window.cut(grid.check_field("spin_field", spin_field)),
                                 dq)
    out, extra = _solve_any(normal, window, friction, operators, W, initial, tol, start,
                            dt=dq / speed, steady=True, dq=dq, law=law)
    return _result(normal, *out, speed=speed, dq=dq, creepage=creepage, **extra)


def solve_shift(normal: NormalSolution, material: ContactMaterial, mu, shift, *, previous=None,
                initial=None, tol: float = TOL, previous_pressure=None) -> TangentialSolution:
    """Transient shift (Cattaneo): rigid shift ``shift`` = (wx, wy) [m] of the wheel relative
    to the rail in one step, from the ``previous`` traction state (default: no traction).

    S = w + A (p − p_previous) [m] per element. For dissimilar materials (K ≠ 0) the change of
    the pressure, from ``previous_pressure`` (nx, ny) [Pa] to the present one, adds
    A_tn (p_n − p_n,previous) (Spence's frictional compression: a load step from zero pressure
    gives zeros); without it the pressure is taken unchanged during the shift.
    """
    _check(normal, material)
    friction = Friction.of(mu, positive="TANG")
    try:
        wx, wy = (float(s) for s in shift)
    except (TypeError, ValueError):
        raise InputError(f"TANG: shift must be (wx, wy) in m, got {shift!r}") from None
    if not (math.isfinite(wx) and math.isfinite(wy)):
        raise InputError(f"TANG: shift must be finite, got {shift!r}")
    window = _window_with(normal, previous)
    space = halfspace(window.grid, material)
    W = np.stack([np.full(window.grid.shape, wx), np.full(window.grid.shape, wy)])
    if previous is not None:
        W = W - space.tangential_stacked(window.cut(np.stack([previous.px, previous.py])))
    if material.K != 0.0 and previous_pressure is not None:  # (on the whole grid: p may shrink)
        change = normal.pressure - normal.grid.check_field("previous_pressure", previous_pressure)
        W = W + window.cut(np.stack(halfspace(normal.grid, material).tangential_from_normal(change)))
    if isinstance(friction, FrictionLaw) and friction.law is not None:
        raise InputError(f"TANG: the {friction.name} friction law needs a slip velocity; a shift "
                         "has no time scale (use a steady or transient rolling problem)")
    out, extra = _solve_any(normal, window, friction, _tangential_operator(window.grid.at_origin(), material),
                            W, initial or previous, tol)
    return _result(normal, *out, shift=(wx, wy), **extra)


def _window_with(normal: NormalSolution, previous) -> _Window:
    """The window around the contact area and the support of the previous tractions."""
    mask = normal.contact
    if previous is not None:
        if previous.px.shape != normal.grid.shape:
            raise InputError("TANG: the previous state must lie on the same grid")
        mask = mask | (previous.px != 0.0) | (previous.py != 0.0)
    return _Window.around(normal.grid, mask)


def solve_transient(normal: NormalSolution, material: ContactMaterial, mu, creepage, *, dt: float,
                    speed: float, previous: TangentialSolution | None = None, spin_field=None,
                    tol: float = TOL, law: dict | None = None) -> TangentialSolution:
    """One step of transient rolling (paper Eq. 47) of duration ``dt`` [s] at speed V [m/s].

    S = c·dq + A p(t) − B p(t − dt), dq = V dt, with c the rigid slip of ``creepage`` and B the
    influence of the previous tractions (on the same grid, moving with the contact) at the
    place the material occupied one step earlier. For dissimilar materials (K ≠ 0) the normal
    pressure, taken unchanged over the step, adds (A_tn − B_tn) p_n to the slip. ``previous`` also warm-starts the solver; the
    vehicle simulation calls this once per time step. Slips in the result are per step [m].
    With a slip-velocity :class:`~railti.model.contact.friction.FrictionLaw` the memory starts
    from ``previous.mu`` (μ_s without one); law: as in :func:`solve_steady`.
    """
    _check(normal, material)
    friction = Friction.of(mu, positive="TANG")
    creepage = _check_creepage(creepage)
    if not (dt > 0 and speed > 0):
        raise InputError(f"TANG: dt and speed must be > 0, got dt={dt!r}, speed={speed!r}")
    grid = normal.grid
    if previous is not None and previous.grid != grid:
        raise InputError("TANG: the previous state must lie on the same grid")
    dq = speed * dt
    window = _window_with(normal, previous)
    origin = window.grid.at_origin()
    B = halfspace(origin, material, (dq, 0.0))
    W = _rigid_slip(grid, creepage, spin_field, dq, window) * dq
    if previous is not None:
        W = W - _previous_operator(origin, material, dq).apply(
            np.stack([window.cut(previous.px), window.cut(previous.py)]))
    if material.K != 0.0:  # pressure (unchanged over the step) acting on the tangential slip
        pn = window.cut(normal.pressure)
        W = W + np.stack(halfspace(origin, material).tangential_from_normal(pn)) \
            - np.stack(B.tangential_from_normal(pn))
    out, extra = _solve_any(normal, window, friction, _tangential_operator(origin, material),
                            W, previous, tol, dt=dt, dq=dq, previous=previous, law=law)
    res = _result(normal, *out, creepage=creepage, **extra)
    if speed:
        power = -float(np.sum(res.px * res.sx + res.py * res.sy)) * grid.element_area / dt
        object.__setattr__(res, "frictional_power", power)
    return res


# -- total force prescribed -------------------------------------------------------------------

def _no_law_with_forces(mu):
    if isinstance(mu, FrictionLaw):
        raise InputError(f"TANG: prescribed forces with friction law {mu.name!r}: not supported "
                         "(give the creepage; the force bound of a varying μ is not μ·Fn)")


def solve_steady_force(normal: NormalSolution, material: ContactMaterial, mu, *, fx=None, fy=None,
                       creepage=(0.0, 0.0, 0.0), speed: float = 1.0, dq: float | None = None,
                       spin_field=None, chi: float = 0.0, initial=None) -> TangentialSolution:
    """Steady rolling with total force(s) prescribed [N]: ξ is solved for when ``fx`` is given,
    η when ``fy`` is given; the other creepages are taken from ``creepage``; chi the rolling
    direction [°] as in :func:`solve_steady`; initial: a solution whose creepage starts the
    search (warm start, e.g. the previous outer iteration of dissimilar materials)."""
    if check_chi(chi):
        mirrored = mirror_normal(normal)
        sol = solve_steady_force(mirrored, material, mu, fx=None if fx is None else -fx, fy=fy,
                                 creepage=mirror_creepage(_check_creepage(creepage)), speed=speed,
                                 dq=dq, spin_field=flip(spin_field, -1.0),
                                 initial=mirror_tangential(initial, mirrored.grid))
        return mirror_tangential(sol, normal.grid)
    targets = {k: float(f) for k, f in ((0, fx), (1, fy)) if f is not None}
    _no_law_with_forces(mu)
    if not targets:
        raise InputError("TANG: give fx and/or fy to solve for the creepages")
    creepage = list(_check_creepage(creepage))
    bound = Friction.of(mu, positive="TANG").kinetic * normal.normal_force

    def run(values, warm, material=material):
        return solve_steady(normal, material, mu, values, speed=speed, dq=dq, spin_field=spin_field,
                            initial=warm)

    def probe_run(values, warm):
        return run(values, warm, uncoupled(material))

    warm = None
    if initial is not None and initial.creepage is not None and len(targets) == 1:
        warm = initial.creepage
    result, _ = solve_for(targets, creepage, run, bound, "TANG", warm=warm, probe_run=probe_run)
    return result


def uncoupled(material: ContactMaterial) -> ContactMaterial:
    """The material with K = 0 (itself when it has K = 0)."""
    return material if material.K == 0.0 else replace(material, K=0.0)


def solve_shift_force(normal: NormalSolution, material: ContactMaterial, mu, *, fx=None, fy=None,
                      shift=(0.0, 0.0), previous=None, previous_pressure=None) -> TangentialSolution:
    """Shift problem with total force(s) prescribed [N]: the rigid shift component(s) of the
    prescribed force(s) are solved for, the other is taken from ``shift`` [m];
    previous_pressure as in :func:`solve_shift`."""
    targets = {k: float(f) for k, f in ((0, fx), (1, fy)) if f is not None}
    _no_law_with_forces(mu)
    if not targets:
        raise InputError("TANG: give fx and/or fy to solve for the shift")
    values = [float(s) for s in shift]
    bound = Friction.of(mu, positive="TANG").kinetic * normal.normal_force

    def run(values, warm, material=material):
        return solve_shift(normal, material, mu, values, previous=previous, initial=warm,
                           previous_pressure=previous_pressure)

    def probe_run(values, warm):
        return run(values, warm, uncoupled(material))

    result, _ = solve_for(targets, values, run, bound, "TANG", probe_run=probe_run)
    return result
