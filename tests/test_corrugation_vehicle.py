"""The whole vehicle as a corrugation passage ([campaign] passage = "vehicle",
railti.model.corrugation.vehicle_passage, railti.io.corrugation_vehicle).

Where the expected values come from:

* collecting the run's rail map onto the section's map: each source cell's volume spread
  evenly over it, a target cell holds the overlaps' shares — computed here independently
  from the intervals' overlap lengths (1e-12 of the map's volume: the cells are differences
  of running sums, whose rounding is relative to the sum);
* the provider: the section's line interpolated, zero outside the section, on both rails;
* the scenario: the vehicle's front wheelset run_in before the section at t = 0 and its rear
  one run_out past it at the end (the vehicle's geometry, arithmetic), the section on a
  sleeper;
* the braked vehicle (braking_force F_b): each wheelset's brake torque is −F_b·r/n and the
  vehicle's d'Alembert force M·a = F_b balances it (railti.model.corrugation.braking), so in
  the steady start every wheel's longitudinal creep force is −F_b/(2n) (n wheelsets, both
  wheels alike on tangent track) within the start's residual (10 N and 10 N m per body: a
  wheelset's spin moment of 10 N m is 22 N at r = 0.46 m, so 25 N per wheel); over the run
  the bodies oscillate about that balance, so the time mean of the wheels' sum is F_b within
  1 % (measured 0.15 % over the passage, 0.13 % over 400 steps) and each wheel's mean its
  share within 1 % (measured 0.68 % over the passage: the trailing wheelset of each bogie
  brakes 0.7 % more than the leading one in the mean, a split the start does not have);
  the followed rail's wear over the run is the energy law's c·Σ P·dt over its wheels' patches'
  frictional power P (the run's own FASTSIM) — the recorder's FASTSIM march is a second
  solve of the same patches, held over each step: 1e-3 (measured 4e-4) — and the braking
  raises it;
* the rails' bending creepage (railti.model.corrugation.rail_bending): on the same rail motion
  (random nodal slope velocities of the run's track window, copied onto the wheelset passage's
  VerticalTrack of the same bays and elements) each wheel's ξ changes by the wheelset
  passage's e·ψ̇/V (VerticalTrack.slope_rate, the passage's lever e/V); the mean of a
  wheelset's two wheels exactly (1e-12 of it: a translation of the wheelset), their difference
  through a yaw rate over the nominal contact distance 2·0.75 m, which the patch's own lateral
  arm (≈ ±0.75 m, within 10 mm) turns into the difference within 2 %;
* the exact path (exact_wheelsets = [1], NORM + transient TANG at 2 mm): over the first 60
  steps on smooth rail the exact wheel's normal force is the table's Hertz force at the same
  state within 6 % each step (NORM against Hertz: 0.9 % in tests of the run at 0.5 mm; here
  2 mm, 7 elements along the patch, NORM's discretisation measured 3.0–5.6 % below), the rail's wear
  is the energy law's c·Σ P·dt with the exact wheels' TANG power (1e-3, as above: its
  patches land on the rail map), and the passage's last patches of the followed wheel are
  NORM + TANG's, the one the contact's normal force counts (1e-9);
* every patch on the map (the band): the section's map holds all of the run's rail-map
  volume within the section's length, across the whole profile (the map's y extent covers
  every patch; the map's cells are differences of running sums of the same volumes: 1e-9),
  of which the patch towards the gauge corner, outside the former band (the dominant
  patch's y_rail ± 8 mm), is a large share (measured: 68 % of it outside; > 50 % asserted);
* every wheel's wear lands on the section (slow): on smooth tangent rail each wheel wears its
  rail uniformly along the run in the steady state, and every wheel rolls the run's distance
  D, the section's length L of it, so the section's band holds L/D of the rail's wear in the
  same band over the whole run — with all four wheels of a rail; one wheel's alone would be
  a quarter of it. 2 %: the wear per metre of a wheel varies along the run (the sleepers; the
  run's first steps leave the steady state); measured 0.07 % (with the band about the
  dominant patch alone, before session 9).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from railti.cli import main
from railti.io.profile_files import load_profile
from railti.model.corrugation.vehicle_passage import SectionRoughness, VehicleSetup, collect, scenario_of
from railti.model.wear.maps import RailWearMap
from test_corrugation import case_of, small

RAIL = load_profile("60E1", "rail", None, 0.025)


def tiny_vehicle(tmp_path) -> str:
    """The Manchester coach with its bogies 1.3 m and its axles 0.5 m from their centres (a short
    run: the machinery, not the coach's dynamics)."""
    from importlib import resources

    text = resources.files("railti.data").joinpath("vehicles/manchester_coach.toml").read_text("utf-8")
    text = text.replace("bogie_semi_spacing = 9.5 ", "bogie_semi_spacing = 1.3 ").replace(
        "wheelset_semi_spacing = 1.28", "wheelset_semi_spacing = 0.5 ")
    assert "bogie_semi_spacing = 1.3 " in text and "wheelset_semi_spacing = 0.5 " in text
    path = tmp_path / "tiny.toml"
    path.write_text(text)
    return str(path)


def vehicle_case(tmp_path, extra: str = "", source: str = "spectrum") -> str:
    """The coarse small case of test_corrugation as a vehicle passage of the tiny vehicle."""
    text = small(coarse=True, source=source).replace("creepage = [0.002, 0.0, 0.0]\n", 'passage = "vehicle"\n')
    return text + f'[vehicle]\nfile = "{tiny_vehicle(tmp_path)}"\ntime_step = 7.0e-5\n{extra}'


def overlap(a0, a1, b0, b1):
    return np.maximum(0.0, np.minimum(a1, b1) - np.maximum(a0, b0))


def test_collect_moves_the_volumes_cell_by_cell():
    """A source map (cells 0.7 mm × 0.6 mm) onto a target of 0.5 mm × 1 mm cells offset in x and
    y: each target cell's volume is Σ source volume × (overlap area / source cell area)."""
    rng = np.random.default_rng(3)
    source = RailWearMap(RAIL, 10.0, 10.1, 7e-4, -0.012, 0.0, 6e-4)
    source.depth[:] = rng.random(source.depth.shape) * 1e-9
    target = RailWearMap(RAIL, 0.0, 0.06, 5e-4, -0.0105, -0.0025, 1e-3)
    offset = 10.02                                   # target x = track distance − offset
    added = collect(source, target, offset)
    vs = source.depth * source.cell_area[None, :]
    sx0 = source.u0 + source.du * np.arange(source.depth.shape[0])
    sy0 = source.y0 + source.dy * np.arange(source.depth.shape[1])
    tx0 = offset + target.u0 + target.du * np.arange(target.depth.shape[0])
    ty0 = target.y0 + target.dy * np.arange(target.depth.shape[1])
    fx = overlap(tx0[:, None], tx0[:, None] + target.du, sx0[None, :], sx0[None, :] + source.du) / source.du
    fy = overlap(ty0[:, None], ty0[:, None] + target.dy, sy0[None, :], sy0[None, :] + source.dy) / source.dy
    expected = fx @ vs @ fy.T
    np.testing.assert_allclose(target.depth * target.cell_area[None, :], expected, rtol=0, atol=1e-12 * vs.sum())
    assert added == pytest.approx(expected.sum(), rel=1e-12)


def test_section_roughness_on_both_rails_and_zero_outside():
    cells = (np.arange(10) + 0.5) * 0.01
    rough = SectionRoughness(5.0, 0.1, cells)
    rough.line = np.sin(cells * 30.0) * 1e-6
    x = np.array([[4.9, 5.005, 5.05], [5.0951, 5.2, 5.03]])
    side = np.array([[1.0, -1.0, 1.0], [-1.0, 1.0, -1.0]])
    out = rough(x, np.zeros_like(x), side)
    np.testing.assert_array_equal(out, np.interp(x - 5.0, cells, rough.line, left=0.0, right=0.0))
    assert out[0, 0] == 0.0 and out[1, 1] == 0.0 and out[0, 2] != 0.0
    np.testing.assert_array_equal(rough.support, [[5.0, 0.1]])


def setup(vehicle: str, **kw) -> VehicleSetup:
    base = dict(vehicle=vehicle, time_step=7e-5, exact_wheelsets=(), rail="left", wheelset=1, tractive_force=0.0,
                track="", elements_per_bay=8, mu=0.3, section_length=0.6, run_in=0.3, run_out=0.05,
                spacing=0.6, element_size=2e-3, cell_width=1e-3)
    base.update(kw)
    return VehicleSetup(**base)


def test_scenario_puts_the_vehicle_before_the_section_and_runs_it_past(tmp_path):
    """Front wheelset run_in before the section at t = 0, rear wheelset run_out past its end
    at the end of the run; the section starts on a sleeper (a multiple of the spacing); a curve
    is the layout's circle; exact wheelsets reach the run's contact."""
    vs = setup(tiny_vehicle(tmp_path), exact_wheelsets=(1, 3))
    scenario, start = scenario_of(vs, 27.0)
    half = 1.3 + 0.5
    assert scenario.run.start + half == pytest.approx(start - 0.3, abs=1e-12)
    assert scenario.run.start + scenario.run.distance - half == pytest.approx(start + 0.6 + 0.05, abs=1e-12)
    assert start / 0.6 == pytest.approx(round(start / 0.6), abs=1e-9)
    assert scenario.contact.exact_wheelsets == (0, 2) and scenario.contact.exact_element_size == 2e-3
    assert scenario.track.flexible.elements_per_bay == 8 and scenario.run.time_step == 7e-5
    curved, _ = scenario_of(setup(tiny_vehicle(tmp_path), radius=300.0, cant=0.15), 24.0)
    element = curved.track.geometry.layout[0]
    assert element.kind == "circle" and element.curvature == pytest.approx(1 / 300.0) and element.cant == 0.15


@pytest.mark.parametrize("edit, expected", [
    (lambda t: t.replace('passage = "vehicle"\n', 'passage = "vehicle"\ncreepage = [0.002, 0.0, 0.0]\n'),
     "[campaign] creepage: is a setting of the wheelset passage"),
    (lambda t: t + "[wheel]\nunsprung_mass = 900.0\n", "wheel: is the wheelset passage's wheel"),
    (lambda t: t.replace('passage = "vehicle"\n', 'passage = "vehicle"\ntangential = "exact"\n'),
     "[vehicle] exact_wheelsets"),
    (lambda t: t.replace('passage = "vehicle"\n', ""), 'needs [campaign] passage = "vehicle"'),
    (lambda t: t + "exact_wheelsets = [5]\n", "[vehicle] exact_wheelsets: must be a list of distinct wheelset numbers 1..4"),
    (lambda t: t + '[curve]\nradius = 300.0\nmodel = "linear"\n', "[curve] model: is a setting of the wheelset passage"),
    (lambda t: t + 'rail = "left"\n[curve]\nradius = 300.0\n', "[vehicle] rail: in a [curve] the followed rail"),
    (lambda t: t + "braking_force = 1.0e6\n", "[vehicle] braking_force"),
])
def test_vehicle_keys_are_checked(tmp_path, capsys, edit, expected):
    """Exit 2 naming the table and key, before the run is built."""
    path = tmp_path / "bad.toml"
    path.write_text(edit(vehicle_case(tmp_path)))
    assert main(["corrugation", str(path), "--json"]) == 2
    assert expected in capsys.readouterr().err


@pytest.mark.slow
def test_every_wheel_of_the_vehicle_wears_the_section(tmp_path):
    """Smooth tangent rail: the section holds L/D of the followed rail's wear over the run (the
    module docstring), so all four wheels of the rail are on the section's map; the run's
    steady state is the passage's static contact (the tiny coach's 54.5 kN per wheel: its
    weight over eight wheels, 44 482 kg · g / 8 within 1 %) and the creepage varies over the
    passage."""
    from railti.model.corrugation.campaign import Campaign

    case = case_of(vehicle_case(tmp_path, source="none"))
    campaign = Campaign(case)
    assert case.axle_mass == pytest.approx(44482.0)
    assert case.static_contact(0).load == pytest.approx(44482.0 * 9.81 / 8, rel=0.01)
    state = campaign.model.state(27.0)
    wear_map = case.new_map()
    result = campaign.model.run(27.0, np.zeros(wear_map.depth.shape[0]), wear_map)
    distance = state.sim.scenario.run.distance
    run_map = campaign.model.last_rail_map
    whole = RailWearMap(case.profile, run_map.u0 - state.start, run_map.u0 - state.start + run_map.depth.shape[0]
                        * run_map.du, case.cell_length, wear_map.y0, wear_map.y0 + wear_map.depth.shape[1]
                        * wear_map.dy, wear_map.dy)
    in_band = collect(run_map, whole, state.start)       # the band's wear over the whole run
    assert result.deposited > 0 and in_band > 0
    assert result.deposited / in_band == pytest.approx(case.setup.section_length / distance, rel=0.02)
    assert np.ptp(result.creepage[:, 0]) > 0.0


@pytest.mark.slow
def test_vehicle_campaign_in_a_curve(tmp_path, capsys):
    """`railti corrugation` with the whole vehicle in R = 300 m, cant 150 mm at 27 m/s (cant
    deficiency 0.15 m · 2.43/0.98 ≈ 0.22 m): the followed wheel is the leading wheelset's on the
    low rail; statics (a cant deficiency moves load to the high rail) put its load below the
    level-track share, the weight over eight wheels; its lateral creepage is the angle of
    attack, η = −ψ within 2 % (the kinematics of tests/test_corrugation_curve.py); the file and
    --json say the passage is the vehicle's."""
    import json

    import h5py

    path = tmp_path / "curve.toml"
    path.write_text(vehicle_case(tmp_path, "[curve]\nradius = 300.0\ncant = 0.15\n"))
    status = main(["corrugation", str(path), "--json", "--out", str(tmp_path / "c.h5")])
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert status == 0 and data["passage"] == "vehicle"
    state = data["curve"]["states"][0]
    assert data["curve"]["rail"] == "low" and data["wheel_load"] == [state["Q"]]
    assert 0 < state["Q"] < 44482.0 * 9.81 / 8
    assert state["creepage"][1] == pytest.approx(-state["yaw"], rel=0.02)
    assert data["passages"] >= 1 and math.isfinite(data["growth_rate"][0][0])
    with h5py.File(tmp_path / "c.h5", "r") as f:
        assert f.attrs["passage"] == "vehicle"
        np.testing.assert_allclose(f["/wheel_load"], [state["Q"]], rtol=1e-12)


def braked_state(tmp_path, force: float, source: str = "none", bending: bool = True, extra: str = "",
                 run_in: float = 0.3):
    from railti.model.corrugation.campaign import Campaign

    text = vehicle_case(tmp_path, f"braking_force = {force!r}\n{extra}", source=source)
    text = text.replace("run_in = 0.3\n", f"run_in = {run_in!r}\n")
    if not bending:
        text = text.replace('passage = "vehicle"\n', 'passage = "vehicle"\nrail_bending_creepage = false\n')
    case = case_of(text)
    campaign = Campaign(case)
    return case, campaign, campaign.model.state(27.0)


class _Longitudinal:
    """Every wheel's longitudinal creep force and normal force [N] and frictional power [W]
    (the contact's, exact wheels' included) per step."""

    def __init__(self):
        self.fx, self.normal, self.power, self.correction = [], [], [], []

    def open(self, sim):
        self.sim = sim

    def add(self, record):
        self.fx.append(record.force[:, 0].copy())
        self.normal.append(record.normal.copy())
        self.power.append(self.sim.contact.last.power.reshape(-1).copy())
        correction = getattr(self.sim.contact, "correction", {}).get((0, 0))
        if correction is not None:             # exact − table force of the leading left wheel
            self.correction.append(correction[0].copy())

    def close(self, completed):
        pass


def test_braked_vehicle_creep_forces_carry_the_brake_force(tmp_path):
    """40 kN of braking on the tiny coach (44 482 kg: 0.9 m/s²): the steady start at the force
    that failed before (the module docstring's expectations), then 400 steps of its run."""
    force = 40000.0
    _case, _campaign, state = braked_state(tmp_path, force)
    trace = _Longitudinal()
    summary = state.sim.run(trace, y0=state.y0, n_steps=400)
    assert summary.error is None
    fx = np.array(trace.fx)
    share = -force / fx.shape[1]
    np.testing.assert_allclose(fx[0], share, rtol=0, atol=25.0)
    assert fx.mean(axis=0).sum() == pytest.approx(-force, rel=0.01)


def run_with_wear(case, state, n_steps=None):
    """The passage's run of ``state`` with a wear recorder as the passage has it: (the left
    rail's worn volume [m³], Fx, N and the frictional power (steps, wheels), the exact − table
    force of the leading left wheel per step (exact contact), the left rail's map)."""
    from railti.io.wear_table import RunWear
    from railti.model.run.observer import Observers
    from railti.model.run.wear import WearRecorder

    vs = case.setup.vehicle
    recorder = WearRecorder(RunWear(case.setup.law, every=1, rail_dx=vs.element_size, rail_dy=vs.cell_width))
    trace = _Longitudinal()
    summary = state.sim.run(Observers([recorder, trace]), y0=state.y0, n_steps=n_steps)
    assert summary.error is None
    return (recorder.worn["rail"][0], np.array(trace.fx), np.array(trace.normal), np.array(trace.power),
            trace.correction, recorder.rails[0])


@pytest.mark.slow
def test_braked_vehicle_passage_share_and_wear(tmp_path):
    """The whole passage of the tiny coach braked by 40 kN on smooth rail: each wheel's mean
    creep force is its share, the rail's wear the energy law's c·Σ P·dt, and more than the
    unbraked passage's (the module docstring). Without the bending creepage: the start's rails
    are static, so its steady part (the moving deflection bowl's, ≈ −e·w''(0)) appears over a
    run's first steps and jolts the bodies longitudinally (measured with it: the leading
    wheelsets' means 1.25 % below their share, the sum 0.6 %)."""
    worn = {}
    for force in (0.0, 40000.0):
        case, _campaign, state = braked_state(tmp_path, force, bending=False)
        worn[force], fx, _normal, power, *_ = run_with_wear(case, state)
        if force:
            share = -force / fx.shape[1]
            np.testing.assert_allclose(fx.mean(axis=0), share, rtol=0.01)
            assert fx.mean(axis=0).sum() == pytest.approx(-force, rel=0.01)
        energy = case.setup.law.coefficient * power[:-1, 0::2].sum() * state.sim.dt     # left wheels
        assert worn[force] == pytest.approx(energy, rel=1e-3)
    assert worn[40000.0] > 2.0 * worn[0.0]


def test_vehicle_passage_has_the_wheelset_passages_bending_creepage(tmp_path):
    """The run's contact with and without the bending creepage at the same state, on a rail
    motion set on the track windows (the module docstring)."""
    from railti.model.corrugation.rail_bending import RailBending
    from railti.model.vehicle.multibody import Vehicle
    from railti.model.corrugation.track_section import VerticalTrack
    from railti.model.run.coupling import RAIL_OF_WHEEL
    from railti.model.track.fe import PSI_V

    case, _campaign, state = braked_state(tmp_path, 0.0)
    sim = state.sim
    assert isinstance(sim.vehicle.rail_bending, RailBending)
    rng = np.random.default_rng(7)
    kin = Vehicle.wheelset_kinematics(sim.vehicle, 0.0, state.y0)          # without the shift
    sim.rails.t0 = 0.0
    expected = np.empty((sim.nw, 2))
    head, speed = sim.scenario.track.params.rail.head_height, kin.speed
    lam = kin.station + kin.position[:, 0]
    for g, model in enumerate(sim.tracks):
        mesh = model.mesh
        model.v[:] = 0.0
        model.a[:] = 0.0
        vertical = VerticalTrack(sim.scenario.track.params, mesh.bays, mesh.epb, 1e-4,
                                 absorbing_length=0.0, absorbing_damping=0.0)
        assert vertical.mesh.nodes == mesh.nodes and vertical.mesh.element_length == mesh.element_length
        for side in (0, 1):                         # wheels left, right
            rail = RAIL_OF_WHEEL[side]
            rates = rng.normal(0.0, 0.05, mesh.nodes)           # rad/s, a few mm/s at the head
            model.v[mesh.rail_dof(rail, np.arange(mesh.nodes), PSI_V)] = rates
            vertical.v[:] = 0.0
            vertical.v[vertical._slope] = rates
            for i in np.flatnonzero(np.asarray(sim.groups) == g):
                expected[i, side] = head / speed * vertical.slope_rate(lam[i] - model.origin)
    sim.rails.sample(0.0, lam)                      # a new sample of the rails (as each step has)
    plain = sim.contact

    def xi():                                       # each wheel's dominant patch
        d = plain.last
        slot = np.argmax(d.patch_normal, axis=-1)[..., None]
        return np.take_along_axis(d.patch_creepage[..., 0], slot, axis=-1)[..., 0].copy()

    plain.evaluate(kin)
    rigid = xi()
    sim.contact.evaluate(sim.vehicle.wheelset_kinematics(0.0, state.y0))
    change = xi() - rigid
    mean, diff = expected.mean(axis=1), 0.5 * (expected[:, 0] - expected[:, 1])
    assert np.all(np.abs(diff) > 1e-6)
    np.testing.assert_allclose(change.mean(axis=1), mean, rtol=0, atol=1e-14)
    np.testing.assert_allclose(0.5 * (change[:, 0] - change[:, 1]), diff, rtol=0.02)


def test_vehicle_passage_exact_wheelset(tmp_path):
    """The quick case of the exact path (the module docstring): 60 steps of the tiny coach with
    NORM + transient TANG on its leading wheelset."""
    from railti.model.run.patches import run_patches

    case, _campaign, state = braked_state(tmp_path, 0.0, extra="exact_wheelsets = [1]\n")
    worn, _fx, normal, power, correction, _map = run_with_wear(case, state, n_steps=60)
    table = normal[:, 0] - np.array(correction)[:, 2]              # the table's N at the same state
    np.testing.assert_allclose(normal[:, 0], table, rtol=0.06)
    energy = case.setup.law.coefficient * power[:-1, 0::2].sum() * state.sim.dt
    assert worn > 0 and worn == pytest.approx(energy, rel=1e-3)
    patches = [p for p in run_patches(state.sim)[state.wheel] if p is not None]
    assert patches and all(p.theory == "NORM + TANG" for p in patches)
    assert sum(p.normal_force for p in patches) == pytest.approx(normal[-1, 0], rel=1e-9)


@pytest.mark.slow
def test_vehicle_campaign_exact_with_rerun_patches(tmp_path, capsys):
    """`railti corrugation` with the exact leading wheelset: one update on the rough section,
    the followed wheel's NORM + TANG patches of the last passage in --rerun at update 1 (as the
    wheelset passage's patch), the growth finite."""
    pytest.importorskip("rerun")
    import json

    from rerun.chunk import RrdReader

    path, rrd = tmp_path / "exact.toml", tmp_path / "e.rrd"
    path.write_text(vehicle_case(tmp_path, "exact_wheelsets = [1]\n"))
    assert main(["corrugation", str(path), "--json", "--rerun", str(rrd)]) == 0
    data = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert data["passage"] == "vehicle" and data["passages"] >= 1
    assert all(math.isfinite(g) for g in data["growth_rate"][0])
    seen = {}
    for chunk in RrdReader(str(rrd)).stream():
        batch = chunk.to_record_batch()
        if "update" in batch.schema.names:
            seen.setdefault(str(chunk.entity_path), set()).update(batch.column("update").to_pylist())
    for entity in ("/patch/pressure_MPa/p1", "/patch/slip_velocity_m_s/p1", "/rail/roughness"):
        assert 1 in seen.get(entity, set()), entity


def test_vehicle_passage_map_holds_every_patch(tmp_path):
    """100 steps of the tiny coach from the section's start (run_in = 0) on smooth rail: the
    wear of every patch of the followed rail lands on the campaign's map (module docstring)."""
    case, _campaign, state = braked_state(tmp_path, 0.0, run_in=0.0)
    assert len(state.extents) == 2                      # tread and gauge-corner patch
    worn, *_, run_map = run_with_wear(case, state, n_steps=100)
    whole = RailWearMap(case.profile, 0.0, case.setup.section_length, case.cell_length, run_map.y0,
                        run_map.y0 + run_map.depth.shape[1] * run_map.dy, run_map.dy)
    on_section = collect(run_map, whole, state.start)
    wear_map = case.new_map()
    landed = collect(run_map, wear_map, state.start)
    assert 0.0 < on_section < worn          # the leading wheelset's (the others are before the section)
    assert landed == pytest.approx(on_section, rel=1e-9)
    y = state.y_rail
    old = RailWearMap(case.profile, 0.0, case.setup.section_length, case.cell_length, y - 8e-3, y + 8e-3,
                      case.cell_width)
    assert collect(run_map, old, state.start) < 0.5 * on_section
