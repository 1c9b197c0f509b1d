"""Input validation of the case readers: values a tester found accepted (or crashing with a
traceback, or refused later with an unrelated message) are refused when the file is read, by
an InputError naming the file, table, key and value and what is allowed.

Reproducers: the tester's probe files (run, contact, wheelset and conicity cases); each test
below is one of them reduced to the key in question.
"""

import pytest

from railti.errors import InputError
from railti.io.scenario_file import parse_scenario_text

SCENARIO = """
[vehicle]
speed = 30.0
[track]
[[track.layout]]
type = "tangent"
length = 60.0
[contact]
{contact}
[run]
distance = 0.6
time_step = 1.0e-4
{run}
"""


def _scenario(contact: str = "", run: str = ""):
    return parse_scenario_text(SCENARIO.format(contact=contact, run=run))


def test_run_mu_must_be_positive():
    # mu = 0 was accepted and the run then stopped with an RK4-stability message about
    # wheelset_3.wx; the reader now says mu must be > 0. A small positive mu is accepted.
    with pytest.raises(InputError, match=r"<string>: \[contact\] mu: must be > 0, got 0"):
        _scenario("mu = 0.0")
    assert _scenario("mu = 0.01").contact.mu == 0.01


def test_run_initial_lateral_must_lie_within_the_table():
    # initial_lateral 4 mm with lateral_range 1.5 mm stopped at step 0 with "left the
    # contact-geometry table ... flange climbing or derailment"; the reader compares the two.
    with pytest.raises(InputError, match=r"\[run\] initial_lateral = 0.004 m lies outside the "
                                         r"contact-geometry table, \[contact\] lateral_range "
                                         r"= 0.0015 m"):
        _scenario("lateral_range = 0.0015\ntable_step = 0.00025", "initial_lateral = 0.004")
    with pytest.raises(InputError, match="initial_lateral = -0.002 m"):
        _scenario("lateral_range = 0.0015\ntable_step = 0.00025", "initial_lateral = -0.002")
    ok = _scenario("lateral_range = 0.0015\ntable_step = 0.00025", "initial_lateral = 0.001")
    assert ok.run.initial_lateral == 0.001
