"""CONTACT's slip-velocity friction laws in ``railti wheelset``: FASTSIM with μ at each
patch's rigid slip velocity (as CONTACT's FASTSIM), TANG with μ per element (its outer
loop), on Manchester A-2.2 positions (tests/data/wheelset/, tests/mbench_ref.py); and
Coulomb μ across the rail profile, one per patch at its contact angle (mu_by_angle)."""

import json

import mbench_ref
import numpy as np
import pytest
from mbench_ref import cases

from railti.cli import main
from railti.errors import InputError
from railti.io.wheelset_case import parse_wheelset_text
from railti.model.contact.friction import FrictionAcrossRail, FrictionLaw, SlipVelocityLaw
from railti.model.contact.tangential import fastsim as fs
from railti.model.contact.tangential.fastsim_theory import strips
from railti.model.materials import ContactMaterial, Material
from railti.model.wheel_rail.forces import ContactSettings, solve_wheel
from railti.model.wheel_rail.search import Motion, Pose

CASES = cases()
STEEL = Material.from_G_nu(8.2e10, 0.28)
MATERIAL = ContactMaterial.of(STEEL, STEEL)
# a law whose term is zero: μ ≡ μ_k = 0.3, Coulomb's mu = 0.3 (the default)
CONSTANT = FrictionLaw.make(SlipVelocityLaw("exponential", 0.3, ((0.0, 0.1),)))
# falling friction: 0.4 at rest, 0.2 + 0.2·2^(−s / 1 cm/s)
FALLING = FrictionLaw.make(SlipVelocityLaw("exponential", 0.2, ((0.2, 0.01),)))


@pytest.fixture(scope="module")
def track():
    return mbench_ref.track()


def _solve(track, k, **settings):
    c = CASES[k]
    return solve_wheel(track, MATERIAL, Pose(c["lateral"], 0.0, c["roll"], c["yaw"]),
                       Motion(c["speed"], c["pitch_rate"]), "left", ContactSettings(**settings),
                       vertical_force=c["vertical_force"])


@pytest.mark.parametrize("normal, tangential", [("hertz", "fastsim"), ("exact", "exact")])
@pytest.mark.parametrize("k", [5, 15])
def test_constant_law_is_coulomb(track, k, normal, tangential):
    # a law with μ(s) ≡ 0.3 takes the law's path (FASTSIM: the Python load iteration instead
    # of the compiled Coulomb one; TANG: its outer loop) and must give Coulomb's μ = 0.3:
    # FASTSIM to rounding and the load iteration's 1e-4 of the load (they iterate alike), TANG
    # to its outer loop's tolerance (1e-7 μN, as tests/test_friction_laws.py)
    coulomb = _solve(track, k, normal=normal, tangential=tangential)
    law = _solve(track, k, normal=normal, tangential=tangential, mu=CONSTANT)
    (p,), (q,) = coulomb.patches, law.patches
    tol = 0.3 * p.normal_force * (1e-7 if tangential == "exact" else 1e-6)
    assert abs(q.fx - p.fx) < tol and abs(q.fs - p.fs) < tol
    assert q.normal_force == pytest.approx(p.normal_force, rel=1e-6)


@pytest.mark.parametrize("k", [5, 15, 20])
def test_fastsim_patches_carry_the_law_at_their_rigid_slip_velocity(track, k):
    # each Hertz patch's forces are FASTSIM's with μ = μ(V |(ξ, η)|) (its own speed and
    # creepage), the flexibilities blended with μ_s = 0.4 — the single-patch law that
    # tests/test_fastsim_friction.py holds against CONTACT — on strips of the element size
    res = _solve(track, k, normal="hertz", tangential="fastsim", mu=FALLING)
    for p in res.patches:
        mu = float(FALLING.law.mu(p.speed * np.hypot(p.creepage[0], p.creepage[1])))
        (nx,), (ny,) = strips([p.a], [p.b], 2e-4)
        one = fs.solve_batch(p.a, p.b, p.normal_force, np.array([p.creepage]), mu, p.speed, MATERIAL.G,
                             MATERIAL.nu, nx=nx, ny=ny, mu_blend=0.4)[0]
        assert (p.fx, p.fs) == pytest.approx((one[0], one[1]), rel=1e-12, abs=1e-9)
        assert np.hypot(p.fx, p.fs) <= mu * p.normal_force * (1 + 1e-12)


def test_tang_full_slip_force_is_the_law_at_the_element_slip_velocities(track):
    # position 15 slips over the whole patch: TANG's traction is μ(|s|) p on every element,
    # s its own slip velocity (the outer loop's fixed point, 1e-3 of rms s), so |F| lies
    # between μ_k N and μ_s N and Σ |p_t| dA = Σ μ(|s|) p dA to the loop's tolerance
    res = _solve(track, 15, normal="exact", tangential="exact", mu=FALLING)
    (p,) = res.patches
    f = p.contact.fields()
    s = np.hypot(f["sx"](), f["sy"]())
    dA = p.contact.grid.element_area
    assert p.n_adhesion == 0
    assert 0.2 * p.normal_force < np.hypot(p.fx, p.fs) < 0.4 * p.normal_force
    bound = float((FALLING.law.mu(s) * f["pressure"]).sum() * dA)
    assert float(np.hypot(f["px"], f["py"]).sum() * dA) == pytest.approx(bound, rel=1e-3)


CASE = """[contact]
normal = "hertz"
tangential = "fastsim"
{extra}
[[position]]
lateral = 0.003
vertical_force = 1e4
speed = 2.0
"""
LAW = 'friction_law = "exponential"\nmu_kinetic = 0.2\nf1 = 0.2\nslip_half1 = 0.01\n'


def test_case_reads_the_law_in_si():
    case = parse_wheelset_text(CASE.format(extra=LAW + "f2 = 0.05\nslip_half2 = 1.0\n"))
    law = case.friction.law
    assert (law.kind, law.kinetic, law.terms) == ("exponential", 0.2, ((0.2, 0.01), (0.05, 1.0)))
    assert case.mu == pytest.approx(0.45)
    assert case.settings().mu is case.friction


@pytest.mark.parametrize("extra, key", [
    (LAW + "memory_distance = 1e-3\n", "memory_distance"),          # FASTSIM has no memory
    ('friction_law = "temperature"\n', "friction_law"),
    ('friction_law = "falling"\n', "friction_law"),
    ('friction_law = "linear"\nmu_kinetic = 0.2\nf1 = -0.1\nslip_half1 = 0.01\n', "f1"),
    ('friction_law = "linear"\nmu_kinetic = 0.2\nf1 = 0.1\nslip_half1 = 0.0\n', "slip_half1"),
    (LAW + "mu = 0.3\n", "mu"),
    # (mu_profile is a key of railti wheelset now: tests/test_wheelset_mu_profile.py)
    (LAW.replace('tangential = "fastsim"', "") + 'tangential = "linear"\n', "friction_law"),
])
def test_case_errors_name_the_key(extra, key):
    text = CASE.format(extra=extra)
    if 'tangential = "linear"' in extra:
        text = text.replace('tangential = "fastsim"\n', "")
    with pytest.raises(InputError, match=rf"\[contact\] {key}"):
        parse_wheelset_text(text)


def test_cli_json_names_the_law(tmp_path, capsys):
    path = tmp_path / "falling.toml"
    path.write_text(CASE.format(extra=LAW))
    assert main(["wheelset", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["friction"]["law"] == "exponential"
    assert out["settings"]["mu"] == pytest.approx(0.4)
    path.write_text(CASE.format(extra=LAW + "memory_distance = 1e-3\n"))
    assert main(["wheelset", str(path)]) == 2
    assert "memory_distance" in capsys.readouterr().err


# -- μ across the rail profile: one Coulomb μ per patch at its contact angle -------------------

TWO_POINT = (Pose(-0.005, 0.0, -0.0003554, -0.012), Motion(2.0, 4.3353637))   # as test_two_point_contact
# a lubricated flange root: 0.4 on the tread (γ < 0.2 rad), 0.1 from γ = 0.25 rad on
ACROSS = FrictionAcrossRail.make((0.2, 0.25), (0.4, 0.1))


def _two_point(track, normal, tangential, mu):
    pose, motion = TWO_POINT
    return solve_wheel(track, MATERIAL, pose, motion, "right",
                       ContactSettings(normal=normal, tangential=tangential, mu=mu), vertical_force=1e4)


def test_mu_by_angle_gives_each_patch_fastsim_with_its_own_mu(track):
    # the right wheel's two patches (tread–flange transition at 0.13 rad, flange root at
    # 0.30 rad): each patch's forces are FASTSIM's with μ(γ) (0.4, 0.1) on its ellipse
    # (strips of the element size), to rounding; both saturate here, |F| = μ(γ) N (the
    # pressure sums to N on the strips) within the spin's turning of the tractions (1 %)
    res = _two_point(track, "hertz", "fastsim", ACROSS)
    assert sorted(round(float(ACROSS.at(p.contact_angle).static), 3) for p in res.patches) == [0.1, 0.4]
    for p in res.patches:
        mu = ACROSS.at(p.contact_angle).static
        (nx,), (ny,) = strips([p.a], [p.b], 2e-4)
        one = fs.solve_batch(p.a, p.b, p.normal_force, np.array([p.creepage]), mu, p.speed, MATERIAL.G,
                             MATERIAL.nu, nx=nx, ny=ny)[0]
        assert (p.fx, p.fs) == pytest.approx((one[0], one[1]), rel=1e-12, abs=1e-9)
        assert np.hypot(p.fx, p.fs) == pytest.approx(mu * p.normal_force, rel=0.01)
    assert res.force_track[2] == pytest.approx(1e4, rel=1e-4)


def test_mu_by_angle_in_tang_bounds_each_patch_by_its_own_mu(track):
    # NORM + TANG: the flange-root patch at μ = 0.1, the other at 0.4, each within its own
    # bound μ(γ) N and near it (both slip almost everywhere: within 2 %)
    res = _two_point(track, "exact", "exact", ACROSS)
    for p in res.patches:
        mu = ACROSS.at(p.contact_angle).static
        assert 0.98 * mu * p.normal_force < np.hypot(p.fx, p.fs) <= mu * p.normal_force * (1 + 1e-9)


def test_constant_mu_by_angle_is_coulomb(track):
    # a table with one value takes the per-patch path (no compiled iteration) and must give
    # Coulomb's μ = 0.3: the same iteration, to 1e-6 of μN
    coulomb = _two_point(track, "hertz", "fastsim", 0.3)
    across = _two_point(track, "hertz", "fastsim", FrictionAcrossRail.make((0.0,), (0.3,)))
    for p, q in zip(coulomb.patches, across.patches):
        assert abs(p.fx - q.fx) < 1e-6 * 0.3 * p.normal_force and abs(p.fs - q.fs) < 1e-6 * 0.3 * p.normal_force


@pytest.mark.parametrize("extra, key", [
    ("mu_by_angle = [[0.25, 0.1], [0.2, 0.4]]\n", "mu_by_angle"),
    ("mu_by_angle = [[0.2, -0.1]]\n", "mu_by_angle"),
    ("mu_by_angle = [0.2, 0.1]\n", "mu_by_angle"),
    ("mu_by_angle = [[0.2, 0.1]]\nmu = 0.3\n", "mu"),
    ("mu_by_angle = [[0.2, 0.1]]\n" + LAW, "friction_law"),
])
def test_mu_by_angle_errors_name_the_key(extra, key):
    with pytest.raises(InputError, match=rf"\[contact\] {key}"):
        parse_wheelset_text(CASE.format(extra=extra))


def test_cli_json_reports_mu_by_angle(tmp_path, capsys):
    path = tmp_path / "gauge.toml"
    path.write_text(CASE.format(extra="mu_by_angle = [[0.2, 0.4], [0.25, 0.1]]\n"))
    assert main(["wheelset", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["friction"]["mu_by_angle"] == [[0.2, 0.4], [0.25, 0.1]]
