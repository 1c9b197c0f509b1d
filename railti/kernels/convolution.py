"""Matrix-vector products with the block-Toeplitz influence matrix of a uniform grid.

u[i, j] = Σ_{k,l} C[i−k, j−l] · p[k, l] for an nx × ny traction p and a (2nx−1) × (2ny−1)
kernel C (offset di = i − k stored at index nx−1+di). Two ways:

* :class:`FFTConvolution` — zero-padded real FFTs (scipy.fft, ``workers=``) with the kernel
  spectra computed once per grid and cached: O(N log N) per product.
* :class:`EvenToeplitz` / :class:`PeriodicInverse` — one kernel even in both offsets (C_nn),
  its real spectrum, on work arrays kept per grid shape: the products of NORM's iteration.
* :func:`convolve_direct` — a Taichi kernel summing directly, rows in parallel: O(N²), faster
  on small grids where the FFT set-up dominates; also the test oracle of the FFT path.
"""


from functools import lru_cache

import numpy as np
from scipy import fft as sfft

from railti.kernels import runtime, thread_count

ti = runtime()


@ti.kernel
def _direct(kernel: ti.types.ndarray(dtype=ti.f64, ndim=2), p: ti.types.ndarray(dtype=ti.f64, ndim=2),
            u: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    nx = p.shape[0]
    ny = p.shape[1]
    for i in range(nx):
        for j in range(ny):
            acc = 0.0
            for k in range(nx):
                for l in range(ny):
                    acc += kernel[i - k + nx - 1, j - l + ny - 1] * p[k, l]
            u[i, j] = acc


def convolve_direct(kernel: np.ndarray, p: np.ndarray) -> np.ndarray:
    """u = C * p by direct summation; kernel (2nx−1, 2ny−1), p (nx, ny) → u (nx, ny)."""
    p = np.ascontiguousarray(p, dtype=np.float64)
    kernel = np.ascontiguousarray(kernel, dtype=np.float64)
    if kernel.shape != (2 * p.shape[0] - 1, 2 * p.shape[1] - 1):
        raise ValueError(f"kernel shape {kernel.shape} does not fit a grid of shape {p.shape}")
    u = np.empty_like(p)
    _direct(kernel, p, u)
    return u


def convolve_numpy(kernel: np.ndarray, p: np.ndarray) -> np.ndarray:
    """NumPy reference of :func:`convolve_direct` (test oracle)."""
    nx, ny = p.shape
    u = np.zeros_like(p, dtype=np.float64)
    for k in range(nx):
        for l in range(ny):
            if p[k, l] != 0.0:
                u += p[k, l] * kernel[nx - 1 - k:2 * nx - 1 - k, ny - 1 - l:2 * ny - 1 - l]
    return u


_THREADED_FFT_SIZE = 512 * 512

try:
    # the C++ transforms behind scipy.fft, called without scipy.fft's argument handling: that
    # costs ~15 µs a call, as much as the transform itself on the grids of a contact patch
    from scipy.fft._pocketfft import pypocketfft as _pocketfft
except ImportError:  # moved in another SciPy: the public functions do the same
    _pocketfft = None


def forward_fft(a: np.ndarray, shape: tuple[int, int], workers: int = 1) -> np.ndarray:
    """Real FFT over the last two axes of ``a`` (..., nx, ny), zero-padded to ``shape``
    (= scipy.fft.rfft2(a, s=shape))."""
    if _pocketfft is None:
        return sfft.rfft2(a, s=shape, workers=workers)
    padded = np.zeros(a.shape[:-2] + tuple(shape))
    padded[..., :a.shape[-2], :a.shape[-1]] = a
    return _pocketfft.r2c(padded, (padded.ndim - 2, padded.ndim - 1), True, 0, None, workers)


def inverse_fft(A: np.ndarray, shape: tuple[int, int], workers: int = 1) -> np.ndarray:
    """Inverse of :func:`forward_fft` for the full padded ``shape`` (= scipy.fft.irfft2(A,
    s=shape)); A has shape (..., shape[0], shape[1] // 2 + 1)."""
    if _pocketfft is None:
        return sfft.irfft2(A, s=shape, workers=workers)
    return _pocketfft.c2r(A, (A.ndim - 2, A.ndim - 1), shape[1], False, 2, None, workers)


def padded_shape(shape: tuple[int, int]) -> tuple[int, int]:
    """The zero-padded FFT grid of an (nx, ny) grid's linear convolution: fast lengths of at
    least 2n − 1."""
    return (sfft.next_fast_len(2 * shape[0] - 1, real=True), sfft.next_fast_len(2 * shape[1] - 1, real=True))


def padded_spectrum(c: np.ndarray, shape: tuple[int, int], fshape: tuple[int, int],
                    workers: int = 1) -> np.ndarray:
    """Spectrum (fshape[0], fshape[1] // 2 + 1) of the (2nx−1, 2ny−1) kernel ``c`` of an
    (nx, ny) grid on the padded grid ``fshape``: C * p = inverse(spectrum · forward(p))."""
    nx, ny = shape
    if c.shape != (2 * nx - 1, 2 * ny - 1):
        raise ValueError(f"kernel shape {c.shape} does not fit grid ({nx}, {ny})")
    padded = np.zeros(fshape)
    padded[:c.shape[0], :c.shape[1]] = c
    # offset (di, dj) to index (di mod Mx, dj mod My): circular = linear after zero padding
    padded = np.roll(padded, (-(nx - 1), -(ny - 1)), axis=(0, 1))
    return forward_fft(padded, fshape, workers)


def fold(c: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The (2nx−1, 2ny−1) kernel ``c`` wrapped onto the periodic (nx, ny) grid (offset d at
    index d mod n)."""
    nx, ny = shape
    out = np.zeros((nx, ny))
    I = (np.arange(c.shape[0]) - (nx - 1)) % nx
    J = (np.arange(c.shape[1]) - (ny - 1)) % ny
    np.add.at(out, (I[:, None], J[None, :]), c)
    return out


def _central_weights(n: int) -> np.ndarray:
    """Weights (2n − 1,) of the offsets −(n−1) … n−1 in Strang's circulant: 1 for |d| < n/2,
    ½ for |d| = n/2 (even n: the two offsets that share an index), 0 beyond."""
    d = np.abs(np.arange(2 * n - 1) - (n - 1))
    return np.where(2 * d < n, 1.0, np.where(2 * d == n, 0.5, 0.0))


def strang(c: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Strang's circulant of the (2nx−1, 2ny−1) kernel ``c`` on the periodic (nx, ny) grid:
    its central offsets (|d| ≤ n/2) at index d mod n. As a preconditioner of NORM's CG (its
    inverse spectrum) it took 8–9 iterations on CONTACT's tractcurv patch from 40² to 160²,
    where :func:`fold` (every offset wrapped, which adds the far field of the slowly decaying
    kernel to the low frequencies) took 17, 17, 13, 9 (both from Hertz's start)."""
    nx, ny = shape
    return fold(c * _central_weights(nx)[:, None] * _central_weights(ny)[None, :], shape)


def periodic_inverse_spectrum(c: np.ndarray, shape: tuple[int, int], floor: float,
                              workers: int = 1) -> np.ndarray:
    """1 / spectrum (nx, ny // 2 + 1) of Strang's circulant of the symmetric kernel ``c``
    (:func:`strang`), |spectrum| lifted to at least ``floor`` × its largest entry (see
    :meth:`FFTConvolution.solve`)."""
    real = np.abs(forward_fft(strang(c, shape), shape, workers).real)
    return 1.0 / np.maximum(real, floor * real.max())


class FFTConvolution:
    """Cached FFT convolution with several kernels of one grid.

    kernels: mapping name → (2nx−1, 2ny−1) array. ``apply(name, p)`` returns C_name * p for an
    (nx, ny) array p, ``spectrum(p)`` / ``apply_spectrum(name, P)`` let one forward FFT of p
    serve several kernels; ``apply_block`` / ``solve_block`` apply a symmetric 2 × 2 block of
    kernels (the tangential influence) or its approximate inverse to stacked (2, nx, ny)
    arrays, one batched transform each way.
    """

    def __init__(self, kernels: dict[str, np.ndarray], shape: tuple[int, int], workers: int | None = None):
        self.nx, self.ny = shape
        self.fshape = padded_shape(shape)
        # threads pay off only for large transforms: on 2 cores a 128² FFT took 0.08 ms with one
        # worker and 0.44 ms with two; from about 512² on two are (slightly) faster
        size = self.fshape[0] * self.fshape[1]
        self.workers = workers or (thread_count() if size >= _THREADED_FFT_SIZE else 1)
        self._spectra = {name: self._kernel_spectrum(c) for name, c in kernels.items()}
        self._inverse: dict = {}
        self._kernels = kernels  # onto the periodic grid when :meth:`solve` needs them

    def _kernel_spectrum(self, c: np.ndarray) -> np.ndarray:
        return padded_spectrum(c, (self.nx, self.ny), self.fshape, self.workers)

    def has(self, name: str) -> bool:
        return name in self._spectra

    def spectrum(self, p: np.ndarray) -> np.ndarray:
        """Forward FFT of the zero-padded (nx, ny) array p, or of each (nx, ny) slice of a
        stack (..., nx, ny) in one call."""
        return forward_fft(p, self.fshape, self.workers)

    def apply_spectrum(self, name: str, P: np.ndarray) -> np.ndarray:
        """C_name * p from the spectrum P of p; returns an (nx, ny) array."""
        return self._back(self._spectra[name] * P)

    def apply_sum(self, terms: list[tuple[str, np.ndarray]]) -> np.ndarray:
        """Σ C_name * P over (name, spectrum) pairs with one inverse FFT."""
        total = None
        for name, P in terms:
            term = self._spectra[name] * P
            total = term if total is None else total + term
        return self._back(total)

    def solve(self, name: str, u: np.ndarray, floor: float = 1e-3) -> np.ndarray:
        """Approximate inverse: p with C_name * p ≈ u, dividing by the spectrum of the kernel's
        Strang circulant on the periodic nx × ny grid (:func:`strang`; no padding: a quarter
        of the FFT work of a product). The kernel must be symmetric; the circulant's spectrum
        need not be positive, so |spectrum| is used, lifted to at least ``floor`` × its
        largest entry: the result stays symmetric positive definite."""
        spec = self._inverse.get((name, floor))
        if spec is None:
            spec = periodic_inverse_spectrum(self._kernels[name], (self.nx, self.ny), floor, self.workers)
            self._inverse[(name, floor)] = spec
        shape = (self.nx, self.ny)
        return inverse_fft(spec * forward_fft(u, shape, self.workers), shape, self.workers)

    def _block_inverse(self, names: tuple[str, str, str], floor: float):
        key = (names, floor)
        inv = self._inverse.get(key)
        if inv is None:
            shape = (self.nx, self.ny)
            a, b, c = (forward_fft(strang(self._kernels[n], shape), shape, self.workers).real
                       for n in names)
            a, c = np.abs(a), np.abs(c)
            eps = floor * max(a.max(), c.max())
            a, c = a + eps, c + eps
            det = np.maximum(a * c - b * b, eps * eps)
            inv = (c / det, -b / det, a / det)
            self._inverse[key] = inv
        return inv

    def solve_block(self, names: tuple[str, str, str], u: np.ndarray,
                    floor: float = 3e-3) -> np.ndarray:
        """Approximate inverse of the symmetric 2 × 2 block [[C_a, C_b], [C_b, C_c]] (names
        (a, b, c)) on a stacked (2, nx, ny) array u, frequency by frequency with the kernels'
        Strang circulants on the periodic nx × ny grid (as :meth:`solve`: transforms of a
        quarter of the padded size). ``floor`` × the largest diagonal entry is added to the diagonal (and the
        determinant kept positive): the result is symmetric positive definite. On TANG's
        Newton steps this (with the kernels wrapped onto the periodic grid, before Strang's
        circulants) took 40 % fewer GMRES iterations than the same inverse on the
        zero-padded grid with floor 1e-4 (12 Hertzian steady cases, 704 against 1163); floors
        of 1e-3 or 1e-2 took about 10 % more than 3e-3."""
        ia, ib, ic = self._block_inverse(names, floor)
        shape = (self.nx, self.ny)
        U = forward_fft(u, shape, self.workers)
        return inverse_fft(np.stack([ia * U[0] + ib * U[1], ib * U[0] + ic * U[1]]), shape,
                           self.workers)

    def apply_block(self, names: tuple[str, str, str], p: np.ndarray) -> np.ndarray:
        """[[C_a, C_b], [C_b, C_c]] applied to a stacked (2, nx, ny) array p, one batched FFT
        each way; returns (2, nx, ny)."""
        a, b, c = (self._spectra[n] for n in names)
        P = self.spectrum(p)
        return self._back(np.stack([a * P[0] + b * P[1], b * P[0] + c * P[1]]))

    def _back(self, S: np.ndarray) -> np.ndarray:
        """Inverse FFT of a padded spectrum (or a stack of them), cropped to the grid."""
        return inverse_fft(S, self.fshape, self.workers)[..., :self.nx, :self.ny]

    def apply(self, name: str, p: np.ndarray) -> np.ndarray:
        """C_name * p for an (nx, ny) array p."""
        return self.apply_spectrum(name, self.spectrum(p))


def pruned_forward(rows: np.ndarray, spec: np.ndarray) -> None:
    """Unnormalised 2-D real FFT of fields zero-padded to a larger grid, into ``spec``.

    rows (..., nx, my): the fields in [..., :ny], zeros in [..., ny:]; spec (..., mx,
    my // 2 + 1) complex receives the transform of rows zero-padded to (mx, my). The row
    transforms run on the nx rows that hold data only (the others are zero), a quarter of
    the work of the padded 2-D transform saved."""
    nx = rows.shape[-2]
    if _pocketfft is not None:
        _pocketfft.r2c(rows, (rows.ndim - 1,), True, 0, spec[..., :nx, :], 1)
        spec[..., nx:, :] = 0.0
        _pocketfft.c2c(spec, (spec.ndim - 2,), True, 0, spec, 1)
    else:
        spec[..., :nx, :] = sfft.rfft(rows, axis=-1)
        spec[..., nx:, :] = 0.0
        spec[...] = sfft.fft(spec, axis=-2)


def pruned_inverse(spec: np.ndarray, out: np.ndarray) -> None:
    """Unnormalised inverse of :func:`pruned_forward` (a factor mx·my), its first nx rows:
    spec (..., mx, my // 2 + 1) complex (overwritten) → out (..., nx, my) real, the
    inverse row transforms on those rows only."""
    nx, my = out.shape[-2:]
    if _pocketfft is not None:
        _pocketfft.c2c(spec, (spec.ndim - 2,), False, 0, spec, 1)
        _pocketfft.c2r(spec[..., :nx, :], (spec.ndim - 1,), my, False, 0, out, 1)
    else:
        spec[...] = sfft.ifft(spec, axis=-2, norm="forward")
        out[...] = sfft.irfft(spec[..., :nx, :], n=my, axis=-1, norm="forward")


def _doubled(real: np.ndarray) -> np.ndarray:
    """A real spectrum with each entry twice: multiplies a complex array seen as floats
    (NumPy's complex × real product casts the real factor entry by entry, 3× slower)."""
    return np.ascontiguousarray(np.repeat(real, 2, axis=-1))


@lru_cache(maxsize=8)
def _spectrum_scratch(mx: int, k: int) -> np.ndarray:
    """A complex work array (mx, k), shared by the operators of one shape (one caller at a
    time, as all kernels)."""
    return np.zeros((mx, k), dtype=complex)


class EvenToeplitz:
    """u = C * p for one (2nx−1, 2ny−1) kernel even in both offsets (C(−di, dj) = C(di, −dj)
    = C(di, dj), as C_nn): its padded spectrum is real (imaginary parts of round-off
    dropped), normalised once; zero-padded FFTs pruned by axis (:func:`pruned_forward`), one
    thread, in a work array shared by the operators of one shape.

    Fields are kept in row buffers (nx, my) (``padded_shape``'s my ≥ 2ny − 1): the field in
    [:, :ny]; a source buffer must hold zeros in [:, ny:] (:meth:`buffer` makes one).
    """

    def __init__(self, kernel: np.ndarray, shape: tuple[int, int]):
        self.shape = (int(shape[0]), int(shape[1]))
        self.fshape = padded_shape(self.shape)
        mx, my = self.fshape
        kernel = np.asarray(kernel, dtype=np.float64)
        scale = np.abs(kernel).max()
        if max(np.abs(kernel - kernel[::-1]).max(), np.abs(kernel - kernel[:, ::-1]).max()) > 1e-12 * scale:
            raise ValueError("EvenToeplitz needs a kernel even in both offsets")
        spectrum = padded_spectrum(kernel, self.shape, self.fshape)
        self._spectrum = _doubled(spectrum.real / (mx * my))
        self._spec = _spectrum_scratch(mx, my // 2 + 1)
        self._floats = self._spec.view(np.float64)
        nx = self.shape[0]
        self._head, self._tail = self._spec[:nx], self._spec[nx:]  # rows with data, zero rows

    def buffer(self) -> np.ndarray:
        """A zeroed row buffer (nx, my)."""
        return np.zeros((self.shape[0], self.fshape[1]))

    def product(self, source: np.ndarray, target: np.ndarray) -> None:
        """target[:, :ny] = C * source[:, :ny] [m] for row buffers (nx, my) [Pa]; target's
        columns ny: receive junk."""
        if _pocketfft is None:
            pruned_forward(source, self._spec)
            np.multiply(self._floats, self._spectrum, out=self._floats)
            pruned_inverse(self._spec, target)
            return
        # pruned_forward, the product, pruned_inverse on kept views (~1 µs a call less)
        spec = self._spec
        _pocketfft.r2c(source, (1,), True, 0, self._head, 1)
        self._tail.fill(0.0)
        _pocketfft.c2c(spec, (0,), True, 0, spec, 1)
        np.multiply(self._floats, self._spectrum, out=self._floats)
        _pocketfft.c2c(spec, (0,), False, 0, spec, 1)
        _pocketfft.c2r(self._head, (1,), self.fshape[1], False, 0, target, 1)


class PeriodicInverse:
    """z ≈ C⁻¹ g for one symmetric kernel by the spectrum of its Strang circulant on the
    periodic (nx, ny) grid (:meth:`FFTConvolution.solve`, floor 1e-3 as there; normalised
    once), on arrays (nx, ny), one thread, a work array shared per shape."""

    def __init__(self, kernel: np.ndarray, shape: tuple[int, int], floor: float = 1e-3):
        self.shape = (int(shape[0]), int(shape[1]))
        nx, ny = self.shape
        inverse = periodic_inverse_spectrum(np.asarray(kernel, dtype=np.float64), self.shape, floor)
        self._spectrum = _doubled(inverse / (nx * ny))
        self._spec = _spectrum_scratch(nx, ny // 2 + 1)
        self._floats = self._spec.view(np.float64)

    def solve(self, source: np.ndarray, target: np.ndarray) -> None:
        """target ≈ C⁻¹ source, (nx, ny) arrays or views with rows of unit stride [m → Pa]."""
        spec = self._spec
        if _pocketfft is not None:
            _pocketfft.r2c(source, (0, 1), True, 0, spec, 1)
        else:
            spec[...] = sfft.rfft2(source)
        np.multiply(self._floats, self._spectrum, out=self._floats)
        if _pocketfft is not None:  # split: the 2-D inverse would copy its input first
            _pocketfft.c2c(spec, (0,), False, 0, spec, 1)
            _pocketfft.c2r(spec, (1,), self.shape[1], False, 0, target, 1)
        else:
            target[...] = sfft.irfft2(spec, s=self.shape, norm="forward")
