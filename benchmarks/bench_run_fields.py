"""Benchmark of [temperature] and [subsurface] in ``railti run``: what the recorded patches'
surface temperature and subsurface maxima cost (railti.model.run.patches.add_temperature_subsurface).

They are computed only on the recorded steps (``[output] patch_every`` for HDF5,
``--rerun-every`` for Rerun: the recorders ask for the patches), never on the others, and
only with the tables (off by default). So the cost is per recorded step: the time of
``run_patches`` (all patches of one step with their fields) without the tables and with
them, interleaved in rounds in one process (the machine is shared: the load average is
printed and stored, the ratios within one run are what means something), and that time
spread over ``patch_every`` = 200 steps (the default scenario's) against the run's own step
time measured in the same process.

Configurations: the default scenario (8 table wheels, FASTSIM patches on [output] patch_grid
= 24 × 24) and the same with exact contact on wheelset 1 (its NORM/TANG patches on 0.5 mm
elements, ~40 × 30). Subsurface depths: nz = 21 and 41 over 0 … 10 mm.

    .venv/bin/python benchmarks/bench_run_fields.py

Writes benchmarks/results/bench_run_fields.json.
"""

from __future__ import annotations

import os
import statistics
import time
from dataclasses import replace

from _common import print_table, time_call, write_json
from railti.io.contact_case import Subsurface, Temperature
from railti.io.scenario_file import load_scenario
from railti.model.contact.temperature import ThermalBody
from railti.model.run.patches import run_patches
from railti.model.run.simulation import Simulation

PATCH_EVERY = 200      # the default scenario's [output] patch_every
ROUNDS = 5
STEEL = ThermalBody(bulk=20.0, conductivity=50.0, density=7850.0, heat_capacity=450.0)


def _depths(nz: int) -> tuple[float, ...]:
    return tuple(0.01 * i / (nz - 1) for i in range(nz))


OPTIONS = {
    "none (default)": {},
    "[temperature]": {"temperature": Temperature(STEEL, STEEL)},
    "[subsurface] nz 21, k": {"subsurface": Subsurface(_depths(21), 350e6)},
    "[subsurface] nz 41, k": {"subsurface": Subsurface(_depths(41), 350e6)},
    "both (nz 41)": {"temperature": Temperature(STEEL, STEEL), "subsurface": Subsurface(_depths(41), 350e6)},
}


def _simulation(exact: bool) -> tuple[Simulation, float]:
    """A Simulation of the default scenario (exact: with exact contact on wheelset 1) after
    40 steps, and its wall time per step [s] over steps 11 … 40."""
    sc = load_scenario()
    if exact:
        sc = replace(sc, contact=replace(sc.contact, exact_wheelsets=(0,)))
    sim = Simulation(sc)
    marks = {}

    def progress(step, _n, _wall):
        marks.setdefault(step, time.perf_counter())

    sim.run(lambda r: None, progress=progress, n_steps=40)   # steps 0-9: JIT, the settling exact step
    return sim, (marks[40] - marks[10]) / 30


def main():
    rows, records = [], []
    for label, exact in (("default scenario", False), ("exact wheelset 1", True)):
        sim, step = _simulation(exact)
        base = sim.scenario
        n_patches = sum(p is not None for w in run_patches(sim) for p in w)
        times = {name: [] for name in OPTIONS}
        for _ in range(ROUNDS):
            for name, opts in OPTIONS.items():
                sim.scenario = replace(base, **opts)
                times[name].append(time_call(lambda: run_patches(sim), min_time=0.2, max_repeats=20)[0])
        sim.scenario = base
        none = statistics.median(times["none (default)"])
        for name in OPTIONS:
            t = statistics.median(times[name])
            extra = t - none
            rows.append([label, name, n_patches, t * 1e3, t / none, extra * 1e3 / n_patches,
                         extra / PATCH_EVERY * 1e6, 100 * extra / PATCH_EVERY / step])
            records.append(dict(configuration=label, option=name, patches=n_patches, recorded_step_ms=t * 1e3,
                                ratio=t / none, extra_per_patch_ms=extra * 1e3 / n_patches,
                                per_step_us_at_patch_every_200=extra / PATCH_EVERY * 1e6,
                                percent_of_step=100 * extra / PATCH_EVERY / step, step_ms=step * 1e3))
    load = os.getloadavg()
    print(f"load average {load[0]:.1f} {load[1]:.1f} {load[2]:.1f}; {ROUNDS} interleaved rounds")
    print_table(["configuration", "option", "patches", "recorded step [ms]", "× none", "extra / patch [ms]",
                 "per step @200 [µs]", "% of a step"], rows)
    print("step time [ms]: " + ", ".join(f"{r['configuration']} {r['step_ms']:.3g}" for r in records[::len(OPTIONS)]))
    path = write_json("bench_run_fields", {"load_average": load, "rounds": ROUNDS, "patch_every": PATCH_EVERY,
                                           "results": records})
    print(f"written: {path}")


if __name__ == "__main__":
    main()
