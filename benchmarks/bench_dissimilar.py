"""Benchmark of dissimilar materials: the NORM ↔ TANG outer loop (Panagiotopoulos) against
the same problem with K = 0 and with Johnson's approximation (one pass), in one process.

Problems (steady rolling, creepage given, so each pass is one NORM and one TANG solve):

* bentall: CONTACT's 2-D aluminium-on-steel roller (216 × 1 elements, K = 0.1002, χ = 180°,
  μ = 0.05, ξ = 4.294e-4: bentall.inp case 4's free-rolling creepage);
* hertz 64²: a circular Hertz patch (A = B = 1 /m, Fn = 100 kN) of aluminium on steel,
  ±1.1 a, μ = 0.3, ξ = 1e-3 (mid-curve);
* the run's exact wheel (search, gap, NORM, TANG of railti.model.wheel_rail.exact_wheelsets),
  steady and one transient step: approach prescribed, so each pass is a NORM and a TANG solve.

Per problem: the median wall time after a warm-up (JIT, kernel spectra excluded) of K = 0
(the same G and ν, K set to 0), of one pass with K ≠ 0 (max_outer = 1) and of the outer loop,
the passes, and the ratios outer loop / one pass (what the coupling costs over Johnson's
approximation) and / K = 0. At the same creepage K = 0 may be a different problem: bentall's
ξ is in full slip without the pressure's A_tn p (one Newton step), in partial slip with it
(127 of 200 elements in adhesion). The machine is shared: the load average is
printed and stored, and only the ratios within one run mean much.

    .venv/bin/python benchmarks/bench_dissimilar.py

Writes benchmarks/results/bench_dissimilar.json.
"""

from __future__ import annotations

import os

from _common import print_table, time_call, write_json
from railti.model.contact.grid import Grid
from railti.model.contact.tangential.tang import solve_steady, uncoupled
from railti.model.contact.tangential.tang_coupled import solve_coupled
from railti.model.materials import ContactMaterial, Material

ALU_STEEL = ContactMaterial.of(Material.from_G_nu(23.0e9, 0.31), Material.from_G_nu(82.0e9, 0.28))


def problems():
    """(name, grid, gap h, force [N], μ, creepage, χ [°])."""
    line = Grid(-0.108e-3, -0.5, 1e-6, 1.0, 216, 1)
    yield "bentall 216x1", line, line.quadratic_gap(20.0, 0.0), 16_201.9, 0.05, (4.294e-4, 0.0, 0.0), 180.0
    from railti.model.contact.normal import hertz

    h = hertz.solve_force(1.0, 1.0, 1.0e5, ALU_STEEL)
    patch = Grid.hertzian(h.a, h.b, 64, 64)
    yield "hertz 64x64", patch, patch.quadratic_gap(1.0, 1.0), 1.0e5, 0.3, (1.0e-3, 0.0, 0.0), 0.0


def main():
    rows, records = [], []
    for name, grid, h, force, mu, creepage, chi in problems():
        def run(material, max_outer):
            return solve_coupled(grid, h, material,
                                 lambda n, prev: solve_steady(n, material, mu, creepage, chi=chi, initial=prev),
                                 force=force, max_outer=max_outer)

        t0, _ = time_call(lambda: run(uncoupled(ALU_STEEL), 10))
        t1, _ = time_call(lambda: run(ALU_STEEL, 1))
        t_outer, _ = time_call(lambda: run(ALU_STEEL, 10))
        passes = run(ALU_STEEL, 10).outer_iterations
        rows.append([name, t0 * 1e3, t1 * 1e3, t_outer * 1e3, passes, t_outer / t1, t_outer / t0])
        records.append({"problem": name, "k0_s": t0, "one_pass_s": t1, "outer_s": t_outer,
                        "passes": passes, "outer_over_one_pass": t_outer / t1,
                        "outer_over_k0": t_outer / t0})
    rows += _run_patch(records)
    load = os.getloadavg()
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f} (2 cores)")
    print_table(["problem", "K=0 [ms]", "1 pass [ms]", "outer [ms]", "passes", "outer/1 pass", "outer/K=0"], rows)
    path = write_json("bench_dissimilar", {"load_average": list(load), "results": records})
    print(f"written: {path}")


def _run_patch(records: list) -> list:
    """The run's exact wheel (railti.model.wheel_rail.exact_wheelsets): the left wheel of an
    S1002/UIC60 wheelset 2 mm off centre at 60 kN, 1 mm elements; a steady solve, and one
    transient step (1e-4 s at 30 m/s) from the settled state of the same material (a run's
    step: its loop starts from the last step's tractions) — steel on steel (K = 0), aluminium
    on steel with one pass (the run before the outer loop) and with the loop."""
    import sys
    from dataclasses import replace
    from pathlib import Path

    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from mbench_ref import track as mbench_track

    import railti.model.wheel_rail.exact_wheelsets as ec
    from railti.model.wheel_rail.forces import ContactSettings, solve_wheelset
    from railti.model.wheel_rail.search import Motion, Pose

    track, V = mbench_track(), 30.0
    motion = Motion(speed=V, pitch_rate=V / 0.46 * 1.001)
    pose = solve_wheelset(track, ALU_STEEL, Pose(0.002, 0.0, 0.0, 0.0), motion,
                          ContactSettings(normal="hertz", tangential="fastsim", element_size=1e-3),
                          vertical_force=60e3, wheels=("left",))["left"].pose
    job = ec.WheelJob(pose=pose, velocity=np.array([V, 0.0, 0.0]), omega=np.array([0.0, motion.pitch_rate, 0.0]),
                      wheel=ec._WheelSamples(track.wheel, None, 0.0, 0, 1.0),
                      rail=ec._RailSamples(track.rail, None, 0.0, 1.0), previous=[], name="w", speed=V)
    settings = ec.ExactSettings(wheelsets=(0,), element_size=1e-3, mu=0.3)
    materials = {"k0": uncoupled(ALU_STEEL), "coupled": ALU_STEEL}
    settled = {}
    for key, material in materials.items():
        settled[key] = ec.solve_exact_wheels(track, material, [job], settings, mode="settle", dt=1e-4)[0]
        for p in settled[key]:
            p.previous = None

    def run(key, mode, one_pass=False):
        this = replace(job, previous=settled[key] if mode == "transient" else [])
        if not one_pass:
            return ec.solve_exact_wheels(track, materials[key], [this], settings, mode=mode, dt=1e-4)
        original = ec._coupled      # the run before the outer loop: K ≠ 0 in TANG only
        ec._coupled = lambda st, n, m, solve, start=None: (n, solve(n, None))
        try:
            return ec.solve_exact_wheels(track, materials[key], [this], settings, mode=mode, dt=1e-4)
        finally:
            ec._coupled = original

    rows = []
    for mode in ("steady", "transient"):
        t0, _ = time_call(lambda: run("k0", mode))
        t1, _ = time_call(lambda: run("coupled", mode, one_pass=True))
        t_outer, _ = time_call(lambda: run("coupled", mode))
        passes = run("coupled", mode)[0][0].tangential.outer_iterations
        name = f"run's exact wheel, {mode}"
        rows.append([name, t0 * 1e3, t1 * 1e3, t_outer * 1e3, passes, t_outer / t1, t_outer / t0])
        records.append({"problem": name, "k0_s": t0, "one_pass_s": t1, "outer_s": t_outer, "passes": passes,
                        "outer_over_one_pass": t_outer / t1, "outer_over_k0": t_outer / t0})
    return rows


if __name__ == "__main__":
    main()
