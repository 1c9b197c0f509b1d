"""TANG: tangential problems (steady rolling, shift, transient rolling) against analytic theory."""

import csv
import math
from pathlib import Path

import numpy as np
import pytest

from railti.errors import InputError
from railti.model.contact.normal import hertz
from railti.model.contact.grid import Grid
from railti.model.contact.normal.norm import solve_normal
from railti.model.contact.tangential.tang import (Friction, solve_shift, solve_shift_force, solve_steady,
                                       solve_steady_force, solve_transient)
from railti.model.materials import ContactMaterial, Material

STEEL = ContactMaterial.of(Material.from_G_nu(82e9, 0.25))
KALKER_CSV = Path("/work/shared/reference/kalker_coefficients.csv")


def _hertz_normal(a_over_b, n, force=1.0e4, scale=1.05, material=STEEL):
    A = 1.0
    B = hertz.curvature_B_from_ratio(A, a_over_b)
    hz = hertz.solve_force(A, B, force, material)
    grid = Grid.hertzian(hz.a, hz.b, n, n, scale)
    return hz, solve_normal(grid, grid.quadratic_gap(A, B), material, force=force)


def _kalker_row(a_over_b, nu):
    kind, g = ("a/b", a_over_b) if a_over_b <= 1 else ("b/a", 1.0 / a_over_b)
    with KALKER_CSV.open() as f:
        for row in csv.reader(line for line in f if not line.startswith("#")):
            if row[0] == kind and float(row[1]) == g and float(row[2]) == nu:
                return tuple(float(v) for v in row[3:])
    raise LookupError((a_over_b, nu))


@pytest.mark.parametrize("a_over_b", [0.5, 1.0, 2.0])
def test_small_creepage_limit_gives_kalker_coefficients(a_over_b):
    # Kalker (1990) Table E.3 at ν = 0.25 (the published table, no interpolation): in full
    # adhesion Fx = −G c² C11 ξ, Fy = −G c² C22 η − G c³ C23 φ, c = √(ab). The grid error is
    # O(dx) (traction singular at the leading edge): 1.2–1.6 % on 64 × 64, hence 2 %.
    C11, C22, C23, _ = _kalker_row(a_over_b, 0.25)
    hz, normal = _hertz_normal(a_over_b, 64)
    c = math.sqrt(hz.a * hz.b)
    G, small = STEEL.G, 1e-9
    fx = solve_steady(normal, STEEL, 0.3, (small, 0.0, 0.0)).fx
    fy = solve_steady(normal, STEEL, 0.3, (0.0, small, 0.0)).fy
    fy_spin = solve_steady(normal, STEEL, 0.3, (0.0, 0.0, small / c)).fy
    assert -fx / (G * c * c * small) == pytest.approx(C11, rel=0.02)
    assert -fy / (G * c * c * small) == pytest.approx(C22, rel=0.02)
    assert -fy_spin / (G * c ** 3 * small / c) == pytest.approx(C23, rel=0.02)


def test_cattaneo_shift_against_analytic():
    # Cattaneo (1938), Johnson (1985) Eq. 7.42 for two equal spheres: with Q = |Fx| < μP the
    # adhesion radius is c = a (1 − Q/μP)^{1/3} and the shift δ = 3μP(2−ν)/(8Ga)·[1 − (1 −
    # Q/μP)^{2/3}]. On a 40 × 40 grid over ±1.05a the shift agrees within 0.5 % and the
    # adhesion area within about two element rows.
    mat = ContactMaterial.of(Material.from_G_nu(200e6, 0.42))
    hz, normal = _hertz_normal(1.0, 40, force=9.1954, material=mat)
    mu, ratio = 0.4, 0.875
    sol = solve_shift_force(normal, mat, mu, fx=-ratio * mu * hz.normal_force)
    a = hz.a
    expected = 3 * mu * hz.normal_force * (2 - mat.nu) / (8 * mat.G * a) * (1 - (1 - ratio) ** (2 / 3))
    assert sol.shift[0] == pytest.approx(expected, rel=5e-3)
    assert sol.fx == pytest.approx(-ratio * mu * hz.normal_force, rel=1e-9)
    c = a * (1 - ratio) ** (1 / 3)
    cell = normal.grid.element_area
    assert sol.n_adhesion * cell == pytest.approx(math.pi * c * c, abs=2 * 2 * math.pi * c * normal.grid.dx)
    # slip opposite to the traction everywhere in the slip area, |p| = μ p there
    slip = sol.slip
    dot = sol.px * sol.sx + sol.py * sol.sy
    assert np.all(dot[slip] < 0)
    assert np.allclose(sol.traction[slip], mu * normal.pressure[slip], rtol=1e-12)
    assert np.all(sol.traction <= mu * normal.pressure * (1 + 1e-12))


def test_carter_two_dimensional_rolling():
    # Carter (1926), Johnson Eq. 8.37: for a cylinder (h = x²/2R) the creep force obeys
    # |ξ| = (μa/R)(1 − √(1 − F/μN)) with adhesion at the leading edge, width 2a√(1 − F/μN).
    # One strip 200 mm wide (CONTACT's carter2d set-up), 200 elements over ±1.05a: 0.5 %.
    mat = ContactMaterial.of(Material.from_G_nu(82e9, 0.28))
    R, a, mu = 0.5, 1e-3, 0.3
    grid = Grid(-1.05 * a, -0.1, 2.1 * a / 200, 0.2, 200, 1)
    # 2-D Hertz: N per unit length = π a² E*/(4R), E* = G/(1−ν) (Johnson Eq. 4.43)
    N = math.pi * a * a * mat.G / (1 - mat.nu) / (4 * R) * 0.2
    normal = solve_normal(grid, grid.quadratic_gap(1 / (2 * R), 0.0), mat, force=N)
    ratio = 0.64
    xi = -(mu * a / R) * (1 - math.sqrt(1 - ratio))
    sol = solve_steady(normal, mat, mu, (xi, 0.0, 0.0))
    assert sol.fx / (mu * N) == pytest.approx(ratio, rel=5e-3)
    adhesion_x = grid.x[sol.adhesion[:, 0]]
    assert adhesion_x.max() > 0.95 * a  # adhesion at the leading edge (+x)
    assert len(adhesion_x) * grid.dx == pytest.approx(2 * a * math.sqrt(1 - ratio), abs=3 * grid.dx)


def test_signs_saturation_and_power():
    # DESIGN.md §3: positive creepage gives negative force. Large creepage: full slip with
    # |F| = μ Fn up to the slight turning of the slip by the xy coupling (antisymmetric in y,
    # relative O(u/(ξ dq)) ~ 1e-7 here), and the frictional power ≈ μ Fn |ξ| V.
    hz, normal = _hertz_normal(1.0, 16)
    sol = solve_steady(normal, STEEL, 0.3, (2e-4, -1e-4, 0.0), speed=20.0)
    assert sol.fx < 0 < sol.fy
    big = solve_steady(normal, STEEL, 0.3, (0.2, 0.0, 0.0), speed=20.0)
    assert big.n_adhesion == 0 and big.n_slip == normal.n_contact
    assert big.fx == pytest.approx(-0.3 * normal.normal_force, rel=1e-6)
    assert big.frictional_power == pytest.approx(0.3 * normal.normal_force * 0.2 * 20.0, rel=2e-3)
    assert big.frictional_power > 0


def test_force_prescribed_steady_rolling_inverts_creepage():
    hz, normal = _hertz_normal(0.7, 20)
    direct = solve_steady(normal, STEEL, 0.3, (3e-4, 2e-4, 0.5))
    back = solve_steady_force(normal, STEEL, 0.3, fx=direct.fx, fy=direct.fy, creepage=(0, 0, 0.5))
    assert back.creepage[0] == pytest.approx(3e-4, rel=1e-6)
    assert back.creepage[1] == pytest.approx(2e-4, rel=1e-6)
    one = solve_steady_force(normal, STEEL, 0.3, fx=direct.fx, creepage=(0, 2e-4, 0.5))
    assert one.creepage[0] == pytest.approx(3e-4, rel=1e-8)


def test_transient_rolling_reaches_steady_state():
    # Eq. 47 stepped with dq = dx from zero traction tends to the steady state of the same
    # discretisation (memory of the start decays by a factor ≈ 0.74 per step here, so after
    # 4·nx = 56 steps to ~1e-8 of μ p_max), and warm-started steps need one active-set pass.
    hz, normal = _hertz_normal(1.0, 14)
    speed, dx = 10.0, normal.grid.dx
    creep = (4e-4, 1e-4, 2.0)
    steady = solve_steady(normal, STEEL, 0.3, creep)
    state = None
    for _ in range(4 * normal.grid.nx):
        state = solve_transient(normal, STEEL, 0.3, creep, dt=dx / speed, speed=speed, previous=state)
    scale = 0.3 * normal.pmax
    assert np.abs(state.px - steady.px).max() < 1e-6 * scale
    assert np.abs(state.py - steady.py).max() < 1e-6 * scale
    assert state.n_adhesion == steady.n_adhesion
    assert state.iterations == 1


def test_static_and_kinetic_friction():
    hz, normal = _hertz_normal(1.0, 16)
    sol = solve_steady(normal, STEEL, Friction(0.4, 0.3), (8e-4, 0.0, 0.0))
    assert np.allclose(sol.traction[sol.slip], 0.3 * normal.pressure[sol.slip], rtol=1e-12)
    assert np.all(sol.traction[sol.adhesion] <= 0.4 * normal.pressure[sol.adhesion] * (1 + 1e-12))


def test_bad_input():
    hz, normal = _hertz_normal(1.0, 8)
    with pytest.raises(InputError, match="friction coefficient must be > 0"):
        solve_steady(normal, STEEL, -0.1, (1e-3, 0, 0))
    with pytest.raises(InputError, match="exceeds static"):
        Friction(0.2, 0.3)
    with pytest.raises(InputError, match="three finite numbers"):
        solve_steady(normal, STEEL, 0.3, (1e-3, float("nan"), 0))
    with pytest.raises(InputError, match="creepage must be"):
        solve_steady(normal, STEEL, 0.3, "fast")
    with pytest.raises(InputError, match="strictly within"):
        solve_steady_force(normal, STEEL, 0.3, fx=0.31 * normal.normal_force)
    with pytest.raises(InputError, match="shift must be"):
        solve_shift(normal, STEEL, 0.3, (1.0,))
    with pytest.raises(InputError, match="dt and speed"):
        solve_transient(normal, STEEL, 0.3, (0, 0, 0), dt=0.0, speed=1.0)
    empty = solve_normal(normal.grid, np.full(normal.grid.shape, 1e-3), STEEL, approach=1e-5)
    with pytest.raises(InputError, match="no contact area"):
        solve_steady(empty, STEEL, 0.3, (1e-3, 0, 0))


def test_strip_sum_kernel_matches_numpy():
    # Taichi kernel vs its NumPy oracle, and the defining property: it inverts the backward
    # difference p_i − p_{i+1} inside each run of the mask.
    from railti.kernels.tang_operators import strip_sum_from_leading_edge, strip_sum_numpy

    rng = np.random.default_rng(7)
    q = rng.standard_normal((13, 6))
    mask = rng.random((13, 6)) < 0.7
    got = strip_sum_from_leading_edge(q, mask)
    assert np.allclose(got, strip_sum_numpy(q, mask), rtol=1e-14, atol=1e-14)
    nxt = np.vstack([got[1:], np.zeros((1, 6))])
    assert np.allclose((got - nxt)[mask & np.vstack([mask[1:], np.zeros((1, 6), bool)])],
                       q[mask & np.vstack([mask[1:], np.zeros((1, 6), bool)])])


def test_gmres_solves_a_nonsymmetric_system():
    # Oracle: numpy.linalg.solve on a well-conditioned nonsymmetric matrix.
    from railti.model.contact.tangential.krylov import gmres

    rng = np.random.default_rng(11)
    J = np.eye(120) * 4 + rng.standard_normal((120, 120)) / 12
    b = rng.standard_normal(120)
    x, count = gmres(lambda v: J @ v, b, rtol=1e-12, restart=30)
    assert np.allclose(x, np.linalg.solve(J, b), rtol=1e-9, atol=1e-10)
    assert 0 < count < 200


def test_dissimilar_materials_couple_pressure_into_rolling():
    # Kalker's difference parameter K: at zero creepage the pressure alone makes tangential
    # tractions in rolling (steady and transient). Swapping wheel and rail keeps G and ν and
    # flips K, hence the slip right-hand side, so the Coulomb solution flips sign exactly.
    soft, hard = Material.from_G_nu(60e9, 0.2), Material.from_G_nu(82e9, 0.3)
    pair, swapped = ContactMaterial.of(soft, hard), ContactMaterial.of(hard, soft)
    assert pair.K != 0 and pair.K == pytest.approx(-swapped.K) and pair.G == swapped.G
    hz, normal = _hertz_normal(1.0, 16, material=pair)
    one = solve_steady(normal, pair, 0.3, (0.0, 0.0, 0.0))
    two = solve_steady(normal, swapped, 0.3, (0.0, 0.0, 0.0))
    assert np.abs(one.px).max() > 1e-4 * 0.3 * normal.pmax
    assert np.allclose(one.px, -two.px, rtol=1e-6, atol=1e-9 * normal.pmax)
    step = solve_transient(normal, pair, 0.3, (0.0, 0.0, 0.0), dt=1e-4, speed=1.0)
    assert np.abs(step.px).max() > 0.0
    same = ContactMaterial.of(hard)
    quiet = solve_steady(normal, same, 0.3, (0.0, 0.0, 0.0))
    assert quiet.n_slip == 0 and np.abs(quiet.px).max() == 0.0


@pytest.mark.slow
def test_kalker_c11_convergence_slope():
    # Accuracy study (run by name): the full-adhesion C11 of a circular contact approaches
    # Kalker's 4.12 (Table E.3, ν = 0.25, 3 digits) about as O(dx) — the leading-edge traction
    # singularity limits piecewise-constant elements to first order. Fitted over 4 grids.
    C11 = _kalker_row(1.0, 0.25)[0]
    sizes, errors = [16, 32, 64, 128], []
    for n in sizes:
        hz, normal = _hertz_normal(1.0, n)
        c2 = hz.a * hz.b
        fx = solve_steady(normal, STEEL, 0.3, (1e-9, 0.0, 0.0)).fx
        errors.append(-fx / (STEEL.G * c2 * 1e-9) / C11 - 1.0)
    slope = np.polyfit(np.log(1.0 / np.asarray(sizes)), np.log(np.abs(errors)), 1)[0]
    assert 0.8 < slope < 1.6
    assert abs(errors[-1]) < 0.01


@pytest.mark.parametrize("problem", ["steady", "transient"])
def test_solve_on_the_contact_window_equals_the_full_grid(problem, monkeypatch):
    # TANG solves on the bounding box of the contact area (plus a margin) when it is small
    # against the grid: tractions vanish outside the contact, so the restricted operator is
    # the same and only the preconditioner differs. On a grid of ±2.5 semi-axes (contact box
    # ~17 % of the grid) the windowed and full-grid solutions (both to tolerance 1e-8 on the
    # slip) agree to 1e-6 of μ p_max, in partial slip.
    from railti.model.contact.tangential import tang

    hz = hertz.solve_force(1.0, 1.0, 1.0e4, STEEL)
    grid = Grid.hertzian(hz.a, hz.b, 40, 40, 2.5)
    normal = solve_normal(grid, grid.quadratic_gap(1.0, 1.0), STEEL, force=1.0e4)
    window = tang._Window.around(grid, normal.contact)
    assert window.grid.size < 0.3 * grid.size

    def solve():
        if problem == "steady":
            return solve_steady(normal, STEEL, 0.3, (5e-4, 0.0, 0.0), tol=1e-8)
        # two steps of 0.4 mm from rest at ξ = 3e-3: the leading part adheres, the rest slips
        first = solve_transient(normal, STEEL, 0.3, (3e-3, 0.0, 0.0), dt=4e-4, speed=1.0, tol=1e-8)
        return solve_transient(normal, STEEL, 0.3, (3e-3, 0.0, 0.0), dt=4e-4, speed=1.0,
                               previous=first, tol=1e-8)

    windowed = solve()
    monkeypatch.setattr(tang, "_WINDOW_SHARE", 0.0)  # every box is "too large": full grid
    full = solve()
    scale = 0.3 * normal.pmax
    assert 0 < windowed.n_adhesion < normal.n_contact
    np.testing.assert_array_equal(windowed.adhesion, full.adhesion)
    np.testing.assert_allclose(windowed.px, full.px, atol=1e-6 * scale)
    np.testing.assert_allclose(windowed.py, full.py, atol=1e-6 * scale)


def test_operators_are_cached_per_shape_not_position():
    # The influence kernels depend on the element size and count only (Boussinesq–Cerruti on
    # a uniform grid is translation invariant): Grid.at_origin is the cache key, so grids of
    # one shape at different places share one operator, and a part of an operator is the
    # operator of that part's shape (same kernels, cut from the larger ones).
    from railti.model.contact.halfspace import halfspace

    grid = Grid(-3e-3, 1e-3, 2e-4, 1.5e-4, 12, 9)
    origin = grid.at_origin()
    assert (origin.x0, origin.y0) == (0.0, 0.0)
    assert (origin.dx, origin.dy, origin.shape) == (grid.dx, grid.dy, grid.shape)
    moved = Grid(5.0, -2.0, grid.dx, grid.dy, grid.nx, grid.ny)
    assert halfspace(grid, STEEL) is halfspace(moved, STEEL)
    assert halfspace(grid, STEEL).grid == origin
    part = halfspace(grid, STEEL).part(7, 4)
    assert part.grid == Grid(0.0, 0.0, grid.dx, grid.dy, 7, 4)
    small = halfspace(part.grid, STEEL)
    for c in part.kernels:
        np.testing.assert_array_equal(part.kernels[c], small.kernels[c])


@pytest.mark.parametrize("path", ["pocketfft", "scipy.fft", "kernel product"])
def test_block_operators_match_fft_convolution(path, monkeypatch):
    # The Newton step's split-axis block convolution and periodic inverse against
    # railti.kernels.convolution.FFTConvolution (apply_block / solve_block, themselves checked
    # against the direct sum in test_halfspace), with and without SciPy's internal pocketfft
    # binding, and with the spectrum product of the large grids' Taichi kernel (whose NumPy
    # reference is the NumPy product of the other paths); same transforms in another order:
    # agreement to rounding (1e-12 of the largest).
    from railti.kernels import tang_operators as ktang
    from railti.kernels.convolution import FFTConvolution
    from railti.model.contact.halfspace import halfspace

    if path == "scipy.fft":
        monkeypatch.setattr(ktang, "_pocketfft", None)
    if path == "kernel product":
        monkeypatch.setattr(ktang, "_KERNEL_PRODUCT_SIZE", 0)
    grid = Grid(0.0, 0.0, 2e-4, 1.5e-4, 13, 9)
    space = halfspace(grid, STEEL, (1e-4, 0.0))
    names = ("xx", "xy", "yy")
    kernels = [space.kernels[c] for c in names]
    ref = FFTConvolution(dict(zip(names, kernels)), grid.shape)
    op = ktang.BlockToeplitz(*kernels, grid.shape)
    assert (op._kernel_product is not None) == (path == "kernel product")
    p = np.random.default_rng(3).standard_normal((2,) + grid.shape)
    u = ref.apply_block(names, p)
    scale = np.abs(u).max()
    np.testing.assert_allclose(op.apply(p), u, rtol=0, atol=1e-12 * scale)
    cells = np.flatnonzero(np.random.default_rng(4).random(grid.shape) < 0.6)
    index = op.index(cells)
    masked = np.zeros_like(p)
    masked.reshape(2, -1)[:, cells] = p.reshape(2, -1)[:, cells]
    want = ref.apply_block(names, masked).reshape(2, -1)[:, cells]
    np.testing.assert_allclose(op.apply_at(p.reshape(2, -1)[:, cells], index), want,
                               rtol=0, atol=1e-12 * scale)
    # a series on one set of positions after clear() (no zeroing per call)
    op.apply(p)
    op.clear()
    for _ in range(2):
        np.testing.assert_allclose(op.apply_at(p.reshape(2, -1)[:, cells], index, clear=False),
                                   want, rtol=0, atol=1e-12 * scale)
    assert op.centre == (kernels[0][12, 8], kernels[2][12, 8])
    inv = ktang.PeriodicBlockInverse(*kernels, grid.shape)
    z = ref.solve_block(names, u)
    np.testing.assert_allclose(inv.solve(u), z, rtol=0, atol=1e-12 * np.abs(z).max())


@pytest.mark.parametrize("transport", [False, True])
def test_newton_preconditioner_kernel_matches_numpy(transport):
    # Taichi kernel of the Newton step's strip preconditioner vs its Python oracle on a random
    # partition (outside / adhesion / slip) of a 17 × 6 grid: same sums in the same order.
    from railti.kernels.tang_operators import newton_preconditioner, newton_preconditioner_numpy

    rng = np.random.default_rng(5)
    shape = (17, 6)
    kind = rng.choice(np.array([0, 1, 2], dtype=np.int8), size=shape, p=[0.2, 0.5, 0.3])
    pos = np.zeros(shape, dtype=np.int32)
    na, ns = int((kind == 1).sum()), int((kind == 2).sum())
    pos[kind == 1] = np.arange(na)
    pos[kind == 2] = np.arange(ns)
    z = rng.standard_normal((2,) + shape)
    rs, d = rng.standard_normal(ns), 1.0 + rng.random(ns)
    angle = rng.random(ns) * 2 * np.pi
    t = np.ascontiguousarray(np.stack([-np.sin(angle), np.cos(angle)]))
    coupling = (-0.9, -0.7)
    got = newton_preconditioner(z, kind, pos, rs, d, t, na, transport, coupling)
    want = newton_preconditioner_numpy(z, kind, pos, rs, d, t, na, transport, coupling)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-14)
    if not transport:  # without transport: z in adhesion, the diagonal in slip
        np.testing.assert_array_equal(got[2 * na:], rs / d)


@pytest.mark.parametrize("case", ["creepage", "spin field", "dissimilar"])
def test_coarse_grid_start_changes_only_the_path(case, monkeypatch):
    # A cold steady solve on a window of >= _COARSE_MIN elements each way starts from the
    # same problem on 2 × 2 elements (copied state). Only the starting point differs, so the
    # solution is the one of the plain start to the solver's tolerance (1e-8 on the slip:
    # tractions within 1e-6 of μ p_max, the same adhesion area), in no more fine Newton steps
    # (here 7 / 7, 6 / 14 and 6 / 8 against the plain start).
    from railti.model.contact.tangential import tang

    material = STEEL
    if case == "dissimilar":
        material = ContactMaterial.of(Material.from_G_nu(60e9, 0.2), Material.from_G_nu(82e9, 0.3))
    _hz, normal = _hertz_normal(1.0, 48, material=material)
    assert min(tang._Window.around(normal.grid, normal.contact).grid.shape) >= tang._COARSE_MIN
    spin = None
    if case == "spin field":
        X, _Y = normal.grid.mesh()
        spin = 2.0 + 300.0 * X  # [1/m], varying along x
    creep = (3e-4, 1e-4, 0.0)

    def solve():
        return solve_steady(normal, material, 0.3, creep, spin_field=spin)

    coarse = solve()
    monkeypatch.setattr(tang, "_COARSE_MIN", 10 ** 9)
    plain = solve()
    scale = 0.3 * normal.pmax
    assert 0 < plain.n_adhesion < normal.n_contact
    np.testing.assert_array_equal(coarse.adhesion, plain.adhesion)
    np.testing.assert_allclose(coarse.px, plain.px, atol=1e-6 * scale)
    np.testing.assert_allclose(coarse.py, plain.py, atol=1e-6 * scale)
    assert coarse.iterations <= plain.iterations


def test_no_coarse_start_with_static_above_kinetic_friction(monkeypatch):
    # With μ_s > μ_k the steady problem has more than one solution and which one a solve
    # reaches depends on its start (a reviewer found Fy 1.581e3 / 1.577e3 N and 73 / 61 adhesion
    # elements with and without the coarse start): the coarse start is skipped there, so the
    # result is exactly the plain start's, whatever the window size.
    from railti.model.contact.tangential import tang

    _hz, normal = _hertz_normal(1.0, 48)
    assert min(tang._Window.around(normal.grid, normal.contact).grid.shape) >= tang._COARSE_MIN
    friction = Friction(0.5, 0.25)
    first = solve_steady(normal, STEEL, friction, (1e-3, 3e-4, 0.5))
    monkeypatch.setattr(tang, "_COARSE_MIN", 10 ** 9)
    plain = solve_steady(normal, STEEL, friction, (1e-3, 3e-4, 0.5))
    np.testing.assert_array_equal(first.px, plain.px)
    np.testing.assert_array_equal(first.adhesion, plain.adhesion)


@pytest.mark.parametrize("transport", [False, True])
def test_strip_preconditioner_from_cell_lists_equals_from_masks(transport):
    # StripPreconditioner.prepare_cells (the Newton steps' partition from the flat indices of
    # the adhesion and slip elements) against prepare (from kind / pos masks, itself checked
    # against the Python oracle above) on one random partition: the same launch inputs, so
    # the same floats.
    from railti.kernels.tang_operators import StripPreconditioner

    rng = np.random.default_rng(8)
    shape = (13, 9)
    kind = rng.choice(np.array([0, 1, 2], dtype=np.int8), size=shape, p=[0.2, 0.5, 0.3])
    adh, slip = np.flatnonzero(kind == 1), np.flatnonzero(kind == 2)
    na, ns = adh.size, slip.size
    pos = np.zeros(shape, dtype=np.int32)
    pos.reshape(-1)[adh] = np.arange(na)
    pos.reshape(-1)[slip] = np.arange(ns)
    d = 1.0 + rng.random(ns)
    angle = rng.random(ns) * 2 * np.pi
    t = np.ascontiguousarray(np.stack([-np.sin(angle), np.cos(angle)]))
    rs = rng.standard_normal(ns)
    z = rng.standard_normal((2,) + shape)
    results = []
    for from_cells in (False, True):
        strips = StripPreconditioner(z)
        strips.kind[:] = 2          # stale state of an earlier partition: must be overwritten
        if from_cells:
            strips.prepare_cells(adh, slip, d, t[0], t[1], transport, (-0.9, -0.7))
        else:
            strips.prepare(kind, pos, d, t, na, transport, (-0.9, -0.7))
        results.append(strips(rs).copy())
    np.testing.assert_array_equal(results[1], results[0])


def test_gmres_kept_basis_arrays_give_the_fresh_result(monkeypatch):
    # GMRES keeps its Arnoldi arrays between calls (krylov._basis): solves of different sizes
    # in turn must equal, to the bit, the same solves on fresh arrays (_KEEP_BASIS = 0), and
    # numpy.linalg.solve to the GMRES tolerance.
    from railti.model.contact.tangential import krylov

    rng = np.random.default_rng(12)
    systems = []
    for n in (150, 60, 150):
        J = np.eye(n) * 4 + rng.standard_normal((n, n)) / 12
        systems.append((J, rng.standard_normal(n)))

    def solve_all():
        return [krylov.gmres(lambda v, J=J: J @ v, b, rtol=1e-10, restart=40 if b.size > 100 else 100)
                for J, b in systems]

    kept = solve_all()
    monkeypatch.setattr(krylov, "_KEEP_BASIS", 0)
    fresh = solve_all()
    for (x, count), (y, count_fresh), (J, b) in zip(kept, fresh, systems):
        np.testing.assert_array_equal(x, y)
        assert count == count_fresh
        np.testing.assert_allclose(x, np.linalg.solve(J, b), rtol=1e-8, atol=1e-9)
