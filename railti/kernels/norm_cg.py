"""The steps of NORM's bound-constrained conjugate gradients between its FFT products
(:func:`railti.model.contact.normal.norm._iterate`), on the work arrays of one grid shape.

An iteration is two launches (:class:`BoundLaunch`) around the products: after the
preconditioner, :func:`_direction` (the shift of z to zero mean on the free set, G, β and the
new search direction t); after r = A t, :func:`_step` (the step length τ, the trial pressure,
its rescaling to the force, and p, u and the free set of the next iteration). After a step cut
to p ≥ 0, u = A p is completed by :func:`_add_cut` (a few elements cut) or computed anew, and
:func:`_classify` finds the free set; :func:`_finish` gathers the solution's scalars. Each
launch is a few serial loops over the grid with the CG's scalar arithmetic between them, so
the iteration's scalars never pass through Python (every top-level loop is serialised: Taichi
would run it on its thread pool, with atomic sums). No thread pool is woken here, and no BLAS
is called (OpenBLAS threads from 10 000 entries on; on the busy 2-core machine each call waited
for the other core).

Everything a kernel reads or writes lies in one float64 array, the *arena*, so that a kernel
takes one argument: Taichi's launch costs ≈ 0.9 µs per array argument (1.4 µs with none,
12 µs with twelve, this machine), as much as the kernel's own work on a 40² grid. The arena
holds a header (the dimensions, ``par``, ``state``, the cut elements) and then the fields as
row buffers (nx, my) of :class:`railti.kernels.convolution.EvenToeplitz` (the field in
[:, :ny]; the loops touch nothing else, so ``p`` and ``t`` stay zero beyond): h the undeformed
distance [m], p the pressure [Pa], u = A p [m], g = u + h − δ [m] (written by
:func:`_classify` and, as the gap e, by :func:`_finish`; the CG reads g on the free set from pin),
pin = g on the free set, 0 elsewhere (the preconditioner's input) [m], z its output [Pa], t the search direction [Pa],
r = A t [m], free (1.0 or 0.0) the CG's free set (p > 0, or p = 0 and g < 0). Sums over the
grid run in the order Taichi's fast math gives them (vectorised where a loop stores nothing).
"""

from functools import lru_cache

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, runtime

ti = runtime()

# ``par``: the normal force F [N] (0: the approach is prescribed), the element area [m²], the
# prescribed approach [m]
FORCE, AREA, APPROACH = range(3)
# ``state``: δ of the current free set [m]; elements with p > 0, free elements, 1 if the free
# set is the last one, Σ g over it; G of the last direction (1 before the first); the step's
# outcome (OK; EXACT: the direction gives no descent, the solution is exact on the current
# set; VANISHED: no pressure is left; FRESH: the step was cut to p ≥ 0 at many elements or
# left no contact, u = A p must be computed anew; CUT: it was cut at no more than MAX_CUT
# elements, listed in ``cut``: u holds A of the uncut step, :func:`_add_cut` adds the rest);
# Σ p and Σ |Δp| of the step; the number of elements cut; after :func:`_finish`: max p,
# Σ p, the complementarity residual max(|e| on p > 0, max(−e, 0) elsewhere) [m]
(DELTA, N_ACTIVE, N_FREE, SAME, FREE_G, G_OLD, OUTCOME, P_SUM, CHANGE, N_CUT,
 P_MAX, TOTAL, WORST) = range(13)
OK, EXACT, VANISHED, FRESH, CUT = range(5)
#: the most cut elements whose influence is added element by element (N·k multiply-adds, ~1 ns
#: each, against ~28 N ns for an FFT product at 40²…512²)
MAX_CUT = 12

#: the fields of the arena, in order, after its header
FIELDS = ("h", "p", "u", "g", "pin", "z", "t", "r", "free")
H, P, U, G, PIN, Z, T, R, FREE = range(len(FIELDS))
# the header: nx, ny, my; par; state; the cut elements' indices and pressures
_DIMS = 0
_PAR = 3
_STATE = _PAR + APPROACH + 1
_CUT = _STATE + WORST + 1
_CUT_P = _CUT + MAX_CUT
#: the parameters of :func:`_hertz_start` (in) and its sums (out), after the cut elements
HERTZ_IN = ("i", "j", "dx", "dy", "sx", "sy", "A", "B", "C", "q_min", "a", "b", "p0", "reach2")
HERTZ_OUT = ("misfit", "near", "loaded", "total")
_HERTZ = _CUT_P + MAX_CUT
_HERTZ_OUT = _HERTZ + len(HERTZ_IN)
#: the level of :func:`_box` (in: c0 + c1 min h + c2 max h) and its results (out: min h, max h,
#: the first and last row and column with h below the level; rows −1 where none is)
BOX_IN = ("c0", "c1", "c2")
BOX_OUT = ("h_min", "h_max", "i_first", "i_last", "j_first", "j_last")
_BOX = _HERTZ_OUT + len(HERTZ_OUT)
_BOX_OUT = _BOX + len(BOX_IN)
_HEAD = 80  # (≥ the header's entries; fields start on a 640-byte boundary of the arena)
assert _BOX_OUT + len(BOX_OUT) <= _HEAD

F64 = ti.types.ndarray(dtype=ti.f64, ndim=1)


@ti.func
def _shape(a: ti.template()):
    """(nx, ny, my, the size nx·my of a field) from the arena's header."""
    nx, ny, my = ti.cast(a[_DIMS], ti.i32), ti.cast(a[_DIMS + 1], ti.i32), ti.cast(a[_DIMS + 2], ti.i32)
    return nx, ny, my, nx * my


@ti.func
def _free(a: ti.template(), k, size, delta):
    """free and pin of element k (offset in a field): returns (1 if free, 1 if free changed,
    g if free, g)."""
    gk = a[_HEAD + U * size + k] + a[_HEAD + H * size + k] - delta
    f = 0.0
    if a[_HEAD + P * size + k] > 0.0 or gk < 0.0:  # loaded elements and penetrating unloaded ones
        f = 1.0
    changed = f != a[_HEAD + FREE * size + k]
    a[_HEAD + FREE * size + k] = f
    v = f * gk
    a[_HEAD + PIN * size + k] = v
    return f, changed, v, gk


@ti.kernel
def _classify(a: F64):
    """δ (the mean of u + h over p > 0 for a prescribed force) and the free set at it."""
    ti.loop_config(serialize=True)
    for _ in range(1):  # one serial task: the scalars stay in registers
        nx, ny, my, size = _shape(a)
        oh, op, ou = _HEAD + H * size, _HEAD + P * size, _HEAD + U * size
        n, s = 0.0, 0.0
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                on = a[op + k] > 0.0
                n += ti.select(on, 1.0, 0.0)
                s += ti.select(on, a[ou + k] + a[oh + k], 0.0)
        delta = a[_PAR + APPROACH]
        if a[_PAR + FORCE] > 0.0 and n > 0.0:
            delta = s / n
        nf, same, sg = 0.0, 1.0, 0.0
        og = _HEAD + G * size
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                f, changed, v, gk = _free(a, k, size, delta)
                a[og + k] = gk
                nf += f
                sg += v
                if changed:
                    same = 0.0
        a[_STATE + DELTA], a[_STATE + N_ACTIVE] = delta, n
        a[_STATE + N_FREE], a[_STATE + SAME], a[_STATE + FREE_G] = nf, same, sg


@ti.kernel
def _direction(a: F64):
    """z shifted to zero mean on the free set (force prescribed), G = Σ g z there, and
    t = z + (G / G_old) t on it (t = z for a new free set), 0 elsewhere."""
    ti.loop_config(serialize=True)
    for _ in range(1):  # one serial task: the scalars stay in registers
        nx, ny, my, size = _shape(a)
        oz, opin, of, ot = _HEAD + Z * size, _HEAD + PIN * size, _HEAD + FREE * size, _HEAD + T * size
        sz, sgz = 0.0, 0.0
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                sz += a[of + k] * a[oz + k]
                sgz += a[opin + k] * a[oz + k]  # pin = g on the free set, 0 elsewhere
        shift = 0.0
        if a[_PAR + FORCE] > 0.0:
            shift = sz / a[_STATE + N_FREE]
        G_ = sgz - shift * a[_STATE + FREE_G]  # Σ g (z − shift) over the free set
        beta = 0.0
        if a[_STATE + SAME] != 0.0:
            beta = G_ / a[_STATE + G_OLD]
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                a[ot + k] = a[of + k] * (a[oz + k] - shift + beta * a[ot + k])
        a[_STATE + G_OLD] = G_


@ti.kernel
def _step(a: F64):
    """The step p − τ t along t (r = A t), rescaled to the force, cut to p ≥ 0; u and the
    free set of the next iteration unless the cut makes u = A p to be computed anew."""
    ti.loop_config(serialize=True)
    for _ in range(1):  # one serial task: the scalars stay in registers
        nx, ny, my, size = _shape(a)
        oh, op, ou, opin = _HEAD + H * size, _HEAD + P * size, _HEAD + U * size, _HEAD + PIN * size
        of, ot, orr = _HEAD + FREE * size, _HEAD + T * size, _HEAD + R * size
        force, n_free = a[_PAR + FORCE], a[_STATE + N_FREE]
        rt, rf, ts, gt = 0.0, 0.0, 0.0, 0.0
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                rk, tk = a[orr + k], a[ot + k]
                rt += rk * tk
                ts += tk
                gt += a[opin + k] * tk  # Σ g t over the free set (t = 0 elsewhere)
                rf += a[of + k] * rk
        denom = rt
        if force > 0.0:  # r = A t − its mean over the free set
            denom -= rf / n_free * ts
        outcome = OK
        if denom <= 0.0 or a[_STATE + G_OLD] <= 0.0:
            outcome = EXACT
        else:
            tau = gt / denom
            s, negative, n, su, sh = 0.0, 0.0, 0.0, 0.0, 0.0
            for i in range(nx):
                for j in range(ny):
                    k = i * my + j
                    trial = a[op + k] - tau * a[ot + k]
                    on = trial > 0.0
                    s += ti.select(on, trial, 0.0)
                    n += ti.select(on, 1.0, 0.0)
                    su += ti.select(on, a[ou + k] - tau * a[orr + k], 0.0)
                    sh += ti.select(on, a[oh + k], 0.0)
                    negative += ti.select(trial < 0.0, 1.0, 0.0)
            c, delta = 1.0, a[_PAR + APPROACH]
            if force > 0.0:
                if s > 0.0:
                    c = force / (s * a[_PAR + AREA])
                    if n > 0.0:  # the mean of u + h over the new contact
                        delta = (c * su + sh) / n
                else:
                    outcome = VANISHED
            if outcome == OK:
                with_u = negative == 0.0 and n > 0.0  # u and the free set of the next iteration
                if n == 0.0 or negative > MAX_CUT:
                    outcome = FRESH
                elif negative > 0.0:
                    outcome = CUT
                ps, change, nf, same, sg, m = 0.0, 0.0, 0.0, 1.0, 0.0, 0
                if with_u:  # the usual step: p, u and the free set, without branches
                    of, opin = _HEAD + FREE * size, _HEAD + PIN * size
                    moved = 0.0
                    for i in range(nx):
                        for j in range(ny):
                            k = i * my + j
                            old = a[op + k]
                            q = c * ti.max(old - tau * a[ot + k], 0.0)
                            uk = c * (a[ou + k] - tau * a[orr + k])
                            gk = uk + a[oh + k] - delta
                            f = ti.select(q > 0.0, 1.0, ti.select(gk < 0.0, 1.0, 0.0))  # as _free
                            change += ti.abs(q - old)
                            moved += ti.abs(f - a[of + k])
                            a[op + k] = q
                            a[ou + k] = uk
                            a[of + k] = f
                            a[opin + k] = f * gk
                    if moved > 0.0:
                        same = 0.0
                    for i in range(nx):  # the sums over what was stored (vectorised)
                        for j in range(ny):
                            k = i * my + j
                            ps += a[op + k]
                            nf += a[of + k]
                            sg += a[opin + k]
                else:
                    for i in range(nx):
                        for j in range(ny):
                            k = i * my + j
                            old = a[op + k]
                            trial = old - tau * a[ot + k]
                            q = c * ti.max(trial, 0.0)
                            a[op + k] = q
                            ps += q
                            change += ti.abs(q - old)
                            if outcome == CUT:  # A (p − τ t), the cut elements listed
                                a[ou + k] = c * (a[ou + k] - tau * a[orr + k])
                                if trial < 0.0:
                                    a[_CUT + m] = ti.cast(k, ti.f64)
                                    a[_CUT_P + m] = -c * trial  # p − c (p_old − τ t) there
                                    m += 1
                a[_STATE + P_SUM], a[_STATE + CHANGE] = ps, change
                a[_STATE + N_CUT] = ti.cast(m, ti.f64)
                if with_u:
                    a[_STATE + DELTA], a[_STATE + N_ACTIVE] = delta, n
                    a[_STATE + N_FREE], a[_STATE + SAME], a[_STATE + FREE_G] = nf, same, sg
        a[_STATE + OUTCOME] = ti.cast(outcome, ti.f64)


@ti.kernel
def _add_cut(a: F64, kernel: F64):
    """u += A (the pressure the cut added back), element by element: kernel is the flat
    (2nx−1, 2ny−1) influence kernel of the grid."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        nx, ny, my, size = _shape(a)
        ou = _HEAD + U * size
        ky = 2 * ny - 1
        for m in range(ti.cast(a[_STATE + N_CUT], ti.i32)):
            c = ti.cast(a[_CUT + m], ti.i32)
            im, jm = c // my, c % my
            v = a[_CUT_P + m]
            for i in range(nx):
                row = (i - im + nx - 1) * ky + ny - 1 - jm
                for j in range(ny):
                    a[ou + i * my + j] += v * kernel[row + j]


@ti.kernel
def _finish(a: F64):
    """The solution's scalars from p and u: δ (the mean of u + h over p > 0 for a prescribed
    force), g = u + h − δ (0 where p > 0: the gap e), max p, Σ p, the number of elements with
    p > 0 and the complementarity residual (module docstring's state)."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        nx, ny, my, size = _shape(a)
        oh, op, ou, og = _HEAD + H * size, _HEAD + P * size, _HEAD + U * size, _HEAD + G * size
        n, s, total, pmax = 0.0, 0.0, 0.0, 0.0
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                pk = a[op + k]
                on = pk > 0.0
                n += ti.select(on, 1.0, 0.0)
                s += ti.select(on, a[ou + k] + a[oh + k], 0.0)
                total += pk
                pmax = ti.max(pmax, pk)
        delta = a[_PAR + APPROACH]
        if a[_PAR + FORCE] > 0.0 and n > 0.0:
            delta = s / n
        worst = 0.0
        for i in range(nx):
            for j in range(ny):
                k = i * my + j
                e = a[ou + k] + a[oh + k] - delta
                on = a[op + k] > 0.0
                worst = ti.max(worst, ti.select(on, ti.abs(e), -e))
                a[og + k] = ti.select(on, 0.0, e)
        a[_STATE + DELTA], a[_STATE + N_ACTIVE] = delta, n
        a[_STATE + P_MAX], a[_STATE + TOTAL], a[_STATE + WORST] = pmax, total, worst


@ti.kernel
def _hertz_start(a: F64):
    """Hertz's pressure p0 √(1 − r²), r² = x²/a² + y²/b², into p, with (x, y) = ((i' − i) dx
    − sx, (j' − j) dy − sy) from element (i, j); and how far h departs from the quadratic form
    q = q_min + A x² + B y² + C x y where r² < reach²: max |q − h| there (misfit), the
    elements there (near), those with p > 0 (loaded) and Σ p (total) (HERTZ_IN, HERTZ_OUT)."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        nx, ny, my, size = _shape(a)
        oh, op = _HEAD + H * size, _HEAD + P * size
        i0, j0 = a[_HERTZ], a[_HERTZ + 1]
        dx, dy, sx, sy = a[_HERTZ + 2], a[_HERTZ + 3], a[_HERTZ + 4], a[_HERTZ + 5]
        A, B, C, q_min = a[_HERTZ + 6], a[_HERTZ + 7], a[_HERTZ + 8], a[_HERTZ + 9]
        sa, sb, p0, reach2 = a[_HERTZ + 10], a[_HERTZ + 11], a[_HERTZ + 12], a[_HERTZ + 13]
        misfit, near, loaded, total = 0.0, 0.0, 0.0, 0.0
        ia, ib = 1.0 / (sa * sa), 1.0 / (sb * sb)
        for i in range(nx):
            x = (ti.cast(i, ti.f64) - i0) * dx - sx
            xa = x * x * ia
            qx = q_min + A * x * x
            for j in range(ny):
                k = i * my + j
                y = (ti.cast(j, ti.f64) - j0) * dy - sy
                r2 = xa + y * y * ib
                q = qx + B * y * y + C * x * y
                close = r2 < reach2
                misfit = ti.max(misfit, ti.select(close, ti.abs(q - a[oh + k]), 0.0))
                near += ti.select(close, 1.0, 0.0)
                pk = 0.0
                if r2 < 1.0:
                    pk = p0 * ti.sqrt(1.0 - r2)
                    loaded += 1.0
                    total += pk
                a[op + k] = pk
        a[_HERTZ_OUT], a[_HERTZ_OUT + 1], a[_HERTZ_OUT + 2], a[_HERTZ_OUT + 3] = misfit, near, loaded, total


@ti.kernel
def _box(a: F64):
    """min h, max h and the bounding rows and columns of h < c0 + c1 min h + c2 max h
    (BOX_IN, BOX_OUT)."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        nx, ny, my, size = _shape(a)
        oh = _HEAD + H * size
        lo, hi = a[oh], a[oh]
        for i in range(nx):
            for j in range(ny):
                v = a[oh + i * my + j]
                lo = ti.min(lo, v)
                hi = ti.max(hi, v)
        level = a[_BOX] + a[_BOX + 1] * lo + a[_BOX + 2] * hi
        i0, i1, j0, j1 = -1, -1, ny, -1
        for i in range(nx):
            first, last = ny, -1
            for j in range(ny):
                below = a[oh + i * my + j] < level
                first = ti.min(first, ti.select(below, j, ny))
                last = ti.max(last, ti.select(below, j, -1))
            if last >= 0:
                if i0 < 0:
                    i0 = i
                i1 = i
                j0 = ti.min(j0, first)
                j1 = ti.max(j1, last)
        a[_BOX_OUT], a[_BOX_OUT + 1] = lo, hi
        a[_BOX_OUT + 2], a[_BOX_OUT + 3] = ti.cast(i0, ti.f64), ti.cast(i1, ti.f64)
        a[_BOX_OUT + 4], a[_BOX_OUT + 5] = ti.cast(j0, ti.f64), ti.cast(j1, ti.f64)


class Workspace:
    """The arena of one grid shape (nx, ny) with row buffers (nx, my), and the bound launches
    of the CG's steps. The (nx, ny) views of the fields are the attributes named as in
    :data:`FIELDS` (``p``, ``u``, …), the row buffers the same names with a trailing
    underscore; ``par``, ``state``, ``cut`` and ``cut_p`` are views of the header. One solve
    at a time (module rules)."""

    def __init__(self, nx: int, ny: int, my: int):
        if my < ny:
            raise ValueError(f"row buffers of {my} columns cannot hold {ny}")
        self.shape = (nx, ny)
        size = nx * my
        self.arena = a = np.zeros(_HEAD + len(FIELDS) * size)
        a[_DIMS:_DIMS + 3] = nx, ny, my
        for f, name in enumerate(FIELDS):
            rows = a[_HEAD + f * size:_HEAD + (f + 1) * size].reshape(nx, my)
            setattr(self, name + "_", rows)
            setattr(self, name, rows[:, :ny])
        self.par = a[_PAR:_STATE]
        self.state = a[_STATE:_CUT]
        self.cut = a[_CUT:_CUT_P]
        self.cut_p = a[_CUT_P:_CUT_P + MAX_CUT]
        self.classify = BoundLaunch(_classify, a)
        self.direction = BoundLaunch(_direction, a)
        self.step = BoundLaunch(_step, a)
        self.finish = BoundLaunch(_finish, a)
        self.hertz_in = a[_HERTZ:_HERTZ_OUT]
        self.hertz_out = a[_HERTZ_OUT:_HERTZ_OUT + len(HERTZ_OUT)]
        self.hertz_start = BoundLaunch(_hertz_start, a)
        self.box_in = a[_BOX:_BOX_OUT]
        self.box_out = a[_BOX_OUT:_BOX_OUT + len(BOX_OUT)]
        self.box = BoundLaunch(_box, a)

    def add_cut(self, kernel: np.ndarray) -> BoundLaunch:
        """A launcher of :func:`_add_cut` for the influence kernel (2nx−1, 2ny−1) [m/Pa] of
        this shape (kept with the kernel's operator)."""
        nx, ny = self.shape
        kernel = np.ascontiguousarray(kernel, dtype=np.float64)
        if kernel.shape != (2 * nx - 1, 2 * ny - 1):
            raise ValueError(f"kernel shape {kernel.shape} does not fit grid {self.shape}")
        return BoundLaunch(_add_cut, self.arena, kernel.reshape(-1))

    def start(self, h: np.ndarray, p: np.ndarray, force: float | None, area: float,
              approach: float | None) -> None:
        """Load h [m] and the starting pressure p [Pa] (nx, ny), the force [N] or the approach
        [m] (the other None) and the element area [m²]; an empty free set, G_old = 1. u is
        the caller's to set (u = A p) before :attr:`classify`."""
        self.h[...] = h
        self.p[...] = p
        self.free_[...] = 0.0
        self.par[FORCE] = 0.0 if force is None else force
        self.par[AREA] = area
        self.par[APPROACH] = 0.0 if approach is None else approach
        self.state[G_OLD] = 1.0


@lru_cache(maxsize=8)
def workspace(nx: int, ny: int, my: int) -> Workspace:
    """The :class:`Workspace` of a shape (shared: one solve at a time)."""
    return Workspace(nx, ny, my)
