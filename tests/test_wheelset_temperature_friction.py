"""Temperature-dependent friction (CONTACT's L = 6) in ``railti wheelset``: TANG on each
NORM patch with μ(T) of the wheel's surface temperature ([temperature]'s bodies, the model of
railti contact's [temperature]); FASTSIM refuses it as CONTACT's input check does for its
FASTSIM (m_sinput.f90: "Temperature dep. friction not supported for FASTSIM"). Positions:
Manchester A-2.2 (tests/data/wheelset/, tests/mbench_ref.py)."""

import json

import mbench_ref
import numpy as np
import pytest
from mbench_ref import cases

from railti.cli import main
from railti.errors import InputError
from railti.io.wheelset_case import parse_wheelset_text
from railti.model.contact.friction import FrictionLaw, TemperatureLaw
from railti.model.contact.temperature import ThermalBody, surface_temperature
from railti.model.materials import ContactMaterial, Material
from railti.model.wheel_rail.forces import ContactSettings, solve_wheel
from railti.model.wheel_rail.search import Motion, Pose

CASES = cases()
STEEL = Material.from_G_nu(8.2e10, 0.28)
MATERIAL = ContactMaterial.of(STEEL, STEEL)
BODY = ThermalBody(20.0, 50.0, 7850.0, 450.0)       # steel at 20 °C ([temperature]'s defaults)
# README's example law: μ 0.4 up to 30 °C, falling by 0.2 over 200 K
FALLING = TemperatureLaw(0.4, 30.0, -0.2, 200.0, wheel=BODY, rail=BODY)


@pytest.fixture(scope="module")
def track():
    return mbench_ref.track()


def _solve(track, k, mu, speed=None):
    c = CASES[k]
    return solve_wheel(track, MATERIAL, Pose(c["lateral"], 0.0, c["roll"], c["yaw"]),
                       Motion(c["speed"] if speed is None else speed, c["pitch_rate"]), "left",
                       ContactSettings(normal="exact", tangential="exact", mu=mu), vertical_force=c["vertical_force"])


def test_constant_temperature_law_is_coulomb(track):
    # d_mu = 0: μ(T) ≡ μ_ref = 0.3 through the law's outer loop, against Coulomb μ = 0.3 on
    # the same position: TANG's tolerance (1e-7 μN, as tests/test_wheelset_friction.py)
    coulomb = _solve(track, 15, 0.3)
    law = _solve(track, 15, FrictionLaw.make(TemperatureLaw(0.3, 30.0, 0.0, 200.0, wheel=BODY, rail=BODY)))
    (p,), (q,) = coulomb.patches, law.patches
    tol = 1e-7 * 0.3 * p.normal_force
    assert abs(q.fx - p.fx) < tol and abs(q.fs - p.fs) < tol


def test_tang_patch_carries_mu_of_its_own_surface_temperature(track):
    # position 15 (nearly full slip; its 2 m/s) heats the wheel's surface to ≈ 50 °C, past t_ref:
    # μ per element is μ(T) of the temperature of the patch's own frictional power (the
    # outer loop's fixed point: rms ΔT ≤ 1e-4 rms T, so μ to |d_mu|/dt_heat · 1e-3 rms T,
    # ten times that), the force below Coulomb's at μ_ref and above μ_ref + d_mu's bound
    coulomb = _solve(track, 15, 0.4)
    res = _solve(track, 15, FrictionLaw.make(FALLING))
    (p,), (c,) = res.patches, coulomb.patches
    r = p.contact
    f = {k: v() if callable(v) else v for k, v in r.fields().items()}
    contact = f["state"] > 0
    q = np.maximum(-(f["px"] * f["sx"] + f["py"] * f["sy"]), 0.0)
    T = surface_temperature(r.grid, q, contact, p.speed, BODY, BODY).wheel
    assert T[contact].max() > 40.0                      # the law acts: past t_ref = 30 °C
    mu = r.solution.mu
    rms = float(np.sqrt(np.mean(T ** 2)))
    assert np.abs(mu - FALLING.mu_temp(T))[contact].max() < 0.2 / 200.0 * 1e-3 * rms
    assert mu[contact].min() < 0.39
    assert 0.2 * p.normal_force < np.hypot(p.fx, p.fs) < np.hypot(c.fx, c.fs) - 0.01 * 0.4 * p.normal_force


CASE = """[contact]
normal = "exact"
tangential = "{tangential}"
{extra}
[[position]]
lateral = 0.003
vertical_force = 1e4
speed = 2.0
{tail}"""
HEAT = 'friction_law = "temperature"\nmu_reference = 0.4\nt_ref = 30.0\nd_mu = -0.2\ndt_heat = 200.0\n'


def test_case_gives_the_law_the_temperature_tables_bodies():
    case = parse_wheelset_text(CASE.format(tangential="exact", extra=HEAT, tail="[temperature]\nbulk = [25.0, 15.0]\n"))
    law = case.settings().mu.law
    assert isinstance(law, TemperatureLaw) and (law.reference, law.t_ref, law.d_mu, law.dt_heat) == (0.4, 30, -0.2, 200)
    assert (law.wheel.bulk, law.rail.bulk) == (25.0, 15.0) and law.wheel.density == 7850.0


@pytest.mark.parametrize("tangential, tail, words", [
    ("fastsim", "[temperature]\n", "not supported for FASTSIM"),     # CONTACT's own refusal
    ("exact", "", r"needs a \[temperature\] table"),
])
def test_case_errors_name_the_key(tangential, tail, words):
    text = CASE.format(tangential=tangential, extra=HEAT, tail=tail)
    if tangential == "fastsim":
        text = text.replace('normal = "exact"', 'normal = "hertz"')
    with pytest.raises(InputError, match=rf"\[contact\] friction_law.*{words}"):
        parse_wheelset_text(text)


def test_cli_json_reports_the_temperature_law(tmp_path, capsys):
    path = tmp_path / "heat.toml"
    path.write_text(CASE.format(tangential="exact", extra=HEAT, tail="[temperature]\n"))
    assert main(["wheelset", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["settings"]["friction"] == {"law": "temperature", "mu_reference": 0.4, "t_ref": 30.0, "d_mu": -0.2,
                                           "dt_heat": 200.0, "memory_distance": 0.0, "memory_velocity": 0.01}
    assert main(["wheelset", str(path)]) == 0          # the text summary names the law
    assert "friction temperature (mu 0.4 -> 0.2 from 30 to 230 °C)" in capsys.readouterr().out
