"""The fused RK4 stages of ``railti run`` (railti.model.run.fused_stage) against the general path.

The expected values are the general path's: ``Vehicle.rhs(TabulatedContact)`` for a stage and
``Vehicle.wheelset_kinematics`` + ``TabulatedContact.evaluate`` for the end of a step, the
code the run used before (kept as the reference and as the fallback). The fused path only
moves the same operations into kernels on fixed buffers, so the comparison is
``np.array_equal``, every step: a difference in the last bit grows to ~1e-8 of the contact
forces within a few steps (docs/DESIGN.md §4), so "equal to rounding" would not show that a
run is unchanged.
"""

from __future__ import annotations

import numpy as np
import pytest
from scenario_ref import scenario_text

from railti.io.scenario_file import load_scenario, parse_scenario_text
from railti.model.run import simulation
from railti.model.run.fused_stage import FusedStage, fused_rhs
from railti.model.run.simulation import Simulation

IRREGULAR = '[track.irregularities]\nspectrum = "erri-low"\nseed = 3\ncomponents = 100\n'
# the 300 m curve with 150 mm cant of tests/test_wheel_rail_coupling.py: its leading outer
# wheel reaches its flange slide after ~115 steps, where the implicit correction acts
CURVE = 'type = "circle"\nradius = 300.0\ncant = 0.150\nlength = 80.0'


def _capture(monkeypatch) -> list:
    """The FusedStage objects the runs build, in order (None where the general path runs)."""
    made = []

    def capturing(sim):
        f = fused_rhs(sim)
        made.append(f)
        return f

    monkeypatch.setattr(simulation, "fused_rhs", capturing)
    return made


def _records(sim: Simulation, y0: np.ndarray, fused: bool, steps: int | None = None) -> np.ndarray:
    """Per recorded step the state, the wheels' forces, creepages, points and normal forces."""
    sim.fused_stages = fused
    rows = []
    summary = sim.run(lambda r: rows.append(np.concatenate([r.y, r.force.ravel(), r.creepage.ravel(),
                                                           r.point.ravel(), r.normal])), y0=y0, n_steps=steps)
    assert summary.error is None, summary.error
    return np.array(rows)


def _both(sim: Simulation, steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    y0 = sim.initial_state()
    return _records(sim, y0, True, steps), _records(sim, y0, False, steps)


@pytest.mark.slow     # ~20 s: the default scenario's steady start on its deflected track (the quick tests below run the same paths)
def test_default_scenario_runs_as_the_general_path_to_the_bit(monkeypatch):
    made = _capture(monkeypatch)
    sim = Simulation(load_scenario())            # irregularities, corrugation (not reached), flexible track
    fused, general = _both(sim, steps=120)
    assert len(made) == 1 and isinstance(made[0], FusedStage)     # the fused run only asked for it
    assert made[0].fallbacks == 0
    assert sim.contact.times.calls > 0
    np.testing.assert_array_equal(fused, general)


def test_flanging_curve_with_the_implicit_correction_runs_as_the_general_path_to_the_bit(monkeypatch):
    made = _capture(monkeypatch)
    text = scenario_text(speed=24.4, layout=CURVE, track=IRREGULAR + "[track.flexible]\nwindow = 12.0",
                         run="distance = 0.39\ntime_step = 1.0e-4\ninitial_lateral = 0.001")
    sim = Simulation(parse_scenario_text(text))
    fused, general = _both(sim)
    assert isinstance(made[0], FusedStage)
    assert sim.interface.corrected_steps > 0     # the correction re-evaluated the contact in the fused run's steps too
    np.testing.assert_array_equal(fused, general)


def test_rigid_track_without_irregularities_runs_as_the_general_path_to_the_bit(monkeypatch):
    made = _capture(monkeypatch)
    text = scenario_text(track="[track.flexible]\nenabled = false", run="distance = 0.03\ntime_step = 1.0e-4")
    sim = Simulation(parse_scenario_text(text))
    fused, general = _both(sim)
    assert isinstance(made[0], FusedStage)
    np.testing.assert_array_equal(fused, general)


def test_a_corrugated_section_under_a_wheelset_leaves_its_stages_to_the_general_path(monkeypatch):
    made = _capture(monkeypatch)
    track, run = IRREGULAR + "[track.flexible]\nwindow = 12.0", "distance = 0.03\ntime_step = 1.0e-4"
    probe = Simulation(parse_scenario_text(scenario_text(track=track, run=run)))
    front = float(np.max(probe.vehicle.stations(0.0)[probe.vehicle.wheelsets]))
    corrugation = (f"[[rail_corrugation]]\nwavelength = 0.06\namplitude = 20.0e-6\nstart = {front - 0.3:.3f}\n"
                   "length = 0.6\ntaper = 0.05\nrails = [\"left\", \"right\"]")
    text = scenario_text(track=track, run=run, tail=corrugation)
    sim = Simulation(parse_scenario_text(text))
    fused, general = _both(sim)
    stage = made[0]
    assert isinstance(stage, FusedStage)
    assert stage.fallbacks == 4 * (len(fused) - 1)      # three stages and the end of every step
    np.testing.assert_array_equal(fused, general)


@pytest.fixture(scope="module")
def moving():
    """The coach on irregular flexible track after 20 steps (rails deflected and moving): the
    simulation and its state."""
    text = scenario_text(track=IRREGULAR + "[track.flexible]\nwindow = 12.0", run="distance = 0.06\ntime_step = 1.0e-4")
    sim = Simulation(parse_scenario_text(text))
    rows = []
    sim.run(lambda r: rows.append(r.y.copy()), n_steps=20)
    return sim, rows[-1]


@pytest.mark.parametrize("static", [False, True])
@pytest.mark.parametrize("rails", ["sampled", "none"])
def test_one_stage_is_the_general_right_hand_side_in_each_rail_branch(moving, static, rails):
    sim, y = moving
    f = fused_rhs(sim)
    saved = (sim.rails.static, sim.rails.disp)
    try:
        sim.rails.static = static
        if rails == "none":
            sim.rails.disp = None
        t = sim.rails.t0 + 0.5 * sim.dt
        got = f(t, y)
        detail = sim.contact.last                # the stage's detail, from the buffers
        want = f.general(t, y)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(detail.normal, sim.contact.last.normal)
        np.testing.assert_array_equal(detail.tangential, sim.contact.last.tangential)
        kin, forces = f.end_of_step(t, y)
        ref = sim.contact.evaluate(sim.vehicle.wheelset_kinematics(t, y))
        for name in ("force", "moment", "point", "normal", "creepage", "in_contact"):
            np.testing.assert_array_equal(getattr(forces, name), getattr(ref, name))
        assert f.fallbacks == 0
    finally:
        sim.rails.static, sim.rails.disp = saved


def test_the_general_path_is_kept_where_the_fused_launches_cannot_take_the_model():
    def sim_of(**keys) -> Simulation:
        contact = "\n".join(f"{k} = {v}" for k, v in keys.pop("contact", {}).items()) or None
        return Simulation(parse_scenario_text(scenario_text(contact=contact, **keys)))

    assert isinstance(fused_rhs(sim_of()), FusedStage)
    assert fused_rhs(sim_of(contact={"tangential": '"linear"'})) is None            # no FASTSIM launch
    assert fused_rhs(sim_of(contact={"exact_wheelsets": "[1]"})) is None             # exact contact (ExactContact)
    law = {"friction_law": '"exponential"', "mu_kinetic": "0.2", "f1": "0.2", "slip_half1": "0.01"}
    assert fused_rhs(sim_of(contact=law)) is None                                    # a friction law's launches
    oor = "[[wheel_out_of_round]]\nwheelsets = [1]\norder = 3\namplitude = 2.0e-4"
    assert fused_rhs(sim_of(tail=oor)) is None                                       # a Python provider in every stage
    sim = sim_of()
    sim.contact.fused = False                                                        # the contact's reference path
    assert fused_rhs(sim) is None
    from railti.model.corrugation.braking import LoadedVehicle
    sim = sim_of()
    sim.vehicle.__class__ = LoadedVehicle                                            # a subclass's own frames / kinematics
    assert fused_rhs(sim) is None


def test_the_contact_details_two_slot_reductions_are_numpys():
    # expected: NumPy's own reductions over the patch axis, which ContactDetail used before
    from railti.model.wheel_rail.tabulated import _patch_max, _patch_sum

    rng = np.random.default_rng(5)
    for _ in range(200):
        x = rng.normal(size=(4, 2, 2)) * 10.0 ** rng.integers(-8, 8, size=(4, 2, 2))
        x[rng.random(x.shape) < 0.3] = 0.0
        np.testing.assert_array_equal(_patch_max(x), x.max(axis=-1))
        assert np.array_equal(np.signbit(_patch_max(x)), np.signbit(x.max(axis=-1)))
        y = np.abs(x)                               # the sums' arguments are >= +0 (N / δ, powers)
        np.testing.assert_array_equal(_patch_sum(y), y.sum(axis=-1))
        assert np.array_equal(np.signbit(_patch_sum(y)), np.signbit(y.sum(axis=-1)))
    z = rng.normal(size=(3, 5))
    np.testing.assert_array_equal(_patch_sum(np.abs(z)), np.abs(z).sum(axis=-1))   # other slot counts: the reduction
