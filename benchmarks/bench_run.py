"""`railti run`: wall time per simulated second of the coupled vehicle–track–contact simulation.

The default scenario (Manchester coach at 30 m/s, ERRI-low irregularities, 60 mm / 20 µm
corrugation, flexible track in two 12 m windows, time step 1e-4 s), timed over a stretch of
its run after a warm-up of 50 steps (Taichi JIT compilation and the contact tables are not
timed; the set-up — tables, static equilibrium, step-size checks — is reported apart).
Reported per configuration: wall time per step, wall time per simulated second (wall time / simulated
time) and the split of wall time per step by stage [µs] (geometry, normal, tangential, vehicle,
track, output), with the machine's load average (the timings scale with it on a shared machine).

Configurations: Hertz + FASTSIM (the default: its RK4 stages fused, railti.model.run.fused_stage),
the same with its RK4 stages by the general path (Simulation.fused_stages = False: Vehicle.rhs
with TabulatedContact.evaluate, the same numbers), the same with the table contact's path before
its one-launch kernels as well (TabulatedContact.fused = False: the Python FASTSIM batch and
separate launches, the same numbers; the three alternated three times in this process, the
fastest by CPU time kept; ``--stages-only`` stops after them and one RK4 stage and one end
of step timed alone, fused and general alternated, best of 7 × 1000 calls), the stage
"stages" the wall time of the fused RK4 stages and ends of steps (kinematics, rails, contact,
right-hand side), Hertz + Kalker linear (no FASTSIM launch), Hertz + FASTSIM on rigid track (no FE
windows). Each row gives the wall and the CPU time per step (the CPU time is what a loaded
machine inflates least). Baseline, in the same process: the contact
of railti.model.wheel_rail.forces.solve_wheelset (the compiled contact search, tested against
CONTACT) for the same eight wheels at the same positions, per contact evaluation; the simulation makes four evaluations per step (three RK4 stages and the end of
the step, whose forces load the rails and serve as the next first stage), which gives the
wall time per simulated second that a run calling it would have for the contact alone.

Exact contact: NORM + transient TANG on wheelset 1 (railti.model.wheel_rail.exact_wheelsets, 0.5 mm
elements, one TANG step per time step), the others Hertz + FASTSIM, flexible track; its own
split (search + gap grids, NORM, TANG) is reported apart. Its element size is checked on one
pose (wheelset 1 at the static equilibrium of the default scenario, steady TANG): N, Fx, Fy
and the time of one exact evaluation of both wheels at 0.2, 0.5 and 1 mm.
Targets (issue 5): wall time per simulated second <= 20 with Hertz + FASTSIM, <= 300 with exact contact on
one wheelset, on 2 cores.

Side by side with another tree (``--against DIR``, e.g. /work/main): the default
configuration's step, µs per step by stage (CPU time of the whole loop and wall time per
stage), measured in child processes that import railti from DIR and from this tree in turn,
alternated ``--rounds`` times (default 3; each child warms up, then times ``--steps`` steps,
default 1000, twice and keeps the faster by CPU time), so both see the same machine load;
the table gives each tree's median by CPU time and the ratio. The two trees cannot share one
process (one railti package per interpreter, one Taichi runtime).

Usage: python benchmarks/bench_run.py [--quick] [--exact-only] [--stages-only]
       python benchmarks/bench_run.py --against DIR [--steps N] [--rounds R] [--coupling staggered]
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import print_table, write_json  # noqa: E402

from railti.io.scenario_file import load_scenario  # noqa: E402
from railti.model.run.simulation import Simulation  # noqa: E402

WARM_UP = 50


EXACT = "norm+tang transient on wheelset 1, others hertz+fastsim, flexible track"


def scenario(tangential: str = "fastsim", flexible: bool = True, exact: tuple[int, ...] = (),
             element_size: float = 5e-4):
    sc = load_scenario()
    contact = replace(sc.contact, tangential=tangential, exact_wheelsets=exact, exact_element_size=element_size)
    track = replace(sc.track, flexible=replace(sc.track.flexible, enabled=flexible))
    return replace(sc, contact=contact, track=track)


def prepared(sc, fused: bool = True, stages: bool = True):
    """(Simulation, y0, set-up wall time [s]) of scenario ``sc``, warmed up (JIT and caches);
    ``fused`` False: the table contact's path before its one-launch kernels (the Python FASTSIM
    batch and separate launches: the same numbers, TabulatedContact.fused); ``stages`` False:
    the RK4 stages by the general path (Vehicle.rhs with TabulatedContact.evaluate, the same
    numbers: Simulation.fused_stages, railti.model.run.fused_stage)."""
    t0 = time.perf_counter()
    sim = Simulation(sc)
    sim.contact.fused = fused
    sim.fused_stages = stages
    y0 = sim.initial_state()
    sim.check_step(y0)
    setup = time.perf_counter() - t0
    warm = sim.run(y0=y0, n_steps=WARM_UP)
    assert warm.error is None, warm.error
    return sim, y0, setup


def bench_config(name: str, sc, steps: int, rounds: int = 1, fused: bool = True, ready=None) -> dict:
    """One configuration: the fastest (CPU time) of ``rounds`` runs of ``steps`` steps."""
    sim, y0, setup = prepared(sc, fused) if ready is None else ready
    best = None
    for _ in range(rounds):
        c0 = time.process_time()
        summary = sim.run(y0=y0, n_steps=steps)
        cpu = time.process_time() - c0
        assert summary.error is None, summary.error
        if best is None or cpu < best[0]:
            best = (cpu, summary)
    cpu, summary = best
    per_step = summary.wall_time / steps
    exact = getattr(sim.contact, "exact_times", None)
    extra = {} if exact is None else {"exact_stages_s": {"search+gap": exact.geometry, "NORM": exact.normal,
                                                         "TANG": exact.tangential}}
    return {**extra, "config": name, "steps": steps, "time_step_s": sim.dt, "simulated_s": summary.simulated_time,
            "wall_s": summary.wall_time, "us_per_step": per_step * 1e6, "cpu_us_per_step": cpu / steps * 1e6,
            "wall_per_simulated_second": summary.wall_per_simulated_second, "setup_s": setup,
            "stages_s": summary.stages, "contact_evaluations": sim.contact.times.calls,
            "default_scenario_estimate_s": per_step * load_scenario().n_steps + setup}


def bench_baseline(evaluations_per_step: float) -> dict:
    """solve_wheelset for the 8 wheels of the coach at its static equilibrium."""
    from railti.model.wheel_rail.search import Motion, Pose
    from railti.model.wheel_rail.forces import ContactSettings, solve_wheelset

    sim = Simulation(scenario(flexible=False))
    y = sim.initial_state()
    veh = sim.vehicle
    kin = veh.wheelset_kinematics(0.0, y)
    settings = ContactSettings(normal="hertz", tangential="fastsim")

    def evaluate():
        for i in range(sim.nw):
            pose = Pose(float(kin.position[i, 1]), float(kin.position[i, 2]), float(kin.angles[i, 0]),
                        float(kin.angles[i, 2]))
            solve_wheelset(sim.wheel_track, sim.material, pose, Motion(speed=veh.speed), settings)

    evaluate()
    t0 = time.perf_counter()
    repeats = 3
    for _ in range(repeats):
        evaluate()
    per_eval = (time.perf_counter() - t0) / repeats

    def table():
        sim.contact.evaluate(kin)

    table()
    t0 = time.perf_counter()
    for _ in range(200):
        table()
    per_table = (time.perf_counter() - t0) / 200
    return {"config": "baseline: solve_wheelset contact search, 8 wheels", "per_evaluation_s": per_eval,
            "table_per_evaluation_s": per_table, "speed_up": per_eval / per_table,
            "evaluations_per_step": evaluations_per_step,
            "contact_only_wall_per_simulated_second": per_eval * evaluations_per_step / sim.dt,
            "table_contact_only_wall_per_simulated_second": per_table * evaluations_per_step / sim.dt}


def bench_element_sizes(sizes=(2e-4, 5e-4, 1e-3)) -> list[dict]:
    """Exact contact of wheelset 1 (both wheels, steady TANG) at the default scenario's static
    equilibrium for each element size: N, Fx, Fy per wheel and the wall time of one evaluation."""
    from railti.model.wheel_rail.exact_wheelsets import ExactSettings, solve_exact_wheels

    sim = Simulation(scenario(exact=(0,)))
    y = sim.initial_state()
    kin = sim.vehicle.wheelset_kinematics(0.0, y)
    sim.rails.sample(0.0, sim.rails.lam(kin))
    rails = sim.rails(0.0, kin)
    out = []
    for d in sizes:
        settings = ExactSettings(wheelsets=(0,), element_size=d, mu=sim.scenario.contact.mu)

        def solve():
            jobs = [sim.contact._job(kin, rails, 0, c) for c in (0, 1)]
            for job in jobs:
                job.previous = []
            return solve_exact_wheels(sim.wheel_track, sim.material, jobs, settings, mode="steady")

        solve()
        t0 = time.perf_counter()
        wheels = solve()
        wall = time.perf_counter() - t0
        rows = [(sum(p.normal_force for p in w), sum(p.tangential.fx for p in w if p.tangential),
                 sum(p.tangential.fy for p in w if p.tangential)) for w in wheels]
        out.append({"element_size_m": d, "wall_s": wall, "left_N_Fx_Fy": rows[0], "right_N_Fx_Fy": rows[1],
                    "grid_left": list(wheels[0][0].grid.shape)})
    return out


STAGES = ("geometry", "normal", "tangential", "stages", "vehicle", "track", "output")


def bench_stage_calls(ready, calls: int = 1000, rounds: int = 7) -> list[list]:
    """One RK4 stage f(t, y) and one end of step (kinematics + contact) of the default
    scenario after 20 steps, by the fused launches and by the general path, alternated in this
    process: the best of ``rounds`` × ``calls`` calls, CPU µs per call (the best of many short
    batches is what a loaded machine inflates least), with the numbers checked equal first."""
    from railti.model.run.fused_stage import fused_rhs

    sim, y0, _ = ready
    rows = []
    sim.run(lambda r: rows.append(r.y.copy()), y0=y0, n_steps=20)
    y, t = rows[-1], 20.5 * sim.dt
    f = fused_rhs(sim)
    veh, contact = sim.vehicle, sim.contact
    pairs = {"RK4 stage f(t, y)": (lambda: f.general(t, y), lambda: f(t, y)),
             "end of step (kinematics + contact)": (lambda: contact.evaluate(veh.wheelset_kinematics(t, y)).force,
                                                    lambda: f.end_of_step(t, y)[1].force)}
    for name, (general, fused) in pairs.items():
        assert np.array_equal(general(), fused()), name
    best = {(name, k): np.inf for name in pairs for k in (0, 1)}
    for _ in range(rounds):
        for name, fns in pairs.items():
            for k, fn in enumerate(fns):
                c0 = time.process_time()
                for _ in range(calls):
                    fn()
                best[name, k] = min(best[name, k], (time.process_time() - c0) / calls * 1e6)
    assert f.fallbacks == 0
    return [[name, best[name, 0], best[name, 1], best[name, 1] / best[name, 0]] for name in pairs]


def _option(name: str, default: str) -> str:
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def step_child(steps: int, coupling: str) -> dict:
    """The default configuration (``[track.flexible] coupling`` as given) in this process:
    the faster by CPU time of two runs of ``steps`` steps after the warm-up; CPU and wall
    µs per step and the stages' wall µs per step."""
    sc = scenario()
    sc = replace(sc, track=replace(sc.track, flexible=replace(sc.track.flexible, coupling=coupling)))
    ready = prepared(sc)
    row = bench_config("default", sc, steps, rounds=2, ready=ready)
    return {"cpu_us_per_step": row["cpu_us_per_step"], "us_per_step": row["us_per_step"],
            "stages_us": {k: row["stages_s"].get(k, 0.0) / steps * 1e6 for k in STAGES}}


def against(other: str) -> None:
    """This tree against ``other``'s railti, alternated in child processes (module docstring)."""
    import json
    import os
    import subprocess

    here = str(__import__("pathlib").Path(__file__).resolve().parents[1])
    steps, rounds = int(_option("--steps", "1000")), int(_option("--rounds", "3"))
    coupling = _option("--coupling", "implicit")
    trees = {"baseline": other, "this tree": here}
    runs = {name: [] for name in trees}
    loads = []
    for r in range(rounds):
        for name in (("baseline", "this tree") if r % 2 == 0 else ("this tree", "baseline")):
            env = {**os.environ, "PYTHONPATH": trees[name], "TI_SKIP_VERSION_CHECK": "ON"}
            out = subprocess.run([sys.executable, __file__, "--child", str(steps), coupling], env=env,
                                 capture_output=True, text=True, check=True).stdout
            runs[name].append(json.loads(out.strip().splitlines()[-1]))
            loads.append(os.getloadavg()[0])
    rows, medians = [], {}
    for name, rs in runs.items():
        med = medians[name] = sorted(rs, key=lambda x: x["cpu_us_per_step"])[len(rs) // 2]
        rows.append([f"{name} ({trees[name]})", med["cpu_us_per_step"], med["us_per_step"],
                     *(med["stages_us"][k] for k in STAGES)])
    ratio = medians["this tree"]["cpu_us_per_step"] / medians["baseline"]["cpu_us_per_step"]
    print(f"default scenario, coupling = {coupling!r}, {steps} steps per run, median of {rounds} alternated runs")
    print_table(["tree", "CPU µs/step", "wall µs/step", *(f"{k} µs" for k in STAGES)], rows)
    print(f"CPU ratio this tree / baseline: {ratio:.3f}; load average (1 min) during the runs: "
          f"{min(loads):.2f} … {max(loads):.2f}")
    path = write_json("bench_run_against", {"steps": steps, "rounds": rounds, "coupling": coupling, "trees": trees,
                                            "runs": runs, "cpu_ratio": ratio, "load_average_1min": loads,
                                            "cpu_us_per_step_all": {n: [x["cpu_us_per_step"] for x in rs]
                                                                    for n, rs in runs.items()},
                                            "median": medians})
    print(f"wrote {path}")


def main() -> None:
    if "--child" in sys.argv:
        import json

        i = sys.argv.index("--child")
        print(json.dumps(step_child(int(sys.argv[i + 1]), sys.argv[i + 2])))
        return
    if "--against" in sys.argv:
        against(_option("--against", ""))
        return
    quick = "--quick" in sys.argv
    exact_only = "--exact-only" in sys.argv
    steps = 500 if quick else 3000
    exact_steps = 100 if quick else 500
    if exact_only:
        rows = [bench_config("hertz+fastsim, flexible track (default)", scenario(), exact_steps)]
    else:
        # the default, its RK4 stages by the general path and its table contact before the
        # one-launch kernels, alternated in this process (the fastest of 3 by CPU time each)
        paths = {"hertz+fastsim, flexible track (default: fused RK4 stages)": (True, True),
                 "the same, RK4 stages by the general path (Simulation.fused_stages = False)": (True, False),
                 "the same, table contact without its one-launch kernels (before session 8)": (False, False)}
        ready = {name: prepared(scenario(), *flags) for name, flags in paths.items()}
        runs = {name: [] for name in paths}
        for r in range(3):
            for name in (list(paths) if r % 2 == 0 else list(paths)[::-1]):
                runs[name].append(bench_config(name, scenario(), steps, ready=ready[name]))
        rows = [min(rs, key=lambda row: row["cpu_us_per_step"]) for rs in runs.values()]
        fused, general = rows[0]["cpu_us_per_step"], rows[1]["cpu_us_per_step"]
        stage_part = [sum(r["stages_s"].get(k, 0.0) for k in ("geometry", "normal", "tangential", "stages", "vehicle"))
                      / r["steps"] * 1e6 for r in rows[:2]]
        print(f"CPU per step, fused RK4 stages / general path: {fused:.0f} / {general:.0f} µs = {fused / general:.3f}; "
              f"wall of the RK4 part (geometry + tangential + stages + vehicle): {stage_part[0]:.0f} / "
              f"{stage_part[1]:.0f} µs = {stage_part[0] / stage_part[1]:.3f}")
        if "--stages-only" in sys.argv:
            print_table(["configuration", "steps", "µs/step", "CPU µs/step", *(f"{k} µs" for k in STAGES)],
                        [[r["config"], r["steps"], r["us_per_step"], r["cpu_us_per_step"],
                          *(r["stages_s"].get(k, 0.0) / r["steps"] * 1e6 for k in STAGES)] for r in rows])
            calls = bench_stage_calls(ready[list(paths)[0]])
            print()
            print_table(["one call, the default scenario", "general path CPU µs", "fused CPU µs", "ratio"], calls)
            load = __import__("os").getloadavg()
            print(f"load average (1, 5, 15 min): {', '.join(f'{v:.2f}' for v in load)}")
            print(f"wrote {write_json('bench_run_stages', {'configs': rows, 'calls': calls, 'load_average': list(np.round(load, 2))})}")
            return
        if quick:
            rows.append(bench_config("hertz+linear, flexible track", scenario("linear"), steps))
        else:
            rows += [bench_config("hertz+linear, flexible track", scenario("linear"), steps),
                     bench_config("hertz+fastsim, rigid track", scenario(flexible=False), steps)]
    rows.append(bench_config(EXACT, scenario(exact=(0,)), exact_steps))
    per_step = (rows[0]["contact_evaluations"] - 1) / rows[0]["steps"]      # 4: three RK4 stages + the end
    base = bench_baseline(per_step)
    sizes = bench_element_sizes()
    print_table(["configuration", "steps", "µs/step", "CPU µs/step", "wall time per simulated second",
                 *(f"{k} µs" for k in STAGES), "set-up s"],
                [[r["config"], r["steps"], r["us_per_step"], r["cpu_us_per_step"], r["wall_per_simulated_second"],
                  *(r["stages_s"].get(k, 0.0) / r["steps"] * 1e6 for k in STAGES), r["setup_s"]] for r in rows])
    print(f"load average (1, 5, 15 min): {', '.join(f'{v:.2f}' for v in __import__('os').getloadavg())}")
    print()
    print_table(["contact evaluation of 8 wheels", "ms", "wall time per simulated second (contact only)"],
                [["solve_wheelset (baseline)", base["per_evaluation_s"] * 1e3, base["contact_only_wall_per_simulated_second"]],
                 ["contact table (railti run)", base["table_per_evaluation_s"] * 1e3,
                  base["table_contact_only_wall_per_simulated_second"]]])
    ex = rows[-1]
    split = ", ".join(f"{k} {v / ex['steps'] * 1e3:.1f} ms" for k, v in ex["exact_stages_s"].items())
    print(f"\n{EXACT}: exact contact per step {split} (wall time per simulated second {ex['wall_per_simulated_second']:.0f}, "
          "target <= 300)")
    ref = sizes[0]
    print()
    print_table(["element size mm", "grid (left)", "N left kN", "dN vs 0.2 mm", "Fx left N", "Fy left N",
                 "N right kN", "Fx right N", "Fy right N", "ms per evaluation"],
                [[r["element_size_m"] * 1e3, "x".join(map(str, r["grid_left"])), r["left_N_Fx_Fy"][0] / 1e3,
                  f"{r['left_N_Fx_Fy'][0] / ref['left_N_Fx_Fy'][0] - 1:+.2%}", r["left_N_Fx_Fy"][1],
                  r["left_N_Fx_Fy"][2], r["right_N_Fx_Fy"][0] / 1e3, r["right_N_Fx_Fy"][1], r["right_N_Fx_Fy"][2],
                  r["wall_s"] * 1e3] for r in sizes])
    print(f"\ndefault scenario (100 m), estimated: {rows[0]['default_scenario_estimate_s']:.0f} s "
          f"(target: < 180 s; wall time per simulated second target <= 20)")
    path = write_json("bench_run", {"configs": rows, "baseline": base, "element_sizes": sizes, "quick": quick,
                                    "exact_only": exact_only,
                                    "load_average": list(np.round(__import__("os").getloadavg(), 2))})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
