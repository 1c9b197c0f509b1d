"""The wear law inside FASTSIM's march (railti.kernels.fastsim_wear, model/wear/fastsim_march.py)
against the wear of the same FASTSIM solution evaluated after the solve.

The reference of each test is the grid kernel's stored fields of the same batch
(``fastsim(..., store_tractions=True)``: pressure, traction, slip velocity and power per
element, whose agreement with the kernel's own dissipated power tests/test_wear_contact.py
shows) and a formula written out here or the law's NumPy form (model/wear/*.py) on them.
The march computes the same numbers in the same order, so the tolerance is rounding: 1e-12
relative (|s| is √(sx² + sy²) in the march, NumPy's hypot after it: a few ulp).
"""

import numpy as np
import pytest

from railti.errors import SolverError
from railti.kernels.fastsim_strips import PARAMS, fastsim as fastsim_kernel
from railti.model.contact.tangential import fastsim
from railti.model.materials import ContactMaterial
from railti.model.wear.archard import Archard, WearCoefficientMap
from railti.model.wear.base import WearLaw
from railti.model.wear.energy import FrictionalPower
from railti.model.wear.fastsim_march import fastsim_wear
from railti.model.wear.fields import from_fastsim
from railti.model.wear.usfd import USFD

STEEL = ContactMaterial.steel()
MU, SPEED, NX, NY = 0.3, 20.0, 24, 18
HARDNESS, K = 2.8e9, 1e-4


def _rows(creepage, bound="parabolic", flexibility="three"):
    """Five patches of mixed sizes, loads and creepages (ξ, η, φ) scaled by ``creepage``."""
    a = np.array([4e-3, 6e-3, 8e-3, 5e-3, 7e-3])
    b = a * np.array([0.6, 1.0, 1.4, 0.8, 1.2])
    force = np.array([4e4, 6e4, 9e4, 5e4, 8e4])
    c = creepage * np.array([[3e-3, 1e-3, 0.4], [-2e-3, 2e-3, -0.5], [1e-3, -1e-3, 0.1],
                             [5e-4, 0.0, 0.0], [-4e-3, -2e-3, 1.0]])
    return fastsim.patch_rows(a, b, force, c, MU, SPEED, STEEL.G, STEEL.nu, bound=bound,
                              flexibility=flexibility)


def _stored(rows):
    totals, grids = fastsim_kernel(rows, NX, NY, store_tractions=True)
    return totals, grids, from_fastsim(rows, totals, grids, NX, NY)


@pytest.mark.parametrize("bound", ["parabolic", "elliptic"])
@pytest.mark.parametrize("flexibility", ["three", "weighted"])
def test_in_march_archard_is_k_p_s_over_h_of_the_stored_fields(bound, flexibility):
    # Archard with a constant k: ḣ = k·p·|s|/H per element, written out here on the grid
    # kernel's stored pressure and slip velocity; zero on every element that does not slip;
    # the volume rate per patch Σ ḣ·dA; the forces those of the totals-only kernel (the same
    # march: rounding).
    rows = _rows(1.0, bound, flexibility)
    totals, grids, fields = _stored(rows)
    got_totals, wear = fastsim_wear(rows, NX, NY, Archard(HARDNESS, k=K))
    expected = K * grids.pressure * np.sqrt(grids.sx ** 2 + grids.sy ** 2) / HARDNESS
    assert np.all(expected.max(axis=(1, 2)) > 0)
    assert np.allclose(wear.depth_rate, expected, rtol=1e-12, atol=0)
    assert np.all(wear.depth_rate[grids.state != 2] == 0)
    assert np.allclose(wear.volume_rate, (expected * fields.element_area).sum(axis=(1, 2)), rtol=1e-12, atol=0)
    assert np.allclose(wear.max_depth_rate, expected.max(axis=(1, 2)), rtol=1e-12, atol=0)
    plain, _ = fastsim_kernel(rows, NX, NY)
    scale = MU * rows[:, 2] * np.maximum(1.0, np.max(rows[:, 0]))       # μN (and μN·a for Mz)
    assert np.allclose(got_totals[:, :3], plain[:, :3], rtol=0, atol=1e-12 * scale.max())
    assert np.array_equal(got_totals[:, 4:6], plain[:, 4:6])


def _map(unit):
    """A wear map whose bands the test patches straddle (pressures of 0.4–1.7 GPa, slip
    velocities up to ≈ 0.2 m/s): three pressure bands × three velocity bands, nine distinct k."""
    bounds = (0.0, 0.35, 0.55) if unit == "hardness" else (0.0, 1.0e9, 1.5e9)
    return WearCoefficientMap(bounds, (0.0, 0.01, 0.05), np.arange(1.0, 10.0).reshape(3, 3) * 1e-4,
                              pressure_unit=unit, name="test")


LAWS = {"usfd": USFD(), "energy": FrictionalPower(1e-10),
        "energy longitudinal": FrictionalPower(1e-10, longitudinal_only=True),
        "archard map (Pa)": Archard(HARDNESS, coefficient_map=_map("Pa")),
        "archard map (p/H)": Archard(HARDNESS, coefficient_map=_map("hardness"))}


@pytest.mark.parametrize("bound", ["parabolic", "elliptic"])
@pytest.mark.parametrize("name", list(LAWS))
def test_in_march_law_equals_the_law_on_the_stored_fields(name, bound):
    # Each law with a march form, for each pressure shape (the march with a law is compiled
    # once per shape): its NumPy form (model/wear) on the stored fields of the same solution is
    # the reference. For the maps the test first checks that the elements do fall in several
    # bands (else the look-up would not be tested).
    law = LAWS[name]
    rows = _rows(1.0, bound)
    _totals, grids, fields = _stored(rows)
    reference = law.evaluate(fields)
    _t, wear = fastsim_wear(rows, NX, NY, law)
    if law.name == "archard":
        k = law.coefficient(fields.pressure, fields.slip_speed)[grids.state == 2]
        assert len(np.unique(k)) >= 6
    assert np.max(reference.depth_rate) > 0
    assert np.allclose(wear.depth_rate, reference.depth_rate, rtol=1e-12, atol=0)
    assert np.allclose(wear.volume_rate, reference.volume_rate, rtol=1e-12, atol=0)
    assert np.allclose(wear.max_depth_rate, reference.max_depth_rate, rtol=1e-12, atol=0)


def test_usfd_in_march_across_its_regimes():
    # USFD's regimes in the march: the frictional work density Tγ/A = q/V of the elements
    # spans the mild, severe and catastrophic regimes at 60× the creepages (q/V up to
    # ≈ 160 N/mm²: checked first); the march equals the law's NumPy form on the stored q.
    from railti.model.wear.usfd import CATASTROPHIC_START, MILD_END, SEVERE_END

    rows = _rows(60.0)
    _totals, grids, fields = _stored(rows)
    x = np.maximum(grids.power, 0) / SPEED * 1e-6
    assert np.any((x > 0) & (x < MILD_END)) and np.any((x > MILD_END) & (x < SEVERE_END))
    assert np.any(x > CATASTROPHIC_START)
    _t, wear = fastsim_wear(rows, NX, NY, USFD())
    assert np.allclose(wear.depth_rate, USFD().evaluate(fields).depth_rate, rtol=1e-12, atol=0)


@pytest.mark.parametrize("name", ["archard", "usfd", "energy"])
def test_no_wear_without_creepage(name):
    # Zero creepage: FASTSIM has no traction and no slip, so no element wears (exactly 0).
    law = {"archard": Archard(HARDNESS, k=K), "usfd": USFD(), "energy": FrictionalPower(1e-10)}[name]
    _t, wear = fastsim_wear(_rows(0.0), NX, NY, law)
    assert np.all(wear.depth_rate == 0) and np.all(wear.volume_rate == 0)


def test_a_law_without_march_form_takes_the_stored_grids():
    # A law the march does not know (march_form None): fastsim_wear stores the grids and
    # evaluates the law on them; here a law ḣ = p·1e-20 on slipping elements, written out.
    class PressureLaw(WearLaw):
        name = "pressure"

        def depth_rate(self, fields):
            return np.where(fields.slip_speed > 0, fields.pressure * 1e-20, 0.0)

    rows = _rows(1.0)
    _totals, grids, _fields = _stored(rows)
    _t, wear = fastsim_wear(rows, NX, NY, PressureLaw())
    assert np.array_equal(wear.depth_rate, np.where(grids.state == 2, grids.pressure * 1e-20, 0.0))


def test_non_finite_wear_is_a_solver_error():
    # An infinite rolling speed in a patch's parameters (a broken patch) gives an infinite
    # slip velocity and a non-finite volume: a SolverError naming the law, never a silent NaN.
    rows = _rows(1.0)
    rows[1, PARAMS.V] = np.inf
    with pytest.raises(SolverError, match="archard"):
        fastsim_wear(rows, NX, NY, Archard(HARDNESS, k=K))


def test_the_kernel_keeps_a_bounded_number_of_batch_shapes():
    # A run's recorder calls the kernel with as many batch sizes as its samples have patches in
    # contact; each shape kept holds its n·nx·ny depth array. Only the newest LAUNCHES are
    # kept, and a shape dropped and made again gives the same wear (the reference: the first
    # call of that shape, the march being deterministic).
    from railti.kernels import fastsim_wear as kernel

    rows = _rows(1.0)
    code, coef = Archard(HARDNESS, k=K).march_form()
    first = kernel.fastsim_wear(rows[:1], NX, NY, code, coef)[1].copy()
    for n in range(2, kernel.LAUNCHES + 4):
        kernel.fastsim_wear(np.repeat(rows, n, axis=0)[:n], NX, NY, code, coef)
    assert len(kernel._LAUNCH) <= kernel.LAUNCHES
    assert np.array_equal(kernel.fastsim_wear(rows[:1], NX, NY, code, coef)[1], first)
