"""The flexible track's part of a run's time step, for all track windows in one serial launch.

What :meth:`railti.model.track.dynamics.TrackModel.step` (with the loads of
``Simulation.rail_point_loads``) and ``TrackModel.rail_top_unchecked`` (the run's rail
sampling) compute with ≈ 60 NumPy/SciPy/LAPACK calls per step for two windows, term by term:

1. per wheel, the load on its rail (the force of the wheel on the rail, −F, and the moment
   about the rail's roll axis, (y_c − y_axis) (−F_z) − h (−F_y), y_axis = s · rail_origin + the
   rail's lateral displacement sampled at the step's start, h the head height; a wheel whose
   force is exactly zero carries none), shared to its element's DOFs by the shape functions
   (weights [1, ξ, ξ², ξ³] · coefficients), summed into a load vector in the solver's row
   order, wheel by wheel;
2. per window, the Newmark right-hand side: the history matrix (CSR, rows in the solver's
   order) times the state [u, v, a], plus the load vector;
3. the banded Cholesky solve U^T U x = b (U upper, half bandwidth kd: LAPACK's dpbtrs);
   per row the older terms summed in two chains and the newest one last, times the
   diagonal's reciprocal (the rows' dependency chain is the kernel's critical path);
4. Newmark's update of u, v, a, in the reference's order of operations;
   (steps 2–4 take two windows side by side: their chains interleave)
5. per wheel, the rail top's displacement, velocity and acceleration (vertical; lateral minus
   h times roll) at its position, with the new state.

The results agree with the reference to rounding, not to the bit (LAPACK's and BLAS's own
orders of summation, and the compiler's fused multiply–adds: docs/DESIGN.md §4); the tests
say by how much. Every input of a wheel is checked first: a position outside its window (local
x within [0, L]) or a value that is not finite sets ``flag[0]`` = 1 and the launch changes
nothing (the caller then takes the reference path, which raises its error).

Arrays: packed into three (a launch costs ≈ 0.45 µs per array argument): ``state`` (W · 3n,)
the W windows' [u, v, a] (n DOFs each), ``fixed`` (f64) and ``index`` (i32) the shared
matrices, tables and parameters, ``work`` (f64) the per-step inputs, outputs and work
vectors; the offsets of every part in ``index``'s head (:data:`HEAD`). :class:`TrackStep`
packs them and gives the parts as NumPy views.
"""

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, Columns, runtime

ti = runtime()

# the packed arrays' layouts: offsets and sizes in ``index``'s head, the scalars in ``fixed``
HEAD = Columns(("n", "kd", "windows", "wheelsets", "elements", "last_element",
                "ptr", "idx", "inverse", "dofs", "group",                        # into index
                "hist", "lower", "upper", "recip", "coeffs", "params",           # into fixed
                "origin", "wheels", "lam", "sample", "flag", "rhs", "load", "x"))  # into work
PARAMS = Columns(("a0", "a2", "half_dt", "element_length", "length", "head_height", "rail_origin"))
WHEEL = Columns(("fx", "fy", "fz", "y", "rail_y"))
# the rail under each wheel (wheels left first, rails right first: 0 right, 1 left) and the
# wheel's side sign (left +1, right −1)
RAIL_OF_WHEEL = (1, 0)
SIGN_OF_WHEEL = (1.0, -1.0)
_LATERAL, _VERTICAL, _ROLL = 1, 2, 3
_ROWS = 4                 # the point table's rows: axial, lateral, vertical, roll
_WHEEL_COLUMNS = len(WHEEL)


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
def _loads(w, state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 1 for window w: its wheels' loads into ``work``'s load vector (solver's rows)."""
    n = index[HEAD.n]
    p0, c0 = index[HEAD.params], index[HEAD.coeffs]
    h = fixed[p0 + PARAMS.head_height]
    for i in range(index[HEAD.wheelsets]):
        if index[index[HEAD.group] + i] == w:
            e, xi, xi2, xi3 = _element(index, fixed, work[index[HEAD.lam] + i] - work[index[HEAD.origin] + w])
            for c in ti.static(range(2)):
                q = index[HEAD.wheels] + (2 * i + c) * _WHEEL_COLUMNS
                fx, fy, fz = -work[q + WHEEL.fx], -work[q + WHEEL.fy], -work[q + WHEEL.fz]
                if fx != 0.0 or fy != 0.0 or fz != 0.0:
                    axis = SIGN_OF_WHEEL[c] * fixed[p0 + PARAMS.rail_origin] + work[q + WHEEL.rail_y]
                    moment = (work[q + WHEEL.y] - axis) * fz - h * fy
                    coeff = ti.Vector([fx, fy, fz, moment], dt=ti.f64)
                    for row in ti.static(range(_ROWS)):
                        for k in ti.static(range(4)):
                            at = index[index[HEAD.inverse] + _dof(index, RAIL_OF_WHEEL[c], e, row, k)]
                            work[index[HEAD.load] + w * n + at] += _weight(fixed, c0, 4 * row + k, xi, xi2, xi3) \
                                * coeff[row]


@ti.func
def _newmark_pair(w0, w1, state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Steps 2–4 for the windows w0 and w1 side by side (w1 = w0 for an odd last window:
    every element is read before it is written, so it comes out the same)."""
    n, kd = index[HEAD.n], index[HEAD.kd]
    ptr, idx, hist = index[HEAD.ptr], index[HEAD.idx], index[HEAD.hist]
    rhs, load, x = index[HEAD.rhs], index[HEAD.load], index[HEAD.x]
    s0, s1 = w0 * 3 * n, w1 * 3 * n
    r0, r1 = w0 * n, w1 * n
    # 2. history × state + loads (the load vector left zero for the next step)
    for r in range(n):
        a = 0.0
        b = 0.0
        for jj in range(index[ptr + r], index[ptr + r + 1]):
            col = index[idx + jj]
            value = fixed[hist + jj]
            a += value * state[s0 + col]
            b += value * state[s1 + col]
        l0, l1 = work[load + r0 + r], work[load + r1 + r]
        work[load + r0 + r] = 0.0
        work[load + r1 + r] = 0.0
        work[rhs + r0 + r] = a + l0
        work[rhs + r1 + r] = b + l1
    # 3. U^T y = b, then U z = y; per row the older terms in two chains, the newest last
    lower, upper, recip = index[HEAD.lower], index[HEAD.upper], index[HEAD.recip]
    for j in range(n):
        lo = ti.max(0, j - kd)
        row = lower + j * (kd + 1) + kd - j           # + i: U[i, j]
        a0, b0, a1, b1 = 0.0, 0.0, 0.0, 0.0
        older = ti.max(j - 1 - lo, 0)
        for mm in range(older // 2):
            i = lo + 2 * mm
            a0 += fixed[row + i] * work[x + r0 + i]
            b0 += fixed[row + i + 1] * work[x + r0 + i + 1]
            a1 += fixed[row + i] * work[x + r1 + i]
            b1 += fixed[row + i + 1] * work[x + r1 + i + 1]
        if older % 2 == 1:
            i = j - 2
            a0 += fixed[row + i] * work[x + r0 + i]
            a1 += fixed[row + i] * work[x + r1 + i]
        t0 = work[rhs + r0 + j] - (a0 + b0)
        t1 = work[rhs + r1 + j] - (a1 + b1)
        if j > 0:
            t0 -= fixed[row + j - 1] * work[x + r0 + j - 1]
            t1 -= fixed[row + j - 1] * work[x + r1 + j - 1]
        work[x + r0 + j] = t0 * fixed[recip + j]
        work[x + r1 + j] = t1 * fixed[recip + j]
    for jj in range(n):
        i = n - 1 - jj
        top = ti.min(kd, n - 1 - i)
        row = upper + i * (kd + 1)                    # + m: U[i, i + m]
        a0, b0, a1, b1 = 0.0, 0.0, 0.0, 0.0
        older = ti.max(top - 1, 0)                    # the terms m = 2 … top
        for mm in range(older // 2):
            m = top - 2 * mm
            a0 += fixed[row + m] * work[x + r0 + i + m]
            b0 += fixed[row + m - 1] * work[x + r0 + i + m - 1]
            a1 += fixed[row + m] * work[x + r1 + i + m]
            b1 += fixed[row + m - 1] * work[x + r1 + i + m - 1]
        if older % 2 == 1:
            a0 += fixed[row + 2] * work[x + r0 + i + 2]
            a1 += fixed[row + 2] * work[x + r1 + i + 2]
        t0 = work[x + r0 + i] - (a0 + b0)
        t1 = work[x + r1 + i] - (a1 + b1)
        if top > 0:
            t0 -= fixed[row + 1] * work[x + r0 + i + 1]
            t1 -= fixed[row + 1] * work[x + r1 + i + 1]
        work[x + r0 + i] = t0 * fixed[recip + i]
        work[x + r1 + i] = t1 * fixed[recip + i]
    # 4. Newmark's update (β = ¼, γ = ½) in the reference's order of operations
    p0 = index[HEAD.params]
    c0, c2, half_dt = fixed[p0 + PARAMS.a0], fixed[p0 + PARAMS.a2], fixed[p0 + PARAMS.half_dt]
    inverse = index[HEAD.inverse]
    for d in range(n):
        k = index[inverse + d]
        un0, un1 = work[x + r0 + k], work[x + r1 + k]
        u0, v0, acc0 = state[s0 + d], state[s0 + n + d], state[s0 + 2 * n + d]
        u1, v1, acc1 = state[s1 + d], state[s1 + n + d], state[s1 + 2 * n + d]
        new0 = ((u0 - un0) * -c0 - c2 * v0) - acc0
        new1 = ((u1 - un1) * -c0 - c2 * v1) - acc1
        state[s0 + d], state[s0 + n + d], state[s0 + 2 * n + d] = un0, v0 + (acc0 + new0) * half_dt, new0
        state[s1 + d], state[s1 + n + d], state[s1 + 2 * n + d] = un1, v1 + (acc1 + new1) * half_dt, new1


@ti.func
def _sample(state: ti.template(), fixed: ti.template(), index: ti.template(), work: ti.template()):
    """Step 5: the rail top at each wheel into ``work``'s sample (3, nw, 2, 2)."""
    n, nw = index[HEAD.n], index[HEAD.wheelsets]
    c0, h = index[HEAD.coeffs], fixed[index[HEAD.params] + PARAMS.head_height]
    for i in range(nw):
        w = index[index[HEAD.group] + i]
        e, xi, xi2, xi3 = _element(index, fixed, work[index[HEAD.lam] + i] - work[index[HEAD.origin] + w])
        for c in ti.static(range(2)):
            rail = RAIL_OF_WHEEL[c]
            for part in ti.static(range(3)):
                vals = ti.Vector([0.0, 0.0, 0.0, 0.0], dt=ti.f64)
                for row in ti.static((_LATERAL, _VERTICAL, _ROLL)):
                    s = 0.0
                    for k in ti.static(range(4)):
                        s += state[(w * 3 + part) * n + _dof(index, rail, e, row, k)] \
                            * _weight(fixed, c0, 4 * row + k, xi, xi2, xi3)
                    vals[row] = s
                out = index[HEAD.sample] + ((part * nw + i) * 2 + c) * 2
                work[out] = vals[_VERTICAL]
                work[out + 1] = vals[_LATERAL] - h * vals[_ROLL]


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
        if bad == 0:
            W = index[HEAD.windows]
            for w in range(W):
                _loads(w, state, fixed, index, work)
            for p in range((W + 1) // 2):
                _newmark_pair(2 * p, ti.min(2 * p + 1, W - 1), state, fixed, index, work)
            _sample(state, fixed, index, work)


class TrackStep:
    """The packed arrays and the bound launch of :func:`_track_step` (the module docstring).

    ``state`` (W, 3n) the windows' [u, v, a] (the caller's: the windows' own buffers are views
    of its rows); ``indptr``, ``indices``, ``data`` the history matrix (n, 3n) in CSR, rows in
    the solver's order; ``band`` (kd + 1, n) the Cholesky factor U in LAPACK's upper band form
    (band[kd + i − j, j] = U[i, j]); ``inverse`` (n,) natural DOF → solver row; ``dofs``
    (2, elements, 4, 4) and ``coeffs`` (4, 16) the point table (natural DOFs and the shape
    functions' coefficients, rows axial, lateral, vertical, roll); ``group`` (nw,) each
    wheelset's window; ``params`` {name: value} the :data:`PARAMS`. Per step, write the views
    ``origin`` (W,) [m], ``wheels`` (nw, 2, len(WHEEL)), ``lam`` (nw,) [m], call, read
    ``sample`` (3, nw, 2, 2)."""

    def __init__(self, state, indptr, indices, data, band, inverse, dofs, coeffs, group, params: dict):
        W, n = state.shape[0], inverse.shape[0]
        kd = band.shape[0] - 1
        nw = group.shape[0]
        self.state = state
        lower = band.T                                        # lower[j, m] = U[j − kd + m, j]
        upper = np.zeros((n, kd + 1))                         # upper[i, m] = U[i, i + m]
        for m in range(kd + 1):
            upper[: n - m, m] = band[kd - m, m:]
        fixed_parts = {"hist": data, "lower": lower, "upper": upper, "recip": 1.0 / band[kd],
                       "coeffs": coeffs, "params": np.array([params[name] for name in PARAMS], dtype=float)}
        index_parts = {"ptr": indptr, "idx": indices, "inverse": inverse, "dofs": dofs, "group": group}
        work_parts = {"origin": W, "wheels": nw * 2 * _WHEEL_COLUMNS, "lam": nw, "sample": 3 * nw * 4, "flag": 1,
                      "rhs": W * n, "load": W * n, "x": W * n}
        head = {"n": n, "kd": kd, "windows": W, "wheelsets": nw, "elements": dofs.shape[1],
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
        self._launch = BoundLaunch(_track_step, state.reshape(-1), self.fixed, self.index, self.work)

    def __call__(self) -> bool:
        """One launch; False (nothing changed) where a wheel's input is not finite or outside
        its window."""
        self._launch()
        return self.flag[0] == 0.0
