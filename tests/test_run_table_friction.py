"""Friction laws in the run's table FASTSIM (railti.kernels.table_fastsim with its law row,
railti.model.wheel_rail.table_friction): CONTACT's slip-velocity laws as its FASTSIM takes
them (μ(s_R) per patch at the rigid slip velocity, the flexibilities blended with μ_s, the
slope reduction), with a memory from time step to time step, and the scenario's keys.

The oracle of each law is railti contact's single-patch FASTSIM with that law
(railti.model.contact.tangential.fastsim_theory.Fastsim, checked against CONTACT's
tractcurv series with a friction law in tests/test_fastsim_friction.py) on the same patch:
the kernel evaluates the same formulas in another order (the blending and the law in the
launch instead of NumPy), so they agree to rounding, held to 1e-12 of μ_s N.
"""

import numpy as np
import pytest
from scenario_ref import scenario_text
from test_table_fastsim import _patches

from railti.errors import InputError
from railti.io.scenario_file import parse_scenario_text
from railti.kernels.contact_table import PATCH_ROW
from railti.kernels.table_fastsim import TableFastsim
from railti.kernels.wheel_sums import WheelSums
from railti.model.contact.friction import FrictionAcrossProfile, FrictionLaw, SlipVelocityLaw
from railti.model.contact.problem import ContactProblem, Ellipse, Kinematics
from railti.model.contact.tangential import fastsim, kalker
from railti.model.contact.tangential.fastsim_theory import Fastsim
from railti.model.materials import ContactMaterial, Material
from railti.model.wheel_rail.table_friction import TableFriction, recorder_rows

G, NU, V, DT = 8.2e10, 0.28, 30.0, 1e-4
MAT = ContactMaterial.of(Material.from_G_nu(G, NU))
GRID, SCALE = (20, 20), (1.0, 1.0)
SLOPE = (0.54, 0.02, 0.62)          # tractcurv's 4th series (K0_MF, ALFAMF, BETAMF)
LAWS = {"linear": SlipVelocityLaw("linear", 0.2, ((0.1, 0.05), (0.05, 0.5))),
        "rational": SlipVelocityLaw("rational", 0.2, ((0.1, 0.05), (0.05, 0.5))),
        "exponential": SlipVelocityLaw("exponential", 0.2, ((0.15, 0.05),))}
NW = 4


def _table(friction, slope=None, seed=5):
    """The kernel on random patches (test_table_fastsim's: adhesion to full slip, spin, one
    slot lifted off) with ``friction``; returns (sums, power, launcher, state)."""
    rng = np.random.default_rng(seed)
    pk, approach, trig = _patches(rng, NW, rng.uniform(0.2, 5.0, NW * 4))
    sums = WheelSums(NW)
    sums.pk[...], sums.approach[...], sums.trig[...] = pk, approach, trig
    power = np.zeros((NW, 2, 2))
    table = kalker.table_at_nu(NU)
    extra, state = {}, None
    if friction is not None:
        state = TableFriction(friction, time_step=DT, grid=GRID, scale=SCALE, G=G, slope_reduction=slope)
        extra = dict(law=state.law, memory=state.ensure(NW * 4), strip_mu=state.strip_mu)
    fused = TableFastsim(sums.pk, sums.approach, sums.trig, sums.out, sums.pick, power, ratios=table.ratios,
                         inverse=table.inverse, lo=table.lo, hi=table.hi, G=G,
                         mu=0.3 if friction is None else friction.static, grid=GRID, scale=SCALE, bound=0.0,
                         offset=fastsim.SPIN_OFFSETS["dx/6"], scaled=1.0, blend=1.0, **extra)
    return sums, power, fused, state


def _rows(sums):
    R = PATCH_ROW
    flat = sums.pk.reshape(-1, len(R))
    return flat, np.flatnonzero(sums.approach.reshape(-1) > 0.0)


@pytest.mark.parametrize("slope", [None, SLOPE])
@pytest.mark.parametrize("kind", sorted(LAWS))
def test_each_law_in_the_table_is_the_single_patch_fastsim_with_that_law(kind, slope):
    friction = FrictionLaw.make(LAWS[kind])
    sums, power, fused, state = _table(friction, slope)
    assert fused(V)
    R = PATCH_ROW
    flat, on = _rows(sums)
    theory = Fastsim(grid=GRID, scale=SCALE, slope_reduction=slope)
    scale = friction.static * flat[on, R.normal].max()
    mus = []
    for k in on:
        r = flat[k]
        ref = theory.solve(ContactProblem(Ellipse(r[R.a], r[R.b], r[R.normal]), MAT, friction,
                                          Kinematics(creepage=tuple(r[R.xi:R.phi + 1]), speed=V)))
        assert np.allclose(r[R.fx:R.mz + 1], [ref.fx, ref.fy, ref.mz], rtol=0, atol=1e-12 * scale), k
        assert power.reshape(-1)[k] == pytest.approx(ref.frictional_power, rel=1e-12, abs=1e-9)
        mus.append(state.memory[1, k])
    # the law acts: the patches' μ spread between μ_k and μ_s; a lifted slot reads μ_s
    assert min(mus) < friction.static - 0.02 and max(mus) > min(mus) + 0.02
    assert min(mus) >= LAWS[kind].kinetic
    lifted = np.setdiff1d(np.arange(NW * 4), on)
    assert lifted.size and np.all(state.memory[1, lifted] == friction.static)


def test_a_constant_law_is_coulomb():
    # f1 = 0: μ(s) ≡ μ_k = 0.3 through the law's launch against the Coulomb launch (μ = 0.3)
    # on the same patches: equal to rounding (the blending runs in another function)
    coulomb, coulomb_power, launch, _ = _table(None)
    assert launch(V)
    law, law_power, launch, _ = _table(FrictionLaw.make(SlipVelocityLaw("exponential", 0.3, ((0.0, 0.1),))))
    assert launch(V)
    scale = 0.3 * coulomb.pk[..., PATCH_ROW.normal].max()
    np.testing.assert_allclose(law.pk, coulomb.pk, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(law_power, coulomb_power, rtol=1e-12, atol=1e-9)


def test_memory_relaxes_from_the_last_step_within_the_law():
    # memory distance d_c = 1 mm: μ = θ μ_before + (1 − θ) μ(s_R), θ = d_c / (d_c + dt max(s_R,
    # s_0)) (CONTACT's relaxation, m_stang.f90, over the step dt), the forces FASTSIM's at that
    # μ (flexibilities blended with μ_s); μ stays within μ_k … μ_s step after step
    law = SlipVelocityLaw("exponential", 0.2, ((0.15, 0.05),), memory_distance=1e-3, memory_velocity=0.01)
    sums, power, launch, state = _table(FrictionLaw.make(law))
    R = PATCH_ROW
    flat, on = _rows(sums)
    s = V * np.hypot(flat[on, R.xi], flat[on, R.eta])
    steady = 0.2 + 0.15 * 2.0 ** (-s / 0.05)
    assert launch(V)                              # no memory yet: the steady μ(s_R)
    np.testing.assert_allclose(state.memory[1, on], steady, rtol=1e-14)
    state.memory[0] = 0.35                        # the last step's μ, then relaxed towards μ(s_R)
    for step in range(3):
        assert launch(V)
        before = state.memory[0, on]
        theta = 1e-3 / (1e-3 + DT * np.maximum(s, 0.01))
        expected = theta * before + (1.0 - theta) * steady
        np.testing.assert_allclose(state.memory[1, on], expected, rtol=1e-14)
        assert np.all((state.memory[1, on] >= 0.2) & (state.memory[1, on] <= 0.35))
        for k, mu in zip(on, state.memory[1, on]):
            r = flat[k]
            ref = fastsim.solve(Ellipse(r[R.a], r[R.b], r[R.normal]), r[R.xi:R.phi + 1], float(mu), V, G, NU,
                                nx=GRID[0], ny=GRID[1], scale=SCALE, mu_blend=law.static, store_tractions=False)
            assert np.allclose(r[R.fx:R.mz + 1], [ref.fx, ref.fy, ref.mz], rtol=0,
                               atol=1e-12 * law.static * r[R.normal]), k
        state.commit()
    # three steps moved μ from 0.35 towards μ(s_R) without reaching it (θ < 1)
    moved = state.memory[0, on]
    assert np.all(np.abs(moved - steady) < np.abs(0.35 - steady) + 1e-15)
    assert np.any(np.abs(moved - steady) > 1e-4)


FALLING = 'friction_law = "exponential"\nmu_kinetic = 0.2\nf1 = 0.2\nslip_half1 = 0.01\nmemory_distance = 1e-3\n'


def test_a_run_carries_the_memory_from_step_to_step_within_the_law():
    # the run's table patches with a falling law and memory: at each step's end every slot's
    # μ is θ μ_before + (1 − θ) μ(s_R) with μ_before the slot's μ at the end of the step
    # before (μ_s where it was out of contact; the first step from the steady start) — the
    # relaxation over the time step, written out here (CONTACT's form, m_stang.f90) — and
    # within μ_k … μ_s, below μ_s somewhere
    from railti.model.run.simulation import Simulation

    sim = Simulation(parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false", contact=FALLING,
                                                       run="distance = 0.3\ntime_step = 1.0e-4")))
    steps = []

    def record(r):
        g = sim.contact.patch_geometry()
        steps.append((g["mu"], g["creepage"], g["in_contact"]))
    assert sim.run(observer=record, n_steps=6).error is None
    for (before, _c, was_on), (mu, creepage, on) in zip(steps, steps[1:]):
        s = 30.0 * np.hypot(creepage[..., 0], creepage[..., 1])
        theta = 1e-3 / (1e-3 + DT * np.maximum(s, 0.01))
        steady = 0.2 + 0.2 * 2.0 ** (-s / 0.01)
        expected = np.where(on, theta * np.where(was_on, before, 0.4) + (1 - theta) * steady, 0.4)
        np.testing.assert_allclose(mu, expected, rtol=1e-13)
    mu = np.array([m for m, _c, _o in steps])
    assert mu.min() >= 0.2 - 1e-15 and mu.max() <= 0.4 + 1e-15 and mu.min() < 0.39


def test_the_python_path_keeps_the_same_memory():
    # TableFriction.patch_mu (the NumPy path: the fallback outside Kalker's table and the
    # reference) on the kernel's memory gives the kernel's μ (rounding)
    law = SlipVelocityLaw("exponential", 0.2, ((0.15, 0.05),), memory_distance=1e-3)
    sums, _power, launch, state = _table(FrictionLaw.make(law))
    flat, on = _rows(sums)
    state.memory[0] = np.linspace(0.2, 0.35, state.memory.shape[1])
    assert launch(V)
    kernel = state.memory[1].copy()
    python = state.patch_mu(on, flat[on, PATCH_ROW.xi:PATCH_ROW.phi + 1], V)
    np.testing.assert_allclose(python, kernel[on], rtol=1e-14)
    np.testing.assert_allclose(state.memory[1], np.where(np.isin(np.arange(kernel.size), on), kernel, 0.35),
                               rtol=1e-14)


@pytest.mark.parametrize("contact, key, words", [
    (FALLING + "mu = 0.3\n", "mu", "friction_law gives the friction"),
    ('friction_law = "temperature"\nmu_reference = 0.3\nt_ref = 20\nd_mu = -0.1\ndt_heat = 100\n', "friction_law",
     "not supported for FASTSIM"),
    ('tangential = "linear"\n' + FALLING, "friction_law", "FASTSIM"),
    (FALLING.replace("0.01", "-0.01"), "slip_half1", ""),
    ("slope_reduction = [1.5, 0.02, 0.62]\n", "slope_reduction", "k0"),
    ("mu_profile = [[0.0, 0.3]]\nmu = 0.3\n", "mu", "mu_profile"),
    ("mu_profile = [[0.0, 0.3], [-0.01, 0.1]]\n", "mu_profile", "increasing"),
    ('tangential = "linear"\nmu_profile = [[0.0, 0.3]]\n', "mu_profile", "fastsim"),
])
def test_scenario_errors_name_the_key(contact, key, words):
    with pytest.raises(InputError, match=rf"\[contact\] {key}.*{words}"):
        parse_scenario_text(scenario_text(contact=contact))


def test_scenario_keys_reach_the_contact():
    c = parse_scenario_text(scenario_text(contact=FALLING + "slope_reduction = [0.54, 0.02, 0.62]\n")).contact
    assert c.friction.law == SlipVelocityLaw("exponential", 0.2, ((0.2, 0.01),), memory_distance=1e-3)
    assert c.mu == 0.4 and c.slope_reduction == SLOPE


@pytest.mark.parametrize("slope", ["", "slope_reduction = [0.54, 0.02, 0.62]\n"])
def test_recorders_solve_the_patches_with_the_runs_friction(slope):
    # the wear and patch recorders solve the run's patches again (table_friction.recorder_rows
    # with patch_geometry's "mu"): on the run's own grid they give the run's forces (1e-12 of
    # μ_s N; the slope factors from NumPy instead of the launch)
    from railti.kernels.fastsim_strips import fastsim as kernel
    from railti.model.run.simulation import Simulation

    sim = Simulation(parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false",
                                                       contact=FALLING + slope, run="distance = 0.3\ntime_step = 1.0e-4")))
    assert sim.run(n_steps=3).error is None
    table = sim.contact
    g = table.patch_geometry()
    on = g["in_contact"].reshape(-1)
    pick = {k: v.reshape((-1,) + v.shape[3:])[on] for k, v in g.items()}
    assert 0.2 <= pick["mu"].min() and pick["mu"].max() <= 0.4 and pick["mu"].min() < 0.39
    rows = recorder_rows(table, pick["a"], pick["b"], pick["normal"], pick["creepage"], pick["mu"], sim.vehicle.speed,
                         grid=table.grid)
    totals, _ = kernel(rows, *table.grid)
    expected = table.last.patch_tangential.reshape(-1, 3)[on]
    np.testing.assert_allclose(totals[:, :3], expected, rtol=0, atol=1e-12 * 0.4 * pick["normal"].max())


# -- μ across the rail profile within each patch (mu_profile) --------------------------------

STEP = FrictionAcrossProfile.make((-1e-3, 1e-3), (0.4, 0.1))    # a lubricated side 2 mm across


def test_profile_in_the_table_is_fastsim_with_mu_per_strip():
    # strip j of a patch at y_rail with contact angle γ lies at y_r = y_rail + s y_j cos γ (s =
    # +1 left, −1 right: the table's tangent axis t₂ points to +y of the track for both
    # wheels, the rail coordinate towards the field side) and takes μ(y_r): each patch is the
    # single-patch FASTSIM with that μ per strip (blended with its first strip's, as railti
    # contact and CONTACT), 1e-12 of μ_s N
    rng = np.random.default_rng(11)
    sums, power, launch, state = _table(STEP)
    R = PATCH_ROW
    sums.pk[..., R.y_rail] = rng.uniform(-3e-3, 3e-3, sums.pk.shape[:3])
    assert launch(V)
    flat, on = _rows(sums)
    cos = sums.trig.reshape(-1, 3)[:, 1]
    side = np.tile(np.repeat([1.0, -1.0], 2), NW)
    spread = 0
    for k in on:
        r = flat[k]
        _x, y = fastsim.element_centres(r[R.a], r[R.b], *GRID, SCALE)
        mu = np.interp(r[R.y_rail] + side[k] * cos[k] * y, STEP.y, STEP.values)
        np.testing.assert_allclose(state.strip_mu[k], mu, rtol=1e-14)
        spread += mu.max() - mu.min() > 0.1
        ref = fastsim.solve(Ellipse(r[R.a], r[R.b], r[R.normal]), r[R.xi:R.phi + 1], mu, V, G, NU, nx=GRID[0],
                            ny=GRID[1], scale=SCALE, store_tractions=False)
        assert np.allclose(r[R.fx:R.mz + 1], [ref.fx, ref.fy, ref.mz], rtol=0, atol=1e-12 * 0.4 * r[R.normal]), k
        assert power.reshape(-1)[k] == pytest.approx(ref.frictional_power, rel=1e-12, abs=1e-9)
    assert spread >= 3          # patches across the step, not only on one side of it


def test_profile_of_one_value_is_coulomb():
    coulomb, coulomb_power, launch, _ = _table(None)
    assert launch(V)
    one, one_power, launch, _ = _table(FrictionAcrossProfile.make((0.0,), (0.3,)))
    assert launch(V)
    scale = 0.3 * coulomb.pk[..., PATCH_ROW.normal].max()
    np.testing.assert_allclose(one.pk, coulomb.pk, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(one_power, coulomb_power, rtol=1e-12, atol=1e-9)


def test_profile_with_wear_is_refused():
    with pytest.raises(InputError, match=r"\[contact\] mu_profile.*wear"):
        parse_scenario_text(scenario_text(contact="mu_profile = [[0.0, 0.3]]\n", tail='[wear]\nlaw = "energy"\ncoefficient = 1.0\n'))
