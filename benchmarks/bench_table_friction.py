"""Benchmark of the run's table FASTSIM (railti.kernels.table_fastsim) with friction laws,
against the Coulomb launch of the session's base (main 36d71cb), side by side in one process.

The problem: the default coach's batch, 4 wheelsets × 2 wheels × 2 patch slots of random
Hertzian patches (a/b 0.2 … 5, N 1 … 80 kN, creepages from adhesion to full slip, spin,
one slot lifted off), FASTSIM on 20 × 20 with CONTACT's options, V = 30 m/s. Variants, each
its bound launch (:class:`railti.kernels.BoundLaunch`, the run's path) on the same buffers'
copies:

* ``base``: the Coulomb kernel as it was before the friction laws (its source and that of
  the FASTSIM march from git ``36d71cb:railti/kernels/{table_fastsim,fastsim_strips}.py``,
  loaded as modules of their own);
* ``coulomb``: the Coulomb kernel now (must not be slower: the same code compiled);
* ``exponential``: CONTACT's exponential law (μ_k = 0.2, f1 = 0.15, s_h = 0.05 m/s);
* ``memory``: the same with a memory distance of 1 mm (dt = 1e-4 s);
* ``slope``: the law with the modified FASTSIM's slope reduction (0.54, 0.02, 0.62);
* ``profile``: μ across the rail profile (0.4 to 0.1 across 2 mm), μ per strip.

Each round calls every variant once, in a new random order; medians of wall and thread CPU
time per launch and, per variant, the median of its paired ratio to ``base`` in the same
round. The load average is written with the results (8 helpers share 2 cores).

    .venv/bin/python benchmarks/bench_table_friction.py [--rounds 4000]

Writes benchmarks/results/bench_table_friction.json.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from _common import print_table, write_json

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

BASE_COMMIT = "36d71cb"
G, NU, V = 8.2e10, 0.28, 30.0


def _load(name: str, src: str):
    """Module ``name`` from the source text ``src``."""
    path = Path(tempfile.mkdtemp()) / f"{name}.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def _base_module():
    """The table FASTSIM module of BASE_COMMIT with the FASTSIM march of BASE_COMMIT, each
    imported under a name of its own."""
    def show(path):
        return subprocess.run(["git", "-C", str(ROOT), "show", f"{BASE_COMMIT}:{path}"], check=True,
                              capture_output=True, text=True).stdout

    _load("fastsim_strips_base", show("railti/kernels/fastsim_strips.py"))
    src = show("railti/kernels/table_fastsim.py").replace("from railti.kernels.fastsim_strips import",
                                                          "from fastsim_strips_base import")
    return _load("table_fastsim_base", src)


def _variants():
    from test_table_fastsim import _patches

    from railti.kernels import table_fastsim
    from railti.kernels.contact_table import PATCH_ROW
    from railti.kernels.wheel_sums import WheelSums
    from railti.model.contact.friction import FrictionAcrossProfile, FrictionLaw, SlipVelocityLaw
    from railti.model.contact.tangential import kalker
    from railti.model.wheel_rail.table_friction import TableFriction

    rng = np.random.default_rng(3)
    nw = 4
    pk, approach, trig = _patches(rng, nw, rng.uniform(0.2, 5.0, nw * 4))
    pk[..., PATCH_ROW.y_rail] = rng.uniform(-3e-3, 3e-3, pk.shape[:3])    # patches across the profile's step
    table = kalker.table_at_nu(NU)
    law = FrictionLaw.make(SlipVelocityLaw("exponential", 0.2, ((0.15, 0.05),)))
    remembering = FrictionLaw.make(SlipVelocityLaw("exponential", 0.2, ((0.15, 0.05),), memory_distance=1e-3))
    cases = {"base": (_base_module(), None, None), "coulomb": (table_fastsim, None, None),
             "exponential": (table_fastsim, law, None), "memory": (table_fastsim, remembering, None),
             "slope": (table_fastsim, law, (0.54, 0.02, 0.62)),
             "profile": (table_fastsim, FrictionAcrossProfile.make((-1e-3, 1e-3), (0.4, 0.1)), None)}
    out = {}
    for name, (module, friction, slope) in cases.items():
        sums = WheelSums(nw)
        sums.pk[...], sums.approach[...], sums.trig[...] = pk, approach, trig
        power = np.zeros((nw, 2, 2))
        extra = {}
        if friction is not None:
            state = TableFriction(friction, time_step=1e-4, grid=(20, 20), scale=(1.0, 1.0), G=G,
                                  slope_reduction=slope)
            extra = dict(law=state.law, memory=state.ensure(nw * 4), strip_mu=state.strip_mu)
        fused = module.TableFastsim(sums.pk, sums.approach, sums.trig, sums.out, sums.pick, power,
                                    ratios=table.ratios, inverse=table.inverse, lo=table.lo, hi=table.hi, G=G,
                                    mu=0.3 if friction is None else friction.static, grid=(20, 20),
                                    scale=(1.0, 1.0), bound=0.0, offset=1.0 / 6.0, scaled=1.0, blend=1.0, **extra)
        assert fused(V)      # compiled, bound, warm
        if getattr(getattr(friction, "law", None), "memory_distance", 0.0) > 0:
            extra["memory"][0] = extra["memory"][1]     # a memory in use
        out[name] = (fused, sums)
    base, now = out["base"][1], out["coulomb"][1]
    assert np.array_equal(base.out, now.out) and np.array_equal(base.pk, now.pk), "Coulomb differs from base"
    return {name: fused for name, (fused, _sums) in out.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=4000)
    args = parser.parse_args()
    variants = _variants()
    names = list(variants)
    launches = {name: fused._launch for name, fused in variants.items()}
    wall = {n: [] for n in names}
    cpu = {n: [] for n in names}
    rng = np.random.default_rng(0)
    load0 = os.getloadavg()
    for _ in range(args.rounds):
        for n in rng.permutation(names):
            launch = launches[n]
            c0, w0 = time.thread_time(), time.perf_counter()
            launch()
            w1, c1 = time.perf_counter(), time.thread_time()
            wall[n].append(w1 - w0)
            cpu[n].append(c1 - c0)
    load1 = os.getloadavg()
    rows, results = [], {}
    for n in names:
        ratio = statistics.median(np.array(wall[n]) / np.array(wall["base"]))
        w, c = statistics.median(wall[n]) * 1e6, statistics.median(cpu[n]) * 1e6
        rows.append([n, w, c, ratio])
        results[n] = {"wall_us": w, "cpu_us": c, "paired_ratio_to_base": ratio}
    print(f"table FASTSIM, 16 patch slots of 20 x 20, {args.rounds} interleaved rounds; "
          f"load average {load0[0]:.1f} -> {load1[0]:.1f}")
    print_table(["variant", "wall µs", "cpu µs", "÷ base (paired)"], rows)
    path = write_json("bench_table_friction", {"rounds": args.rounds, "load_average": [load0[0], load1[0]],
                                               "results": results})
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
