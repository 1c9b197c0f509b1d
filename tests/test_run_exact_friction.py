"""`railti run` with exact wheelsets and a slip-velocity friction law: TANG's outer loop on
the exact wheels, the law's memory carried from step to step (the tabulated wheelsets' FASTSIM
takes the same law: tests/test_run_table_friction.py)."""

import numpy as np
import pytest
from scenario_ref import scenario_text

from railti.errors import InputError
from railti.io.scenario_file import parse_scenario_text
from railti.model.run.simulation import Simulation

PROFILES = '[profiles]\nrail = "uic60_true.prr"\nrail_inclination = 0.025\n'   # as tests/test_run_exact.py
EXACT = "exact_wheelsets = [1]\nexact_element_size = 1.0e-3\n"
STEPS = 12


def _scenario(contact: str):
    return parse_scenario_text(scenario_text(track="[track.flexible]\nenabled = false", contact=contact,
                                             run="distance = 0.6\ntime_step = 1.0e-4\ninitial_lateral = 0.001",
                                             tail=PROFILES))


def _run(contact: str):
    sim = Simulation(_scenario(contact))
    summary = sim.run(n_steps=STEPS)
    assert summary.error is None
    return sim


def _exact_states(sim):
    return [st for key, states in sim.contact.state.items() for st in states if st.tangential is not None]


@pytest.mark.slow   # two runs with their set-up (~40 s on a loaded machine)
def test_constant_law_is_the_coulomb_run():
    # μ(s) ≡ 0.3 through the law's path gives the Coulomb run: the exact wheels' TANG forces
    # agree to TANG's tolerance over the steps (1e-6 μN; the dynamics follow those forces)
    coulomb = _run(EXACT + "mu = 0.3\n")
    law = _run(EXACT + 'friction_law = "exponential"\nmu_kinetic = 0.3\nf1 = 0.0\nslip_half1 = 0.1\n')
    for a, b in zip(_exact_states(coulomb), _exact_states(law)):
        scale = 0.3 * a.normal.normal_force
        assert abs(a.tangential.fx - b.tangential.fx) < 1e-6 * scale
        assert abs(a.tangential.fy - b.tangential.fy) < 1e-6 * scale


def test_falling_law_carries_its_memory_within_the_law():
    # with memory the μ of each element lies within μ_k … μ_s and stays on the patch's grid
    # from step to step (the memory shifted with the grid, μ_s where material enters)
    sim = _run(EXACT + 'friction_law = "exponential"\nmu_kinetic = 0.2\nf1 = 0.2\nslip_half1 = 0.01\n'
                       "memory_distance = 1e-4\n")
    states = _exact_states(sim)
    assert states
    for st in states:
        mu = st.tangential.solution.mu
        assert mu.shape == st.grid.shape
        assert mu.min() >= 0.2 - 1e-12 and mu.max() <= 0.4 + 1e-12
    # the law acts: where elements slip their μ has fallen below μ_s (on this tangent track
    # the creepages are small: slip velocities of mm/s, μ a few 1e-4 below 0.4)
    slipping = [st.tangential.solution.mu[st.tangential.solution.slip] for st in states
                if st.tangential.solution.slip.any()]
    assert slipping and min(m.min() for m in slipping) < 0.4 - 1e-4


@pytest.mark.parametrize("contact, key", [
    # the law gives the friction of every patch: mu beside it is refused
    (EXACT + 'mu = 0.3\nfriction_law = "exponential"\nmu_kinetic = 0.2\nf1 = 0.2\nslip_half1 = 0.01\n', "mu"),
    (EXACT + 'friction_law = "temperature"\n', "friction_law"),
    (EXACT + 'friction_law = "linear"\nmu_kinetic = 0.2\nf1 = 0.1\nslip_half1 = -0.01\n', "slip_half1"),
    # (mu_profile with exact wheelsets is a key now: tests/test_run_mu_profile.py)
    (EXACT + "mu_profile = [[0.0, 0.3]]\nmu = 0.3\n", "mu"),
])
def test_scenario_errors_name_the_key(contact, key):
    with pytest.raises(InputError, match=rf"\[contact\] {key}"):
        _scenario(contact)
