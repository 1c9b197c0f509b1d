"""FASTSIM (Kalker's simplified theory) for many elliptic contact patches in one launch.

Each patch p has a uniform grid of nx × ny elements covering [−sx·a, sx·a] × [−sy·b, sy·b]
(element centres x_i = −sx·a + (i+½)dx, y_j = −sy·b + (j+½)dy). An element is in contact when
its centre lies inside the ellipse x²/a² + y²/b² < 1. Along each strip j the traction is
marched from the leading edge (x = +a, rolling direction +x) to the trailing edge:

    p_H = p_prev − dx · u,   u_x = ξ/L1 − φ y/L3,   u_y = η/L2 + φ x̄/L3,

with x̄ = x_i + f·dx, f the column ``offset``: ½ the middle of the step, or CONTACT's FACPHI
⅙ (its ``set_tang_rhs``, x + dq/6 with dq = dx); p_prev = 0 ahead of the strip's first contact
element, and the traction bound g = μ·p_bound(x, y): where |p_H| ≤ g the element adheres
(p = p_H), otherwise it slips (p = g·p_H/|p_H|). The slip velocity is
s = (V/dx)·(L1 (p − p_H)_x, L2 (p − p_H)_y); the dissipated power is −Σ p·s dA ≥ 0. The
kernels that store the grids write per element the traction, the state, this slip velocity,
the power density −p·s and the pressure (:class:`FastsimGrids`): what wear needs, from the
march itself, so no caller rebuilds the slip.

The normal pressure is p = p̂·(1 − x²/a² − y²/b²) (parabolic, the simplified theory) or
p̂·√(1 − …) (elliptic, Hertz), with the scale p̂ chosen (column ``scaled`` = 1) so that the
pressure of the contact elements sums to N exactly on the grid (Σ p dA = N): the full-slip
force is then exactly μN on any grid. With ``scaled`` = 0 p̂ is the continuous 2N/(πab) resp.
3N/(2πab), as CONTACT takes it (the grid sum then differs from N: by 1e-4 on its 48 × 44
tractcurv grid, 8e-4 on the 44 × 44 elliptic grid of its ``fastsim`` example).

Patches are the parallel loop; within a patch the strips and the march along x are serial,
so the results do not depend on the thread count. (A parallel loop over strips was measured:
its extra launch and dispatch cost more than it gains for the 1–16 patches of a time step.)
Within a patch the strips are marched in pairs (k, ny−1−k) in one loop, two independent
dependency chains side by side, which the CPU overlaps (the gain measured is in
docs/DESIGN.md §4). The totals are summed strip pair by strip pair, so they differ from a
strip-by-strip sum by rounding (≈ 1e-16 relative).

Parameter layout, ``params[p, :]`` (float64), the columns :data:`PARAMS`: a, b [m], N [N],
ξ, η, φ [1/m], μ, L1, L2, L3 [m³/N], V [m/s], sx, sy, bound (0 = parabolic, 1 = elliptic),
offset (f above), scaled (1: p̂ from the grid sum, 0: the continuous p̂), blend (1: CONTACT's
blending of L1, L2, L3 by the creepage, :func:`_blend`; the totals flx1..3 are the
flexibilities the march used).

Launch cost: a Taichi launch's fixed and per-argument costs are as large as the march of a
run-sized batch (16 patches of 20 × 20; docs/DESIGN.md §4). So every kernel takes one packed
float64 buffer ``buf`` (n, :data:`ROW`) whose columns are :data:`COLUMN`: per row the
parameters :data:`PARAMS`, the grid size nx, ny and the :data:`TOTALS` written by the kernel
(from column :data:`C_TOTALS` on); only the kernels that store the traction grids take the
grid as a second array. :func:`packed_buffer` hands out one such buffer per batch size,
reused from call to call, so a time step allocates nothing but its result.
:func:`run_packed` launches on such a buffer through :class:`railti.kernels.BoundLaunch` (a
captured launch context: no per-launch argument checks).
"""


from typing import NamedTuple

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, Columns, Relaunch, runtime
from railti.kernels import wear_laws

ti = runtime()


class FastsimGrids(NamedTuple):
    """The per-element fields of a batch, each (n, nx, ny) [i, j] = [x, y], as the kernel
    computes them in its march: the traction px, py [Pa] (of the rail on the wheel), the state
    (int32: 0 outside contact, 1 adhesion, 2 slip), the slip velocity sx, sy [m/s] of the wheel
    relative to the rail (zero unless in slip), the frictional power density
    power = −(px sx + py sy) [W/m²] (≥ 0) and the pressure [Pa] (the simplified theory's,
    scaled to N)."""

    px: np.ndarray
    py: np.ndarray
    state: np.ndarray
    sx: np.ndarray
    sy: np.ndarray
    power: np.ndarray
    pressure: np.ndarray

# per patch: the parameters (module docstring), the grid size, and the totals the kernel
# writes: fx, fy, mz, dissipated power, n_contact, n_adhesion, pressure scale p̂, the
# flexibilities the march used
PARAMS = Columns(("a", "b", "N", "xi", "eta", "phi", "mu", "L1", "L2", "L3", "V", "sx", "sy", "bound",
                  "offset", "scaled", "blend"))
TOTALS = Columns(("fx", "fy", "mz", "power", "n_contact", "n_adhesion", "peak", "flx1", "flx2", "flx3"))
# per element, the channels of the stored grid (channel first, (7, n, nx, ny))
GRID = Columns(FastsimGrids._fields)
COLUMN = Columns(PARAMS + ("nx", "ny") + TOTALS)     # the packed row: all of them
N_PARAMS = len(PARAMS)
N_TOTALS = len(TOTALS)
C_NX = COLUMN.nx
C_NY = COLUMN.ny
C_TOTALS = COLUMN.fx
ROW = len(COLUMN)


@ti.func
def _strip_range(a, ry, sx, dx, nx):
    """First and last element index of a strip inside the ellipse, |x| < a √ry."""
    half = a * ti.sqrt(ti.max(ry, 0.0))
    i_lo = ti.max(0, ti.cast(ti.ceil((sx * a - half) / dx - 0.5), ti.i32))
    i_hi = ti.min(nx - 1, ti.cast(ti.floor((sx * a + half) / dx - 0.5), ti.i32))
    if ry <= 0.0:
        i_hi = -1
    return i_lo, i_hi


#: the creepage (over the characteristic creepage) from which CONTACT's blending takes the one
#: combined flexibility alone (its simpflex: weight min(1, f/3))
BLEND_FULL = 3.0


@ti.func
def _blend(L1, L2, L3, a, b, N, mu, xi, eta, phi):
    """CONTACT's blending of the three flexibilities (``simpflex``, m_hertz.f90; Vollebregt &
    Voltr 2023): L_i + w (L_c − L_i) with the combined L_c = (ξ² + η² + (φk)²) / (ξ²/L1 + η²/L2
    + (φk)²/L3), k = (πa²/4)/(8a/3), and w = min(1, f/3), f = √((ξ² + η²)/(c_ξ² + c_η²)) over
    the characteristic creepages c_ξ = μN/(ab G C11) = 3μN L1/(8a²b), c_η likewise with L2
    (G C11 = 8a/(3 L1)); w = 0 without ξ, η (CONTACT: 1e-10/3)."""
    k = 3.0 * ti.math.pi / 32.0 * a
    spin2 = phi * phi * k * k
    xi2 = xi * xi
    eta2 = eta * eta
    creep2 = xi2 + eta2
    denom = xi2 / L1 + eta2 / L2 + spin2 / L3
    combined = L1
    if denom > 0.0:
        combined = (creep2 + spin2) / denom
    ch = 3.0 * mu * N / (8.0 * a * a * b)
    ch2 = ch * ch * (L1 * L1 + L2 * L2)
    weight = 0.0
    if creep2 > 0.0:
        weight = 1.0
        if ch2 > 0.0:
            weight = ti.min(ti.sqrt(creep2 / ch2), BLEND_FULL) / BLEND_FULL
    return L1 + weight * (combined - L1), L2 + weight * (combined - L2), L3 + weight * (combined - L3)


@ti.func
def _unit_load(a, b, sx, sy, dx, dy, nx, ny, elliptic):
    """Σ shape(r) dA over the contact elements of a patch, for a unit pressure peak."""
    total = 0.0
    for j in range(ny):
        y = -sy * b + (j + 0.5) * dy
        ry = 1.0 - y * y / (b * b)
        i_lo, i_hi = _strip_range(a, ry, sx, dx, nx)
        if elliptic > 0.5:
            for step in range(i_hi - i_lo + 1):
                x = -sx * a + (i_lo + step + 0.5) * dx
                r = ry - x * x / (a * a)
                if r > 0.0:
                    total += ti.sqrt(r)
        elif i_hi >= i_lo:
            # parabolic: Σ (ry − x_i²/a²) over i_lo..i_hi in closed form, x_i = c + i·dx
            c = -sx * a + 0.5 * dx
            n = ti.cast(i_hi - i_lo + 1, ti.f64)
            lo = ti.cast(i_lo, ti.f64)
            hi = ti.cast(i_hi, ti.f64)
            s1 = 0.5 * (hi * (hi + 1.0) - (lo - 1.0) * lo)
            s2 = (hi * (hi + 1.0) * (2.0 * hi + 1.0) - (lo - 1.0) * lo * (2.0 * lo - 1.0)) / 6.0
            total += n * ry - (n * c * c + 2.0 * c * dx * s1 + dx * dx * s2) / (a * a)
    return total * dx * dy


@ti.func
def _element(qx, qy, ux, uy, r, inside, mu_peak, elliptic, slip_x, slip_y):
    """One element of a strip's march: traction (tx, ty) from the previous element's (qx, qy),
    the rigid-slip steps ux, uy and r = 1 − x²/a² − y²/b²; state code (0 outside, 1
    adhesion, 2 slip), the dissipated power density (≥ 0) of the element, its slip velocity
    (vx, vy) [m/s] (zero unless it slips) and its pressure shape (r or √r, zero outside)."""
    tx = 0.0
    ty = 0.0
    code = 0
    work = 0.0
    vx = 0.0
    vy = 0.0
    shape = 0.0
    if inside and r > 0.0:  # r > 0 guards rounding at the strip ends
        hx = qx - ux
        hy = qy - uy
        shape = r
        if elliptic > 0.5:
            shape = ti.sqrt(r)
        bound = mu_peak * shape
        mag2 = hx * hx + hy * hy
        tx = hx
        ty = hy
        code = 1
        if mag2 > bound * bound:
            scale = bound / ti.sqrt(mag2)
            tx = hx * scale
            ty = hy * scale
            code = 2
            vx = slip_x * (tx - hx)
            vy = slip_y * (ty - hy)
            work = -(tx * vx + ty * vy)
    return tx, ty, code, work, vx, vy, shape


@ti.func
def _store(grid: ti.template(), p, i, j, tx, ty, code, vx, vy, work, pressure):
    """Element (i, j) of patch p into the channels :data:`GRID` of ``grid`` (channel first)."""
    grid[GRID.px, p, i, j] = tx
    grid[GRID.py, p, i, j] = ty
    grid[GRID.state, p, i, j] = code
    grid[GRID.sx, p, i, j] = vx
    grid[GRID.sy, p, i, j] = vy
    grid[GRID.power, p, i, j] = work
    grid[GRID.pressure, p, i, j] = pressure


@ti.func
def solve_row(p, params: ti.template(), store: ti.template(), grid: ti.template()):
    """FASTSIM of patch p, row p of the packed buffer ``params`` (columns :data:`COLUMN`):
    strips and the march along x, serial; the totals go to the row's columns TOTALS, the
    per-element fields to ``grid`` (the channels :data:`GRID`, (7, n, nx, ny)) when ``store``
    (compile-time: the kernels without it compile none of the stores). Also called by other kernels on
    rows they pack themselves (:mod:`railti.kernels.hertz_fastsim`)."""
    march(p, params, store, grid, 0, params, params)


@ti.func
def march(p, params: ti.template(), store: ti.template(), grid: ti.template(), law: ti.template(),
          coef: ti.template(), depth: ti.template(), strip_mu: ti.template() = 0):
    """:func:`solve_row` with a wear law evaluated in the march: for ``law`` (compile-time, a
    code of :data:`railti.kernels.wear_laws.LAW`; 0: none, and nothing of it is compiled) each
    slipping element's depth rate [m/s] goes to ``depth[(p·nx + i)·ny + j]`` (``depth`` 1-D,
    the C order of (n, nx, ny); elements not in slip are not written), the law's coefficients
    read from ``coef`` (:mod:`railti.kernels.wear_laws`). Returns the patch's volume rate
    Σ rate·dA [m³/s] (0 without a law). ``strip_mu`` (compile-time: 0, none): an array whose
    ``strip_mu[p, j]`` is strip j's μ in the traction bound instead of the row's μ (which then
    only blends the flexibilities)."""
    worn = 0.0
    if ti.static(law):
        # with a law, the march compiled once per pressure shape: else LLVM computes the
        # elliptic shape's square root on every element and selects, and the divider it
        # takes is what the law's own square root needs (Archard: −7 points of the solve)
        if params[p, COLUMN.bound] > 0.5:
            worn = _march(p, params, store, grid, law, coef, depth, strip_mu, 1.0)
        else:
            worn = _march(p, params, store, grid, law, coef, depth, strip_mu, 0.0)
    else:
        worn = _march(p, params, store, grid, law, coef, depth, strip_mu, params[p, COLUMN.bound])
    return worn


@ti.func
def _march(p, params: ti.template(), store: ti.template(), grid: ti.template(), law: ti.template(),
           coef: ti.template(), depth: ti.template(), strip_mu: ti.template(), elliptic):
    """:func:`march` with the pressure shape ``elliptic`` (the column ``bound``)."""
    nx = ti.cast(params[p, COLUMN.nx], ti.i32)
    ny = ti.cast(params[p, COLUMN.ny], ti.i32)
    a = params[p, COLUMN.a]
    b = params[p, COLUMN.b]
    xi = params[p, COLUMN.xi]
    eta = params[p, COLUMN.eta]
    phi = params[p, COLUMN.phi]
    mu = params[p, COLUMN.mu]
    L1 = params[p, COLUMN.L1]
    L2 = params[p, COLUMN.L2]
    L3 = params[p, COLUMN.L3]
    V = params[p, COLUMN.V]
    sx = params[p, COLUMN.sx]
    sy = params[p, COLUMN.sy]
    if params[p, COLUMN.blend] > 0.5:
        L1, L2, L3 = _blend(L1, L2, L3, a, b, params[p, COLUMN.N], mu, xi, eta, phi)
    dx = 2.0 * sx * a / nx
    dy = 2.0 * sy * b / ny
    peak = 0.0
    if params[p, COLUMN.scaled] > 0.5:
        unit = _unit_load(a, b, sx, sy, dx, dy, nx, ny, elliptic)
        if unit > 0.0:
            peak = params[p, COLUMN.N] / unit
    else:   # the continuous p̂: 2N/(πab) parabolic, 3N/(2πab) elliptic
        peak = (2.0 - 0.5 * elliptic) * params[p, COLUMN.N] / (ti.math.pi * a * b)
    # invariants, hoisted by hand (the compiler cannot: the outputs may alias params)
    uy0 = dx * eta / L2
    uy1 = dx * phi / L3
    x_offset = params[p, COLUMN.offset] * dx
    inv_a2 = 1.0 / (a * a)
    # behind a select, else LLVM sinks both divisions into the march (x²/a², dx·φ·x̄/L3 per
    # element): the divider they took is what the slip branch's square root and division
    # need (measured: the solve −6 … −9 %, the wear law in the march 6–12 points of it less)
    inv_a2 = ti.select(a > 0.0, inv_a2, 0.0)
    uy1 = ti.select(L3 > 0.0, uy1, 0.0)
    mu_peak = mu * peak
    slip_x = V / dx * L1
    slip_y = V / dx * L2
    wc = wear_laws.constants(law, coef, V)
    worn = 0.0
    fx = 0.0
    fy = 0.0
    mz = 0.0
    power = 0.0
    n_con = 0.0
    n_adh = 0.0
    # strips in pairs (k, ny−1−k): two independent marches interleaved in one loop over the
    # union of their element ranges, so that the CPU overlaps their dependency chains
    for k in range((ny + 1) // 2):
        jA = k
        jB = ny - 1 - k
        yA = -sy * b + (jA + 0.5) * dy
        yB = -sy * b + (jB + 0.5) * dy
        uxA = dx * (xi / L1 - phi * yA / L3)
        uxB = dx * (xi / L1 - phi * yB / L3)
        ryA = 1.0 - yA * yA / (b * b)
        ryB = 1.0 - yB * yB / (b * b)
        loA, hiA = _strip_range(a, ryA, sx, dx, nx)  # only elements inside the ellipse
        loB, hiB = _strip_range(a, ryB, sx, dx, nx)
        if jB == jA:                                 # the middle strip of an odd ny: once
            loB = 0
            hiB = -1
        mpA = mu_peak
        mpB = mu_peak
        if ti.static(not isinstance(strip_mu, int)):
            mpA = strip_mu[p, jA] * peak
            mpB = strip_mu[p, jB] * peak
        lo = loA
        hi = hiA
        if hiB >= loB:
            if hiA >= loA:
                lo = ti.min(loA, loB)
                hi = ti.max(hiA, hiB)
            else:
                lo = loB
                hi = hiB
        qxA = 0.0
        qyA = 0.0
        qxB = 0.0
        qyB = 0.0
        wornA = 0.0
        wornB = 0.0
        at = (p * nx + hi) * ny    # depth's index of element (hi, 0), one row less per step
        sA = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])   # Σ tx, Σ ty, Σ x ty, power, n_con, n_adh
        sB = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        for step in range(hi - lo + 1):
            i = hi - step
            x = -sx * a + (i + 0.5) * dx
            x2 = x * x * inv_a2
            uy = uy0 + uy1 * (x + x_offset)
            txA, tyA, codeA, wA, vxA, vyA, shA = _element(qxA, qyA, uxA, uy, ryA - x2, i >= loA and i <= hiA,
                                           mpA, elliptic, slip_x, slip_y)
            txB, tyB, codeB, wB, vxB, vyB, shB = _element(qxB, qyB, uxB, uy, ryB - x2, i >= loB and i <= hiB,
                                           mpB, elliptic, slip_x, slip_y)
            sA += ti.Vector([txA, tyA, x * tyA, wA, ti.cast(codeA > 0, ti.f64), ti.cast(codeA == 1, ti.f64)])
            sB += ti.Vector([txB, tyB, x * tyB, wB, ti.cast(codeB > 0, ti.f64), ti.cast(codeB == 1, ti.f64)])
            qxA = txA
            qyA = tyA
            qxB = txB
            qyB = tyB
            if ti.static(store):
                if i >= loA and i <= hiA:
                    _store(grid, p, i, jA, txA, tyA, codeA, vxA, vyA, wA, peak * shA)
                if i >= loB and i <= hiB:
                    _store(grid, p, i, jB, txB, tyB, codeB, vxB, vyB, wB, peak * shB)
            if ti.static(law):
                if codeA == 2:
                    rate = wear_laws.depth_rate(law, wc, coef, peak * shA, txA, vxA, vyA, wA)
                    depth[at + jA] = rate
                    if ti.static(not wear_laws.from_power(law)):
                        wornA += rate
                if codeB == 2:
                    rate = wear_laws.depth_rate(law, wc, coef, peak * shB, txB, vxB, vyB, wB)
                    depth[at + jB] = rate
                    if ti.static(not wear_laws.from_power(law)):
                        wornB += rate
                at -= ny
        fx += sA[0] + sB[0]
        fy += sA[1] + sB[1]
        mz += (sA[2] - yA * sA[0]) + (sB[2] - yB * sB[0])
        power += sA[3] + sB[3]
        n_con += sA[4] + sB[4]
        n_adh += sA[5] + sB[5]
        worn += wornA + wornB
    dA = dx * dy
    params[p, COLUMN.fx] = fx * dA
    params[p, COLUMN.fy] = fy * dA
    params[p, COLUMN.mz] = mz * dA
    params[p, COLUMN.power] = power * dA
    params[p, COLUMN.n_contact] = n_con
    params[p, COLUMN.n_adhesion] = n_adh
    params[p, COLUMN.peak] = peak
    params[p, COLUMN.flx1] = L1
    params[p, COLUMN.flx2] = L2
    params[p, COLUMN.flx3] = L3
    if ti.static(wear_laws.from_power(law)):
        worn = wear_laws.volume_from_power(law, wc, power)
    return worn * dA



@ti.kernel
def _fastsim_serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    ti.loop_config(serialize=True)
    for p in range(buf.shape[0]):
        solve_row(p, buf, False, buf)


@ti.kernel
def _fastsim_parallel(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    for p in range(buf.shape[0]):
        solve_row(p, buf, False, buf)


@ti.kernel
def _fastsim_grid_serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2),
                         grid: ti.types.ndarray(dtype=ti.f64, ndim=4)):
    ti.loop_config(serialize=True)
    for p in range(buf.shape[0]):
        solve_row(p, buf, True, grid)


@ti.kernel
def _fastsim_grid_parallel(buf: ti.types.ndarray(dtype=ti.f64, ndim=2),
                           grid: ti.types.ndarray(dtype=ti.f64, ndim=4)):
    for p in range(buf.shape[0]):
        solve_row(p, buf, True, grid)


# Below this many elements per launch one thread is faster: waking the thread pool costs as
# much as marching this many elements (docs/DESIGN.md §4).
SERIAL_ELEMENTS = 20_000

_BUFFERS: dict[int, np.ndarray] = {}
_LAUNCHERS: dict = {}   # (id of a packed buffer, serial) -> its BoundLaunch
# the grid kernels (serial?) -> their launcher (a new grid array every call)
_GRID_LAUNCH = {True: Relaunch(_fastsim_grid_serial), False: Relaunch(_fastsim_grid_parallel)}


def packed_buffer(n: int) -> np.ndarray:
    """The packed buffer (n, ROW) for a batch of n patches, reused across calls (one per n,
    for this thread: kernels are launched from one thread). Its contents are overwritten by
    the next launch of the same size."""
    buf = _BUFFERS.get(n)
    if buf is None:
        buf = _BUFFERS[n] = np.zeros((n, ROW))
    return buf


def run_packed(buf: np.ndarray, nx, ny) -> np.ndarray:
    """FASTSIM of the patches whose parameters are in ``buf[:, :N_PARAMS]`` (a buffer of
    :func:`packed_buffer`) on nx × ny grids (ints, or one per patch (n,)), in one launch.
    Returns a view of the totals ``buf[:, C_TOTALS:]`` (n, N_TOTALS) (see :func:`fastsim`), valid
    until the next launch."""
    n = buf.shape[0]
    if n:
        buf[:, C_NX] = nx
        buf[:, C_NY] = ny
        elements = n * nx * ny if isinstance(nx, int) and isinstance(ny, int) \
            else float(np.dot(buf[:, C_NX], buf[:, C_NY]))
        serial = elements < SERIAL_ELEMENTS
        launch = _LAUNCHERS.get((id(buf), serial))
        if launch is None or launch.arrays[0] is not buf:
            launch = _LAUNCHERS[id(buf), serial] = BoundLaunch(_fastsim_serial if serial else _fastsim_parallel, buf)
        launch()
    return buf[:, C_TOTALS:]


def checked_batch(params, nx, ny) -> tuple[np.ndarray, int, int]:
    """A batch's parameters as float64 (n, N_PARAMS) and its grid size as ints >= 1, else
    ValueError."""
    params = np.asarray(params, dtype=np.float64)
    if params.ndim != 2 or params.shape[1] != N_PARAMS:
        raise ValueError(f"params must have shape (n, {N_PARAMS}), got {params.shape}")
    nx, ny = int(nx), int(ny)
    if nx < 1 or ny < 1:
        raise ValueError(f"FASTSIM grid must have nx, ny >= 1, got {nx} x {ny}")
    return params, nx, ny


def fastsim(params: np.ndarray, nx: int, ny: int, *, store_tractions: bool = False):
    """Run FASTSIM on a batch of patches.

    params: (n, N_PARAMS) float64, the columns :data:`PARAMS` (module docstring). Returns
    ``(totals, grids)`` with totals (n, N_TOTALS), the columns :data:`TOTALS`: fx [N], fy [N],
    mz [N m], dissipated power [W], n_contact, n_adhesion, pressure scale p̂ [Pa], the
    flexibilities flx1..3 [m³/N] the march used (blended or as given), and grids
    a :class:`FastsimGrids` (px, py, state, sx, sy, power, pressure, each (n, nx, ny), written
    by the kernel in its march) or None when ``store_tractions`` is False (the kernels
    without the grids store nothing per element: the run's path).
    """
    params, nx, ny = checked_batch(params, nx, ny)
    n = params.shape[0]
    buf = packed_buffer(n)
    buf[:, :N_PARAMS] = params
    if not store_tractions:
        return run_packed(buf, nx, ny).copy(), None
    buf[:, C_NX] = nx
    buf[:, C_NY] = ny
    grid = np.zeros((len(GRID), n, nx, ny))
    if n:
        _GRID_LAUNCH[n * nx * ny < SERIAL_ELEMENTS](buf, grid)
    fields = list(grid)
    fields[GRID.state] = grid[GRID.state].astype(np.int32)
    return buf[:, C_TOTALS:].copy(), FastsimGrids(*fields)
