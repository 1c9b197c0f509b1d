"""Benchmark of per-element wear (railti.model.wear) against the contact solve it follows, and
of the run's wear recorder against the run.

All comparisons are side by side in one process; the machine is shared (8 helpers on 2
cores, load 6–16), so every variant is timed interleaved with its baseline, in CPU time as
well as wall time, and the load average is written with the results.

* TANG: steady rolling on a 64² Hertzian grid (steel, Fn = 100 kN, A = B = 1 /m, ξ = 1e-3,
  μ = 0.3, as benchmarks/bench_norm_tang.py), the solve alone against the wear of each law
  (fields from the TANG solution + the law), and the deposit of that wear on a rail and a
  wheel wear map.
* FASTSIM: a run-sized batch of 16 patches of 20² (Hertzian ellipses, mixed creepages). The
  solve alone is the run's totals-only batch path (``run_packed``, its packed buffer and bound
  launch). Each round calls every variant once, in a new random order: the solve, its bound
  launch alone, the same totals-only march compiled once per pressure shape as the wear
  kernels compile theirs (benchmarks/_wear_baselines.py), and per law the kernel call with the
  law in the march (``kernels/fastsim_wear``), its bound launch alone (against the solve's
  launch, and against the per-shape one: the law's own cost) and the model's wrapper
  (``model/wear/fastsim_march.fastsim_wear``: + copies, peak per patch, PatchWear). Medians of
  wall and thread CPU time, and per variant the paired ratio to its baseline in the same round
  (launch to launch, call to call): median, quartiles and the range of the median over blocks
  of rounds. Then apart the solve that produces the per-element fields (the grid kernel's seven
  stored channels) and, against it, the law's NumPy form on those fields (what a caller with
  the fields does) and the law in that solve's own march (launch against launch;
  benchmarks/_wear_baselines.py); and the deposit of all 16 patches.
* command: ``railti contact``'s and ``railti wheelset``'s path, one Hertzian patch of 40²
  solved by the FASTSIM theory with its fields, then the law's NumPy form on them, against the
  solve alone.
* the run: the default scenario (8 wheels, Hertz + FASTSIM 20², flexible track), a stretch
  of steps after a warm-up, without wear and with the wear recorder (model/run/wear.py: FASTSIM
  again with the law in its march, the deposit on 2 rail maps and 8 wheel maps) sampling every
  1, 2, 5 and 10 steps, alternated; the recorder's CPU time (on its thread) over the rest of the
  run's CPU time. With ``--exact-steps`` the same with exact contact on wheelset 1 (NORM +
  transient TANG, TANG's wear on its elements).
* sampling accuracy: one run of the default scenario with recorders sampling every 1, 2, 5,
  10 and 20 steps side by side (the wear does not act on the run): the maps of every N against
  every step (volume, L2 and largest cell difference, deepest cell).

Targets (issue 17): wear ≤ 10 % of the solve, the wear maps ≤ 10 % of the run. Writes
benchmarks/results/bench_wear.json.

    .venv/bin/python benchmarks/bench_wear.py [--tang-grid 64] [--patches 16] [--fastsim-grid 20]
                                              [--fastsim-rounds 3000] [--blocks 5] [--command-grid 40]
                                              [--run-steps 1000] [--rounds 3] [--exact-steps 0]
                                              [--accuracy-steps 5000]
                                              [--skip tang fastsim command run accuracy]
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from _common import print_table, time_call, write_json
from railti.io.profile_files import uic60_contact
from railti.kernels.fastsim_strips import N_PARAMS, packed_buffer, run_packed
from railti.kernels.fastsim_strips import fastsim as fastsim_kernel
from railti.kernels.fastsim_wear import fastsim_wear as fastsim_wear_kernel
from railti.model.contact.grid import Grid
from railti.model.contact.normal import hertz
from railti.model.contact.normal.norm import solve_normal
from railti.model.contact.tangential import fastsim
from railti.model.contact.tangential.tang import solve_steady
from railti.model.materials import ContactMaterial
from railti.model.profiles import s1002
from railti.model.wear.archard import Archard
from railti.model.wear.energy import FrictionalPower
from railti.model.wear.fastsim_march import fastsim_wear
from railti.model.wear.fields import from_fastsim, from_tang
from railti.model.wear.maps import RailWearMap, WheelWearMap
from railti.model.wear.usfd import USFD

MATERIAL = ContactMaterial.steel()
FORCE, CURVATURE, XI, MU, SPEED = 1.0e5, 1.0, 1.0e-3, 0.3, 20.0
LAWS = (Archard(2.8e9, k=1e-4), USFD(), FrictionalPower(1e-10))


def _maps():
    rail, wheel = uic60_contact(math.atan(1 / 40)), s1002()
    return (RailWearMap(rail, -0.05, 0.05, 2e-4, *rail.y_range, 1e-4),
            WheelWearMap(wheel, 0.46, 8192, wheel.y_range[0], wheel.y_range[1], 1e-4))


def tang_case(n: int) -> dict:
    hz = hertz.solve_force(CURVATURE, CURVATURE, FORCE, MATERIAL)
    grid = Grid.hertzian(hz.a, hz.b, n, n, 1.1)
    normal = solve_normal(grid, grid.quadratic_gap(CURVATURE, CURVATURE), MATERIAL, force=FORCE)
    t_solve, reps = time_call(lambda: solve_steady(normal, MATERIAL, MU, (XI, 0.0, 0.0), speed=SPEED),
                              min_time=2.0, max_repeats=20)
    tang = solve_steady(normal, MATERIAL, MU, (XI, 0.0, 0.0), speed=SPEED)
    row = {"case": f"TANG {n}²", "elements": n * n, "n_slip": tang.n_slip, "solve_s": t_solve,
           "solve_repeats": reps}
    for law in LAWS:
        row[f"wear_{law.name}_s"] = time_call(lambda: law.evaluate(from_tang(normal, tang, SPEED)))[0]
    wear = LAWS[0].evaluate(from_tang(normal, tang, SPEED))
    volume = wear.depth_rate * grid.element_area * 1e-4
    rail_map, wheel_map = _maps()

    def deposit():
        rail_map.add(volume, grid, 0.0, 0.0, 0.0, travel=SPEED * 1e-4)
        wheel_map.add(volume, grid, 1.0, 0.0, 0.0, travel=SPEED * 1e-4)

    row["deposit_rail_wheel_s"] = time_call(deposit)[0]
    row["wear_max_over_solve"] = max(row[f"wear_{law.name}_s"] for law in LAWS) / t_solve
    row["deposit_over_solve"] = row["deposit_rail_wheel_s"] / t_solve
    return row


def _interleaved(fns: dict, rounds: int, blocks: int, baseline=None, seed: int = 0) -> dict:
    """Each function of ``fns`` called once per round, in a new random order every round,
    ``rounds`` rounds after one warm-up call each, in one process: the machine's load (8
    helpers on 2 cores) falls on every variant alike. Per call the wall time
    (perf_counter) and this thread's CPU time (thread_time: the serial kernels run on the
    calling thread, so it is the kernel's CPU time, without the time other processes held the
    core; under load it still includes the slowdown of sharing a core's caches and pipeline
    with the other hyperthread). Returns per key: median wall and CPU [s], their quartiles, and
    per key except the baselines (those with a baseline of their own included) the ratio to its
    baseline in the same round (``baseline[key]``, default "solve"; the paired ratio: median, quartiles, and the range of its median over
    ``blocks`` consecutive blocks of rounds — the spread a shorter run would have shown)."""
    baseline = baseline or {}
    for fn in fns.values():
        fn()
    keys = list(fns)
    wall = {k: np.empty(rounds) for k in keys}
    cpu = {k: np.empty(rounds) for k in keys}
    order = np.random.default_rng(seed)
    for r in range(rounds):
        order.shuffle(keys)
        for k in keys:
            fn = fns[k]
            c0, t0 = time.thread_time_ns(), time.perf_counter_ns()
            fn()
            t1, c1 = time.perf_counter_ns(), time.thread_time_ns()
            wall[k][r], cpu[k][r] = (t1 - t0) * 1e-9, (c1 - c0) * 1e-9
    out = {}
    for k in fns:
        row = {"wall_s": float(np.median(wall[k])), "wall_q25_s": float(np.percentile(wall[k], 25)),
               "wall_q75_s": float(np.percentile(wall[k], 75)), "cpu_s": float(np.median(cpu[k])),
               "cpu_q25_s": float(np.percentile(cpu[k], 25)), "cpu_q75_s": float(np.percentile(cpu[k], 75))}
        base = baseline.get(k, "solve")
        if k != base and (k in baseline or k not in baseline.values()):
            row["baseline"] = base
            for kind, t in (("wall", wall), ("cpu", cpu)):
                ratio = t[k] / t[base] - 1.0
                per_block = [np.median(b) for b in np.array_split(ratio, blocks)]
                row[f"{kind}_over_solve"] = float(np.median(ratio))
                row[f"{kind}_over_solve_q25"] = float(np.percentile(ratio, 25))
                row[f"{kind}_over_solve_q75"] = float(np.percentile(ratio, 75))
                row[f"{kind}_over_solve_blocks"] = [float(min(per_block)), float(max(per_block))]
        out[k] = row
    return out


def _split_solve_launch(buf: np.ndarray, serial: bool):
    """A bound launch of the totals-only FASTSIM compiled as the wear kernels compile their
    march (once per pressure shape, :func:`railti.kernels.fastsim_strips.march`), on a copy
    ``buf`` of the solve's packed buffer: the baseline that leaves the law's own cost (the
    project's solve does not split; benchmarks/_wear_baselines.py)."""
    from railti.kernels import BoundLaunch

    from _wear_baselines import split_parallel, split_serial

    launch = BoundLaunch(split_serial if serial else split_parallel, buf)
    launch()
    return launch


def _fields_launch(buf: np.ndarray, nx: int, ny: int, serial: bool):
    """A bound launch of the fields-producing FASTSIM kernel (the grid kernel behind
    ``fastsim(store_tractions=True)``) on a copy ``buf`` of the solve's packed buffer and a
    grid of its own: the baseline of :func:`_fields_law_launch`."""
    from railti.kernels import BoundLaunch
    from railti.kernels import fastsim_strips as strips

    grid = np.zeros((len(strips.GRID), buf.shape[0], nx, ny))
    launch = BoundLaunch(strips._fastsim_grid_serial if serial else strips._fastsim_grid_parallel, buf, grid)
    launch()
    return launch


def _fields_law_launch(buf: np.ndarray, nx: int, ny: int, law, rows: np.ndarray):
    """A bound launch of the fields-producing FASTSIM with ``law`` in its march
    (benchmarks/_wear_baselines.py) on a copy ``buf`` of the solve's packed buffer; its depth
    rates checked against the wear kernel's (kernels/fastsim_wear) to 1e-12."""
    from railti.kernels import BoundLaunch
    from railti.kernels import fastsim_strips as strips

    from _wear_baselines import FIELDS_WITH_LAW

    code, coef = law.march_form()
    n = buf.shape[0]
    grid, depth, worn = np.zeros((len(strips.GRID), n, nx, ny)), np.zeros(n * nx * ny), np.zeros(n)
    launch = BoundLaunch(FIELDS_WITH_LAW[code], buf, grid, np.array(coef, dtype=float), depth, worn)
    launch()
    _totals, want, want_worn = fastsim_wear_kernel(rows, nx, ny, code, coef)
    assert np.allclose(depth.reshape(want.shape), want, rtol=1e-12, atol=0)
    assert np.allclose(worn, want_worn, rtol=1e-12, atol=0)
    return launch


def command_case(n: int, rounds: int, blocks: int) -> dict:
    """``railti contact``'s and ``railti wheelset``'s path: the FASTSIM theory on one Hertzian
    patch with its per-element fields (``theory("fastsim", grid=(n, n))``, as
    model/wear/wheelset.patch_result calls it), then the law's NumPy form on those fields
    (``law.evaluate(from_result(...))``, as commands/contact.py and model/wear/wheelset.py
    call it; the fields of a new result are built at their first read, included). Per law the
    solve followed by the wear against the solve alone in the same round."""
    from railti.model.contact.problem import ContactProblem, Ellipse, Kinematics
    from railti.model.contact.tangential import theory
    from railti.model.wear.fields import from_result

    hz = hertz.solve_force(CURVATURE, CURVATURE, FORCE, MATERIAL)
    method = theory("fastsim", grid=(n, n))
    problem = ContactProblem(Ellipse(hz.a, hz.b, FORCE), MATERIAL, MU,
                             Kinematics(creepage=(2e-3, 1e-3, 0.2), speed=SPEED))

    def solve():
        return method.solve(problem)

    res = solve()
    fns = {"solve": solve}
    fns.update({f"wear_{law.name}": (lambda law=law: law.evaluate(from_result(solve(), SPEED))) for law in LAWS})
    return {"case": f"one patch {n}², fields + NumPy law", "elements": n * n,
            "n_contact": int(np.sum(res.state > 0)), "n_slip": int(np.sum(res.state == 2)),
            "timings": _interleaved(fns, rounds, blocks)}


def fastsim_case(n_patches: int, n: int, rounds: int, blocks: int) -> dict:
    """The FASTSIM batch of the module docstring: the solve alone and, per law, the law in
    the march, interleaved (:func:`_interleaved`); then the old grid path and the deposit."""
    from railti.kernels import fastsim_strips as strips
    from railti.kernels import fastsim_wear as wear_kernels

    rng = np.random.default_rng(3)
    a = rng.uniform(4e-3, 8e-3, n_patches)
    b = a * rng.uniform(0.5, 1.5, n_patches)
    creepage = np.column_stack([rng.uniform(-3e-3, 3e-3, n_patches), rng.uniform(-2e-3, 2e-3, n_patches),
                                rng.uniform(-0.5, 0.5, n_patches)])
    force = rng.uniform(4e4, 9e4, n_patches)
    G, nu = MATERIAL.G, MATERIAL.nu
    rows = fastsim.patch_rows(a, b, force, creepage, MU, SPEED, G, nu)
    buf = packed_buffer(n_patches)

    def solve():
        buf[:, :N_PARAMS] = rows
        return run_packed(buf, n, n).copy()

    solve()
    serial = n_patches * n * n < strips.SERIAL_ELEMENTS
    split = _split_solve_launch(buf.copy(), serial)
    fns = {"solve": solve, "solve_launch": strips._LAUNCHERS[(id(buf), serial)], "split_launch": split}
    baseline = {"split_launch": "solve_launch"}
    for law in LAWS:
        form = law.march_form()
        fastsim_wear_kernel(rows, n, n, *form)
        fns[f"kernel_{law.name}"] = (lambda form=form: fastsim_wear_kernel(rows, n, n, *form))
        launch = wear_kernels._LAUNCH[(form[0], len(form[1]), n_patches, n, n, serial)].launch
        fns[f"launch_{law.name}"] = fns[f"same_{law.name}"] = launch
        baseline[f"launch_{law.name}"], baseline[f"same_{law.name}"] = "solve_launch", "split_launch"
        fns[f"march_{law.name}"] = (lambda law=law: fastsim_wear(rows, n, n, law))
    t = _interleaved(fns, rounds, blocks, baseline)
    totals, _grids = fastsim_kernel(rows, n, n, store_tractions=True)
    out = {"case": f"FASTSIM {n_patches} × {n}²", "elements": n_patches * n * n, "rounds": rounds,
           "blocks": blocks, "serial": serial, "n_contact": int(np.sum(totals[:, 4])),
           "n_slip": int(np.sum(totals[:, 4] - totals[:, 5])), "timings": t}

    def fields():
        return fastsim_kernel(rows, n, n, store_tractions=True)

    def fields_then_law(law):
        totals, grids = fields()
        return law.evaluate(from_fastsim(rows, totals, grids, n, n))

    # the fields-producing solve, the NumPy law on its fields, and the law in that solve's
    # march, apart (their 7 × 51 kB of grids would leave the caches cold for the others)
    with_fields = {"solve": solve, "fields": fields, "fields_launch": _fields_launch(buf.copy(), n, n, serial)}
    base = {f"fields_{law.name}": "fields" for law in LAWS}
    for law in LAWS:
        with_fields[f"fields_{law.name}"] = (lambda law=law: fields_then_law(law))
        with_fields[f"fieldslaw_{law.name}"] = _fields_law_launch(buf.copy(), n, n, law, rows)
        base[f"fieldslaw_{law.name}"] = "fields_launch"
    old = _interleaved(with_fields, max(rounds // 5, 10), blocks, base)
    out["fields"] = old
    out["grid_then_archard"] = old["fields_archard"]
    wear = fastsim_wear(rows, n, n, LAWS[0])[1]
    dx, dy = 2 * a / n, 2 * b / n
    patch_grids = [Grid(-a[k], -b[k], dx[k], dy[k], n, n) for k in range(n_patches)]
    volume = wear.depth_rate * (dx * dy)[:, None, None] * 1e-4
    rail_map, wheel_map = _maps()

    def deposit():
        for k, g in enumerate(patch_grids):
            rail_map.add(volume[k], g, 0.01 * k, 0.0, 0.0, travel=SPEED * 1e-4)
            wheel_map.add(volume[k], g, 0.3 * k, 0.0, 0.0, travel=SPEED * 1e-4)

    out["deposit_rail_wheel_s"] = time_call(deposit)[0]
    out["deposit_over_solve"] = out["deposit_rail_wheel_s"] / t["solve"]["wall_s"]
    return out


def run_case(steps: int, rounds: int, everies=(1, 2, 5, 10), exact: bool = False) -> list[dict]:
    """The default run (``exact``: with exact contact on wheelset 1) without and with the wear
    recorder sampling every N steps, ``rounds`` rounds alternated (none, 1, 2, …, none, 1, …)
    after a warm-up that also compiles the wear kernels. Per run its wall and process CPU
    time and the recorder's own wall and CPU time (measured inside the run: its first sample
    builds the rail maps, included). The recorder's share is its CPU time over the run's
    CPU time without it (the run's slowdown by the wear), median over the rounds with the
    range; whole-run times differ from run to run by more than that under load."""
    from railti.io.scenario_file import load_scenario
    from railti.io.wear_table import RunWear
    from railti.model.run.simulation import Simulation
    from railti.model.run.wear import WearRecorder

    scenario = load_scenario()
    if exact:
        from dataclasses import replace

        scenario = replace(scenario, contact=replace(scenario.contact, exact_wheelsets=(0,), exact_element_size=1e-3))
    sim = Simulation(scenario)
    y0 = sim.initial_state()
    sim.run(WearRecorder(RunWear(LAWS[0], every=1)), y0=y0, n_steps=min(50, steps))
    runs = {e: [] for e in (None, *everies)}
    for _ in range(rounds):
        for every in runs:
            recorder = None if every is None else WearRecorder(RunWear(LAWS[0], every=every))
            c0 = time.process_time()
            summary = sim.run(recorder, y0=y0, n_steps=steps)
            cpu = time.process_time() - c0
            assert summary.error is None, summary.error
            runs[every].append({"wall_s": summary.wall_time, "cpu_s": cpu,
                                "recorder_wall_s": recorder.seconds if recorder else 0.0,
                                "recorder_cpu_s": recorder.cpu_seconds if recorder else 0.0})
    label = "run (exact wheelset 1)" if exact else "run"
    base = float(np.median([r["cpu_s"] for r in runs[None]]))
    out = [{"case": f"{label}, no wear", "every": None, "runs": runs[None], "us_per_step": base / steps * 1e6}]
    for every in everies:
        share = [r["recorder_cpu_s"] / (r["cpu_s"] - r["recorder_cpu_s"]) for r in runs[every]]
        out.append({"case": f"{label}, wear every {every}", "every": every, "runs": runs[every],
                    "us_per_step": float(np.median([r["cpu_s"] for r in runs[every]])) / steps * 1e6,
                    "recorder_us_per_step": float(np.median([r["recorder_cpu_s"] for r in runs[every]])) / steps * 1e6,
                    "recorder_share": float(np.median(share)), "recorder_share_range": [min(share), max(share)],
                    "wall_share": float(np.median([r["recorder_wall_s"] / (r["wall_s"] - r["recorder_wall_s"])
                                                   for r in runs[every]]))})
    return out


def accuracy_case(steps: int, everies=(1, 2, 5, 10, 20)) -> list[dict]:
    """The wear maps of one run of the default scenario (``steps`` steps, Archard k = 1e-4,
    H = 2.8 GPa) sampled every N steps against sampling every step: one simulation drives one
    recorder per N (:class:`~railti.model.run.observer.Observers`; the wear does not act on the
    run, so all see the same trajectory). Per N and body kind (rails, wheels): the largest
    relative difference of a body's volume on its map, the relative L2 and max-norm difference
    of the depth maps and of the deepest cell."""
    from railti.io.scenario_file import load_scenario
    from railti.io.wear_table import RunWear
    from railti.model.run.observer import Observers
    from railti.model.run.simulation import Simulation
    from railti.model.run.wear import WearRecorder

    sim = Simulation(load_scenario())
    recorders = {e: WearRecorder(RunWear(LAWS[0], every=e)) for e in everies}
    summary = sim.run(Observers(list(recorders.values())), n_steps=steps)
    assert summary.error is None, summary.error
    ref = recorders[everies[0]]
    rows = []
    for e, rec in recorders.items():
        row = {"every": e, "distance_m": steps * sim.dt * sim.vehicle.speed,
               "hold_m": e * sim.dt * sim.vehicle.speed}
        for kind, maps, refs in (("rail", rec.rails, ref.rails), ("wheel", rec.wheels, ref.wheels)):
            got, want = [m.depth for m in maps], [m.depth for m in refs]
            volume = np.array([m.volume() for m in maps]) / np.array([m.volume() for m in refs]) - 1.0
            peak = max(w.max() for w in want)
            row[kind] = {
                "volume_rel": float(np.max(np.abs(volume))),
                "map_l2_rel": float(math.sqrt(sum(((g - w) ** 2).sum() for g, w in zip(got, want))
                                              / sum((w ** 2).sum() for w in want))),
                "map_max_rel": float(max(np.abs(g - w).max() for g, w in zip(got, want)) / peak),
                "peak_rel": float(max(g.max() for g in got) / peak - 1.0)}
        rows.append(row)
    return rows


def _timing_row(label: str, r: dict) -> list:
    """A table row of one :func:`_interleaved` variant: label, wall and CPU µs, and its paired
    ratio to its baseline in wall and CPU time (median [quartiles] (range over the blocks))."""
    def ratio(kind):
        if "baseline" not in r:
            return ""
        return (f"{r[kind + '_over_solve']:+.1%} [{r[kind + '_over_solve_q25']:+.0%}, "
                f"{r[kind + '_over_solve_q75']:+.0%}] ({r[kind + '_over_solve_blocks'][0]:+.1%} … "
                f"{r[kind + '_over_solve_blocks'][1]:+.1%})")

    return [label, r["wall_s"] * 1e6, r["cpu_s"] * 1e6, ratio("wall"), ratio("cpu")]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tang-grid", type=int, default=64)
    parser.add_argument("--patches", type=int, default=16)
    parser.add_argument("--fastsim-grid", type=int, default=20)
    parser.add_argument("--fastsim-rounds", type=int, default=3000,
                        help="rounds of the interleaved FASTSIM calls (each variant once per round)")
    parser.add_argument("--blocks", type=int, default=5, help="blocks of rounds whose medians give the spread")
    parser.add_argument("--run-steps", type=int, default=1000)
    parser.add_argument("--exact-steps", type=int, default=0, help="0: no exact-wheelset run")
    parser.add_argument("--rounds", type=int, default=3, help="alternated rounds of the run case")
    parser.add_argument("--accuracy-steps", type=int, default=5000,
                        help="steps of the sampling-accuracy run (0: none)")
    parser.add_argument("--command-grid", type=int, default=40, help="the one patch of the command case: n × n")
    parser.add_argument("--skip", nargs="*", default=(), choices=("tang", "fastsim", "command", "run", "accuracy"))
    parser.add_argument("--name", default="bench_wear", help="results/<name>.json")
    args = parser.parse_args(argv)
    load = {"start": os.getloadavg()}
    us = 1e6
    result = {"target_wear_over_solve": 0.10, "target_maps_over_run": 0.10, "run_steps": args.run_steps,
              "exact_steps": args.exact_steps, "accuracy_steps": args.accuracy_steps,
              "problem": {"tang": {"force_N": FORCE, "xi": XI, "mu": MU, "speed_m_s": SPEED, "grid_scale": 1.1},
                          "fastsim": {"patches": args.patches, "grid": args.fastsim_grid}}}
    if "tang" not in args.skip:
        tang = result["tang"] = tang_case(args.tang_grid)
        print_table(["case", "elements", "solve µs", "archard µs", "usfd µs", "energy µs", "wear/solve",
                     "deposit µs", "deposit/solve"],
                    [[tang["case"], tang["elements"], tang["solve_s"] * us, tang["wear_archard_s"] * us,
                      tang["wear_usfd_s"] * us, tang["wear_energy_s"] * us, tang["wear_max_over_solve"],
                      tang["deposit_rail_wheel_s"] * us, tang["deposit_over_solve"]]])
    if "fastsim" not in args.skip:
        fs = result["fastsim"] = fastsim_case(args.patches, args.fastsim_grid, args.fastsim_rounds, args.blocks)
        t = fs["timings"]
        print(f"\n{fs['case']} ({fs['n_contact']} elements in contact, {fs['n_slip']} slipping), "
              f"{fs['rounds']} rounds, each variant once per round in random order; medians, and the "
              f"paired ratio to the solve of the same round: median [quartiles] (range over "
              f"{fs['blocks']} blocks); load at start {load['start'][0]:.1f}")
        table = []
        for key, label in [("solve", "solve: run_packed (the run's call)"),
                           ("solve_launch", "solve: its bound launch alone"),
                           ("split_launch", "solve compiled per pressure shape (vs the solve's launch)")] + [
                (f"{kind}_{law.name}", f"{law.name}: {text}") for law in LAWS for kind, text in (
                    ("kernel", "kernels/fastsim_wear call"), ("launch", "its bound launch (vs the solve's)"),
                    ("same", "its bound launch (vs the per-shape solve's)"),
                    ("march", "model/wear/fastsim_march"))]:
            table.append(_timing_row(label, t[key]))
        f = fs["fields"]
        table.append(_timing_row("solve with the fields (fastsim(store_tractions=True))", f["fields"]))
        table.append(_timing_row("solve with the fields: its bound launch alone", f["fields_launch"]))
        for law in LAWS:
            table.append(_timing_row(f"{law.name}: fields + NumPy law (vs the fields' solve)", f[f"fields_{law.name}"]))
            table.append(_timing_row(f"{law.name}: in the fields' march (vs its launch)", f[f"fieldslaw_{law.name}"]))
        print_table(["variant", "wall µs", "CPU µs", "wall over the solve", "CPU over the solve"], table)
        print(f"deposit of the {args.patches} patches on a rail and a wheel map: {fs['deposit_rail_wheel_s'] * us:.0f} µs")
    if "command" not in args.skip:
        cmd = result["command"] = command_case(args.command_grid, max(args.fastsim_rounds // 5, 10), args.blocks)
        print(f"\n{cmd['case']} ({cmd['n_contact']} elements in contact, {cmd['n_slip']} slipping): "
              f"railti contact's and wheelset's path; the solve followed by the wear against the solve")
        print_table(["variant", "wall µs", "CPU µs", "wall over the solve", "CPU over the solve"],
                    [_timing_row(k, r) for k, r in cmd["timings"].items()])
    if "run" not in args.skip:
        run = result["run"] = run_case(args.run_steps, args.rounds)
        if args.exact_steps:
            run += run_case(args.exact_steps, args.rounds, everies=(1, 10), exact=True)
        print(f"\nrun: default scenario, {args.run_steps} steps (exact: {args.exact_steps}), {args.rounds} "
              f"alternated rounds; CPU time (process; the recorder's on its thread), medians")
        print_table(["case", "CPU µs/step", "recorder CPU µs/step", "recorder / rest of the run (range)",
                     "the same in wall time"],
                    [[r["case"], r["us_per_step"], r.get("recorder_us_per_step", 0.0),
                      "" if r["every"] is None else f"{r['recorder_share']:.1%} ({r['recorder_share_range'][0]:.1%} … "
                                                    f"{r['recorder_share_range'][1]:.1%})",
                      "" if r["every"] is None else f"{r['wall_share']:.1%}"] for r in run])
    if args.accuracy_steps and "accuracy" not in args.skip:
        acc = result["accuracy"] = accuracy_case(args.accuracy_steps)
        print(f"\nsampling every N steps against every step: default scenario, {args.accuracy_steps} steps "
              f"({acc[0]['distance_m']:.1f} m), Archard; relative differences")
        print_table(["every", "held over m", "rail volume", "rail map L2", "rail map max", "rail peak",
                     "wheel volume", "wheel map L2", "wheel map max", "wheel peak"],
                    [[r["every"], r["hold_m"]] + [r[kind][m] for kind in ("rail", "wheel")
                                                  for m in ("volume_rel", "map_l2_rel", "map_max_rel", "peak_rel")]
                     for r in acc[1:]])
    load["end"] = os.getloadavg()
    print(f"load average (1, 5, 15 min): start {load['start']}, end {load['end']}")
    out = write_json(args.name, {**result, "load_average": load})
    print(f"written: {out}")


if __name__ == "__main__":
    main()
