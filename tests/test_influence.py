"""Influence coefficients of rectangular elements and the FFT / direct mat-vecs."""

import math

import numpy as np
import pytest
from scipy import integrate

from railti.kernels.convolution import FFTConvolution, convolve_direct, convolve_numpy
from railti.kernels.influence import COMPONENTS, influence_kernels, influence_kernels_numpy
from railti.model.contact.grid import Grid
from railti.model.contact.halfspace import HalfSpace
from railti.model.materials import ContactMaterial, Material

G, NU, K = 8.2e10, 0.28, 0.05


def test_taichi_kernel_matches_numpy_reference():
    # Oracle: the same closed forms vectorised in NumPy; round-off only (rtol 1e-12).
    for shift in ((0.0, 0.0), (0.3e-3, -0.1e-3)):
        ti_k = influence_kernels(9, 6, 0.4e-3, 0.7e-3, G, NU, K, shift)
        np_k = influence_kernels_numpy(9, 6, 0.4e-3, 0.7e-3, G, NU, K, shift)
        scale = np.abs(np_k).max(axis=(1, 2), keepdims=True)
        assert np.abs(ti_k - np_k).max() / scale.min() < 1e-12


def _point_load(component, x, y):
    """Point-load displacement difference per unit force (Kalker 1990 §1.4 / Johnson §3.2)."""
    r = math.hypot(x, y)
    c = 1.0 / (math.pi * G)
    return {"nn": c * (1 - NU) / r,
            "xx": c * ((1 - NU) / r + NU * x * x / r ** 3),
            "yy": c * ((1 - NU) / r + NU * y * y / r ** 3),
            "xy": c * NU * x * y / r ** 3,
            "xn": -c * K * x / r ** 2,
            "yn": -c * K * y / r ** 2}[component]


@pytest.mark.parametrize("offset", [(1, 0), (2, -1), (-1, 3), (0, -2)])
def test_closed_forms_match_quadrature_of_point_load(offset):
    # Independent check of the antiderivatives: adaptive quadrature of the point-load solution
    # over one element seen from a neighbouring element centre (smooth integrand, so 1e-9).
    dx, dy, nx, ny = 1.0e-3, 0.6e-3, 4, 4
    kern = influence_kernels(nx, ny, dx, dy, G, NU, K)
    X, Y = offset[0] * dx, offset[1] * dy
    for name in COMPONENTS:
        value, _ = integrate.dblquad(lambda t, s: _point_load(name, X - s, Y - t),
                                     -dx / 2, dx / 2, -dy / 2, dy / 2, epsabs=0, epsrel=1e-11)
        got = kern[COMPONENTS.index(name), nx - 1 + offset[0], ny - 1 + offset[1]]
        assert got == pytest.approx(value, rel=1e-9, abs=1e-9 * abs(kern[0]).max()), name


def test_uniform_pressure_on_square_centre_and_corner():
    # Love (1929), Johnson (1985) §3.5: uniform p on a square of side 2c deflects one body by
    # 2.2444 p c (1−ν²)/E at the centre (= (8/π) asinh 1) and half of it at a corner. For two
    # equal bodies the displacement difference doubles: 2.2444 p c (1−ν)/G.
    c = 2.0e-3
    centre = influence_kernels(1, 1, 2 * c, 2 * c, G, NU)[0, 0, 0]
    expected = 8.0 / math.pi * math.asinh(1.0) * c * (1 - NU) / G
    assert 8.0 / math.pi * math.asinh(1.0) == pytest.approx(2.2444, abs=1e-4)
    assert centre == pytest.approx(expected, rel=1e-13)
    corner = influence_kernels(1, 1, 2 * c, 2 * c, G, NU, shift=(c, c))[0, 0, 0]
    assert corner == pytest.approx(0.5 * expected, rel=1e-13)


def test_far_field_tends_to_point_load():
    # Far from the element the integrated kernel tends to dA × point-load value, error O((d/r)²).
    dx = dy = 1e-3
    kern = influence_kernels(60, 1, dx, dy, G, NU, K)
    di = 50
    for name in COMPONENTS:
        got = kern[COMPONENTS.index(name), 59 + di, 0]
        point = dx * dy * _point_load(name, di * dx, 0.0) if name not in ("xy", "yn") else 0.0
        assert got == pytest.approx(point, rel=1e-3, abs=1e-12 * abs(kern[0]).max()), name


def test_coupling_sign_and_reciprocity():
    # Johnson Eq. 3.19b: a pressure pulls the surface towards the load, more on the body with
    # the larger (1−2ν)/G. K > 0 (wheel more so): u_x(wheel) − u_x(rail) < 0 ahead of the load.
    kern = influence_kernels(5, 5, 1e-3, 1e-3, G, NU, K)
    assert kern[COMPONENTS.index("xn"), 4 + 2, 4] < 0.0
    # Betti: the dense matrix [[A_nn, A_nt], [A_tn, A_tt]] of the pair is symmetric.
    grid = Grid(0.0, 0.0, 1e-3, 0.8e-3, 4, 3)
    wheel = Material.from_G_nu(G, 0.2)
    mat = ContactMaterial.of(wheel, Material.from_G_nu(1.5 * G, 0.3))
    space = HalfSpace(grid, mat)
    n = grid.size
    dense = np.zeros((3 * n, 3 * n))
    for col in range(3 * n):
        p = np.zeros(3 * n)
        p[col] = 1.0
        pn, px, py = (p[k * n:(k + 1) * n].reshape(grid.shape) for k in range(3))
        ux, uy = space.tangential(px, py)
        tx, ty = space.tangential_from_normal(pn)
        un = space.normal(pn) + space.normal_from_tangential(px, py)
        dense[:, col] = np.concatenate([un.ravel(), (ux + tx).ravel(), (uy + ty).ravel()])
    assert mat.K != 0.0
    assert np.abs(dense - dense.T).max() < 1e-12 * np.abs(dense).max()
    assert np.all(np.linalg.eigvalsh(0.5 * (dense + dense.T)) > 0.0)  # positive definite


def test_shifted_kernel_is_kernel_one_element_on():
    # The B influence with shift dq = dx is the A kernel moved by one element: C_B[d] = C[d+1].
    a = influence_kernels(6, 4, 0.3e-3, 0.5e-3, G, NU, K)
    b = influence_kernels(6, 4, 0.3e-3, 0.5e-3, G, NU, K, shift=(0.3e-3, 0.0))
    scale = np.abs(a).max(axis=(1, 2), keepdims=True)
    assert np.all(np.abs(b[:, :-1] - a[:, 1:]) <= 1e-12 * scale)


@pytest.mark.parametrize("shape", [(7, 5), (1, 9), (12, 1), (16, 16)])
def test_fft_and_direct_sums_match_numpy(shape):
    # Oracle: the plain NumPy sum over source elements; FFT round-off ~1e-15 of the largest term.
    rng = np.random.default_rng(3)
    kern = influence_kernels(*shape, 0.2e-3, 0.3e-3, G, NU, K)
    conv = FFTConvolution({c: kern[i] for i, c in enumerate(COMPONENTS)}, shape)
    p = rng.random(shape)
    for i, c in enumerate(COMPONENTS):
        ref = convolve_numpy(kern[i], p)
        scale = np.abs(kern[i]).max() * p.sum()
        assert np.abs(conv.apply(c, p) - ref).max() < 1e-13 * scale
        assert np.abs(convolve_direct(kern[i], p) - ref).max() < 1e-13 * scale


def test_bad_kernel_shape_is_rejected():
    kern = influence_kernels(4, 4, 1e-3, 1e-3, G, NU)
    with pytest.raises(ValueError, match="does not fit"):
        convolve_direct(kern[0], np.ones((3, 4)))


def test_fft_preconditioners_are_symmetric_positive_and_approximate_inverses():
    # The preconditioners must be SPD (CG) and close to A⁻¹: on a random traction the
    # preconditioned product M A p is within a factor of a few of p in norm.
    rng = np.random.default_rng(5)
    for dx, dy in ((1e-3, 1e-3), (0.5e-3, 1.1e-3)):  # square and elongated elements
        grid = Grid(0.0, 0.0, dx, dy, 10, 8)
        space = HalfSpace(grid, ContactMaterial.of(Material.from_G_nu(G, NU)))
        n = grid.size
        dense = np.zeros((n, n))
        for col in range(n):
            e = np.zeros(n)
            e[col] = 1.0
            dense[:, col] = space.normal_preconditioner(e.reshape(grid.shape)).ravel()
        assert np.abs(dense - dense.T).max() < 1e-10 * np.abs(dense).max()
        assert np.linalg.eigvalsh(0.5 * (dense + dense.T)).min() > 0.0
        p = rng.random(grid.shape)
        back = space.normal_preconditioner(space.normal(p))
        assert 0.2 < np.linalg.norm(back) / np.linalg.norm(p) < 5.0
        qx, qy = space.tangential_preconditioner(*space.tangential(p, 0.5 * p))
        assert 0.2 < np.linalg.norm(np.concatenate([qx, qy])) / (1.25 ** 0.5 * np.linalg.norm(p)) < 5.0


def test_half_integer_shift_is_finite():
    # Regression: a B-influence shift of 1.5·dx leaves the corner coordinate s ≈ 1e-20 by
    # round-off; s·asinh(t/|s|) must tend to 0, not to s·log(0) (found in review).
    rng = np.random.default_rng(0)
    for _ in range(60):
        dx, dy = rng.uniform(1e-4, 1e-3, 2)
        K = influence_kernels(20, 20, dx, dy, 8e10, 0.28, 0.0, (1.5 * dx, 0.0))
        assert np.all(np.isfinite(K))


@pytest.mark.parametrize("shape, fshape", [((5, 7), (9, 14)), ((2, 6, 4), (12, 8)), ((4, 4), (4, 4))])
def test_fast_fft_path_equals_scipy_fft(shape, fshape):
    # The convolution calls SciPy's C++ transforms directly (without scipy.fft's argument
    # handling); the public functions are the reference: equal to round-off (1e-13 relative).
    from scipy import fft as sfft

    from railti.kernels.convolution import forward_fft, inverse_fft

    a = np.random.default_rng(3).standard_normal(shape)
    A = forward_fft(a, fshape)
    np.testing.assert_allclose(A, sfft.rfft2(a, s=fshape), rtol=1e-13, atol=1e-13 * np.abs(A).max())
    B = A * (1.0 + 0.5j)
    np.testing.assert_allclose(inverse_fft(B, fshape), sfft.irfft2(B, s=fshape), rtol=1e-13,
                               atol=1e-13 * np.abs(a).max())
