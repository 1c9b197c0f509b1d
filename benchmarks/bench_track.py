"""Flexible track: time step of the moving window and receptance, banded vs SuperLU baseline.

Window: 2 rails × 30 m (50 sleeper bays of 0.6 m), 4 and 6 elements per bay, default UIC60
ballasted track with absorbing end layers; two wheelsets 2.5 m apart (four 80 kN wheel loads)
running at 30 m/s, the window following them. Time step 1e-5 s: Newmark's period error
(ω dt)²/12 is 0.8 % at 5 kHz. Reported: wall time per step (loads, solve, state update and
window advance), a 1 s simulated run, and the receptance of the built-in case over 1000
frequencies (symmetric load solved as one rail on half sleepers, and as the full two-rail
model). The baseline is scipy's general sparse LU (SuperLU) in the same process.
Target (issue #4): ≤ 200 µs per step on 2 cores.

Run-sized track stage (issue #5, one step of `railti run`'s default scenario): two 12 m windows
(one per bogie, centres ±9.5 m), each with four wheel loads (two wheelsets 2.56 m apart, both
rails, with moments), Newmark step + window advance + the rail-top state (displacement,
velocity, acceleration) at the eight wheels, time step 1e-4 s. Batched sampling
(TrackModel.rail_top_states, one call per window) beside point-by-point sampling with
TrackMesh.point (as the run did before) in the same process.

The run's own track part (issue 15 item 3): the default scenario of `railti run`
(benchmarks/bench_run.py's, warmed up), its track lines of the step timed as the run calls
them, the reference path (Simulation.rail_point_loads + TrackModel.step per window, the
interface's check, the windows' advance, RailState.sample) against the fused one
(railti.model.run.track_step: one launch for the loads, both Newmark steps, the sampling and
the interface's gain bound, then the same check given that bound, and the advance) on the same state, alternated in this process: the best of
7 rounds of 1000 calls, CPU µs per step; and the compiled launch alone. Then whole runs of
the scenario (Simulation.fused_track False / True alternated, 3 rounds of 500 steps, the
fastest by CPU time): CPU µs per step and the run's "track" stage (which also holds the
contact detail that the table check of the step builds, ContactDetail: ≈ 40–70 µs).

Usage: python benchmarks/bench_track.py [--quick] [--run-step-only]
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import replace
from importlib import resources

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import print_table, write_json  # noqa: E402

from railti.io.toml_table import Table, parse_toml  # noqa: E402
from railti.io.track_file import receptance_case_from_table  # noqa: E402
from railti.model.track.receptance import compute_receptance  # noqa: E402
from railti.model.track.dynamics import TrackModel  # noqa: E402
from railti.model.track.params import RailParams  # noqa: E402

DT = 1.0e-5
SPEED = 30.0
WHEEL_LOAD = -8.0e4
AXLES = (0.0, 2.5)


def loads(lam: float):
    return [(rail, lam - x, [0.0, 0.0, WHEEL_LOAD]) for x in AXLES for rail in (0, 1)]


def run(model: TrackModel, steps: int, start: float = 0.0) -> float:
    """Run ``steps`` steps from λ = start; returns wall seconds (the first step, which
    factorises the matrix, is excluded by the caller's warm-up)."""
    t0 = time.perf_counter()
    lam = start
    for _ in range(steps):
        lam += SPEED * DT
        model.advance_to(lam - 1.25)
        model.step(DT, loads(lam))
    return time.perf_counter() - t0


def bench_steps(quick: bool) -> list[dict]:
    """µs per step over chunks of 1000 steps: mean, and median / minimum over the chunks (the
    machine is shared; the median and minimum are robust to other processes)."""
    rows = []
    chunks = 2 if quick else 10
    for epb in (4, 6):
        for solver in ("banded", "superlu"):
            model = TrackModel(window=30.0, elements_per_bay=epb, centre=0.0, solver=solver)
            model.step(DT, loads(0.0))                        # factorisation: not timed
            walls = [run(model, 1000, start=k * 1000 * SPEED * DT) / 1000 * 1e6 for k in range(chunks)]
            rows.append({"elements_per_bay": epb, "solver": solver, "dofs": model.mesh.size,
                         "band": getattr(model._lu, "kd", None), "steps": 1000 * chunks,
                         "us_per_step_mean": float(np.mean(walls)),
                         "us_per_step_median": float(np.median(walls)),
                         "us_per_step_min": float(np.min(walls))})
    return rows


RUN_DT = 1.0e-4
RUN_CENTRES = (-9.5, 9.5)
RUN_AXLES = (-1.28, 1.28)
HEAD_HEIGHT = RailParams().head_height   # m, UIC60


def _run_loads(centre: float):
    return [(rail, centre + x, np.array([1.0e3, 2.0e3, WHEEL_LOAD]), 50.0) for x in RUN_AXLES for rail in (1, 0)]


def _pointwise_top(model: TrackModel, rail: int, lam: float) -> np.ndarray:
    d, w = model.mesh.point(rail, lam - model.origin)
    out = np.empty((3, 2))
    for k, x in enumerate((model.u, model.v, model.a)):
        out[k] = (w[2] @ x[d[2]], w[1] @ x[d[1]] - HEAD_HEIGHT * (w[3] @ x[d[3]]))
    return out


def bench_run_stage(quick: bool) -> dict:
    """µs per step of the run's track stage, batched vs point-by-point rail sampling."""
    models = [TrackModel(window=12.0, centre=c) for c in RUN_CENTRES]
    for m, c in zip(models, RUN_CENTRES):
        m.step(RUN_DT, _run_loads(c))                     # factorisation: not timed
    lam = np.array([c + x for c in RUN_CENTRES for x in RUN_AXLES])
    rails, lams = np.tile([1, 0], 2), np.repeat(lam[:2], 2)

    def step():
        for m, c in zip(models, RUN_CENTRES):
            m.step(RUN_DT, _run_loads(c))
            m.advance_to(c)

    def batched():
        step()
        return [m.rail_top_states(rails, lams + (c - RUN_CENTRES[0]), head_height=HEAD_HEIGHT)
                for m, c in zip(models, RUN_CENTRES)]

    def pointwise():
        step()
        return [[_pointwise_top(m, r, float(x) + c - RUN_CENTRES[0]) for r, x in zip(rails, lams)]
                for m, c in zip(models, RUN_CENTRES)]

    def per_step(fn, n):
        fn()
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        return (time.perf_counter() - t0) / n * 1e6

    n = 500 if quick else 3000
    walls = {"batched": [], "pointwise": [], "step_only": []}
    for _ in range(3):                                     # interleaved: load changes hit both
        walls["batched"].append(per_step(batched, n))
        walls["pointwise"].append(per_step(pointwise, n))
        walls["step_only"].append(per_step(step, n))
    return {"windows": len(models), "dofs_per_window": models[0].mesh.size, "wheels": 2 * len(RUN_AXLES) * len(models),
            "time_step_s": RUN_DT, "steps_per_sample": n,
            **{f"{k}_us_per_step_min": float(np.min(v)) for k, v in walls.items()},
            **{f"{k}_us_per_step_median": float(np.median(v)) for k, v in walls.items()}}


def bench_run_track(quick: bool) -> dict:
    """The track lines of `railti run`'s step, reference vs fused (module docstring)."""
    from bench_run import prepared, scenario

    sim, y0, _ = prepared(scenario())
    veh, rails, dt = sim.vehicle, sim.rails, sim.dt
    run = sim.run(y0=y0, n_steps=20)                  # the rails deflected; sim.interface set
    assert run.error is None, run.error
    interface = sim.interface
    t = rails.t0
    kin = veh.wheelset_kinematics(t, y0)
    forces = sim.contact.evaluate(kin)
    fused = sim.fused_track_step()
    assert fused is not None

    def reference():
        for model, loads in zip(sim.tracks, sim.rail_point_loads(kin, forces)):
            model.step(dt, loads)
        interface.after_track_step(20, t, kin, forces)
        for model, centre in zip(sim.tracks, sim._group_centres(t)):
            model.advance_to(centre)
        rails.sample(t, rails.lam(kin))

    def fused_step():
        assert fused.step(kin, forces)
        corrected = interface.after_track_step(20, t, kin, forces, fused.bound)
        moved = False
        for model, centre in zip(sim.tracks, sim._group_centres(t)):
            moved = bool(model.advance_to(centre)) or moved
        assert corrected is None and not moved
        fused.publish(t)

    launch = fused._kernel
    calls, rounds = (300, 3) if quick else (1000, 7)
    best = {"reference": np.inf, "fused": np.inf, "launch only": np.inf}
    saved = [m.state.copy() for m in sim.tracks]
    for _ in range(rounds):
        for name, fn in (("reference", reference), ("fused", fused_step), ("launch only", launch)):
            fn()
            c0 = time.process_time()
            for _ in range(calls):
                fn()
            best[name] = min(best[name], (time.process_time() - c0) / calls * 1e6)
            for m, x in zip(sim.tracks, saved):
                m.state = x
    steps, runs = (200, 2) if quick else (500, 3)
    whole = {False: None, True: None}
    for _ in range(runs):
        for flag in (False, True):
            sim.fused_track = flag
            c0 = time.process_time()
            summary = sim.run(y0=y0, n_steps=steps)
            cpu = (time.process_time() - c0) / steps * 1e6
            assert summary.error is None, summary.error
            if whole[flag] is None or cpu < whole[flag]["cpu_us_per_step"]:
                whole[flag] = {"cpu_us_per_step": cpu, "track_stage_us_per_step": summary.stages["track"] / steps * 1e6}
    sim.fused_track = True
    return {"calls": calls, "rounds": rounds, "cpu_us_per_step": best, "ratio": best["reference"] / best["fused"],
            "run_steps": steps, "run": {"reference": whole[False], "fused": whole[True]},
            "windows": len(sim.tracks), "dofs_per_window": sim.tracks[0].mesh.size,
            "half_bandwidth": sim.tracks[0]._lu.kd}


def bench_one_second(quick: bool) -> dict:
    model = TrackModel(window=30.0, elements_per_bay=4)
    model.step(DT, loads(0.0))
    steps = round((0.1 if quick else 1.0) / DT)
    wall = run(model, steps)
    return {"simulated_s": steps * DT, "steps": steps, "wall_s": wall, "dofs": model.mesh.size,
            "travelled_m": steps * DT * SPEED}


def bench_receptance(quick: bool) -> list[dict]:
    text = resources.files("railti.data").joinpath("receptance_default.toml").read_text("utf-8")
    case = receptance_case_from_table(Table(parse_toml(text), "", "default"))
    rows = []
    for solver, symmetry in (("banded", True), ("banded", False), ("superlu", False)):
        n = 1000 if solver == "banded" and symmetry and not quick else 100
        sub = replace(case, frequencies=case.frequencies[:: len(case.frequencies) // n][:n])
        compute_receptance(replace(case, frequencies=case.frequencies[:2]), solver=solver, symmetry=symmetry)
        t0 = time.perf_counter()
        result = compute_receptance(sub, solver=solver, symmetry=symmetry)
        wall = time.perf_counter() - t0
        rows.append({"solver": solver, "model": "one rail, half sleepers" if symmetry else "two rails",
                     "frequencies": n, "dofs": result.dofs, "wall_s": wall,
                     "ms_per_frequency": wall / n * 1e3, "wall_1000_s": wall / n * 1000})
    return rows


def print_run_track(r: dict) -> None:
    b, run = r["cpu_us_per_step"], r["run"]
    print(f"`railti run` default scenario, track part of the step ({r['windows']} windows x {r['dofs_per_window']} DOFs, "
          f"kd = {r['half_bandwidth']}): CPU µs per step, best of {r['rounds']} x {r['calls']} calls")
    print_table(["path", "track lines µs", "run CPU µs/step", "run track stage µs/step"],
                [["reference", b["reference"], run["reference"]["cpu_us_per_step"], run["reference"]["track_stage_us_per_step"]],
                 ["fused", b["fused"], run["fused"]["cpu_us_per_step"], run["fused"]["track_stage_us_per_step"]],
                 ["fused launch only", b["launch only"], "-", "-"]])
    print(f"reference / fused (track lines): {r['ratio']:.2f}")


def main() -> None:
    quick = "--quick" in sys.argv
    if "--run-step-only" in sys.argv:
        r = bench_run_track(quick)
        print_run_track(r)
        load = os.getloadavg()
        path = write_json("bench_track_run_step", {**r, "quick": quick, "load_average_1_5_15min_at_end": load})
        print(f"\nload average (1, 5, 15 min) at the end: {load}; written {path}")
        return
    run_track = bench_run_track(quick)
    print_run_track(run_track)
    print()
    steps = bench_steps(quick)
    print(f"Time step, window 2 rails x 30 m, dt = {DT:g} s, 4 moving wheel loads at {SPEED} m/s")
    print_table(["el/bay", "solver", "DOFs", "band", "steps", "µs/step mean", "median", "min"],
                [[r["elements_per_bay"], r["solver"], r["dofs"], r["band"] or "-", r["steps"],
                  r["us_per_step_mean"], r["us_per_step_median"], r["us_per_step_min"]] for r in steps])
    stage = bench_run_stage(quick)
    print(f"\nRun-sized track stage: {stage['windows']} windows x {stage['dofs_per_window']} DOFs, "
          f"{stage['wheels']} wheels, dt = {RUN_DT:g} s (µs per step, min / median of 3)")
    print_table(["step + advance", "+ batched sampling", "+ pointwise sampling"],
                [[f"{stage['step_only_us_per_step_min']:.1f} / {stage['step_only_us_per_step_median']:.1f}",
                  f"{stage['batched_us_per_step_min']:.1f} / {stage['batched_us_per_step_median']:.1f}",
                  f"{stage['pointwise_us_per_step_min']:.1f} / {stage['pointwise_us_per_step_median']:.1f}"]])
    one = bench_one_second(quick)
    print(f"\n{one['simulated_s']:g} s simulated ({one['steps']} steps, {one['dofs']} DOFs): "
          f"{one['wall_s']:.2f} s wall")
    rec = bench_receptance(quick)
    print("\nReceptance, built-in case (120 bays, 8 el/bay)")
    print_table(["solver", "model", "freqs", "DOFs", "wall s", "ms/freq", "1000 freqs s"],
                [[r["solver"], r["model"], r["frequencies"], r["dofs"], r["wall_s"],
                  r["ms_per_frequency"], r["wall_1000_s"]] for r in rec])
    path = write_json("bench_track", {"dt_s": DT, "speed_m_s": SPEED, "wheel_load_N": WHEEL_LOAD,
                                      "window_m": 30.0, "quick": quick, "time_step": steps,
                                      "one_second_run": one, "receptance": rec, "run_stage": stage,
                                      "run_track_part": run_track,
                                      "target_us_per_step": 200.0,
                                      "load_average_1_5_15min_at_end": os.getloadavg()})
    print(f"\nload average (1, 5, 15 min) at the end: {os.getloadavg()}; written {path}")


if __name__ == "__main__":
    main()
