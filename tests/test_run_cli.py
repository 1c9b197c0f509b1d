"""`railti run` end to end: a short scenario through the command, the HDF5 layout and the
Rerun recording read back (issue §4: "an end-to-end test runs a short scenario")."""

import json

import h5py
import numpy as np
import pytest
from scenario_ref import scenario_text

from railti.cli import main

SCENARIO = scenario_text(layout='type = "tangent"\nlength = 40.0', track="""
[track.irregularities]
spectrum = "erri-low"
seed = 2
wavelength_max = 20.0
components = 100
[track.flexible]
window = 12.0""", run="""
distance = 0.6          # 200 steps
time_step = 1.0e-4""", tail="""
[[rail_corrugation]]
wavelength = 0.06
amplitude = 20.0e-6
start = 0.0
length = 40.0
taper = 0.1
[output]
every = 1
patch_every = 50
patch_grid = [8, 6]
[scenario]
name = "short e2e"
""")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    path = tmp / "short.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    h5, rrd = tmp / "out.h5", tmp / "out.rrd"
    return path, h5, rrd


def test_short_run_writes_hdf5_rerun_and_one_json_object(finished_run, capsys):
    path, h5, rrd = finished_run
    code = main(["run", str(path), "--out", str(h5), "--rerun", str(rrd), "--rerun-every", "50", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    out = strict_json(captured.out)            # exactly one JSON object on stdout, no NaN/Infinity
    assert out["steps"] == 200 and out["error"] is None
    assert out["distance_m"] == pytest.approx(0.6)
    assert out["nadal_limit"] == pytest.approx((np.tan(np.radians(70)) - 0.3) / (1 + 0.3 * np.tan(np.radians(70))))
    assert set(out["wall_time_by_stage_s"]) == {"geometry", "normal", "tangential", "stages", "vehicle", "track",
                                                 "output", "evaluation"}

    with h5py.File(h5, "r") as f:
        assert f.attrs["input_toml"] == SCENARIO
        assert "railti_version" in f.attrs and f.attrs["completed_steps"] == 201
        n = f["time"].shape[0]
        assert n == 201 and f["time"][-1] == pytest.approx(0.02)
        shapes = {"vehicle/q": (n, 42), "vehicle/qd": (n, 42), "contact/force": (n, 8, 3),
                  "contact/creepage": (n, 8, 3), "contact/position": (n, 8, 3), "contact/normal": (n, 8),
                  "contact/y_over_q": (n, 8), "contact/in_contact": (n, 8),
                  "contact/patch/pressure": (5, 8, 2, 8, 6), "rail/deflection": (n, 8, 2)}
        for name, shape in shapes.items():
            assert f[name].shape == shape, name
            assert f[name].attrs["units"], name
        assert f["contact/force"].attrs["units"] == "N"
        assert [w.decode() for w in f["contact/wheel"][:]] == [f"wheelset_{i}_{side}" for i in range(1, 5)
                                                               for side in ("left", "right")]
        # pressure grids only at the patch steps, every 50 steps (patch_every): 0, 50, ..., 200
        assert f["patch_time"][:] == pytest.approx(np.arange(5) * 50 * 1e-4)
        p = f["contact/patch/pressure"][:]
        assert np.all(np.isfinite(p))
        # FASTSIM's own (parabolic) pressure p̂·(1 − x²/a² − y²/b²) on the 8 x 6 patch grid over
        # ±a × ±b, p̂ scaled so that Σ p dA = N on the grid (kernels/fastsim_strips docstring):
        # its peak over Hertz's p0 = 3N/(2πab) is (2π/3)·max(shape)/(Σ shape · dA/(ab)),
        # computed here from the element centres alone (round-off: 1e-9)
        u = (np.arange(8) + 0.5) / 4 - 1.0
        w = (np.arange(6) + 0.5) / 3 - 1.0
        shape = np.clip(1 - u[:, None] ** 2 - w[None, :] ** 2, 0.0, None)
        ratio = (2 * np.pi / 3) * shape.max() / (shape.sum() * (2 / 8) * (2 / 6))
        assert np.max(p[0]) == pytest.approx(ratio * np.max(f["contact/max_pressure"][0]), rel=1e-9)
        # the wheels stay on the rails and carry the weight: the mean over the 20 ms of the
        # summed vertical forces is M g (M = 32 000 + 2·2615 + 4·1813 kg) within 3 % (20 ms
        # holds only a few periods of the wheelset-on-track bounce excited by the corrugation)
        assert np.all(f["contact/in_contact"][:] == 1)
        Q = f["contact/force"][:, :, 2].sum(axis=1)
        assert np.mean(Q) == pytest.approx((32_000 + 2 * 2615 + 4 * 1813) * 9.81, rel=0.03)
        # contact positions: track distance of the wheelsets; laterally on the treads, within
        # 15 mm of the taping lines at ±(1.360 / 2 + 0.070) m (flange-back distance and the
        # flange back's position from the taping line; S1002's flange root begins 26 mm inside)
        pos = f["contact/position"][0]
        assert np.all(np.abs(np.abs(pos[:, 1]) - 0.750) < 0.015)
        assert np.ptp(pos[:, 0]) == pytest.approx(2 * (9.5 + 1.28), abs=0.01)
        # rails deflected downwards under the wheels
        assert np.all(f["rail/deflection"][:, :, 0] < 0.0)
        # the corrugation (on the whole track here) drives the wheel loads at the passing
        # frequency V/λ = 30 / 0.06 = 500 Hz (kinematics): above 200 Hz (clear of the
        # wheelset-on-track bounce) the load spectrum of every wheel peaks there; 20 ms give
        # 50 Hz bins, and 500 Hz is one of them
        N = f["contact/normal"][:200]
        spectrum = np.abs(np.fft.rfft(N - N.mean(axis=0), axis=0))
        freq = np.fft.rfftfreq(200, 1e-4)
        high = freq > 200.0
        assert np.all(freq[high][np.argmax(spectrum[high], axis=0)] == 500.0)

    from rerun.chunk import RrdReader

    chunks = list(RrdReader(str(rrd)).stream())
    entities = {str(c.entity_path) for c in chunks}
    for name in ("/scene/rails", "/scene/sleepers", "/scene/bodies/car_body/box",
                 "/scene/bodies/wheelset_1", "/scene/contact/points", "/scene/contact/forces",
                 "/patch/wheelset_1_left/pressure_MPa/p1", "/series/Q/wheelset_4_right",
                 "/series/Y_over_Q/wheelset_1_left", "/series/creepage_eta/wheelset_2_left"):
        assert name in entities, (name, sorted(entities))
    # the recording's Q series are not decimated to its frames (every 50 steps: 200 Hz, where
    # the 500 Hz corrugation response would alias to 100 Hz) but kept at 2 kHz, filtered: above
    # 200 Hz their spectrum peaks at 500 Hz as the HDF5 rows' does (40 samples, 50 Hz bins)
    for wheel in ("wheelset_1_left", "wheelset_3_right"):
        batch = [c for c in chunks if str(c.entity_path) == f"/series/Q/{wheel}" and not c.is_static][0].to_record_batch()
        steps = np.array(batch.column("step").to_pylist())
        q = np.array([v[0] for v in batch.column("Scalars:scalars").to_pylist()])
        assert np.all(np.diff(steps) == 5) and steps[-1] == 200
        spectrum = np.abs(np.fft.rfft(q[:40] - q[:40].mean()))
        freq = np.fft.rfftfreq(40, 5e-4)
        assert freq[freq > 200.0][np.argmax(spectrum[freq > 200.0])] == 500.0


def test_unknown_scenario_key_is_a_one_line_input_error(tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(SCENARIO.replace("time_step = 1.0e-4", "time_step = 1.0e-4\ntimestep = 2"), encoding="utf-8")
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "timestep" in err and "unknown key" in err


def test_track_too_short_is_an_input_error(tmp_path, capsys):
    path = tmp_path / "short_track.toml"
    path.write_text(SCENARIO.replace("distance = 0.6 ", "distance = 30.0 "), encoding="utf-8")
    assert main(["run", str(path)]) == 2
    assert "run off the end of the track" in capsys.readouterr().err


# Wheelsets started 2.9 mm off centre with a ±3 mm contact table (the scenario reader refuses a
# start outside the table): the static equilibrium under the coach's load takes the left wheel
# of wheelset 1 beyond the table at step 0 (measured: "left the contact-geometry table ... ±3.0
# mm", 0 steps), so the run stops there.
DERAIL_AT_STEP_0 = SCENARIO.replace(
    "[run]", "[contact]\nlateral_range = 0.003\ntable_step = 5.0e-4\n[run]\n"
    "initial_lateral = 0.0029\ncheck_step = false").replace("window = 12.0", "window = 12.0\nenabled = false")


def test_derailment_stop_saves_the_steps_so_far(tmp_path, capsys):
    # the run stops at step 0 with exit status 3 and a one-line message; the HDF5 file holds
    # that step
    path = tmp_path / "derail.toml"
    path.write_text(DERAIL_AT_STEP_0, encoding="utf-8")
    h5 = tmp_path / "derail.h5"
    assert main(["run", str(path), "--out", str(h5), "--json"]) == 3
    captured = capsys.readouterr()
    assert "left the contact-geometry table" in captured.err and "\n" not in captured.err.strip()
    assert json.loads(captured.out)["error"]
    with h5py.File(h5, "r") as f:
        assert f["time"].shape == (1,) and f["contact/force"].shape[0] == 1


def test_block_append_writes_what_row_appends_write(tmp_path):
    # RunWriter.append with blocks of rows (used by the run recorder) against one call per row
    from railti.io.hdf5_run import RunWriter, Series

    series = [Series("a", (2,), "m"), Series("b", (3,), "N")]
    rng = np.random.default_rng(0)
    t, a, b = np.arange(5) * 0.1, rng.normal(size=(5, 2)), rng.normal(size=(5, 3))
    with RunWriter(tmp_path / "rows.h5", series) as w:
        for k in range(5):
            w.append_step(t[k], {"a": a[k], "b": b[k]})
    with RunWriter(tmp_path / "block.h5", series) as w:
        w.append(t[:2], {"a": a[:2], "b": b[:2]})
        w.append(t[2:], {"a": a[2:], "b": b[2:]})
    with h5py.File(tmp_path / "rows.h5") as f, h5py.File(tmp_path / "block.h5") as g:
        for name in ("time", "a", "b"):
            np.testing.assert_array_equal(f[name][:], g[name][:])
        assert g.attrs["completed_steps"] == 5


def strict_json(text):
    """json.loads that refuses the NaN / Infinity tokens Python's json accepts by default."""
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    return json.loads(text, parse_constant=refuse)


def test_run_stopped_at_step_0_prints_strict_json_with_null_wall_time_per_simulated_second(tmp_path, capsys):
    # DERAIL_AT_STEP_0 stops at step 0: no time simulated, so the wall time per simulated
    # second (wall / simulated time) is undefined and must be null, not Infinity
    path = tmp_path / "derail.toml"
    path.write_text(DERAIL_AT_STEP_0, encoding="utf-8")
    assert main(["run", str(path), "--json"]) == 3
    out = strict_json(capsys.readouterr().out)
    assert out["steps"] == 0 and out["simulated_time_s"] == 0.0 and out["wall_time_per_simulated_second"] is None


def test_summary_without_evaluated_steps_has_null_maxima():
    # a run that evaluated no step keeps the initial maxima (Y/Q -inf, pressure 0): undefined,
    # so null in the JSON; a normal summary is passed through unchanged
    from railti.commands.run import summary_json
    from railti.model.run.simulation import RunSummary

    empty = RunSummary(steps=0, simulated_time=0.0, distance=0.0, wall_time=0.1,
                       max_y_over_q=float("-inf"), max_y_over_q_wheel="", nadal_limit=1.34,
                       max_pressure=0.0, lift_off=False, lift_off_steps=0, derailment=False)
    out = summary_json(empty)
    assert out["wall_time_per_simulated_second"] is None and out["max_y_over_q"] is None
    assert out["max_y_over_q_wheel"] is None and out["max_pressure_pa"] is None
    full = RunSummary(steps=10, simulated_time=0.5, distance=15.0, wall_time=2.0, max_y_over_q=0.2,
                      max_y_over_q_wheel="wheelset_1_left", nadal_limit=1.34, max_pressure=9e8,
                      lift_off=False, lift_off_steps=0, derailment=False)
    assert summary_json(full) == full.as_dict() and summary_json(full)["wall_time_per_simulated_second"] == 4.0


@pytest.mark.parametrize("make_args", [
    lambda sc, tmp: ["--out", str(sc)],                                    # the very path
    lambda sc, tmp: ["--out", str(tmp / "." / sc.name)],                   # another spelling
    lambda sc, tmp: ["--rerun", str(sc)],
    lambda sc, tmp: ["--out", str(tmp / "x.h5"), "--rerun", str(tmp / "x.h5")],  # two outputs
    lambda sc, tmp: ["--out", str(tmp / "missing" / "x.h5")],              # no such folder
    lambda sc, tmp: ["--rerun", str(tmp / "missing" / "x.rrd")],
])
def test_outputs_that_would_overwrite_the_scenario_or_each_other_are_refused(tmp_path, capsys,
                                                                             make_args):
    # found by a tester: `--out scenario.toml` replaced the scenario by an HDF5 file and
    # `--out X --rerun X` left a corrupt file after a traceback. Refused before any set-up
    # (exit 2, one line), and the scenario file is left as it was. Likewise an output in a
    # folder that does not exist (was refused only after the set-up).
    path = tmp_path / "scenario.toml"
    path.write_text(SCENARIO, encoding="utf-8")
    assert main(["run", str(path), *make_args(path, tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and ("would replace the input" in err or "are the same file" in err
                                 or "does not exist" in err)
    assert path.read_text(encoding="utf-8") == SCENARIO and not (tmp_path / "x.h5").exists()
