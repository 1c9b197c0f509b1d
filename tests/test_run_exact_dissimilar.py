"""Dissimilar materials (K ≠ 0) on the run's exact wheelsets: each patch goes through CONTACT's
Panagiotopoulos outer loop (NORM ↔ TANG, railti.model.wheel_rail.exact_wheelsets._coupled),
as ``railti contact`` does.

Reference: the single-patch coupled solve of ``railti contact`` — the registry's "exact"
theory on the same grid and undeformed distance with the approach prescribed (0: the run's
gap holds it), its own NORM and TANG tolerances (1e-10, 1e-8) and CONTACT's outer loop
(tang_coupled.solve_coupled, itself checked against CONTACT's bentall and spence35 outputs in
tests/test_dissimilar*.py). The run solves NORM to 1e-6 (relative change) and TANG to 1e-4
(slip in adhesion): measured 3e-8 of N apart in the normal force, 4e-8 μN in Fx, Fy and 2.3e-7
of pmax in the pressure; the tolerances below (1e-6 N, 1e-5 μN, 1e-5 pmax) allow for those
tolerances and lie three orders below what one pass (Johnson's approximation) leaves
(45 N = 6e-4 N, 37 N = 2e-3 μN, 3 % of pmax: measured), so the loop itself is what is tested.
"""

from __future__ import annotations

import numpy as np
import pytest
from mbench_ref import track as mbench_track

import railti.model.wheel_rail.exact_wheelsets as ec
from railti.model.contact.problem import ContactProblem, Kinematics, Surface
from railti.model.contact.tangential import theory
from railti.model.materials import ContactMaterial, Material
from railti.model.wheel_rail.forces import ContactSettings, solve_wheelset
from railti.model.wheel_rail.search import Motion, Pose

MU, V, DT = 0.3, 30.0, 1e-4
STEEL = Material.from_G_nu(8.0e10, 0.28)
SOFT = Material.from_G_nu(2.6e10, 0.34)        # an aluminium wheel on a steel rail: K = 0.067


@pytest.fixture(scope="module")
def setting():
    """The left wheel of an S1002/UIC60 wheelset 2 mm off centre at 60 kN (Hertz + FASTSIM's
    vertical position), 0.1 % braking creepage."""
    track = mbench_track()
    material = ContactMaterial.of(SOFT, STEEL)
    motion = Motion(speed=V, pitch_rate=V / 0.46 * 1.001)
    res = solve_wheelset(track, material, Pose(0.002, 0.0, 0.0, 0.0), motion,
                         ContactSettings(normal="hertz", tangential="fastsim", element_size=1e-3),
                         vertical_force=60e3, wheels=("left",))
    job = ec.WheelJob(pose=res["left"].pose, velocity=np.array([V, 0.0, 0.0]),
                      omega=np.array([0.0, motion.pitch_rate, 0.0]),
                      wheel=ec._WheelSamples(track.wheel, None, 0.0, 0, 1.0),
                      rail=ec._RailSamples(track.rail, None, 0.0, 1.0), previous=[], name="w", speed=V)
    return track, material, job


def _solve(setting, mode: str):
    track, material, job = setting
    got = ec.solve_exact_wheels(track, material, [job], ec.ExactSettings(wheelsets=(0,), element_size=1e-3, mu=MU),
                                mode=mode, dt=DT)
    (st,) = got[0]
    return st


def _single(st, material, max_outer: int, **kinematics):
    return theory("exact", max_outer=max_outer).solve(ContactProblem(
        Surface(st.grid, st.gap, approach=0.0), material, MU,
        Kinematics(creepage=st.creepage, speed=st.speed, **kinematics)))


def _agree(st, ref):
    t = st.tangential
    assert st.normal_force == pytest.approx(ref.normal_force, rel=1e-6)
    assert t.normal_force == st.normal_force              # TANG's result on the coupled pressure
    bound = MU * ref.normal_force
    assert abs(t.fx - ref.fx) < 1e-5 * bound and abs(t.fy - ref.fy) < 1e-5 * bound
    assert np.abs(t.pressure - ref.pressure).max() < 1e-5 * ref.pmax
    assert np.array_equal(st.normal.pressure, t.pressure)


@pytest.mark.parametrize("mode, kinematics", [("steady", {}), ("transient", {"problem": "transient", "dt": DT})])
def test_exact_wheel_with_dissimilar_materials_is_the_coupled_single_patch(setting, mode, kinematics):
    st = _solve(setting, mode)
    material = setting[1]
    ref = _single(st, material, 10, **kinematics)
    assert st.tangential.outer_iterations == ref.outer_iterations > 1
    _agree(st, ref)
    one = _single(st, material, 1, **kinematics)          # one pass: what the run did before
    assert abs(one.normal_force - ref.normal_force) > 1e-4 * ref.normal_force


def test_a_step_from_the_last_one_starts_the_loop_from_its_tractions(setting):
    # a transient step after the settled first step: the run's loop starts from the last
    # step's tractions (CONTACT's IESTIM; measured 3 passes instead of 5 from the cold start)
    # and ends at railti contact's coupled transient solve from those tractions, cold-started.
    # Both at the run's TANG tolerance (exact_wheelsets._TANG_TOL = 1e-4: from a traction
    # state TANG's own tolerance moves Fy by 3e-5 μN between 1e-4 and railti contact's 1e-8,
    # more than the loop's start does): measured 4e-8 N, 2e-8 μN apart, the tolerances above
    from dataclasses import replace

    track, material, job = setting
    settings = ec.ExactSettings(wheelsets=(0,), element_size=1e-3, mu=MU)
    (first,) = ec.solve_exact_wheels(track, material, [job], settings, mode="settle", dt=DT)[0]
    first.previous = None
    (st,) = ec.solve_exact_wheels(track, material, [replace(job, previous=[first])], settings,
                                  mode="transient", dt=DT)[0]
    assert st.grid == first.grid                        # the same pose: the same lattice
    ref = theory("exact", max_outer=10, tol=ec._TANG_TOL).solve(ContactProblem(
        Surface(st.grid, st.gap, approach=0.0), material, MU,
        Kinematics(creepage=st.creepage, speed=st.speed, problem="transient", dt=DT, previous=first.tangential.solution)))
    assert st.tangential.outer_iterations < ref.outer_iterations
    _agree(st, ref)


def test_similar_materials_make_one_pass(setting):
    # K = 0: no outer loop (outer_iterations None as railti contact's), the same answer as the
    # single-patch solve (NORM and TANG once)
    track, _material, job = setting
    steel = ContactMaterial.of(STEEL, STEEL)
    st = ec.solve_exact_wheels(track, steel, [job], ec.ExactSettings(wheelsets=(0,), element_size=1e-3, mu=MU),
                               mode="steady")[0][0]
    assert st.tangential.outer_iterations is None
    ref = _single(st, steel, 10)
    bound = MU * ref.normal_force
    assert abs(st.tangential.fx - ref.fx) < 1e-5 * bound


def test_scenario_takes_dissimilar_materials():
    # [contact] G, nu: a number (both bodies, the default 8.2e10 / 0.28) or [wheel, rail];
    # the run's ContactMaterial then has Kalker's K of the two, by hand: K = G/4 ((1 − 2ν₁)/G₁
    # − (1 − 2ν₂)/G₂), G = 2/(1/G₁ + 1/G₂) (Kalker 1990, CONTACT's user guide: AK)
    from scenario_ref import scenario_text

    from railti.errors import InputError
    from railti.io.scenario_file import parse_scenario_text
    from railti.model.run.simulation import Simulation

    sc = parse_scenario_text(scenario_text(contact="G = [2.6e10, 8.0e10]\nnu = [0.34, 0.28]"))
    c = sc.contact
    assert (c.G, c.G_rail, c.nu, c.nu_rail) == (2.6e10, 8.0e10, 0.34, 0.28)
    g1, g2, n1, n2 = 2.6e10, 8.0e10, 0.34, 0.28
    G = 2.0 / (1.0 / g1 + 1.0 / g2)
    assert Simulation(sc).material.K == pytest.approx(0.25 * G * ((1 - 2 * n1) / g1 - (1 - 2 * n2) / g2), rel=1e-12)
    same = parse_scenario_text(scenario_text(contact="G = 8.1e10")).contact
    assert same.G == 8.1e10 and same.G_rail is None and same.nu_rail is None
    for bad, key in (("G = [2.6e10]", "G"), ("G = [2.6e10, 1.0]", "G"), ("nu = [0.3, 0.5]", "nu")):
        with pytest.raises(InputError, match=rf"\[contact\] {key}"):
            parse_scenario_text(scenario_text(contact=bad))
