"""The run's track step in one launch (railti.model.run.track_step, railti.kernels.track_step)
against the reference path it replaces (TrackModel.step with Simulation.rail_point_loads, and
RailState.sample), which stays in the code as the general path and is the expected value here.

The fused kernel sums in other orders than SciPy's and LAPACK's (and the compiler fuses
multiply–adds), so it agrees to rounding, not to the bit (docs/DESIGN.md §4). What "to
rounding" means for a run is measured here, not assumed: the reference run is repeated with
the rails' start state moved by one ulp (every DOF, np.nextafter), and the fused run must stay
within a few times that spread of the reference's own last-bit sensitivity.
"""

from __future__ import annotations

import numpy as np
import pytest
from scenario_ref import scenario_text

from railti.errors import InputError
from railti.io.scenario_file import parse_scenario_text
from railti.model.run.simulation import Simulation
from railti.model.run.track_step import FusedTrack, unsupported
from railti.model.track.dynamics import TrackModel

CURVE = 'type = "circle"\nradius = 300.0\ncant = 0.150\nlength = 80.0'
CASES = {
    # irregular tangent track: the rails' loads and sampling on every step
    "tangent, irregular": scenario_text(
        track='[track.irregularities]\nspectrum = "erri-low"\nseed = 3\ncomponents = 100\n[track.flexible]\nwindow = 12.0',
        run="distance = 0.6\ntime_step = 1.0e-4"),
    # the 300 m curve of tests/test_wheel_rail_coupling.py: the leading outer wheel flanges and
    # the implicit coupling corrects steps (those are sampled by the reference path after it)
    "curve, flanging": scenario_text(
        speed=24.4, layout=CURVE,
        track='[track.irregularities]\nspectrum = "erri-low"\nseed = 1\n[track.flexible]\nwindow = 12.0',
        run=f"distance = {200 * 24.4e-4:.6f}\ntime_step = 1.0e-4\ninitial_lateral = 0.001"),
}
SPREAD_FACTOR = 10.0   # the fused path rounds differently at every step, the perturbation once


def _run(sim, y0, fused: bool):
    sim.fused_track = fused
    forces, rails = [], []
    summary = sim.run(lambda r: (forces.append(r.force.copy()), rails.append(r.rail.copy())), y0=y0)
    assert summary.error is None, summary.error
    return np.array(forces), np.array(rails)


def _compare_with_the_reference(sim, y0, case: str) -> None:
    """The fused run of ``sim`` from y0 against the reference and its one-ulp spread."""
    ref_f, ref_r = _run(sim, y0, False)
    corrected, max_bound = sim.interface.corrected_steps, sim.interface.max_bound
    saved = sim._track_start
    sim._track_start = [(np.nextafter(x, np.inf), origin, t) for x, origin, t in saved]
    ulp_f, ulp_r = _run(sim, y0, False)
    sim._track_start = saved
    sim.fused_track = True
    fused = sim.fused_track_step()
    fused.steps = fused.published = 0
    got_f, got_r = _run(sim, y0, True)
    steps = len(got_f) - 1
    assert fused.steps == steps                       # every step's loads and Newmark step fused
    # sampled by it except after a correction or a window's move (a bay is 0.6 m: at most two
    # moves per window over the ≤ 0.6 m of the run)
    assert fused.published >= steps - corrected - 2 * len(sim.tracks)
    assert sim.interface.corrected_steps == corrected
    assert sim.interface.max_bound == pytest.approx(max_bound, rel=1e-9)   # its wheels' loads: as the forces
    if case != "tangent, irregular":
        assert corrected > 0
    spread_f, spread_r = np.abs(ulp_f - ref_f).max(), np.abs(ulp_r - ref_r).max()
    assert spread_f > 0.0 and spread_r > 0.0           # the baseline measures something
    assert np.abs(got_f - ref_f).max() <= SPREAD_FACTOR * spread_f
    assert np.abs(got_r - ref_r).max() <= SPREAD_FACTOR * spread_r
    # and in absolute terms: ~1e-11 of the wheel load (the measured spread is ~5e-12)
    assert np.abs(got_f - ref_f).max() <= 1e-10 * np.abs(ref_f[..., 2]).max()


@pytest.fixture(scope="module")
def tangent():
    """The irregular tangent case at its start state y0; the tests after the first find it
    after a run (the rails deflected and moving)."""
    sim = Simulation(parse_scenario_text(CASES["tangent, irregular"]))
    return sim, sim.initial_state()


def test_fused_run_equals_the_reference_to_its_own_rounding(tangent):
    sim, y0 = tangent
    _compare_with_the_reference(sim, y0, "tangent, irregular")


def test_steps_the_implicit_coupling_corrects_equal_the_reference(monkeypatch):
    # every wheel's exact gain computed and every step corrected (the thresholds at 0): the
    # fused step's sample is then not used, the reference samples the corrected rails
    from railti.model.run import coupling

    monkeypatch.setattr(coupling, "GAIN_CHECK", 0.0)
    monkeypatch.setattr(coupling, "GAIN_IMPLICIT", 0.0)
    text = CASES["tangent, irregular"].replace("distance = 0.6", "distance = 0.09")
    sim = Simulation(parse_scenario_text(text))
    _compare_with_the_reference(sim, sim.initial_state(), "every step corrected")


@pytest.mark.slow
def test_fused_run_in_the_flanging_curve_equals_the_reference():
    sim = Simulation(parse_scenario_text(CASES["curve, flanging"]))
    _compare_with_the_reference(sim, sim.initial_state(), "curve, flanging")


def _step_inputs(sim, y):
    kin = sim.vehicle.wheelset_kinematics(sim.rails.t0, y)
    return kin, sim.contact.evaluate(kin)


@pytest.mark.parametrize("dt", [None, 5e-5])
def test_one_step_equals_the_track_models_step_and_sampling(tangent, dt):
    # dt: the run's time step changed between runs (tests/test_curve_convergence.py does),
    # which the launch takes up with the windows' new factorisation
    sim, y0 = tangent
    saved_dt = sim.dt
    sim.dt = dt or saved_dt
    try:
        _one_step(sim, y0)
    finally:
        sim.dt = saved_dt


def _one_step(sim, y0):
    kin, forces = _step_inputs(sim, y0)
    before = [m.state.copy() for m in sim.tracks]
    fused = sim.fused_track_step()
    assert fused.step(kin, forces)
    got_states = [m.state.copy() for m in sim.tracks]
    got_sample = fused._kernel.sample.copy()
    for m, x in zip(sim.tracks, before):
        m.state = x
        m.time -= sim.dt
    for m, loads in zip(sim.tracks, sim.rail_point_loads(kin, forces)):
        m.step(sim.dt, loads)
    sim.rails.sample(sim.rails.t0, sim.rails.lam(kin))
    want_sample = np.stack([sim.rails.disp, sim.rails.vel, sim.rails.acc])
    # two backward-stable solves of K_eff x = b differ by at most ~κ(K_eff) ε in x (relative);
    # κ computed here (≈ 2e4 for the 12 m window at 1e-4 s), 10 for the constants of n and kd
    m = sim.tracks[0]
    a0, a1, _ = m._c
    kappa = np.linalg.cond((m.matrices.K + a1 * m.matrices.C + a0 * m.matrices.M).toarray())
    tol = 10 * kappa * np.finfo(float).eps
    n = m.mesh.size
    for model, got in zip(sim.tracks, got_states):
        for part in range(3):
            want = model.state[part * n:(part + 1) * n]
            assert np.abs(got[part * n:(part + 1) * n] - want).max() <= tol * np.abs(want).max()
    for part in range(3):
        assert np.abs(got_sample[part] - want_sample[part]).max() <= tol * np.abs(want_sample[part]).max()


def test_the_gain_bound_of_the_launch_equals_the_interfaces(tangent):
    # Interface.gain_bound is the expected value; a handful of products and one division per
    # wheel: equal to a few ulps (4 ε relative: each of the ≤ 4 roundings may differ once)
    sim, y0 = tangent
    kin, forces = _step_inputs(sim, y0)
    interface, detail = sim.interface, sim.contact.last
    lam = sim.rails.lam(kin)
    want = interface.gain_bound(detail, lam, np.searchsorted(interface._upper, detail.argument)).max()
    fused = sim.fused_track_step()
    assert fused.step(kin, forces)
    assert want > 0.0
    assert abs(fused.bound - want) <= 4 * np.finfo(float).eps * want
    # the run's interface skips its own bound when given one at or below GAIN_CHECK
    from railti.model.run.coupling import GAIN_CHECK

    interface.max_bound = 0.0
    assert interface.after_track_step(1, sim.rails.t0, kin, forces, 0.5 * GAIN_CHECK) is None
    assert interface.max_bound == 0.5 * GAIN_CHECK


def test_a_wheel_outside_its_window_or_a_force_not_finite_changes_nothing(tangent):
    sim, y0 = tangent
    kin, forces = _step_inputs(sim, y0)
    fused = sim.fused_track_step()
    before = [m.state.copy() for m in sim.tracks]
    times = [m.time for m in sim.tracks]
    far = kin.station.copy()
    loaded = int(np.argmax(np.abs(forces.force[..., 2]).min(axis=1)))    # both wheels loaded
    assert np.all(forces.force[loaded, :, 2] != 0.0)
    far[loaded] += 20.0                  # beyond the 12 m window of its bogie
    outside = type(kin)(**{**kin.__dict__, "station": far})
    assert not fused.step(outside, forces)
    bad = type(forces)(**{**forces.__dict__, "force": forces.force.copy()})
    bad.force[1, 0, 2] = np.nan
    assert not fused.step(kin, bad)
    for m, x, t in zip(sim.tracks, before, times):
        assert np.array_equal(m.state, x) and m.time == t
    # the reference path, which the run then takes, names the window
    with pytest.raises(InputError, match="outside the window"):
        for m, loads in zip(sim.tracks, sim.rail_point_loads(outside, forces)):
            m.step(sim.dt, loads)


def test_the_fused_path_is_selected_only_where_it_applies(tangent):
    sim, _ = tangent
    assert unsupported(sim) is None
    assert isinstance(sim.fused_track_step(), FusedTrack)
    sim.fused_track = False
    try:
        assert sim.fused_track_step() is None
    finally:
        sim.fused_track = True
    tracks = sim.tracks
    try:
        sim.tracks = [tracks[0], TrackModel(sim.scenario.track.params, window=12.0, solver="superlu")]
        assert unsupported(sim) == "a window solves with SuperLU" and sim.fused_track_step() is None
        sim.tracks = [tracks[0], TrackModel(sim.scenario.track.params, window=14.4)]
        assert unsupported(sim) == "the windows differ in mesh or parameters"
        sim.tracks = []
        assert unsupported(sim) == "no flexible track"
    finally:
        sim.tracks = tracks
