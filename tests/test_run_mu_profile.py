"""μ across the rail profile (mu_profile) in ``railti run``: the table patches' FASTSIM per
strip (kernel against its Python path at a run's state), the patch recorder's FASTSIM per
strip, the exact wheelsets' TANG per grid row. A strip or row at tangent coordinate s lies at
the rail profile coordinate y_r = y_rail + s cos γ towards the field side (the left-type
frames of the wheelset and the exact contact; the table's tangent axis t₂ points to +y of
the track, so s_c = −1 on the right wheel), where it takes μ(y_r) of the table.
The single-patch check of the kernel is in tests/test_run_table_friction.py."""

import numpy as np
from scenario_ref import scenario_text

from railti.io.scenario_file import parse_scenario_text


def test_a_run_with_a_profile_equals_its_python_path_and_records_mu_per_strip():
    # the default coach's patches lie at y_rail ≈ −7 and −18 mm: a profile from 0.4 to 0.1
    # across −8 … −6 mm reaches into the first. After 3 steps, the kernel's evaluation
    # against the Python path's (per patch, μ per strip) at the same state: 1e-12 of μ_s N
    # (whole runs drift apart by the start's equilibrium iteration, which takes each path's
    # rounding to its own tolerance); the patch recorder's FASTSIM (its own 24 × 24 grid)
    # bounds each slipping element by μ(y_r) p of its strip
    from railti.model.run.patches import run_patches
    from railti.model.run.simulation import Simulation

    profile = "mu_profile = [[-0.008, 0.4], [-0.006, 0.1]]\n"
    sim = Simulation(parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false", contact=profile,
                                                       run="distance = 0.3\ntime_step = 1.0e-4")))
    states = []
    assert sim.run(observer=lambda r: states.append(r.y.copy()), n_steps=2).error is None
    kin = sim.vehicle.wheelset_kinematics(2e-4, states[-1])
    forces = []
    for fused in (True, False):
        sim.contact.fused = fused
        sim.contact.evaluate(kin)
        forces.append(sim.contact.last.patch_tangential.copy())
    normal = sim.contact.last.patch_normal
    np.testing.assert_allclose(forces[0], forces[1], rtol=0, atol=1e-12 * 0.4 * normal.max())
    coulomb = Simulation(parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false",
                                                           contact="mu = 0.4\n", run="distance = 0.3\ntime_step = 1.0e-4")))
    coulomb.contact.evaluate(kin)
    assert np.abs(coulomb.contact.last.patch_tangential - forces[0]).max() > 1e-3 * 0.4 * normal.max()   # it acts

    sim.contact.fused = True
    sim.contact.evaluate(kin)
    g = sim.contact.patch_geometry()
    checked = 0
    for w, patches in enumerate(run_patches(sim)):
        for slot, f in enumerate(patches):
            if f is None:
                continue
            i, c = divmod(w, 2)
            y_r = g["y_rail"][i, c, slot] + (1.0 - 2.0 * c) * np.cos(g["contact_angle"][i, c, slot]) * f.grid.y
            mu = np.interp(y_r, (-0.008, -0.006), (0.4, 0.1))[None, :] * np.ones(f.pressure.shape)
            slip = f.state == 2
            np.testing.assert_allclose(np.hypot(f.px, f.py)[slip], (mu * f.pressure)[slip], rtol=1e-12)
            checked += int(slip.any() and np.ptp(mu[slip]) > 0.01)
    assert checked


def test_exact_wheelsets_take_the_profile_per_grid_row():
    # NORM + TANG on wheelset 1: μ of each element of grid row j is μ(y_rail + s_j cos γ) of
    # the patch's reference point (the exact grid's map to the rail, left-type for both wheels)
    from railti.model.run.simulation import Simulation

    contact = ("exact_wheelsets = [1]\nexact_element_size = 1.0e-3\n"
               "mu_profile = [[-0.008, 0.4], [-0.006, 0.1]]\n")
    sim = Simulation(parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false", contact=contact,
                                                       run="distance = 0.3\ntime_step = 1.0e-4",
                                                       tail='[profiles]\nrail = "uic60_true.prr"\n'
                                                            "rail_inclination = 0.025\n")))
    assert sim.run(n_steps=2).error is None
    states = [st for states in sim.contact.state.values() for st in states if st.tangential is not None]
    assert states
    for st in states:
        _X, S = st.grid.mesh()
        expected = np.interp(st.y_rail + S * st.cos_gamma, (-0.008, -0.006), (0.4, 0.1))
        np.testing.assert_allclose(st.tangential.solution.mu, expected, rtol=1e-14)
