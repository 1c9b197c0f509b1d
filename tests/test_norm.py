"""NORM: normal contact on a grid, against Hertz, a dense NNLS solve and bad input."""

import numpy as np
import pytest
from scipy import linalg, optimize

from railti.errors import InputError, SolverError
from railti.kernels.influence import influence_kernels
from railti.model.contact.normal import hertz
from railti.model.contact.grid import Grid
from railti.model.contact.halfspace import halfspace
from railti.model.contact.normal.norm import solve_normal
from railti.model.materials import ContactMaterial

STEEL = ContactMaterial.steel()


def _hertz_case(a_over_b, n, force=1.0e4, A=1.0):
    B = hertz.curvature_B_from_ratio(A, a_over_b)
    hz = hertz.solve_force(A, B, force, STEEL)
    grid = Grid.hertzian(hz.a, hz.b, n, n, 1.1)
    return hz, grid, grid.quadratic_gap(A, B)


def _slope(sizes, errors):
    return np.polyfit(np.log(1.0 / np.asarray(sizes)), np.log(np.abs(errors)), 1)[0]


@pytest.mark.parametrize("a_over_b", [1.0, 0.5])
def test_converges_to_hertz(a_over_b):
    # Reference: Hertz (railti.model.contact.normal.hertz, checked against Johnson 1985 in its tests).
    # Piecewise-constant elements collocated at centres: p_max (element value nearest the
    # centre) converges as dx², the force at given approach and the approach at given force
    # about as dx^1.5 (the boundary row of elements); fitted over 4 grids.
    sizes = [10, 20, 40, 80]
    err_p, err_f, err_d = [], [], []
    for n in sizes:
        hz, grid, h = _hertz_case(a_over_b, n)
        by_force = solve_normal(grid, h, STEEL, force=hz.normal_force)
        by_approach = solve_normal(grid, h, STEEL, approach=hz.approach)
        err_p.append(by_force.pmax / hz.p0 - 1.0)
        err_d.append(by_force.approach / hz.approach - 1.0)
        err_f.append(by_approach.normal_force / hz.normal_force - 1.0)
    assert 1.8 < _slope(sizes, err_p) < 2.4
    assert _slope(sizes, err_f) > 1.3 and _slope(sizes, err_d) > 1.3
    assert abs(err_p[-1]) < 3e-4 and abs(err_f[-1]) < 1e-4 and abs(err_d[-1]) < 1e-4


def test_contact_area_tends_to_hertz_ellipse():
    # The element count times dA approaches π a b; the staircase boundary error is about one
    # element row, i.e. relative O(dx/a): 1 % on 80 × 80.
    hz, grid, h = _hertz_case(0.5, 80)
    sol = solve_normal(grid, h, STEEL, force=hz.normal_force)
    assert sol.n_contact * grid.element_area == pytest.approx(hz.area, rel=0.01)
    X, Y = grid.mesh()
    inside = (X / hz.a) ** 2 + (Y / hz.b) ** 2 < 0.97
    assert np.all(sol.contact[inside])


@pytest.mark.parametrize("a_over_b", [1.0, 0.5])
def test_contact_area_converges_to_hertz(a_over_b):
    # Issue 3 §4: the contact area (elements in contact × dA) converges to π a b. The staircase
    # boundary makes the error O(dx/a) but not monotone (16² lands on the other side), so the
    # fitted slope over 4 grids is ~0.8 here; we ask > 0.5 and 0.5 % on 128².
    sizes = [16, 32, 64, 128]
    errors = []
    for n in sizes:
        hz, grid, h = _hertz_case(a_over_b, n)
        sol = solve_normal(grid, h, STEEL, force=hz.normal_force)
        errors.append(sol.n_contact * grid.element_area / hz.area - 1.0)
    assert _slope(sizes, errors) > 0.5
    assert abs(errors[-1]) < 5e-3


def test_complementarity_and_force_consistency():
    hz, grid, h = _hertz_case(1.0, 30)
    sol = solve_normal(grid, h, STEEL, force=hz.normal_force)
    assert sol.normal_force == pytest.approx(hz.normal_force, rel=1e-12)  # enforced exactly
    assert np.all(sol.pressure >= 0.0) and np.all(sol.gap >= -1e-9 * sol.approach)
    assert np.all(sol.gap[sol.contact] == 0.0) and sol.residual < 1e-7
    again = solve_normal(grid, h, STEEL, approach=sol.approach)
    assert again.normal_force == pytest.approx(sol.normal_force, rel=1e-7)
    assert again.n_contact == sol.n_contact


def test_matches_dense_nnls():
    # Independent solver: with A = LᵀL (Cholesky of the dense influence matrix), the LCP
    # e = A p + h − δ ≥ 0 ⊥ p ≥ 0 is the NNLS problem min |L p + L⁻ᵀ (h − δ)|.
    hz, grid, h = _hertz_case(0.7, 12)
    k = influence_kernels(grid.nx, grid.ny, grid.dx, grid.dy, STEEL.G, STEEL.nu)[0]
    I, J = np.meshgrid(np.arange(grid.nx), np.arange(grid.ny), indexing="ij")
    I, J = I.ravel(), J.ravel()
    dense = k[I[:, None] - I[None, :] + grid.nx - 1, J[:, None] - J[None, :] + grid.ny - 1]
    L = linalg.cholesky(dense)  # dense = Lᵀ L
    rhs = -linalg.solve_triangular(L, h.ravel() - hz.approach, trans="T")
    p_ref, _ = optimize.nnls(L, rhs)
    sol = solve_normal(grid, h, STEEL, approach=hz.approach)
    assert np.abs(sol.pressure.ravel() - p_ref).max() < 1e-7 * p_ref.max()


def test_normal_force_vector_from_element_normals():
    # Eq. 19: N = Σ p n dA. With every normal tilted by the same angle the vector is F·n.
    hz, grid, h = _hertz_case(1.0, 16)
    n = np.array([0.0, np.sin(0.3), np.cos(0.3)])
    sol = solve_normal(grid, h, STEEL, force=hz.normal_force, normals=np.broadcast_to(n, grid.shape + (3,)))
    assert np.allclose(sol.normal_force_vector, hz.normal_force * n, rtol=1e-12)
    # Normals that turn across the patch (a rail head of radius 0.3 m): each element weights
    # its own normal, summed here by hand from the solved pressures.
    X, Y = grid.mesh()
    angle = Y / 0.3
    normals = np.stack([np.zeros_like(angle), np.sin(angle), np.cos(angle)], axis=-1)
    sol = solve_normal(grid, h, STEEL, force=hz.normal_force, normals=normals)
    by_hand = (sol.pressure[..., None] * normals).sum(axis=(0, 1)) * grid.element_area
    assert np.allclose(sol.normal_force_vector, by_hand, rtol=1e-12)
    assert sol.normal_force_vector[2] < hz.normal_force  # tilted normals carry less vertically


def test_separated_bodies_give_no_contact():
    hz, grid, h = _hertz_case(1.0, 8)
    sol = solve_normal(grid, h + 1e-3, STEEL, approach=1e-4)
    assert sol.n_contact == 0 and sol.normal_force == 0.0


def test_bad_input_and_non_convergence():
    hz, grid, h = _hertz_case(1.0, 8)
    with pytest.raises(InputError, match="exactly one"):
        solve_normal(grid, h, STEEL)
    with pytest.raises(InputError, match="exactly one"):
        solve_normal(grid, h, STEEL, force=1.0, approach=1e-5)
    with pytest.raises(InputError, match="normal force must be > 0"):
        solve_normal(grid, h, STEEL, force=-5.0)
    with pytest.raises(InputError, match="does not match the grid"):
        solve_normal(grid, h[:-1], STEEL, force=1e4)
    bad = h.copy()
    bad[2, 3] = np.nan
    with pytest.raises(InputError, match="NaN"):
        solve_normal(grid, bad, STEEL, force=1e4)
    with pytest.raises(InputError, match="normals"):
        solve_normal(grid, h, STEEL, force=1e4, normals=np.ones((3, 3)))
    with pytest.raises(SolverError, match="did not converge") as info:
        solve_normal(grid, h, STEEL, force=1e4, max_iter=2)
    assert info.value.iterations == 2 and info.value.residual > 0


@pytest.mark.parametrize("prescribed", ["force", "approach"])
def test_window_solution_equals_the_full_grid(prescribed, monkeypatch):
    # Contact can only lie where h < δ (the displacement A p is ≥ 0), so NORM solves on the
    # box of that set when it is small: on a grid of ±3 semi-axes the box holds ~35 % of the
    # elements. Same LCP, so the same pressures as the full-grid solve (both to tol 1e-10 on
    # the relative pressure change): agreement to 1e-8 of p_max, and the same contact set.
    from railti.model.contact.normal import norm

    hz = hertz.solve_force(1.0, 2.0, 1.0e4, STEEL)
    grid = Grid.hertzian(hz.a, hz.b, 48, 48, 3.0)
    h = grid.quadratic_gap(1.0, 2.0)
    kw = {"force": 1.0e4} if prescribed == "force" else {"approach": hz.approach}
    windowed = solve_normal(grid, h, STEEL, tol=1e-10, **kw)
    w = norm._operators(halfspace(grid, STEEL)).work
    w.h[...] = h
    assert norm._window(w, grid, windowed.approach, 0.0, 0.0)[0] is not None  # the box was used
    monkeypatch.setattr(norm, "_WINDOW_SHARE", 0.0)  # no box is small enough: full grid
    full = solve_normal(grid, h, STEEL, tol=1e-10, **kw)
    np.testing.assert_array_equal(windowed.contact, full.contact)
    np.testing.assert_allclose(windowed.pressure, full.pressure, atol=1e-8 * full.pmax)
    assert windowed.approach == pytest.approx(full.approach, rel=1e-8)
    np.testing.assert_allclose(windowed.gap, full.gap, atol=1e-8 * abs(full.approach))


def test_quadratic_gap_starts_from_hertz_and_others_do_not():
    # A quadratic gap about a shifted minimum, with an offset and a linear tilt hidden in it:
    # the start is Hertz's ellipse for its curvatures about that minimum (Hertz: checked
    # against Johnson in test_hertz); the pressure is then exact to round-off at the centre
    # element (it lies on the minimum: grid offsets of whole elements). A gap that is no
    # quadratic form (|x|³ + y²) or a form rotated against the grid gets no Hertz start.
    from railti.model.contact.normal import norm

    A, B, force = 1.0, 2.0, 1.0e4
    hz = hertz.solve_force(A, B, force, STEEL)
    d = 2.2 * hz.a / 40
    grid = Grid(-1.1 * hz.a - 3 * d, -1.1 * hz.b, d, 2.2 * hz.b / 40, 40, 40)
    X, Y = grid.mesh()
    x0, y0 = -3 * d + 0.5 * d, 0.5 * grid.dy       # an element centre
    h = 2e-6 + A * (X - x0) ** 2 + B * (Y - y0) ** 2
    p = norm._quadratic_start(grid, h, STEEL, force, None)
    np.testing.assert_allclose(p, hz.pressure(X - x0, Y - y0), rtol=0, atol=1e-9 * hz.p0)
    by_approach = norm._quadratic_start(grid, h, STEEL, None, 2e-6 + hz.approach)
    np.testing.assert_allclose(by_approach, hz.pressure(X - x0, Y - y0), rtol=0, atol=1e-9 * hz.p0)
    assert norm._quadratic_start(grid, np.abs(X) ** 3 * 1e3 + Y ** 2, STEEL, force, None) is None
    assert norm._quadratic_start(grid, (X + Y) ** 2 + 0.5 * (X - Y) ** 2, STEEL, force, None) is None


def test_cg_iterations_nearly_independent_of_the_grid():
    # CONTACT's tractcurv.ref_out (case 1, 48 × 44, force prescribed, EPS 1e-6 on the RMS
    # update) reports ItCG = 7 from Hertz's start. railti's NORM, from the same start with its
    # preconditioner (Strang's circulant of the kernel), at its tighter 1e-8 on Σ|Δp|/Σp:
    # at most 10 iterations from 40² to 160² (measured 8–9; with the kernel wrapped onto the
    # periodic grid instead, 17, 17, 13, 9), and the result equal to a 1e-12 solve within
    # 1e-7 of p_max.
    import importlib.resources as resources

    from railti.io.contact_case import contact_case_from_text
    from railti.model.contact.single import solve_hertz

    case = contact_case_from_text(resources.files("railti.data").joinpath("cases/tractcurv.toml").read_text(),
                                  "tractcurv.toml")
    hz = solve_hertz(case)
    sx, sy = case.grid.scale
    for shape in [(48, 44), (40, 40), (80, 80), (160, 160)]:
        grid = Grid.centred(sx * hz.a, sy * hz.b, *shape)
        h = grid.quadratic_gap(hz.A, hz.B)
        sol = solve_normal(grid, h, case.material, force=case.normal_force)
        tight = solve_normal(grid, h, case.material, force=case.normal_force, tol=1e-12)
        assert sol.iterations <= 10, shape
        np.testing.assert_allclose(sol.pressure, tight.pressure, rtol=0, atol=1e-7 * tight.pmax)
