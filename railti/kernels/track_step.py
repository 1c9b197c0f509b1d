"""The flexible track's part of a run's time step, for all track windows in one serial launch.

What :meth:`railti.model.track.dynamics.TrackModel.step` (with the loads of
``Simulation.rail_point_loads``), ``TrackModel.rail_top_unchecked`` (the run's rail sampling)
and ``Interface.gain_bound`` (:mod:`railti.model.run.coupling`) compute with ≈ 70 NumPy,
SciPy and LAPACK calls per step for two windows:

0. the largest interface gain bound of the wheels, k (G_zz + G_yy allowed[interval, wheel]),
   k = 1.5 N / max(δ, 1e-12) in contact (else 0), the interval found as ``np.searchsorted``
   finds it (:data:`NOT_FINITE` where a wheel's contact input is not finite);
1. per wheel, the load on its rail (the force of the wheel on the rail, −F, and the moment
   about the rail's roll axis, (y_c − y_axis) (−F_z) − h (−F_y), y_axis = s · rail_origin + the
   rail's lateral displacement sampled at the step's start, h the head height; a wheel whose
   force is exactly zero carries none), shared to its element's DOFs by the shape functions
   (weights [1, ξ, ξ², ξ³] · coefficients), summed into a load vector in the solver's row
   order, wheel by wheel;
2. per window, the Newmark right-hand side, the history written as M (a0 u + a2 v + a) +
   C (a1 u + v) (the reference's [a0 M + a1 C, a2 M + C, M] · [u, v, a] regrouped: 4.9k
   products instead of 13.4k for the default window), M and C on their common pattern in
   the solver's row order (padded rows), plus the load vector;
3. the banded Cholesky solve U^T U x = b (U upper, half bandwidth kd: LAPACK's dpbtrs), over
   rows padded to kd terms, times the diagonal's reciprocal; two windows side by side (their
   dependency chains interleave: the solve is latency-bound);
4. Newmark's update of u, v, a, in the reference's order of operations;
5. per wheel, the rail top's displacement, velocity and acceleration (vertical; lateral minus
   h times roll) at its position, with the new state.

The results agree with the reference to rounding, not to the bit (other orders of
summation, the regrouped history, and the compiler's fast math: docs/DESIGN.md §4); the tests
say by how much. Every input of a wheel is checked first: a position outside its window (local
x within [0, L]) or a value that is not finite sets ``flag[0]`` = 1 and the launch changes
nothing (the caller then takes the reference path, which raises its error).

Arrays: packed into four (a launch costs ≈ 0.45 µs per array argument): ``state`` (W · 3n,)
the W windows' [u, v, a] (n DOFs each), ``fixed`` (f64) and ``index`` (i32) the shared
matrices, tables and parameters, ``work`` (f64) the per-step inputs, outputs and work
vectors; the offsets of every part in ``index``'s head (:data:`HEAD`). :class:`TrackStep`
packs them and gives the parts as NumPy views. The loops are plain (not unrolled; windows
side by side only in the solve, which saved ≈ 20 % of the launch): measured at load ≈ 10 on
the 2 cores, the kernel compiles in 9–11 s from an empty cache and loads from it in 4.3–4.9 s
(one window at a time: 6.7–7.0 s and 3.2–3.4 s; unrolled or fully paired variants compiled
longer still and ran at most 1.4× faster).
"""

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, Columns, runtime

ti = runtime()

# the packed arrays' layouts: offsets and sizes in ``index``'s head, the scalars in ``fixed``
HEAD = Columns(("n", "kd", "width", "windows", "wheelsets", "elements", "last_element", "intervals",
                "ell", "inverse", "dofs", "group",                               # into index
                "mass", "damping", "lower", "upper", "recip", "coeffs", "params",  # into fixed
                "nodes", "allowed",
                "origin", "wheels", "lam", "sample", "flag", "predictor", "rhs", "load", "x",  # into work
                "contact", "bound"))
PARAMS = Columns(("a0", "a1", "a2", "half_dt", "element_length", "length", "head_height", "rail_origin",
                  "g_zz", "g_yy"))
WHEEL = Columns(("fx", "fy", "fz", "y", "rail_y"))
CONTACT = Columns(("in_contact", "normal", "approach", "argument"))
NOT_FINITE = 1.0e300      # the bound written where a wheel's contact input is not finite
# wheel c (0 left, 1 right) stands on rail 1 − c (0 right, 1 left), its side sign is 1 − 2c
_LATERAL, _VERTICAL, _ROLL = 1, 2, 3
_ROWS = 4                 # the point table's rows: axial, lateral, vertical, roll
_WHEEL_COLUMNS = len(WHEEL)
_CONTACT_COLUMNS = len(CONTACT)


@ti.func
def _finite(value):
    """Whether value is finite, from its exponent bits (fast math folds ``x != x``)."""
    high = ti.cast(ti.bit_cast(value, ti.u64) >> 32, ti.u32)
    return (high & 0x7FF00000) != 0x7FF00000


@ti.func
def _element(index: ti.template(), fixed: ti.template(), x):
    """(element, ξ, ξ², ξ³) of the local position x [m]."""
    u = x / fixed[index[HEAD.params] + PARAMS.element_length]
    e = ti.min(ti.cast(u, ti.i32), index[HEAD.last_element])
    xi = u - e
    xi2 = xi * xi
    return e, xi, xi2, xi2 * xi


@ti.func
def _weight(fixed: ti.template(), c0, col, xi, xi2, xi3):
    """Shape function ``col`` of the point table at ξ: its cubic's coefficients of 1, ξ, ξ², ξ³."""
    return ((fixed[c0 + col] + xi * fixed[c0 + 16 + col]) + xi2 * fixed[c0 + 32 + col]) + xi3 * fixed[c0 + 48 + col]


@ti.func
def _dof(index: ti.template(), rail, e, row, k):
    return index[index[HEAD.dofs] + ((rail * index[HEAD.elements] + e) * _ROWS + row) * 4 + k]


@ti.func
def _loads(w, fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 1 for window w: its wheels' loads into ``work``'s load vector (solver's rows)."""
    n = index[HEAD.n]
    p0, c0 = index[HEAD.params], index[HEAD.coeffs]
    h = fixed[p0 + PARAMS.head_height]
    for i in range(index[HEAD.wheelsets]):
        if index[index[HEAD.group] + i] == w:
            e, xi, xi2, xi3 = _element(index, fixed, work[index[HEAD.lam] + i] - work[index[HEAD.origin] + w])
            for c in range(2):
                q = index[HEAD.wheels] + (2 * i + c) * _WHEEL_COLUMNS
                fx, fy, fz = -work[q + WHEEL.fx], -work[q + WHEEL.fy], -work[q + WHEEL.fz]
                if fx != 0.0 or fy != 0.0 or fz != 0.0:
                    axis = (1.0 - 2.0 * c) * fixed[p0 + PARAMS.rail_origin] + work[q + WHEEL.rail_y]
                    moment = (work[q + WHEEL.y] - axis) * fz - h * fy
                    for row in range(_ROWS):
                        f = ti.select(row == 0, fx, ti.select(row == 1, fy, ti.select(row == 2, fz, moment)))
                        for k in range(4):
                            at = index[index[HEAD.inverse] + _dof(index, 1 - c, e, row, k)]
                            work[index[HEAD.load] + w * n + at] += _weight(fixed, c0, 4 * row + k, xi, xi2, xi3) * f


@ti.func
def _history(w, state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 2 for window w."""
    n, kd, width = index[HEAD.n], index[HEAD.kd], index[HEAD.width]
    ell, mass, damp = index[HEAD.ell], index[HEAD.mass], index[HEAD.damping]
    s0, r0 = w * 3 * n, w * n
    rhs, load, q = index[HEAD.rhs] + r0, index[HEAD.load] + r0, index[HEAD.predictor] + 2 * r0
    p0 = index[HEAD.params]
    c0, c1, c2, half_dt = fixed[p0 + PARAMS.a0], fixed[p0 + PARAMS.a1], fixed[p0 + PARAMS.a2], fixed[p0 + PARAMS.half_dt]
    # 2. the history M (a0 u + a2 v + a) + C (a1 u + v), plus the loads (the load vector is
    # left zero for the next step)
    for d in range(n):
        u, v = state[s0 + d], state[s0 + n + d]
        work[q + 2 * d] = (c0 * u + c2 * v) + state[s0 + 2 * n + d]
        work[q + 2 * d + 1] = c1 * u + v
    for r in range(n):
        sm, sc = 0.0, 0.0
        for k in range(width):
            col = 2 * index[ell + r * width + k]
            sm += fixed[mass + r * width + k] * work[q + col]
            sc += fixed[damp + r * width + k] * work[q + col + 1]
        work[rhs + r] = (sm + sc) + work[load + r]
        work[load + r] = 0.0


@ti.func
def _solve_pair(w0, w1, fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 3 for windows w0 and w1 side by side (their chains interleave; w1 = w0 for an odd
    last window: each row is read before it is written, so it comes out the same):
    U^T y = b, then U z = y, x padded by kd zeros at both ends (every row has kd terms)."""
    n, kd = index[HEAD.n], index[HEAD.kd]
    lower, upper, recip = index[HEAD.lower], index[HEAD.upper], index[HEAD.recip]
    b0, b1 = index[HEAD.rhs] + w0 * n, index[HEAD.rhs] + w1 * n
    x0 = index[HEAD.x] + w0 * (n + 2 * kd) + kd    # x_i = work[x0 + i], i ∈ [−kd, n + kd)
    x1 = index[HEAD.x] + w1 * (n + 2 * kd) + kd
    for j in range(n):
        row = lower + j * (kd + 1)                    # + m: U[j − kd + m, j]
        t0, t1 = work[b0 + j], work[b1 + j]
        for m in range(kd):
            f = fixed[row + m]
            t0 -= f * work[x0 + j - kd + m]
            t1 -= f * work[x1 + j - kd + m]
        work[x0 + j] = t0 * fixed[recip + j]
        work[x1 + j] = t1 * fixed[recip + j]
    for jj in range(n):
        i = n - 1 - jj
        row = upper + i * (kd + 1)                    # + m: U[i, i + m]
        t0, t1 = work[x0 + i], work[x1 + i]
        for mm in range(kd):
            m = kd - mm                               # the farthest first
            f = fixed[row + m]
            t0 -= f * work[x0 + i + m]
            t1 -= f * work[x1 + i + m]
        work[x0 + i] = t0 * fixed[recip + i]
        work[x1 + i] = t1 * fixed[recip + i]


@ti.func
def _update(w, state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 4 for window w."""
    n, kd = index[HEAD.n], index[HEAD.kd]
    s0 = w * 3 * n
    p0 = index[HEAD.params]
    c0, c2, half_dt = fixed[p0 + PARAMS.a0], fixed[p0 + PARAMS.a2], fixed[p0 + PARAMS.half_dt]
    # Newmark's update (β = ¼, γ = ½) in the reference's order of operations
    x = index[HEAD.x] + w * (n + 2 * kd) + kd
    inverse = index[HEAD.inverse]
    for d in range(n):
        un = work[x + index[inverse + d]]
        u, v, a = state[s0 + d], state[s0 + n + d], state[s0 + 2 * n + d]
        new = ((u - un) * -c0 - c2 * v) - a
        state[s0 + d] = un
        state[s0 + n + d] = v + (a + new) * half_dt
        state[s0 + 2 * n + d] = new


@ti.func
def _sample(state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 5: the rail top at each wheel into ``work``'s sample (3, nw, 2, 2)."""
    n, nw = index[HEAD.n], index[HEAD.wheelsets]
    c0, h = index[HEAD.coeffs], fixed[index[HEAD.params] + PARAMS.head_height]
    for i in range(nw):
        w = index[index[HEAD.group] + i]
        e, xi, xi2, xi3 = _element(index, fixed, work[index[HEAD.lam] + i] - work[index[HEAD.origin] + w])
        for c in range(2):
            for part in range(3):
                lateral, vertical, roll = 0.0, 0.0, 0.0
                base = (w * 3 + part) * n
                for k in range(4):
                    lateral += state[base + _dof(index, 1 - c, e, _LATERAL, k)] \
                        * _weight(fixed, c0, 4 * _LATERAL + k, xi, xi2, xi3)
                    vertical += state[base + _dof(index, 1 - c, e, _VERTICAL, k)] \
                        * _weight(fixed, c0, 4 * _VERTICAL + k, xi, xi2, xi3)
                    roll += state[base + _dof(index, 1 - c, e, _ROLL, k)] * _weight(fixed, c0, 4 * _ROLL + k, xi, xi2, xi3)
                out = index[HEAD.sample] + ((part * nw + i) * 2 + c) * 2
                work[out] = vertical
                work[out + 1] = lateral - h * roll


@ti.func
def _gain_bound(fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 0: the largest interface gain bound of the wheels (railti.model.run.coupling's
    ``Interface.gain_bound``): k (G_zz + G_yy allowed[interval, wheel]), k = 1.5 N / max(δ, 1e-12)
    in contact, else 0, interval the number of inner table nodes below the wheel's argument
    (``np.searchsorted``'s); :data:`NOT_FINITE` where an input is not finite."""
    p0, nodes, allowed = index[HEAD.params], index[HEAD.nodes], index[HEAD.allowed]
    g_zz, g_yy = fixed[p0 + PARAMS.g_zz], fixed[p0 + PARAMS.g_yy]
    m = index[HEAD.intervals] - 1                  # inner nodes
    largest = 0.0
    for i in range(index[HEAD.wheelsets]):
        for c in range(2):
            q = index[HEAD.contact] + (2 * i + c) * _CONTACT_COLUMNS
            finite = True
            for col in range(_CONTACT_COLUMNS):
                finite = finite and _finite(work[q + col])
            if not finite:
                largest = NOT_FINITE
            elif largest < NOT_FINITE:
                arg = work[q + CONTACT.argument]
                lo, hi = 0, m                       # the first inner node ≥ arg (m: none)
                while lo < hi:
                    mid = (lo + hi) // 2
                    if fixed[nodes + mid] < arg:
                        lo = mid + 1
                    else:
                        hi = mid
                k = 0.0
                if work[q + CONTACT.in_contact] != 0.0:
                    k = 1.5 * work[q + CONTACT.normal] / ti.max(work[q + CONTACT.approach], 1e-12)
                largest = ti.max(largest, k * (g_zz + g_yy * fixed[allowed + 2 * lo + c]))
    work[index[HEAD.bound]] = largest


@ti.kernel
def _track_step(state: ti.types.ndarray(dtype=ti.f64, ndim=1), fixed: ti.types.ndarray(dtype=ti.f64, ndim=1),
                index: ti.types.ndarray(dtype=ti.i32, ndim=1), work: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    ti.loop_config(serialize=True)
    for _ in range(1):
        length = fixed[index[HEAD.params] + PARAMS.length]
        bad = 0
        for i in range(index[HEAD.wheelsets]):
            lam = work[index[HEAD.lam] + i]
            x = lam - work[index[HEAD.origin] + index[index[HEAD.group] + i]]
            if not (_finite(lam) and x >= 0.0 and x <= length):
                bad = 1
            for q in range(2 * _WHEEL_COLUMNS):
                if not _finite(work[index[HEAD.wheels] + i * 2 * _WHEEL_COLUMNS + q]):
                    bad = 1
        work[index[HEAD.flag]] = ti.cast(bad, ti.f64)
        _gain_bound(fixed, index, work)
        if bad == 0:
            W = index[HEAD.windows]
            for w in range(W):
                _loads(w, fixed, index, work)
                _history(w, state, fixed, index, work)
            for p in range((W + 1) // 2):
                _solve_pair(2 * p, ti.min(2 * p + 1, W - 1), fixed, index, work)
            for w in range(W):
                _update(w, state, fixed, index, work)
            _sample(state, fixed, index, work)


class TrackStep:
    """The packed arrays and the launch of :func:`_track_step` (the module docstring).

    ``state`` (W, 3n) the windows' [u, v, a] (the caller's: the windows' own buffers are views
    of its rows); ``mass``, ``damping`` (n, n) the matrices M and C (SciPy sparse) and ``perm``
    (n,) the solver's order (row r of the right-hand side is DOF perm[r]); ``band`` (kd + 1, n)
    the Cholesky factor U of K + a1 C + a0 M in LAPACK's upper band form (band[kd + i − j, j]
    = U[i, j]) in that order; ``inverse`` (n,) natural DOF → solver row; ``dofs``
    (2, elements, 4, 4) and ``coeffs`` (4, 16) the point table (natural DOFs and the shape
    functions' coefficients, rows axial, lateral, vertical, roll); ``group`` (nw,) each
    wheelset's window; ``params`` {name: value} the :data:`PARAMS` (absent ones 0; ``params``
    and ``allowed`` are also views, for the gain bound's factors); ``nodes`` the contact
    table's inner nodes (m,) and ``allowed`` (m + 1, 2) per table interval and wheel the
    bound's factor of G_yy. Per step, write the views ``origin`` (W,) [m], ``wheels`` (nw, 2,
    len(WHEEL)), ``lam`` (nw,) [m], ``contact`` (nw, 2, len(CONTACT)), call, read ``sample``
    (3, nw, 2, 2) and ``bound`` (1,)."""

    def __init__(self, state, mass, damping, perm, band, inverse, dofs, coeffs, group, params: dict,
                 nodes, allowed):
        W, n = state.shape[0], inverse.shape[0]
        kd = band.shape[0] - 1
        nw = group.shape[0]
        self.state = state
        ell, m_rows, c_rows = _rows_of(mass, damping, perm)
        width = ell.shape[1]
        lower = band.T.copy()                                 # lower[j, m] = U[j − kd + m, j]
        for j in range(kd):
            lower[j, : kd - j] = 0.0                          # (outside the matrix)
        upper = np.zeros((n, kd + 1))                         # upper[i, m] = U[i, i + m]
        for m in range(kd + 1):
            upper[: n - m, m] = band[kd - m, m:]
        fixed_parts = {"mass": m_rows, "damping": c_rows, "lower": lower, "upper": upper, "recip": 1.0 / band[kd],
                       "coeffs": coeffs, "params": np.array([params.get(name, 0.0) for name in PARAMS], dtype=float),
                       "nodes": nodes, "allowed": allowed}
        index_parts = {"ell": ell, "inverse": inverse, "dofs": dofs, "group": group}
        work_parts = {"origin": W, "wheels": nw * 2 * _WHEEL_COLUMNS, "lam": nw, "sample": 3 * nw * 4, "flag": 1,
                      "predictor": 2 * W * n, "rhs": W * n, "load": W * n, "x": W * (n + 2 * kd),
                      "contact": nw * 2 * _CONTACT_COLUMNS, "bound": 1}
        head = {"intervals": allowed.shape[0], "n": n, "kd": kd, "width": width, "windows": W, "wheelsets": nw, "elements": dofs.shape[1],
                "last_element": dofs.shape[1] - 1}
        at = len(HEAD)
        for name, part in index_parts.items():
            head[name], at = at, at + np.size(part)
        self.index = np.zeros(at, dtype=np.int32)
        for name, part in index_parts.items():
            self.index[head[name]: head[name] + np.size(part)] = np.ravel(part)
        at = 0
        for name, part in fixed_parts.items():
            head[name], at = at, at + np.size(part)
        self.fixed = np.zeros(at)
        for name, part in fixed_parts.items():
            self.fixed[head[name]: head[name] + np.size(part)] = np.ravel(part)
        at = 0
        for name, size in work_parts.items():
            head[name], at = at, at + size
        self.work = np.zeros(at)
        self.index[: len(HEAD)] = [head[name] for name in HEAD]

        def view(name, shape):
            return self.work[head[name]: head[name] + int(np.prod(shape))].reshape(shape)
        self.origin, self.wheels, self.lam = view("origin", (W,)), view("wheels", (nw, 2, len(WHEEL))), view("lam", (nw,))
        self.sample, self.flag = view("sample", (3, nw, 2, 2)), view("flag", (1,))
        self.contact, self.bound = view("contact", (nw, 2, _CONTACT_COLUMNS)), view("bound", (1,))
        self.params = self.fixed[head["params"]: head["params"] + len(PARAMS)]
        self.allowed = self.fixed[head["allowed"]: head["allowed"] + allowed.size].reshape(allowed.shape)
        self._arrays = (state.reshape(-1), self.fixed, self.index, self.work)
        self._launch = BoundLaunch(_track_step, *self._arrays)

    def __call__(self) -> bool:
        """One launch; False (nothing changed) where a wheel's input is not finite or outside
        its window."""
        self._launch()
        return self.flag[0] == 0.0


def _rows_of(mass, damping, perm):
    """(columns (n, width) i32, M's entries (n, width), C's entries (n, width)): the rows
    perm[r] of M and C on their common pattern, padded to its longest row with zeros (column 0)."""
    import scipy.sparse as sp

    M, C = sp.csr_matrix(mass)[perm], sp.csr_matrix(damping)[perm]
    pattern = (abs(M) + abs(C)).tocsr()
    pattern.sort_indices()
    counts = np.diff(pattern.indptr)
    width = int(counts.max())
    n, nnz = M.shape[0], pattern.nnz
    rows = np.repeat(np.arange(n), counts)
    slot = np.arange(nnz) - pattern.indptr[rows]
    cols = np.zeros((n, width), dtype=np.int32)
    m_rows, c_rows = np.zeros((n, width)), np.zeros((n, width))
    cols[rows, slot] = pattern.indices
    m_rows[rows, slot] = np.asarray(M[rows, pattern.indices]).ravel()
    c_rows[rows, slot] = np.asarray(C[rows, pattern.indices]).ravel()
    return cols, m_rows, c_rows
