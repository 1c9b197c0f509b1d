"""[temperature] and [subsurface] in ``railti run``: the surface temperatures of wheel and rail
and the subsurface maxima of every recorded patch — the table's Hertz + FASTSIM patches and
the exact wheelset's NORM + TANG patches — in HDF5 (/contact/patch, /contact/exact_patch)
and the Rerun recording (railti.model.run.patches.add_temperature_subsurface,
railti.io.run_series, railti.io.hdf5_exact_patches).

The models are ``railti wheelset``'s (railti.model.wheel_rail.patch_temperature /
patch_subsurface, themselves ``railti contact``'s: the flash temperature against Jaeger's
moving source and Ertz & Knothe in tests/test_temperature.py, the stresses against Johnson's
closed forms and CONTACT's subsurf example in tests/test_subsurface*.py). What is tested here
is that the run hands them each recorded patch and writes what they return: the expected
values are those models applied again, outside the run, to the fields the file holds (its
pressure, tractions, state and power density, float64), at the scenario's speed and constants
— to 1e-12 (the same arithmetic on the same numbers; the FFT's rounding of the stresses:
1e-9 relative). The fatigue indices against Ekberg's formulas by hand (FI_surf = μ −
2πabk/(3F_z), FI_sub = τ_max/k, load factor p0/k with Hertz's p0 = 3N/(2πab)).
"""

from __future__ import annotations

import contextlib
import io
import math

import h5py
import numpy as np
import pytest
from scenario_ref import scenario_text

from railti.cli import main
from railti.errors import InputError
from railti.io.contact_case import Temperature
from railti.io.scenario_file import parse_scenario_text
from railti.model.contact.grid import Grid
from railti.model.contact.subsurface import subsurface_stresses
from railti.model.contact.temperature import ThermalBody, surface_temperature

PATCH_EVERY, SPEED, K = 5, 30.0, 350.0e6
G = 8.2e10                                   # the run's default [contact] G, nu
NU = 0.28
DEPTHS = tuple(0.004 * i / 10 for i in range(11))
TABLES = ("[temperature]\nbulk = [25.0, 15.0]\nconductivity = 45.0\n"
          "[subsurface]\nz_max = 0.004\nnz = 11\nk = 350.0e6\n")
STEEL = dict(conductivity=45.0, density=7850.0, heat_capacity=450.0)     # the last two: the keys' defaults
TEMPERATURE = Temperature(ThermalBody(bulk=25.0, **STEEL), ThermalBody(bulk=15.0, **STEEL))


def _scenario(contact: str = "", tables: str = TABLES, distance: float = 0.02) -> str:
    return scenario_text(contact=contact, run=f"distance = {distance}\ntime_step = 1.0e-4",
                         track="[track.flexible]\nenabled = false",
                         tail=f"[output]\nevery = 1\npatch_every = {PATCH_EVERY}\npatch_grid = [16, 16]\n" + tables)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """7 steps with exact contact on wheelset 1 (1 mm elements), patches every 5 steps, HDF5
    and Rerun."""
    pytest.importorskip("rerun")
    d = tmp_path_factory.mktemp("run")
    (d / "s.toml").write_text(_scenario("exact_wheelsets = [1]\nexact_element_size = 1.0e-3"))
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(["run", str(d / "s.toml"), "--out", str(d / "r.h5"), "--rerun", str(d / "r.rrd"),
                     "--rerun-every", str(PATCH_EVERY)]) == 0
    return d / "r.h5", d / "r.rrd"


def _check(grid, pressure, px, py, state, power, normal, fx, fy, a, b, temp, temp_rail, maxima):
    """One recorded patch against the models applied to its recorded fields."""
    t = surface_temperature(grid, power, state > 0, SPEED, TEMPERATURE.wheel, TEMPERATURE.rail)
    assert np.allclose(temp, t.wheel, rtol=1e-12, atol=0) and np.allclose(temp_rail, t.rail, rtol=1e-12, atol=0)
    assert maxima["max_temperature_wheel"] == pytest.approx(t.wheel.max(), rel=1e-12)
    assert maxima["max_temperature_rail"] == pytest.approx(t.rail.max(), rel=1e-12)
    assert maxima["max_flash_temperature"] == pytest.approx(t.flash.max(), rel=1e-12)
    m = subsurface_stresses(grid, pressure, px, py, G, NU, DEPTHS).maxima
    for key in ("max_von_mises", "max_tresca", "max_shear", "max_sigma1", "min_sigma3"):
        assert maxima[key] == pytest.approx(m[key], rel=1e-9), key
    for key in ("max_von_mises_depth", "max_tresca_depth", "max_shear_depth"):
        assert maxima[key] == m[key], key
    mu = math.hypot(fx, fy) / normal
    assert maxima["traction_coefficient"] == pytest.approx(mu, rel=1e-12)
    assert maxima["fi_sub"] == pytest.approx(m["max_shear"] / K, rel=1e-9)
    if a is None:                                   # NORM's patch: no ellipse, p_max/k
        assert math.isnan(maxima["fi_surf"])
        assert maxima["load_factor"] == pytest.approx(pressure.max() / K, rel=1e-12)
    else:
        assert maxima["fi_surf"] == pytest.approx(mu - 2 * math.pi * a * b * K / (3 * normal), rel=1e-12)
        assert maxima["load_factor"] == pytest.approx(1.5 * normal / (math.pi * a * b) / K, rel=1e-12)


MAXIMA = ("max_temperature_wheel", "max_temperature_rail", "max_flash_temperature", "max_von_mises",
          "max_von_mises_depth", "max_tresca", "max_tresca_depth", "max_shear", "max_shear_depth", "max_sigma1",
          "min_sigma3", "traction_coefficient", "load_factor", "fi_surf", "fi_sub")


def test_table_patches_carry_the_models_of_their_recorded_fields(recorded):
    h5, _ = recorded
    with h5py.File(h5) as f:
        g = f["contact/patch"]
        assert g["temperature"].attrs["units"] == "degC" and g["max_von_mises"].attrs["units"] == "Pa"
        on = g["in_contact"][()].astype(bool)
        data = {k: g[k][()] for k in ("pressure", "traction_x", "traction_y", "state", "power_density", "x", "y",
                                      "normal_force", "fx", "fy", "temperature", "temperature_rail") + MAXIMA}
    checked = 0
    for r, w, s in zip(*np.nonzero(on)):
        x, y = data["x"][r, w, s], data["y"][r, w, s]
        dx, dy = x[1] - x[0], y[1] - y[0]
        grid = Grid(x[0] - dx / 2, y[0] - dy / 2, dx, dy, x.size, y.size)
        a, b = x.size * dx / 2, y.size * dy / 2          # the grid spans the ellipse 2a × 2b
        _check(grid, *(data[k][r, w, s] for k in ("pressure", "traction_x", "traction_y", "state", "power_density",
                                                  "normal_force", "fx", "fy")), a, b,
               data["temperature"][r, w, s], data["temperature_rail"][r, w, s],
               {k: data[k][r, w, s] for k in MAXIMA})
        checked += 1
    assert checked >= 2 * 6                       # two recorded steps, six table wheels
    assert np.all(np.isnan(data["max_von_mises"][~on]))


def test_exact_patches_carry_the_models_of_their_recorded_fields(recorded):
    h5, _ = recorded
    with h5py.File(h5) as f:
        g = f["contact/exact_patch"]
        n = g["element_count"][()]
        start = np.concatenate([[0], np.cumsum(n)[:-1]])
        el = {k: g[k][()] for k in ("pressure", "traction_x", "traction_y", "state", "power_density",
                                    "temperature", "temperature_rail")}
        rec = {k: g[k][()] for k in ("nx", "ny", "x0", "y0", "dx", "dy", "normal_force", "fx", "fy") + MAXIMA}
        assert g["temperature"].attrs["units"] == "degC" and g["fi_sub"].attrs["units"] == "1"
    assert len(n) >= 4                            # two recorded steps, two wheels
    for k in range(len(n)):
        shape = (int(rec["nx"][k]), int(rec["ny"][k]))
        grid = Grid(rec["x0"][k], rec["y0"][k], rec["dx"][k], rec["dy"][k], *shape)
        fields = {name: v[start[k]:start[k] + n[k]].reshape(shape) for name, v in el.items()}
        _check(grid, *(fields[name] for name in ("pressure", "traction_x", "traction_y", "state", "power_density")),
               rec["normal_force"][k], rec["fx"][k], rec["fy"][k], None, None,
               fields["temperature"], fields["temperature_rail"], {m: rec[m][k] for m in MAXIMA})


def test_the_recording_shows_the_wheels_temperature(recorded):
    # the wheel's temperature map per patch, as railti wheelset's recording (rerun_patch's
    # "temperature_C" images): its values are the HDF5 field, sent as float16 (rerun_patch's
    # SEND_DTYPE: 10-bit mantissa, half a unit 2^-7 = 0.008 K between 16 and 32 °C; 2^-6 allowed)
    from rrd_read import images, read_rrd

    h5, rrd = recorded
    rec = read_rrd(rrd)
    for wheel in ("wheelset_1_left", "wheelset_2_left"):
        assert f"/patch/{wheel}/temperature_C/p1" in rec, wheel
    with h5py.File(h5) as f:
        g = f["contact/patch"]
        names = [w.decode() for w in g["wheel"][()]]
        t = g["temperature"][()][:, names.index("wheelset_2_left"), 0]
    shown = [img for _row, img in images(rec["/patch/wheelset_2_left/temperature_C/p1"])]
    assert len(shown) == t.shape[0]
    for img, field in zip(shown, t):
        assert np.allclose(img, field.T[::-1], rtol=0, atol=2.0 ** -6)


def test_off_by_default_and_only_on_recorded_steps(tmp_path, monkeypatch):
    # without the tables no model runs and the file has no such variables; with them the
    # models run once per recorded patch (steps 0 and 5 of 7), whatever the number of recorders
    import railti.model.wheel_rail.patch_temperature as pt

    calls = []
    real = pt.surface_temperature
    monkeypatch.setattr(pt, "surface_temperature", lambda *a, **k: calls.append(1) or real(*a, **k))
    for tables, expect in (("", False), (TABLES, True)):
        calls.clear()
        (tmp_path / "s.toml").write_text(_scenario(tables=tables))
        h5 = tmp_path / f"r{int(expect)}.h5"
        with contextlib.redirect_stdout(io.StringIO()):
            assert main(["run", str(tmp_path / "s.toml"), "--out", str(h5)]) == 0
        with h5py.File(h5) as f:
            g = f["contact/patch"]
            assert ("temperature" in g) == ("max_von_mises" in g) == expect
            patches = int(g["in_contact"][()].sum())
        assert len(calls) == (patches if expect else 0)


@pytest.mark.parametrize("tables, key, message", [
    ("[temperature]\nbulk = 5000.0\n", r"\[temperature\] bulk", "1000"),
    ("[temperature]\nconductivity = [45.0]\n", r"\[temperature\] conductivity", ""),
    ("[temperature]\nspeed = 3.0\n", r"\[temperature\] speed", ""),
    ("[subsurface]\nk = 350.0e6\n", r"\[subsurface\] depths", "either"),
    ("[subsurface]\ndepths = [0.0, 0.2]\n", r"\[subsurface\] depths", "0.1"),
    ("[subsurface]\ndepths = [0.001]\nk = 1.0\n", r"\[subsurface\] k", "yield"),
    ("[subsurface]\ndepths = [0.001]\nx = [0.0]\ny = [0.0]\n", r"\[subsurface\] x", "element centres"),
])
def test_bad_keys_name_file_table_and_key(tables, key, message):
    with pytest.raises(InputError, match=key) as err:
        parse_scenario_text(_scenario(tables=tables))
    assert message in str(err.value)


@pytest.mark.parametrize("table", ["temperature", "subsurface"])
def test_tables_need_fastsim(table):
    with pytest.raises(InputError, match=rf"\[{table}\].*tangential = \"fastsim\"") as err:
        parse_scenario_text(_scenario(contact='tangential = "linear"', tables=f"[{table}]\ndepths = [0.0]\n"
                                      if table == "subsurface" else f"[{table}]\n"))
    assert "linear" in str(err.value)


def test_tables_parse_to_the_models_inputs():
    sc = parse_scenario_text(_scenario())
    assert sc.temperature == TEMPERATURE
    assert sc.subsurface.depths == pytest.approx(DEPTHS, abs=1e-15) and sc.subsurface.k == K
    default = parse_scenario_text(_scenario(tables=""))
    assert default.temperature is None and default.subsurface is None
