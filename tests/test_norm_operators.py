"""NORM's FFT operators on kept work arrays and the passes of its CG (railti.kernels.norm_cg)."""

import numpy as np
import pytest
from scipy import fft as sfft

from railti.kernels import convolution
from railti.kernels.convolution import (EvenToeplitz, FFTConvolution, PeriodicInverse, convolve_numpy,
                                        padded_shape, pruned_forward, pruned_inverse)
from railti.kernels.influence import influence_kernels

G, NU = 8.2e10, 0.28


def _nn(shape, dx=0.2e-3, dy=0.3e-3):
    return influence_kernels(*shape, dx, dy, G, NU)[0]


@pytest.mark.parametrize("fallback", [False, True])
@pytest.mark.parametrize("shape", [(7, 5), (1, 9), (12, 1), (16, 16)])
def test_even_toeplitz_matches_numpy_sum(shape, fallback, monkeypatch):
    # Oracle: the plain NumPy sum over source elements (as for FFTConvolution); FFT round-off
    # ~1e-15 of the largest term, so 1e-13. The fallback is the path without SciPy's C++
    # transforms (public scipy.fft functions).
    if fallback:
        monkeypatch.setattr(convolution, "_pocketfft", None)
    kernel = _nn(shape)
    op = EvenToeplitz(kernel, shape)
    p = np.random.default_rng(3).random(shape)
    source, target = op.buffer(), op.buffer()
    source[:, :shape[1]] = p
    op.product(source, target)
    ref = convolve_numpy(kernel, p)
    assert np.abs(target[:, :shape[1]] - ref).max() < 1e-13 * np.abs(kernel).max() * p.sum()
    assert np.all(source[:, shape[1]:] == 0.0)  # the source is left as it was


def test_even_toeplitz_refuses_an_odd_kernel():
    kernel = influence_kernels(5, 5, 1e-3, 1e-3, G, NU, 0.05)[4]  # C_xn: odd in x
    with pytest.raises(ValueError, match="even"):
        EvenToeplitz(kernel, (5, 5))


@pytest.mark.parametrize("fallback", [False, True])
@pytest.mark.parametrize("shape", [(10, 8), (1, 6), (9, 9)])
def test_periodic_inverse_equals_fftconvolution_solve(shape, fallback, monkeypatch):
    # Reference: FFTConvolution.solve, the same inverse spectrum applied with the complex
    # transforms of scipy.fft's layout; equal to round-off (1e-13 of the largest entry).
    if fallback:
        monkeypatch.setattr(convolution, "_pocketfft", None)
    kernel = _nn(shape, 0.5e-3, 1.1e-3)
    g = np.random.default_rng(5).standard_normal(shape)
    ref = FFTConvolution({"nn": kernel}, shape).solve("nn", g)
    out = np.zeros(shape)
    PeriodicInverse(kernel, shape).solve(g, out)
    assert np.abs(out - ref).max() < 1e-13 * np.abs(ref).max()


@pytest.mark.parametrize("fallback", [False, True])
def test_pruned_transforms_are_the_padded_2d_transforms(fallback, monkeypatch):
    # Reference: scipy.fft.rfft2 of the zero-padded field and the unnormalised irfft2 (a factor
    # mx·my); the pruned forms skip the zero rows: equal to round-off (1e-13).
    if fallback:
        monkeypatch.setattr(convolution, "_pocketfft", None)
    nx, ny = 6, 5
    mx, my = padded_shape((nx, ny))
    rows = np.zeros((nx, my))
    rows[:, :ny] = np.random.default_rng(7).standard_normal((nx, ny))
    spec = np.empty((mx, my // 2 + 1), dtype=complex)
    pruned_forward(rows, spec)
    ref = sfft.rfft2(rows, s=(mx, my))
    np.testing.assert_allclose(spec, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    B = ref * (1.0 + 0.5j)
    back = np.empty((nx, my))
    pruned_inverse(B.copy(), back)
    expected = sfft.irfft2(B, s=(mx, my))[:nx] * (mx * my)
    np.testing.assert_allclose(back, expected, rtol=0, atol=1e-13 * np.abs(expected).max())


def _fields(nx, ny, seed=11):
    """A contact-like state: p > 0 on a disc, u, h smooth, z, t, r random."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.linspace(-1.2, 1.2, nx), np.linspace(-1.2, 1.2, ny), indexing="ij")
    r2 = x * x + y * y
    return {"p": np.clip(1.0 - r2, 0.0, None) * 1e9, "u": 1e-5 * (1.0 - 0.3 * r2) + 1e-7 * rng.standard_normal((nx, ny)),
            "h": 1e-5 * r2, "z": rng.standard_normal((nx, ny)) * 1e8, "t": rng.standard_normal((nx, ny)) * 1e8,
            "r": rng.standard_normal((nx, ny)) * 1e-6}


def _close(got, terms):
    """A sum against its terms: within 1e-12 of the sum of their magnitudes (another order
    of summation; Σ g over the free set nearly cancels, by the choice of δ)."""
    return abs(got - terms.sum()) <= 1e-12 * np.abs(terms).sum()


def _loaded(nx, ny, force, area, approach=None, seed=11):
    from railti.kernels.norm_cg import Workspace

    f = _fields(nx, ny, seed)
    w = Workspace(nx, ny, 2 * ny + 3)
    w.start(f["h"], f["p"], force, area, approach)
    w.u[...] = f["u"]
    return w, f


@pytest.mark.parametrize("prescribed", ["force", "approach"])
def test_cg_steps_match_their_numpy_form(prescribed):
    # Oracle: the iteration written out in NumPy (the arithmetic of norm._iterate before the
    # steps moved into kernels); sums in another order (_close); elementwise results to
    # round-off of their inputs (Taichi's fast math may add in another order).
    from railti.kernels import norm_cg as cg

    nx, ny, area = 13, 9, 1e-8
    force = 2e3 if prescribed == "force" else None
    approach = None if force else 1.2e-5
    w, f = _loaded(nx, ny, force, area, approach)
    h, p, u, z, t0 = f["h"], f["p"], f["u"], f["z"], f["t"]
    st = w.state

    w.classify()
    active = p > 0
    assert st[cg.N_ACTIVE] == active.sum()
    delta = float(np.sum(u + h, where=active)) / active.sum() if force else approach
    assert abs(st[cg.DELTA] - delta) <= 1e-12 * abs(delta)
    g = u + h - delta
    free = active | (g < 0)
    atol = 1e-15 * (np.abs(u) + np.abs(h) + abs(delta)).max()
    assert st[cg.N_FREE] == free.sum() and st[cg.SAME] == 0.0 and _close(st[cg.FREE_G], g[free])
    np.testing.assert_array_equal(w.free_[:, :ny], free)
    np.testing.assert_allclose(w.g, g, rtol=0, atol=atol)
    np.testing.assert_allclose(w.pin, np.where(free, g, 0.0), rtol=0, atol=atol)
    w.classify()
    assert st[cg.SAME] == 1.0  # the same set again

    # a new free set: t = z − shift on it; then a continued one: t = (z − shift) + β t
    for g_old, same in ((1.0, 0.0), (3.7e11, 1.0)):
        w.z[...] = z
        w.t[...] = t0
        st[cg.G_OLD], st[cg.SAME] = g_old, same
        w.direction()
        shift = z[free].sum() / free.sum() if force else 0.0
        zs = np.where(free, z - shift, 0.0)
        G = float(np.vdot(g, zs))
        assert abs(st[cg.G_OLD] - G) <= 1e-12 * np.abs(g * zs).sum()
        expected = np.where(free, (z - shift) + (G / g_old) * t0, 0.0) if same else zs
        np.testing.assert_allclose(w.t, expected, rtol=1e-14, atol=1e-14 * np.abs(expected).max())

    # the step: τ from the curvature, the trial pressure rescaled to the force, u and the
    # next free set; along t = −p/1000 with r = 1e-12 t (τ ~ 1e-3) no entry is cut: OUTCOME OK
    t = -1e-3 * p
    r = 1e-12 * t + 1e-20 * f["r"]
    w.t[...] = t
    w.r[...] = r
    st[cg.G_OLD] = 1.0
    w.step()
    denom = float(np.vdot(r, t))
    if force:
        denom -= r[free].sum() / free.sum() * t.sum()
    assert denom > 0.0
    tau = float(np.vdot(g, t)) / denom
    trial = p - tau * t
    assert not np.any(trial < 0)
    c = force / (trial.sum() * area) if force else 1.0
    p_new = c * trial
    assert st[cg.OUTCOME] == cg.OK
    assert _close(st[cg.P_SUM], p_new) and _close(st[cg.CHANGE], np.abs(p_new - p))
    np.testing.assert_allclose(w.p, p_new, rtol=1e-13, atol=0)
    u_new = c * (u - tau * r)
    np.testing.assert_allclose(w.u, u_new, rtol=1e-13, atol=1e-15 * np.abs(u_new).max())
    pos = p_new > 0
    delta2 = float(np.sum(u_new + h, where=pos)) / pos.sum() if force else approach
    assert abs(st[cg.DELTA] - delta2) <= 1e-12 * abs(delta2)
    free2 = pos | (u_new + h - delta2 < 0)
    assert st[cg.N_FREE] == free2.sum() and st[cg.N_ACTIVE] == pos.sum()
    np.testing.assert_array_equal(w.free_[:, :ny], free2)


def test_cg_step_cut_to_nonnegative_pressure_and_no_descent():
    # A step long enough to cut p: OUTCOME FRESH and u left alone; a direction of no
    # descent (G <= 0): OUTCOME EXACT, nothing written.
    from railti.kernels import norm_cg as cg

    w, f = _loaded(11, 8, None, 1e-8, approach=1.2e-5)
    w.classify()
    free = w.free_[:, :8] != 0
    w.t[...] = np.where(free, 1e9, 0.0)  # a direction along which p drops on the whole set
    w.pin[...] = np.where(free, np.abs(w.g) + 1e-9, 0.0)  # Σ g t > 0 (g on the free set: pin): τ > 0
    w.r[...] = 1e-24 * w.t  # a small curvature: τ t ~ 1e18 Pa, far past p
    w.state[cg.G_OLD] = 1.0
    u_before, p_before = w.u.copy(), w.p.copy()
    w.step()
    assert w.state[cg.OUTCOME] == cg.FRESH
    np.testing.assert_array_equal(w.u, u_before)
    assert np.all(w.p >= 0.0) and not np.array_equal(w.p, p_before)

    w, f = _loaded(11, 8, 2e3, 1e-8)
    w.classify()
    w.z[...] = -w.g  # G = −Σ g² < 0
    w.direction()
    p_before = w.p.copy()
    w.r[...] = w.t
    w.step()
    assert w.state[cg.OUTCOME] == cg.EXACT
    np.testing.assert_array_equal(w.p, p_before)


def test_cg_step_with_few_cut_elements_completes_u_elementwise():
    # A step cut to p >= 0 at three elements (OUTCOME CUT): u = A(p − τ t) from the step plus
    # the cut elements' influence summed directly must equal A p by the FFT product, to FFT
    # round-off (1e-13 of max |u|). Approach prescribed, so no rescaling.
    from railti.kernels import norm_cg as cg

    nx, ny = 12, 10
    kernel = _nn((nx, ny), 1e-4, 1e-4)
    op = EvenToeplitz(kernel, (nx, ny))
    w, f = _loaded(nx, ny, None, 1e-8, approach=1.2e-5)
    src, dst = op.buffer(), op.buffer()  # the products in op's own row buffers

    def A(field):
        src[:, :ny] = field
        op.product(src, dst)
        return dst[:, :ny].copy()

    p = f["p"]
    w.u[...] = A(p)
    w.classify()
    free = w.free_[:, :ny] != 0
    t = np.where(free, -1e-3 * p, 0.0)
    edge = [(i, j) for i in range(nx) for j in range(ny) if 0 < p[i, j] < 0.2 * p.max()][:3]
    for i, j in edge:
        t[i, j] = 1e12
    w.t[...] = t
    w.r[...] = A(t)
    w.pin[...] = np.where(free, 1e-6, 0.0)  # Σ g t > 0 (g on the free set: pin): τ > 0, the three elements go negative
    w.state[cg.G_OLD] = 1.0
    add_cut = w.add_cut(kernel)
    w.step()
    assert w.state[cg.OUTCOME] == cg.CUT and w.state[cg.N_CUT] == len(edge)
    add_cut()
    expected = A(w.p)
    np.testing.assert_allclose(w.u, expected, rtol=0, atol=1e-13 * np.abs(expected).max())
    assert all(w.p[i, j] == 0.0 for i, j in edge)


def test_norm_calls_no_blas(monkeypatch):
    # NumPy's BLAS entry points raise while NORM solves (OpenBLAS threads from 10 000 entries
    # on and waits for a busy second core: issue 15): the solve must not reach them.
    import numpy

    from railti.model.contact.grid import Grid
    from railti.model.contact.normal.norm import solve_normal
    from railti.model.materials import ContactMaterial

    def refuse(*args, **kwargs):
        raise AssertionError("a BLAS call on NORM's path")

    for name in ("dot", "vdot", "inner", "matmul", "tensordot"):
        monkeypatch.setattr(numpy, name, refuse)
    grid = Grid.centred(1.2e-3, 1.2e-3, 110, 110)  # 12 100 elements: above OpenBLAS's threshold
    h = grid.quadratic_gap(1.0, 1.0)
    sol = solve_normal(grid, h, ContactMaterial.steel(), force=1e4)
    assert sol.n_contact > 10_000 // 2


@pytest.mark.parametrize("shape", [(6, 5), (7, 8), (1, 4)])
def test_strang_circulant_keeps_the_central_offsets(shape):
    # Definition (Strang 1986): the circulant whose entry at index k is the kernel's at the
    # offset d ≡ k (mod n) with |d| < n/2, the mean of the two offsets ±n/2 for even n.
    # Built here offset by offset from that definition.
    nx, ny = shape
    c = np.random.default_rng(1).random((2 * nx - 1, 2 * ny - 1))

    def central(k, n):
        d = k if k < n / 2 else k - n
        return [(d, 1.0)] if 2 * abs(d) != n else [(n // 2, 0.5), (-(n // 2), 0.5)]

    expected = np.zeros(shape)
    for k in range(nx):
        for l in range(ny):
            expected[k, l] = sum(wi * wj * c[di + nx - 1, dj + ny - 1]
                                 for di, wi in central(k, nx) for dj, wj in central(l, ny))
    np.testing.assert_allclose(convolution.strang(c, shape), expected, rtol=1e-15, atol=0)


@pytest.mark.parametrize("level", [(0.0, 0.5, 0.5), (3e-6, 0.0, 0.0), (-1.0, 0.0, 0.0)])
def test_box_is_the_bounding_box_of_h_below_the_level(level):
    # Oracle: NumPy's min, max and the rows / columns holding h < c0 + c1 min h + c2 max h
    # (np.flatnonzero of the mask's any over each axis); integers and extrema are exact.
    from railti.kernels.norm_cg import Workspace

    nx, ny = 17, 11
    f = _fields(nx, ny, seed=4)
    h = f["h"] + 1e-6 * np.random.default_rng(4).random((nx, ny))
    h[3, 7] = -2e-6  # an isolated low element widens the box
    w = Workspace(nx, ny, 2 * ny + 1)
    w.h[...] = h
    w.box_in[:] = level
    w.box()
    h_min, h_max, i0, i1, j0, j1 = w.box_out.tolist()
    assert h_min == h.min() and h_max == h.max()
    mask = h < level[0] + level[1] * h.min() + level[2] * h.max()
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if rows.size == 0:
        assert i1 < 0
    else:
        assert (i0, i1, j0, j1) == (rows[0], rows[-1], cols[0], cols[-1])


@pytest.mark.parametrize("prescribed", ["force", "approach"])
def test_finish_gives_the_solution_scalars_and_gap(prescribed):
    # Oracle: the NumPy form of norm.solve_normal's result before it moved into a kernel:
    # δ = mean(u + h) over p > 0 (force prescribed) or the approach, e = u + h − δ, the gap
    # e with 0 in contact, the residual max(|e| on p > 0, max(−e, 0) elsewhere), Σ p, max p,
    # the contact count. Sums in another order: 1e-12 relative; elementwise to round-off.
    from railti.kernels import norm_cg as cg

    nx, ny = 13, 9
    force, approach = (2e3, None) if prescribed == "force" else (None, 1.2e-5)
    w, f = _loaded(nx, ny, force, 1e-8, approach)
    w.finish()
    p, u, h = f["p"], f["u"], f["h"]
    on = p > 0
    delta = float((u + h)[on].mean()) if force else approach
    e = u + h - delta
    worst = max(np.abs(e[on]).max(), np.clip(-e[~on], 0.0, None).max(initial=0.0))
    st = w.state
    assert st[cg.DELTA] == pytest.approx(delta, rel=1e-12)
    assert st[cg.N_ACTIVE] == on.sum() and st[cg.P_MAX] == p.max()
    assert st[cg.TOTAL] == pytest.approx(p.sum(), rel=1e-12)
    assert st[cg.WORST] == pytest.approx(worst, rel=1e-9)  # a difference of nearly equal terms
    atol = 1e-15 * (np.abs(u) + np.abs(h) + abs(delta)).max()  # fast math may add in another order
    np.testing.assert_allclose(w.g, np.where(on, 0.0, u + h - st[cg.DELTA]), rtol=0, atol=atol)
    assert np.all(w.g[on] == 0.0)


def test_hertz_start_is_hertz_pressure_and_the_fit():
    # Oracle: the NumPy form of norm._quadratic_start before it moved into a kernel (session
    # 8): x, y from the minimum, r² = x²/a² + y²/b², q = q_min + A x² + B y² + C x y, the
    # misfit max |q − h| where r² < reach², p = p0 √(1 − r²). The grid keeps |1 − r²| ≥ 1e-6,
    # so a few ulp of r² (the kernel may fuse multiply-adds) move p by < 1e-12 p0.
    from railti.kernels.norm_cg import Workspace

    nx, ny, dx, dy = 15, 12, 1e-4, 1.5e-4
    i, j, sx, sy = 7, 5, 0.3e-4, -0.2e-4
    A, B, C, q_min, a, b, p0, reach2 = 1.3, 2.1, 0.05, -1e-7, 6e-4, 5e-4, 1.1e9, 1.44
    x = (np.arange(nx) - i) * dx - sx
    y = (np.arange(ny) - j) * dy - sy
    r2 = (x * x / (a * a))[:, None] + (y * y / (b * b))[None, :]
    assert np.abs(1.0 - r2).min() > 1e-6
    q = (q_min + A * x * x)[:, None] + (B * y * y)[None, :] + C * x[:, None] * y[None, :]
    h = q + 1e-9 * np.random.default_rng(2).standard_normal((nx, ny))
    near = r2 < reach2
    p = p0 * np.sqrt(np.clip(1.0 - r2, 0.0, None))
    w = Workspace(nx, ny, 2 * ny)
    w.h[...] = h
    w.hertz_in[:] = (i, j, dx, dy, sx, sy, A, B, C, q_min, a, b, p0, reach2)
    w.hertz_start()
    misfit, n_near, loaded, total = w.hertz_out.tolist()
    np.testing.assert_allclose(w.p, p, rtol=0, atol=1e-12 * p0)
    assert n_near == near.sum() and loaded == (p > 0).sum()
    assert total == pytest.approx(p.sum(), rel=1e-12)
    assert misfit == pytest.approx(np.abs(q - h)[near].max(), rel=1e-6)  # ~1e-9 from ~1e-7 terms
