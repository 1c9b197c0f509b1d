"""Load stages in one ``railti contact`` case ([[stage]], railti.model.contact.stages) and the
explicit grid ([grid] x0, y0, dx, dy): CONTACT's spence35 example as the packaged case
``spence35`` (railti/data/cases/spence35.toml).

Reference: CONTACT's own output for that input (tests/data/contact/spence35.ref_out, rev.
2707, Apache-2.0: approach and pmax of every stage to its four printed digits — compared to
half a unit of the last —, NCON / NADH / NSLIP exactly where printed, INORM 7 outer passes at
stage 35) and Spence's closed form (1975, CONTACT's user guide: with these parameters the
adhesion radius is half the contact radius at every stage). The packaged case is CONTACT's
scaled by 4 in both moduli and every force (railti's moduli start at 1 MPa, CONTACT's G1 is
0.5 MPa): an exact similarity of linear elasticity, so the approach and the element counts are
CONTACT's and the pressure is 4 × CONTACT's.
"""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest
from contact_ref import read_cases

from railti.cli import main
from railti.errors import InputError
from railti.io.contact_case import _packaged, contact_case_from_text, load_contact_case

REF = read_cases("spence35")
PRINTED = {6: (29, 5, 24), 18: (241, 61, 180), 35: (921, 225, 696)}   # CONTACT STATISTICS
SCALE = 4.0                                                             # the case's similarity factor
TEXT = _packaged("spence35.toml").read_text()


def half_unit(value: float) -> float:
    """Half a unit of the fourth significant digit (CONTACT's printed precision)."""
    return 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - 3)


def _check(stage: dict):
    ref = REF[stage["stage"]]
    assert stage["approach"] == pytest.approx(ref["approach"], abs=half_unit(ref["approach"]))
    assert stage["pmax"] / SCALE == pytest.approx(ref["pmax"], abs=half_unit(ref["pmax"]))
    if stage["stage"] in PRINTED:
        assert (stage["n_contact"], stage["n_adhesion"], stage["n_slip"]) == PRINTED[stage["stage"]]


def _first(n: int) -> str:
    """The packaged case with its first n stages."""
    head, *stages = TEXT.split("\n[[stage]]")
    return head + "".join("\n[[stage]]" + s for s in stages[:n])


def test_packaged_case_is_contacts_spence35_all_35_stages():
    from railti.model.contact.stages import solve_stages

    case = load_contact_case("spence35")
    assert len(case.stages) == 35
    # the material: CONTACT's K = 0.5 (MATERIAL CONSTANTS AK 0.5000)
    assert case.material.K == pytest.approx(0.5, abs=5e-5)
    result, stages = solve_stages(case)
    for stage in stages:
        _check(stage)
    assert stages[-1]["outer_iterations"] == result.outer_iterations
    assert abs(result.outer_iterations - 7) <= 1          # CONTACT's INORM 7 (railti's may differ by one)
    # Spence: adhesion radius / contact radius = 0.5 (contact radius ≈ 17 elements at stage 35:
    # ±0.03 on the ratio; CONTACT's counts give 0.494)
    assert math.sqrt(result.n_adhesion / result.n_contact) == pytest.approx(0.5, abs=0.03)
    # a frictional compression without shift: no net tangential force (symmetry; < 1e-6 μN)
    assert abs(result.fx) < 1e-6 * case.tangential.mu * result.normal_force


def test_railti_contact_runs_the_stages_end_to_end(tmp_path, capsys):
    # the first 6 stages through the command: --json has them all, the main result is the
    # last stage's; --out holds /stages and the last stage's patch on CONTACT's grid (element
    # centres −4.4999 mm + (i + ½) 0.2 mm)
    case = tmp_path / "spence6.toml"
    case.write_text(_first(6))
    h5 = tmp_path / "s.h5"
    assert main(["contact", str(case), "--json", "--out", str(h5)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [s["stage"] for s in out["stages"]] == list(range(1, 7))
    for stage in out["stages"]:
        _check(stage)
    last = out["stages"][-1]
    assert (out["n_contact"], out["n_adhesion"], out["n_slip"]) == PRINTED[6]
    assert out["pmax"] == last["pmax"] and out["normal_force"] == pytest.approx(last["force"], rel=1e-9)
    with h5py.File(h5) as f:
        assert list(f["stages/stage"][()]) == list(range(1, 7))
        assert f["stages/approach"][()] == pytest.approx([s["approach"] for s in out["stages"]], rel=1e-12)
        x = f["patch/x"][()]
        assert x.size == 45 and x[0] == pytest.approx(-4.4999e-3 + 1e-4, abs=1e-15)
        dA = 4e-8
        assert f["patch/pressure"][()].sum() * dA == pytest.approx(last["force"], rel=1e-9)
    assert main(["contact", str(case)]) == 0
    table = capsys.readouterr().out
    assert "load stages" in table and "stage 6" in table


def test_one_stage_is_the_load_step_from_the_unloaded_state():
    # a single [[stage]] at stage 6's force equals the plain shift case at that force (the
    # "exact" theory from the unloaded state: tests/test_dissimilar_spence.py finds 29/1/28
    # there, the user guide's "too few stages")
    from railti.model.contact.single import solve_case
    from railti.model.contact.stages import solve_stages

    force = load_contact_case("spence35").stages[5].force
    one = contact_case_from_text(_first(0) + f"\n[[stage]]\nforce = {force!r}\n")
    plain = contact_case_from_text(_first(0).replace("[tangential]", f"[normal]\nforce = {force!r}\n[tangential]"))
    staged, _ = solve_stages(one)
    single = solve_case(plain)
    assert (staged.n_contact, staged.n_adhesion, staged.n_slip) == (single.n_contact, single.n_adhesion,
                                                                     single.n_slip) == (29, 1, 28)
    assert staged.pmax == pytest.approx(single.pmax, rel=1e-9)
    assert np.allclose(staged.px, single.px, rtol=0, atol=1e-9 * single.pmax)


@pytest.mark.parametrize("edit, key, message", [
    (lambda t: t.replace("[tangential]", "[normal]\nforce = 1.0\n[tangential]"), r"\[normal\] force", "per"),
    (lambda t: t.replace('problem = "shift"', 'problem = "steady"\ncreepage = [0.0, 0.0, 0.0]\nspeed = 1.0')
     .replace("shift = [0.0, 0.0]\n", ""),
     r"\[tangential\] problem", "shift"),
    (lambda t: t.replace("force = 4.4e-05", "force = -1.0", 1), r"\[stage\[0\]\] force", ""),
    (lambda t: t.replace("force = 4.4e-05", "force = 4.4e-05\nshift = [0.5, 0.0]", 1), r"\[stage\[0\]\] shift", ""),
    (lambda t: t.replace("force = 4.4e-05", "force = 4.4e-05\nspeed = 1.0", 1), r"\[stage\[0\]\] speed", ""),
    (lambda t: t.replace("dy = 2.0e-4\n", ""), r"\[grid\] dy", "x0, y0, dx and dy"),
    (lambda t: t.replace("dx = 2.0e-4", "dx = 0.5"), r"\[grid\] dx", "element size"),
    (lambda t: t.replace("x0 = -4.4999e-3", "x0 = -4.4999"), r"\[grid\] x0", ""),
    (lambda t: t.replace("nx = 45", "nx = 45\nscale = 1.2"), r"\[grid\] scale", "explicit"),
    (lambda t: t + "\n[subsurface]\ndepths = [0.0]\n", r"subsurface", "single-stage"),
])
def test_bad_stage_and_grid_keys_name_the_table_and_key(edit, key, message):
    with pytest.raises(InputError, match=key) as err:
        contact_case_from_text(edit(_first(2)), source="spence.toml")
    assert "spence.toml" in str(err.value) and message in str(err.value)


def test_explicit_grid_needs_the_exact_method():
    text = _first(0).replace('[tangential]\nproblem = "shift"\nmethod = "exact"',
                             '[normal]\nforce = 1.0\n[tangential]\nproblem = "steady"\nmethod = "fastsim"\n'
                             'creepage = [0.001, 0.0, 0.0]\nspeed = 1.0')
    text = text.replace("shift = [0.0, 0.0]\nmax_outer = 10\nouter_tol = 1.0e-6\n", "")
    with pytest.raises(InputError, match=r"\[grid\] dx.*exact"):
        contact_case_from_text(text)
