"""FASTSIM on a non-elliptic patch: Kalker's simplified theory marched along the strips of a
potential contact grid whose pressure is given per element (the fast normal methods KPEC
and ANALYN, :mod:`railti.model.contact.normal.kpec`, :mod:`~railti.model.contact.normal.analyn`),
as CONTACT runs FASTSIM after its BOUND = 5, 6 digits (``modif_fastsim`` in ``m_solvpt.f90``
with the traction bound μ p of every element).

The march is that of the elliptic kernel (:mod:`railti.kernels.fastsim_strips`): along each
strip y_j from the leading edge (largest x, rolling in +x) to the trailing edge

    p_H = p_prev − dx · u,   u_x = ξ/L1 − φ y/L3,   u_y = η/L2 + φ (x + f dx)/L3,

p = p_H where |p_H| ≤ μ p_n (adhesion), else p = μ p_n p_H/|p_H| (slip, slip velocity
(V/dx)(L1 (p − p_H)_x, L2 (p − p_H)_y)); p_prev is 0 ahead of a strip and after any element
outside the contact area (CONTACT restarts the strip's displacement there); f = 1/6
(CONTACT's FACPHI, the default as in FASTSIM) or 1/2. The strips are
marched in one serial launch of :mod:`railti.kernels.strip_march` (NumPy, all strips
together one grid row at a time, is its reference).

The flexibilities L1, L2, L3 are Kalker's (:func:`railti.model.contact.tangential.fastsim.flexibilities`)
for the equivalent ellipse of the contact area by Kik & Piotrowski (2008), CONTACT's
``equiv_ellipse``: the area A_c of the contact elements and its extents L × W (rows × strips
in contact) give a = √(A_c/π) √(L/W), b = √(A_c/π) √(W/L) — the same area and aspect ratio.
(The elliptic FASTSIM blends them as CONTACT's simpflex by default; this march takes the
equivalent ellipse's three, or those given.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from railti.errors import InputError
from railti.model.contact.grid import Grid
from railti.model.contact.tangential import fastsim


@dataclass(frozen=True)
class StripFastsim(fastsim.FastsimResult):
    """FASTSIM on one grid patch: a :class:`~railti.model.contact.tangential.fastsim.FastsimResult`
    (forces of the rail on the wheel in the contact frame, mz about the grid's origin; the
    fields (nx, ny) on the grid: x, y its element centres, the given pressure; params None)
    with the equivalent ellipse (a, b) [m] of its flexibilities L1, L2, L3 [m³/N]."""

    a: float = 0.0
    b: float = 0.0
    flexibility: tuple[float, float, float] = (0.0, 0.0, 0.0)


def equivalent_ellipse(grid: Grid, contact: np.ndarray) -> tuple[float, float]:
    """Kik & Piotrowski's equivalent ellipse (a, b) [m] of a contact mask (nx, ny): the
    contact area and the aspect ratio of its extents (module docstring)."""
    area = grid.element_area * int(np.count_nonzero(contact))
    rows, cols = np.flatnonzero(contact.any(axis=1)), np.flatnonzero(contact.any(axis=0))
    length = grid.dx * max(1, int(rows[-1] - rows[0] + 1) if rows.size else 1)
    width = grid.dy * max(1, int(cols[-1] - cols[0] + 1) if cols.size else 1)
    r = math.sqrt(area / math.pi)
    return r * math.sqrt(length / width), r * math.sqrt(width / length)


def solve(grid: Grid, pressure: np.ndarray, creepage, mu: float, speed: float, G: float,
          nu: float, flexibility: tuple[float, float, float] | None = None, *,
          spin_offset: str = "dx/6", reference: bool = False) -> StripFastsim:
    """FASTSIM on the pressure (nx, ny) [Pa] of ``grid`` for the creepages (ξ, η, φ)
    [-, -, 1/m], friction coefficient mu (a number, or one per strip (ny,): the bound μ_j
    p_n of strip j), rolling speed [m/s] and combined G [Pa], ν;
    ``flexibility``: (L1, L2, L3) [m³/N] to use instead of the equivalent ellipse's;
    ``spin_offset``: where along the step the spin's lateral slip is taken, as FASTSIM's
    (:data:`fastsim.SPIN_OFFSETS`: CONTACT's "dx/6" by default, or "dx/2"). The march
    is one launch of :mod:`railti.kernels.strip_march`; ``reference``: the NumPy march
    instead (its oracle)."""
    contact = pressure > 0.0
    if not contact.any():
        zeros = np.zeros(grid.shape)
        return StripFastsim(0.0, 0.0, 0.0, 0.0, 0, 0, 0, x=grid.x, y=grid.y, px=zeros,
                            py=zeros.copy(), state=np.zeros(grid.shape, np.int8),
                            pressure=pressure, sx=zeros.copy(), sy=zeros.copy(),
                            power_density=zeros.copy())
    a, b = equivalent_ellipse(grid, contact)
    if flexibility is None:
        flexibility = fastsim.flexibilities(np.array([a]), np.array([b]), G, nu)[0]
    L = tuple(float(v) for v in flexibility)
    creepage = tuple(float(c) for c in creepage)
    if spin_offset not in fastsim.SPIN_OFFSETS:
        raise InputError(f"FASTSIM spin_offset must be one of {tuple(fastsim.SPIN_OFFSETS)}, got {spin_offset!r}")
    offset = fastsim.SPIN_OFFSETS[spin_offset]
    given = pressure
    if np.ndim(mu):                 # μ per strip: the march's bound μ p_n with μ = 1 on μ_j p_n
        mu = np.asarray(mu, dtype=np.float64)
        if mu.shape != (grid.ny,):
            raise InputError(f"FASTSIM: μ per strip must have shape ({grid.ny},), got {mu.shape}")
        pressure, mu = np.ascontiguousarray(pressure * mu[None, :]), 1.0
    if reference:
        return replace(_march_numpy(grid, pressure, contact, creepage, mu, speed, a, b, L, offset), pressure=given)
    from railti.kernels import strip_march as kernel

    params = np.array([grid.x0, grid.dx, grid.y0, grid.dy, *creepage, mu, *L, speed, offset])
    fields, totals = kernel.march(pressure, params)
    F, T = kernel.FIELDS, kernel.TOTALS
    px, py, sx, sy = fields[F.px], fields[F.py], fields[F.sx], fields[F.sy]
    n_con, n_adh = int(totals[T.n_contact]), int(totals[T.n_adhesion])
    return StripFastsim(
        fx=float(totals[T.fx]), fy=float(totals[T.fy]), mz=float(totals[T.mz]),
        frictional_power=float(totals[T.power]), n_contact=n_con, n_adhesion=n_adh,
        n_slip=n_con - n_adh, x=grid.x, y=grid.y, px=px, py=py,
        state=fields[F.state].astype(np.int8), pressure=given, sx=sx, sy=sy,
        power_density=-(px * sx + py * sy), a=a, b=b, flexibility=L)


def _march_numpy(grid, pressure, contact, creepage, mu, speed, a, b, L, offset) -> StripFastsim:
    """The march in NumPy, all strips together one grid row at a time (the kernel's oracle)."""
    L1, L2, L3 = L
    xi, eta, phi = creepage
    nx, ny = grid.shape
    x, y, dx = grid.x, grid.y, grid.dx
    ux = dx * (xi / L1 - phi * y / L3)                  # (ny,)
    bound = mu * pressure
    px, py = np.zeros(grid.shape), np.zeros(grid.shape)
    state = np.zeros(grid.shape, np.int8)
    sx, sy = np.zeros(grid.shape), np.zeros(grid.shape)
    qx, qy = np.zeros(ny), np.zeros(ny)
    slip_x, slip_y = speed / dx * L1, speed / dx * L2
    for i in range(nx - 1, -1, -1):
        inside = contact[i]
        hx = qx - ux
        hy = qy - dx * (eta / L2 + phi * (x[i] + offset * dx) / L3)
        mag = np.hypot(hx, hy)
        g = bound[i]
        slips = inside & (mag > g)
        scale = np.where(slips, g / np.where(slips, mag, 1.0), 1.0)
        tx, ty = np.where(inside, hx * scale, 0.0), np.where(inside, hy * scale, 0.0)
        px[i], py[i] = tx, ty
        state[i] = np.where(slips, 2, np.where(inside, 1, 0))
        sx[i] = np.where(slips, slip_x * (tx - hx), 0.0)
        sy[i] = np.where(slips, slip_y * (ty - hy), 0.0)
        qx, qy = tx, ty
    dA = grid.element_area
    power = -(px * sx + py * sy)
    n_con = int(np.count_nonzero(contact))
    n_adh = int(np.count_nonzero(state == 1))
    return StripFastsim(
        fx=float(px.sum() * dA), fy=float(py.sum() * dA),
        mz=float((np.einsum("i,ij->", x, py) - np.einsum("j,ij->", y, px)) * dA),
        frictional_power=float(power.sum() * dA), n_contact=n_con, n_adhesion=n_adh,
        n_slip=n_con - n_adh, x=x, y=y, px=px, py=py, state=state, pressure=pressure,
        sx=sx, sy=sy, power_density=power, a=a, b=b, flexibility=(L1, L2, L3))
