"""The numerical parts of TANG's Newton steps: strip sums (Taichi kernels) and the FFT
operators of the block-Toeplitz influence matrix.

:func:`strip_sum_from_leading_edge` inverts the backward difference (D p)_i = p_i − p_{i+1}
along x inside the runs of a mask: p_i = Σ_{k ≥ i, same run} q_k. It is the transport part of
the steady-rolling preconditioner (the analogue of FASTSIM's strip integration); the sum along
each strip is serial. Several fields (e.g. p_x and p_y stacked) go in one launch. Strips run
in parallel only from _PARALLEL_SIZE elements on: below it the thread pool's wake-up costs more
than the sums (as for FASTSIM), and a serial launch does not wait for a busy second core.

:class:`BlockToeplitz` applies the 2 × 2 tangential influence block on the values of a set of
elements (the unknowns of a Newton step), :class:`PeriodicBlockInverse` its approximate
inverse on the periodic grid, and :class:`StripPreconditioner` (one serial kernel) the strip
part of the Newton steps' preconditioner: the strip sums on the adhesion elements and a
forward substitution along the strips on the slip elements.
"""

from functools import lru_cache

import numpy as np

from railti.kernels import BoundLaunch, Relaunch, runtime

ti = runtime()

_PARALLEL_SIZE = 200_000


@ti.func
def _strip(q: ti.template(), mask: ti.template(), out: ti.template(), f: int, j: int):
    nx = q.shape[1]
    acc = 0.0
    for k in range(nx):
        i = nx - 1 - k
        if mask[i, j] != 0:
            acc += q[f, i, j]
            out[f, i, j] = acc
        else:
            acc = 0.0
            out[f, i, j] = 0.0


@ti.kernel
def _strip_sum_parallel(q: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        mask: ti.types.ndarray(dtype=ti.i8, ndim=2),
                        out: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    ny = q.shape[2]
    for s in range(q.shape[0] * ny):
        _strip(q, mask, out, s // ny, s % ny)


@ti.kernel
def _strip_sum_serial(q: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      mask: ti.types.ndarray(dtype=ti.i8, ndim=2),
                      out: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    ny = q.shape[2]
    ti.loop_config(serialize=True)
    for s in range(q.shape[0] * ny):
        _strip(q, mask, out, s // ny, s % ny)


_LAUNCH = {False: Relaunch(_strip_sum_serial), True: Relaunch(_strip_sum_parallel)}


def strip_sum_from_leading_edge(q: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Reverse cumulative sum of q along x within each run of ``mask`` (nx, ny); 0 outside.
    q: (nx, ny), or a stack (k, nx, ny) of fields sharing the mask; returns q's shape."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    m = np.ascontiguousarray(mask, dtype=np.int8)
    stacked = q if q.ndim == 3 else q[None]
    if stacked.ndim != 3 or stacked.shape[1:] != m.shape or m.ndim != 2:
        raise ValueError(f"q {q.shape} must be (nx, ny) or (k, nx, ny) with the mask's shape {m.shape}")
    out = np.empty_like(stacked)
    _LAUNCH[stacked.size >= _PARALLEL_SIZE](stacked, m, out)  # ~7 µs instead of ~45 through
    # Taichi's call, ~50 times per TANG solve
    return out if q.ndim == 3 else out[0]


def strip_sum_numpy(q: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """NumPy reference of :func:`strip_sum_from_leading_edge` on one (nx, ny) field (test oracle)."""
    out = np.zeros_like(q, dtype=np.float64)
    acc = np.zeros(q.shape[1])
    for i in range(q.shape[0] - 1, -1, -1):
        acc = np.where(mask[i], acc + q[i], 0.0)
        out[i] = acc
    return out


# -- the Newton step's operators: block convolution, periodic inverse, preconditioner ---------

try:
    # SciPy's C++ transforms without scipy.fft's argument handling (as in
    # railti.kernels.convolution); the public functions below are the fallback
    from scipy.fft._pocketfft import pypocketfft as _pocketfft
except ImportError:  # moved in another SciPy
    _pocketfft = None


@ti.kernel
def _block_multiply(spec: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    a: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    b: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    c: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    out: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    # out = [[a, b], [b, c]] spec per frequency on complex arrays seen as (re, im) pairs:
    # spec and out (2, m) complex, a, b, c (m,) complex, all flattened
    m = a.shape[0] // 2
    ti.loop_config(serialize=True)
    for k in range(m):
        p0r, p0i = spec[2 * k], spec[2 * k + 1]
        p1r, p1i = spec[2 * m + 2 * k], spec[2 * m + 2 * k + 1]
        ar, ai, br, bi, cr, ci = a[2 * k], a[2 * k + 1], b[2 * k], b[2 * k + 1], c[2 * k], c[2 * k + 1]
        out[2 * k] = ar * p0r - ai * p0i + br * p1r - bi * p1i
        out[2 * k + 1] = ar * p0i + ai * p0r + br * p1i + bi * p1r
        out[2 * m + 2 * k] = br * p0r - bi * p0i + cr * p1r - ci * p1i
        out[2 * m + 2 * k + 1] = br * p0i + bi * p0r + cr * p1i + ci * p1r


def _floats(z: np.ndarray) -> np.ndarray:
    """A C-contiguous complex array as a flat float64 view of its (re, im) pairs."""
    return z.reshape(-1).view(np.float64)


# the spectrum product by the kernel above from this many complex entries per field on (the
# padded grids of 128² and larger): 0.14 against NumPy's 0.22 ms at 256 × 129, 0.56 against
# 1.2 ms at 512 × 257; NumPy ahead below (25 against 43 µs at 128 × 65)
_KERNEL_PRODUCT_SIZE = 256 * 129


class BlockToeplitz:
    """u = K p for the 2 × 2 block K = [[K_xx, K_xy], [K_xy, K_yy]] of Toeplitz influence
    kernels on an (nx, ny) grid: kernels (2nx−1, 2ny−1) [m/Pa] (offset di = i − k at index
    nx−1+di, as :class:`railti.kernels.convolution.FFTConvolution`), tractions stacked
    (2, nx, ny) [Pa], displacements (2, nx, ny) [m].

    Zero-padded FFTs split by axis: the forward transform along y runs on the nx rows that
    hold data only and the inverse along y on the nx rows that are kept (a quarter less work
    than 2-D transforms of the padded grid), one thread (two gained 7–25 % at 256² and lost
    at 128² on the busy 2-core machine), in work arrays shared by the operators of one shape
    (one caller at a time, as all kernels); the product with the kernel spectra is a serial
    kernel on large grids (:data:`_KERNEL_PRODUCT_SIZE`), NumPy below. :meth:`apply_at` works
    on values at buffer positions from :meth:`index` (the unknowns of a Newton step) without
    building fields.
    """

    def __init__(self, kxx: np.ndarray, kxy: np.ndarray, kyy: np.ndarray, shape: tuple[int, int]):
        from scipy import fft as sfft

        nx, ny = self.shape = (int(shape[0]), int(shape[1]))
        mx, my = self.fshape = (sfft.next_fast_len(2 * nx - 1, real=True),
                                sfft.next_fast_len(2 * ny - 1, real=True))
        spectra = []
        for k in (kxx, kxy, kyy):
            if k.shape != (2 * nx - 1, 2 * ny - 1):
                raise ValueError(f"kernel shape {k.shape} does not fit grid {self.shape}")
            padded = np.zeros(self.fshape)
            padded[:k.shape[0], :k.shape[1]] = k
            # offset (di, dj) at index (di mod mx, dj mod my): circular = linear after padding
            spectra.append(sfft.rfft2(np.roll(padded, (-(nx - 1), -(ny - 1)), axis=(0, 1))))
        self._a, self._b, self._c = spectra
        self._kernel_product = None
        #: self-influence (K_xx, K_yy) of one element [m/Pa]
        self.centre = (float(kxx[nx - 1, ny - 1]), float(kyy[nx - 1, ny - 1]))
        # input rows (data in [:, :, :ny], zero elsewhere), spectra, product, output rows
        self._rows, self._spec, self._prod, self._tmp, self._out = _toeplitz_scratch(nx, ny, mx, my)
        if self._a.size >= _KERNEL_PRODUCT_SIZE:
            self._kernel_product = BoundLaunch(_block_multiply, _floats(self._spec), _floats(self._a),
                                               _floats(self._b), _floats(self._c), _floats(self._prod))

    def index(self, cells: np.ndarray) -> np.ndarray:
        """Buffer positions (2, m) of components x and y of the cells with flat indices
        ``cells`` (i·ny + j) of the grid."""
        nx, ny = self.shape
        cells = np.asarray(cells, dtype=np.int64)
        pos = (cells // ny) * self.fshape[1] + cells % ny
        return np.stack([pos, pos + nx * self.fshape[1]])

    def apply(self, p: np.ndarray) -> np.ndarray:
        """u = K p on stacked fields (2, nx, ny); returns a new array."""
        self._rows[:, :, :self.shape[1]] = p
        self._transform()
        return self._out[:, :, :self.shape[1]].copy()

    def clear(self):
        """Zero the input buffer (before a series of :meth:`apply_at` with ``clear=False``)."""
        self._rows[:] = 0.0

    def apply_at(self, values: np.ndarray, index: np.ndarray, clear: bool = True) -> np.ndarray:
        """u at the buffer positions ``index`` (any shape, from :meth:`index`) for tractions
        ``values`` at those positions (same shape) and zero elsewhere. ``clear=False`` skips
        zeroing the input buffer: for a series of calls on one set of positions after
        :meth:`clear` (the buffer is shared by the operators of one shape)."""
        rows = self._rows.reshape(-1)
        if clear:
            rows[:] = 0.0
        rows[index] = values
        self._transform()
        return self._out.reshape(-1)[index]

    def _transform(self):
        nx = self.shape[0]
        my = self.fshape[1]
        spec, prod, tmp = self._spec, self._prod, self._tmp
        if _pocketfft is not None:
            _pocketfft.r2c(self._rows, (2,), True, 0, spec[:, :nx], 1)
            spec[:, nx:] = 0.0
            _pocketfft.c2c(spec, (1,), True, 0, spec, 1)
        else:
            from scipy import fft as sfft
            spec[:, :nx] = sfft.rfft(self._rows, axis=2)
            spec[:, nx:] = 0.0
            spec[:] = sfft.fft(spec, axis=1)
        if self._kernel_product is not None:
            self._kernel_product()
        else:
            np.multiply(self._a, spec[0], out=prod[0])
            np.multiply(self._b, spec[1], out=tmp)
            prod[0] += tmp
            np.multiply(self._b, spec[0], out=prod[1])
            np.multiply(self._c, spec[1], out=tmp)
            prod[1] += tmp
        if _pocketfft is not None:
            _pocketfft.c2c(prod, (1,), False, 2, prod, 1)
            _pocketfft.c2r(prod[:, :nx], (2,), my, False, 2, self._out, 1)
        else:
            from scipy import fft as sfft
            self._out[:] = sfft.irfft(sfft.ifft(prod, axis=1)[:, :nx], n=my, axis=2)


@lru_cache(maxsize=8)
def _toeplitz_scratch(nx: int, ny: int, mx: int, my: int):
    """Work arrays of the BlockToeplitz operators of one shape (shared: one solve at a time;
    the cached operators keep only their spectra)."""
    spec = np.empty((2, mx, my // 2 + 1), dtype=complex)
    return (np.zeros((2, nx, my)), spec, np.empty_like(spec), np.empty(spec.shape[1:], dtype=complex),
            np.empty((2, nx, my)))


@lru_cache(maxsize=8)
def _inverse_scratch(nx: int, ny: int):
    """Work arrays of the PeriodicBlockInverse operators of one shape, their output and its
    StripPreconditioner (shared as :func:`_toeplitz_scratch`)."""
    spec = np.empty((2, nx, ny // 2 + 1), dtype=complex)
    out = np.empty((2, nx, ny))
    return spec, np.empty_like(spec), np.empty(spec.shape[1:], dtype=complex), out, StripPreconditioner(out)


class PeriodicBlockInverse:
    """≈ K⁻¹ for the block K of :class:`BlockToeplitz`: the kernels' Strang circulants on the
    periodic (nx, ny) grid (:func:`railti.kernels.convolution.strang`), the 2 × 2 spectrum
    inverted per frequency with ``floor`` × its largest diagonal entry added to the diagonal
    (symmetric positive definite; the inverse of :meth:`FFTConvolution.solve_block`, floor
    3e-3 as there). Work arrays shared per shape. On TANG's steady Newton steps floors of 1e-3
    and 1e-2 took 4 % and 8 % more mat-vecs (7 Hertzian cases); transient steps were split
    between 3e-3 and 1e-2. Strang's circulants took 3–25 % fewer GMRES mat-vecs than the
    kernels wrapped onto the periodic grid (Hertzian patches 24²–64², a/b 1 and 0.5, ξ, η,
    spin; steady solves and 15 transient steps)."""

    def __init__(self, kxx: np.ndarray, kxy: np.ndarray, kyy: np.ndarray, shape: tuple[int, int],
                 floor: float = 3e-3):
        from scipy import fft as sfft

        from railti.kernels.convolution import strang

        nx, ny = self.shape = (int(shape[0]), int(shape[1]))
        a, b, c = (sfft.rfft2(strang(k, self.shape)).real for k in (kxx, kxy, kyy))
        a, c = np.abs(a), np.abs(c)
        eps = floor * max(a.max(), c.max())
        a, c = a + eps, c + eps
        det = np.maximum(a * c - b * b, eps * eps)
        self._ia, self._ib, self._ic = c / det, -b / det, a / det
        self._spec, self._prod, self._tmp, self.out, self.strips = _inverse_scratch(nx, ny)
        self._out = self.out
        # (self.strips: the Newton steps' StripPreconditioner on self.out)

    def solve(self, r: np.ndarray) -> np.ndarray:
        """z ≈ K⁻¹ r on stacked fields (2, nx, ny) [m → Pa]; returns the kept output buffer
        :attr:`out` (valid until the next call)."""
        r = np.ascontiguousarray(r, dtype=np.float64)
        spec, prod, tmp = self._spec, self._prod, self._tmp
        if _pocketfft is not None:
            _pocketfft.r2c(r, (1, 2), True, 0, spec, 1)
        else:
            from scipy import fft as sfft
            spec[:] = sfft.rfft2(r)
        np.multiply(self._ia, spec[0], out=prod[0])
        np.multiply(self._ib, spec[1], out=tmp)
        prod[0] += tmp
        np.multiply(self._ib, spec[0], out=prod[1])
        np.multiply(self._ic, spec[1], out=tmp)
        prod[1] += tmp
        if _pocketfft is not None:
            _pocketfft.c2r(prod, (1, 2), self.shape[1], False, 2, self._out, 1)
        else:
            from scipy import fft as sfft
            self._out[:] = sfft.irfft2(prod, s=self.shape)
        return self._out


@ti.kernel
def _newton_precond(z: ti.types.ndarray(dtype=ti.f64, ndim=3),
                    kind: ti.types.ndarray(dtype=ti.i8, ndim=2),
                    pos: ti.types.ndarray(dtype=ti.i32, ndim=2),
                    rs: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    d: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    t: ti.types.ndarray(dtype=ti.f64, ndim=2),
                    out: ti.types.ndarray(dtype=ti.f64, ndim=1),
                    sizes: ti.types.ndarray(dtype=ti.i32, ndim=1),
                    coupling: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    nx = z.shape[1]
    na, transport = sizes[0], sizes[1]
    cxx, cyy = coupling[0], coupling[1]
    ti.loop_config(serialize=True)
    for j in range(z.shape[2]):
        ax, ay, zprev = 0.0, 0.0, 0.0
        prev, sprev = 0, 0
        for k in range(nx):
            i = nx - 1 - k
            kd = ti.cast(kind[i, j], ti.i32)
            if kd == 1:
                a = pos[i, j]
                if transport != 0:
                    ax += z[0, i, j]
                    ay += z[1, i, j]
                else:
                    ax, ay = z[0, i, j], z[1, i, j]
                out[a] = ax
                out[na + a] = ay
            elif kd == 2:
                s = pos[i, j]
                acc = rs[s]
                if transport != 0:
                    if prev == 1:
                        acc -= t[0, s] * cxx * ax + t[1, s] * cyy * ay
                    elif prev == 2:
                        acc -= (t[0, s] * t[0, sprev] * cxx + t[1, s] * t[1, sprev] * cyy) * zprev
                zprev = acc / d[s]
                out[2 * na + s] = zprev
                sprev = s
                ax, ay = 0.0, 0.0
            else:
                ax, ay = 0.0, 0.0
            prev = kd


class StripPreconditioner:
    """The strip part of TANG's Newton-step preconditioner, from the leading edge (+x) of
    each strip (x line) j, on the (2, nx, ny) array ``z`` that holds ≈ L⁻¹ of the adhesion
    residuals (the periodic inverse's output) at each call.

    :meth:`prepare` sets a partition: kind (nx, ny) int8: 0 outside the contact, 1 adhesion,
    2 slip; pos (nx, ny) int32: the element's number among the adhesion (a) or slip (s)
    elements; d, t[0], t[1] (ns,): slip diagonals (t·L t + κ) and slip directions. A call
    with the slip residuals rs (ns,) returns the preconditioned vector (2·na + ns,) (a view
    of a kept buffer): adhesion unknowns (a, na + a) get z, or with ``transport`` (steady
    rolling, L ≈ A·D) its sum along x inside each adhesion run (the inverse of the backward
    difference D); slip unknowns 2·na + s get rs/d, or with ``transport`` the bidiagonal
    solve along the strip: the leading neighbour's influence coupling = (L_xx, L_yy) at
    offset −dx, projected on t, is taken off first (forward substitution, block lower
    triangular along the rolling direction). Buffers of the largest size are bound to one
    launch (~1 µs instead of ~25 through Taichi's call).
    """

    def __init__(self, z: np.ndarray):
        nx, ny = z.shape[1:]
        size = nx * ny
        self.kind = np.zeros((nx, ny), dtype=np.int8)
        self.pos = np.zeros((nx, ny), dtype=np.int32)
        self.rs, self.d = np.zeros(size), np.ones(size)
        self.t = np.zeros((2, size))
        self.out = np.zeros(2 * size)
        self.sizes = np.zeros(2, dtype=np.int32)   # na, transport
        self.coupling = np.zeros(2)
        self.n = 0
        self._launch = BoundLaunch(_newton_precond, z, self.kind, self.pos, self.rs, self.d,
                                   self.t, self.out, self.sizes, self.coupling)

    def prepare(self, kind, pos, d, t, na: int, transport: bool, coupling: tuple[float, float]):
        ns = d.size
        self.kind[:] = kind
        self.pos[:] = pos
        self.d[:ns] = d
        self.t[:, :ns] = t
        self.sizes[:] = (int(na), int(bool(transport)))
        self.coupling[:] = coupling
        self.n = 2 * int(na) + ns

    def prepare_cells(self, adhesion: np.ndarray, slip: np.ndarray, d, t0, t1, transport: bool,
                      coupling: tuple[float, float]):
        """:meth:`prepare` from the flat grid indices of the adhesion and slip elements (in
        the order of their unknowns) and the slip directions t0, t1 (ns,) (builds kind and
        pos in place)."""
        na, ns = adhesion.size, slip.size
        kind, pos = self.kind.reshape(-1), self.pos.reshape(-1)
        kind[:] = 0
        kind[adhesion] = 1
        kind[slip] = 2
        pos[adhesion] = np.arange(na, dtype=np.int32)
        pos[slip] = np.arange(ns, dtype=np.int32)
        self.d[:ns] = d
        self.t[0, :ns] = t0
        self.t[1, :ns] = t1
        self.sizes[0], self.sizes[1] = na, int(bool(transport))
        self.coupling[0], self.coupling[1] = coupling
        self.n = 2 * na + ns

    def __call__(self, rs: np.ndarray) -> np.ndarray:
        self.rs[:rs.size] = rs
        self._launch()
        return self.out[:self.n]


def newton_preconditioner(z, kind, pos, rs, d, t, na: int, transport: bool,
                          coupling: tuple[float, float]) -> np.ndarray:
    """One call of :class:`StripPreconditioner` (a new array)."""
    strips = StripPreconditioner(np.ascontiguousarray(z, dtype=np.float64))
    strips.prepare(kind, pos, d, t, na, transport, coupling)
    return strips(rs).copy()


def newton_preconditioner_numpy(z, kind, pos, rs, d, t, na: int, transport: bool,
                                coupling: tuple[float, float]) -> np.ndarray:
    """Python reference of :func:`newton_preconditioner` (test oracle)."""
    nx, ny = kind.shape
    out = np.zeros(2 * na + rs.size)
    cxx, cyy = coupling
    for j in range(ny):
        acc_a = np.zeros(2)
        prev, zprev, sprev = 0, 0.0, 0
        for i in range(nx - 1, -1, -1):
            kd = int(kind[i, j])
            if kd == 1:
                acc_a = acc_a + z[:, i, j] if transport else z[:, i, j].copy()
                out[pos[i, j]], out[na + pos[i, j]] = acc_a
            elif kd == 2:
                s = pos[i, j]
                acc = rs[s]
                if transport and prev == 1:
                    acc -= t[0, s] * cxx * acc_a[0] + t[1, s] * cyy * acc_a[1]
                elif transport and prev == 2:
                    acc -= (t[0, s] * t[0, sprev] * cxx + t[1, s] * t[1, sprev] * cyy) * zprev
                zprev = acc / d[s]
                out[2 * na + s] = zprev
                sprev = s
                acc_a = np.zeros(2)
            else:
                acc_a = np.zeros(2)
            prev = kd
    return out
