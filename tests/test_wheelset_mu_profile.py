"""μ across the rail profile within each patch of ``railti wheelset`` (mu_profile = [[y_rail,
μ], …], e.g. a lubricated gauge corner): FASTSIM per strip (Hertz, KPEC, ANALYN), TANG per
grid row. A strip or row at the patch's tangent coordinate s lies at the rail profile
coordinate y_r = y_rail + s cos γ (the gap grid's map, railti.model.wheel_rail.gaps), where it
takes μ(y_r) of the table (linear between its points, constant beyond). Positions:
Manchester A-2.2 (tests/data/wheelset/, tests/mbench_ref.py)."""

import json

import mbench_ref
import numpy as np
import pytest
from mbench_ref import cases

from railti.cli import main
from railti.errors import InputError
from railti.io.wheelset_case import parse_wheelset_text
from railti.model.contact.friction import FrictionAcrossProfile
from railti.model.contact.tangential import fastsim as fs
from railti.model.contact.tangential.fastsim_theory import strips
from railti.model.materials import ContactMaterial, Material
from railti.model.wheel_rail.forces import ContactSettings, solve_wheel
from railti.model.wheel_rail.search import Motion, Pose

CASES = cases()
STEEL = Material.from_G_nu(8.2e10, 0.28)
MATERIAL = ContactMaterial.of(STEEL, STEEL)
D = 2e-4                                    # the settings' default element size [m]
METHODS = [("hertz", "fastsim"), ("exact", "exact"), ("kpec", "fastsim"), ("analyn", "fastsim")]


@pytest.fixture(scope="module")
def track():
    return mbench_ref.track()


def _solve(track, k, normal, tangential, mu):
    c = CASES[k]
    return solve_wheel(track, MATERIAL, Pose(c["lateral"], 0.0, c["roll"], c["yaw"]), Motion(c["speed"], c["pitch_rate"]),
                       "left", ContactSettings(normal=normal, tangential=tangential, mu=mu),
                       vertical_force=c["vertical_force"])


def _step(p, lo=0.4, hi=0.1):
    """μ falling from ``lo`` to ``hi`` across 1 mm on the field side of patch p's centre line
    (its strips see both values and the ramp)."""
    return FrictionAcrossProfile.make((p.y_rail + 0.2e-3, p.y_rail + 1.2e-3), (lo, hi))


@pytest.mark.parametrize("normal, tangential", METHODS)
def test_one_value_is_coulomb(track, normal, tangential):
    # a profile of one μ = 0.3 takes the per-strip path (Hertz: the Python load iteration
    # instead of the compiled one) and gives Coulomb's μ = 0.3: to rounding and the load
    # iteration's agreement (1e-9 of μN)
    coulomb = _solve(track, 15, normal, tangential, 0.3)
    profile = _solve(track, 15, normal, tangential, FrictionAcrossProfile.make((0.0,), (0.3,)))
    for p, q in zip(coulomb.patches, profile.patches):
        tol = 1e-9 * 0.3 * p.normal_force
        assert abs(p.fx - q.fx) < tol and abs(p.fs - q.fs) < tol


def test_hertz_fastsim_strips_take_mu_at_their_rail_coordinate(track):
    # each strip j of the Hertz patch (strips of the element size over ±b) takes μ(y_rail +
    # y_j cos γ): the patch is railti contact's single-patch FASTSIM with that μ per strip
    # (tests/test_fastsim_friction.py: each strip its own Coulomb solution), to rounding
    p0 = _solve(track, 15, "hertz", "fastsim", 0.3).patches[0]
    friction = _step(p0)
    (p,) = _solve(track, 15, "hertz", "fastsim", friction).patches
    (nx,), (ny,) = strips([p.a], [p.b], D)
    _x, y = fs.element_centres(p.a, p.b, nx, ny, (1.0, 1.0))
    mu = np.interp(p.y_rail + y * np.cos(p.contact_angle), friction.y, friction.values)
    assert mu.min() == 0.1 and mu.max() == 0.4
    ref = fs.solve(p, p.creepage, mu, p.speed, MATERIAL.G, MATERIAL.nu, nx=nx, ny=ny, scale=(1.0, 1.0))
    assert (p.fx, p.fs) == pytest.approx((ref.fx, ref.fy), rel=1e-12, abs=1e-9)
    # between the Coulomb solutions of its two values
    lo, hi = (_solve(track, 15, "hertz", "fastsim", m).patches[0] for m in (0.1, 0.4))
    assert np.hypot(lo.fx, lo.fs) < np.hypot(p.fx, p.fs) < np.hypot(hi.fx, hi.fs)


def test_tang_rows_take_mu_at_their_rail_coordinate(track):
    # NORM + TANG: μ of every element of grid row j is μ(y_rail + s_j cos γ) (the gap grid's
    # map of its tangent coordinate s to the rail); in slip |p_t| = μ p there (TANG's bound)
    p0 = _solve(track, 15, "exact", "exact", 0.3).patches[0]
    friction = _step(p0)
    (p,) = _solve(track, 15, "exact", "exact", friction).patches
    r = p.contact
    _X, S = r.grid.mesh()
    mu = np.interp(p.y_rail + S * np.cos(p.contact_angle), friction.y, friction.values)
    np.testing.assert_allclose(r.solution.mu, mu, rtol=1e-14)
    f = {k: v() if callable(v) else v for k, v in r.fields().items()}
    slip = f["state"] == 2
    assert slip.any() and (mu[slip] == 0.1).any() and (mu[slip] == 0.4).any()
    np.testing.assert_allclose(np.hypot(f["px"], f["py"])[slip], (mu * f["pressure"])[slip], rtol=1e-6)


@pytest.mark.parametrize("normal", ["kpec", "analyn"])
def test_fast_normal_strips_take_mu_at_their_rail_coordinate(track, normal):
    # FASTSIM on the KPEC / ANALYN pressure: strip j's slipping elements carry μ_j p_n (its
    # bound) with μ_j = μ(y_rail + s_j cos γ); adhesion below it
    p0 = _solve(track, 15, normal, "fastsim", 0.3).patches[0]
    friction = _step(p0)
    (p,) = _solve(track, 15, normal, "fastsim", friction).patches
    f = p.contact.solution
    mu = np.interp(p.y_rail + f.y * np.cos(p.contact_angle), friction.y, friction.values)[None, :] \
        * np.ones(f.pressure.shape)
    slip, adh = f.state == 2, f.state == 1
    assert slip.any() and (mu[slip] == 0.1).any() and (mu[slip] == 0.4).any()
    np.testing.assert_allclose(np.hypot(f.px, f.py)[slip], (mu * f.pressure)[slip], rtol=1e-12)
    assert np.all(np.hypot(f.px, f.py)[adh] <= (mu * f.pressure)[adh] * (1 + 1e-12))


CASE = """[contact]
normal = "hertz"
tangential = "{tangential}"
{extra}
[[position]]
lateral = 0.003
vertical_force = 1e4
speed = 2.0
"""


def test_case_reads_mu_profile_and_the_cli_reports_it(tmp_path, capsys):
    case = parse_wheelset_text(CASE.format(tangential="fastsim", extra="mu_profile = [[-0.01, 0.4], [0.0, 0.1]]"))
    assert case.friction == FrictionAcrossProfile.make((-0.01, 0.0), (0.4, 0.1)) and case.mu == 0.4
    path = tmp_path / "lubricated.toml"
    path.write_text(CASE.format(tangential="fastsim", extra="mu_profile = [[-0.01, 0.4], [0.0, 0.1]]"))
    assert main(["wheelset", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["friction"]["mu_profile"] == [[-0.01, 0.4], [0.0, 0.1]]
    assert main(["wheelset", str(path)]) == 0
    assert "friction across the profile (mu 0.1 … 0.4 over y_rail -0.01 … 0 m)" in capsys.readouterr().out


@pytest.mark.parametrize("tangential, extra, key", [
    ("fastsim", "mu_profile = [[0.0, 0.4], [-0.01, 0.1]]", "mu_profile"),     # not increasing
    ("fastsim", "mu_profile = [[0.0, -0.1]]", "mu_profile"),
    ("fastsim", "mu_profile = [[0.5, 0.1]]", "mu_profile"),                  # beyond ±0.2 m
    ("fastsim", "mu_profile = [0.0, 0.1]", "mu_profile"),
    ("fastsim", "mu_profile = [[0.0, 0.1]]\nmu = 0.3", "mu"),
    ("fastsim", "mu_profile = [[0.0, 0.1]]\nmu_by_angle = [[0.2, 0.1]]", "mu_profile"),
    ("linear", "mu_profile = [[0.0, 0.1]]", "mu_profile"),
])
def test_case_errors_name_the_key(tangential, extra, key):
    with pytest.raises(InputError, match=rf"\[contact\] {key}"):
        parse_wheelset_text(CASE.format(tangential=tangential, extra=extra))
