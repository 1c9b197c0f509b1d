"""`railti run` with exact contact on one wheelset: time per step, by exact stage and by call, now and before.

The default scenario with NORM + transient TANG on wheelset 1 (0.5 mm elements, one TANG step
per time step; the other wheelsets Hertz + FASTSIM from the tables, flexible track): bench_run.py's
exact configuration. Timed after a warm-up run (Taichi JIT, kernel spectra, contact tables) over
``--steps`` steps, from step ``--skip`` on (step 0 settles the tractions in steady rolling, a
cost of the start, not of a step). Per configuration, in this process: wall and CPU time per
step (CPU time of the process: what the 8 helpers sharing the 2 cores inflate least), the exact
stages per step (search + gap grids, NORM, TANG: wall time of ExactContact.exact_times) and the
mean NORM iterations and TANG Newton steps / GMRES mat-vecs per solve.

Configurations, alternated ``--rounds`` times (the fastest round by CPU time kept):

* "now": the code as it is;
* "before": the exact path as it was at ``--base`` (default 36d71cb, session 9's start): its
  ``krylov.py``, ``tang_solver.py``, ``tang.py`` and ``exact_wheelsets.py`` read from git and
  executed in this process beside the present modules (the same kernels, NORM and run around
  them);
* "table": the default scenario without exact wheelsets (Hertz + FASTSIM tables for all):
  what the exact contact replaces.

Then one more run of "now" with the exact path's functions wrapped (:class:`Parts`): CPU time
per step of each part, exclusive of the parts it calls, and the calls per step and CPU per
call (the FFT mat-vecs and preconditioner solves of TANG: the floor of its present method).
The wrappers cost ~1 µs per call (a few % of the step), so that table is read for its shares.

Also: the largest difference of the exact wheels' forces between "now" and "before" over the
timed steps, relative to μ N, and of the recorded exact patch fields (pressure, tractions) over
the last steps relative to their largest value (the run's solver tolerances, 1e-6 / 1e-4, bound
them). Target (issue 15 item 3): exact contact on one wheelset <= 3.5 ms per step.

    .venv/bin/python benchmarks/bench_exact.py [--steps 300] [--rounds 2] [--base 36d71cb]

Writes benchmarks/results/bench_exact.json.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
import types
from collections import Counter, defaultdict
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import print_table, write_json  # noqa: E402
from bench_norm import load_average  # noqa: E402

from railti.io.scenario_file import load_scenario  # noqa: E402
from railti.model.run.simulation import Simulation  # noqa: E402

WARM_UP = 30
ROOT = Path(__file__).resolve().parent.parent
FIELDS_KEPT = 10          # last steps whose recorded patch fields are compared
BEFORE_FILES = {"krylov": "railti/model/contact/tangential/krylov.py",
                "tang_solver": "railti/model/contact/tangential/tang_solver.py",
                "tang": "railti/model/contact/tangential/tang.py",
                "exact_wheelsets": "railti/model/wheel_rail/exact_wheelsets.py"}


def scenario(exact: bool):
    sc = load_scenario()
    contact = replace(sc.contact, exact_wheelsets=(0,) if exact else (), exact_element_size=5e-4)
    return replace(sc, contact=contact)


def _module_at(commit: str, path: str, name: str) -> types.ModuleType:
    """The module of ``path`` as of ``commit`` (git show), executed as module ``name``."""
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:{path}"], check=True,
                         capture_output=True, text=True).stdout
    mod = types.ModuleType(name)
    mod.__file__ = f"{commit}:{path}"
    sys.modules[name] = mod       # (dataclasses look their module up)
    exec(compile(src, mod.__file__, "exec"), mod.__dict__)
    return mod


class Before:
    """The exact path of ``commit`` while the context is open: its TANG entry (solve_transient
    with its own window, set-up and active-set solver), its solve_exact_wheels (search, grids,
    gap tables, NORM and TANG glue) and its ExactContact.evaluate_step."""

    def __init__(self, commit: str):
        self.commit = commit
        krylov = _module_at(commit, BEFORE_FILES["krylov"], "railti_before.krylov")
        solver = _module_at(commit, BEFORE_FILES["tang_solver"], "railti_before.tang_solver")
        solver.gmres = krylov.gmres
        self.tang = _module_at(commit, BEFORE_FILES["tang"], "railti_before.tang")
        self.tang.solve_active_set = solver.solve_active_set
        self.wheelsets = _module_at(commit, BEFORE_FILES["exact_wheelsets"], "railti_before.exact_wheelsets")

    def __enter__(self):
        from railti.model.contact.tangential import tang
        from railti.model.wheel_rail import exact_wheelsets as ew

        self._saved = tang.solve_transient, ew.solve_exact_wheels, ew.ExactContact.evaluate_step
        tang.solve_transient = self.tang.solve_transient
        ew.solve_exact_wheels = self.wheelsets.solve_exact_wheels
        ew.ExactContact.evaluate_step = self.wheelsets.ExactContact.evaluate_step
        return self

    def __exit__(self, *exc):
        from railti.model.contact.tangential import tang
        from railti.model.wheel_rail import exact_wheelsets as ew

        tang.solve_transient, ew.solve_exact_wheels, ew.ExactContact.evaluate_step = self._saved


class _Patched:
    """Attributes (owner, name) replaced by wrap(name, original) while the context is open."""

    def __init__(self, targets, wrap):
        self.targets, self.wrap = targets, wrap

    def __enter__(self):
        self._saved = [(owner, name, getattr(owner, name)) for owner, name, _label in self.targets]
        for (owner, name, label), (_o, _n, fn) in zip(self.targets, self._saved):
            setattr(owner, name, self.wrap(label, fn))
        return self

    def __exit__(self, *exc):
        for owner, name, fn in self._saved:
            setattr(owner, name, fn)


class Counts(_Patched):
    """NORM iterations and TANG Newton steps / mat-vecs of the exact solves (wrapping the
    solvers' entry points the exact wheelsets call, in ``tang_modules``)."""

    def __init__(self, tang_modules):
        from railti.model.wheel_rail import exact_wheelsets

        self.norm, self.newton, self.gmres = [], [], []
        targets = [(exact_wheelsets.norm, "solve_normal", "norm")]
        targets += [(m, "solve_active_set", "tang") for m in tang_modules]
        super().__init__(targets, self._counted)

    def _counted(self, label, fn):
        def counted(*args, **kw):
            out = fn(*args, **kw)
            if label == "norm":
                self.norm.append(out.iterations)
            else:
                self.newton.append(out[3])
                self.gmres.append(out[4])
            return out
        return counted


class Parts(_Patched):
    """CPU time (process time) of the exact path's parts, each exclusive of the wrapped parts
    it calls, and their calls."""

    def __init__(self):
        from railti.kernels import gap
        from railti.kernels.tang_operators import BlockToeplitz, PeriodicBlockInverse, StripPreconditioner
        from railti.model.contact.tangential import tang, tang_solver
        from railti.model.wheel_rail import exact_wheelsets as ew

        self.exclusive, self.calls = defaultdict(float), Counter()
        self._stack: list[float] = []
        super().__init__([
            (ew.ExactContact, "evaluate_step", "exact step: table look-up, totals, correction"),
            (ew, "ContactSearch", "contact search (locus kernel)"),
            (ew, "combine", "patches from the search (combine)"),
            (ew, "_plan", "grid plan per patch"),
            (ew, "_gaps", "gap grids: rows, boxes"),
            (ew, "_tables", "gap grids: surface tables (irregularities)"),
            (gap, "gap_patches", "gap grids: gap kernel"),
            (ew, "_normal", "NORM: warm start, edge check"),
            (ew.norm, "solve_normal", "NORM solve"),
            (ew, "_tangential", "TANG glue: creepage, forces"),
            (ew, "_previous_traction", "TANG warm start (last tractions on the grid)"),
            (tang, "solve_transient", "TANG set-up: window, W, B p_prev, result"),
            (tang, "solve_active_set", "TANG Newton loop: partition updates"),
            (tang_solver, "_newton_step", "TANG Newton step set-up"),
            (tang_solver, "gmres", "TANG GMRES: Arnoldi, mat-vec glue"),
            (BlockToeplitz, "apply_at", "TANG FFT mat-vec (block Toeplitz)"),
            (PeriodicBlockInverse, "solve", "TANG FFT preconditioner (periodic inverse)"),
            (StripPreconditioner, "__call__", "TANG strip preconditioner kernel"),
        ], self._timed)

    def _timed(self, label, fn):
        def timed(*args, **kw):
            t0 = time.process_time()
            self._stack.append(0.0)
            try:
                return fn(*args, **kw)
            finally:
                dt = time.process_time() - t0
                inner = self._stack.pop()
                self.exclusive[label] += dt - inner
                self.calls[label] += 1
                if self._stack:
                    self._stack[-1] += dt
        return timed


def run(sim, y0, steps: int, skip: int, tang_modules, parts: Parts | None = None) -> dict:
    """One run of ``steps`` steps; times from step ``skip`` on (with ``parts``: its figures
    from then on too)."""
    mark = {}

    def progress(step, _n, _wall):
        if step == skip:
            ex = getattr(sim.contact, "exact_times", None)
            mark.update(cpu=time.process_time(), wall=time.perf_counter(),
                        exact=None if ex is None else (ex.geometry, ex.normal, ex.tangential))
            if parts is not None:
                parts.exclusive.clear()
                parts.calls.clear()

    forces, fields = [], []

    def observe(record):
        f = getattr(sim.contact, "exact", {})
        if f:
            forces.append(np.array([f[(0, c)].force for c in (0, 1)]))
            pf = sim.contact.patch_fields()
            fields.append({(c, k): (p.pressure.copy(), p.px.copy(), p.py.copy())
                           for (_i, c), patches in pf.items() for k, p in enumerate(patches)})
            del fields[:-FIELDS_KEPT]

    with Counts(tang_modules) as counts:
        if parts is None:
            summary = sim.run(observer=observe, progress=progress, y0=y0, n_steps=steps)
        else:
            with parts:
                summary = sim.run(observer=observe, progress=progress, y0=y0, n_steps=steps)
        cpu, wall = time.process_time(), time.perf_counter()
    assert summary.error is None, summary.error
    n = steps - skip
    out = {"steps": n, "cpu_ms_per_step": (cpu - mark["cpu"]) / n * 1e3,
           "wall_ms_per_step": (wall - mark["wall"]) / n * 1e3, "load_average_1min": load_average()}
    ex = getattr(sim.contact, "exact_times", None)
    if ex is not None and mark["exact"] is not None:
        g, nn, t = (now - then for now, then in zip((ex.geometry, ex.normal, ex.tangential), mark["exact"]))
        k = 2 * skip      # solves of the skipped steps (two wheels each; step 0 settles more)
        out.update(search_gap_ms=g / n * 1e3, norm_ms=nn / n * 1e3, tang_ms=t / n * 1e3,
                   norm_iterations=float(np.mean(counts.norm[k:])), tang_newton=float(np.mean(counts.newton[-2 * n:])),
                   tang_gmres=float(np.mean(counts.gmres[-2 * n:])))
        out["forces"] = np.array(forces[-n:])
        out["fields"] = fields
    return out


def field_change(now: list[dict], old: list[dict]) -> float:
    """Largest |difference| of the recorded patch fields over the kept steps, relative to the
    field's largest value (inf when the patches differ in number or shape)."""
    worst = 0.0
    for a, b in zip(now, old):
        if a.keys() != b.keys():
            return float("inf")
        for key in a:
            for x, y in zip(a[key], b[key]):
                if x.shape != y.shape:
                    return float("inf")
                worst = max(worst, float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300)))
    return worst


def parts_table(parts: Parts, n: int, cpu_ms: float) -> tuple[list[list], dict]:
    rows, out = [], {}
    total = 0.0
    for label in parts.exclusive:
        ms = parts.exclusive[label] / n * 1e3
        calls = parts.calls[label] / n
        total += ms
        rows.append([label, ms, calls, ms / calls * 1e3 if calls else 0.0])
        out[label] = {"cpu_ms_per_step": ms, "calls_per_step": calls}
    rows.sort(key=lambda r: -r[1])
    rows.append(["rest of the step (vehicle, track, table wheels, output)", cpu_ms - total, "-", "-"])
    out["rest of the step"] = {"cpu_ms_per_step": cpu_ms - total}
    return rows, out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--skip", type=int, default=10)
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--base", default="36d71cb", help="commit of the 'before' exact path")
    parser.add_argument("--name", default="bench_exact")
    args = parser.parse_args(argv)

    from railti.model.contact.tangential import tang

    load_start = os.getloadavg()
    before = Before(args.base)
    modules = {"now": [tang], "before": [before.tang], "table": []}
    sims = {}
    for name in ("now", "before", "table"):
        sim = Simulation(scenario(name != "table"))
        y0 = sim.initial_state()
        if name == "before":
            with before:
                sim.run(y0=y0, n_steps=WARM_UP)
        else:
            sim.run(y0=y0, n_steps=WARM_UP)
        sims[name] = (sim, y0)
    best: dict = {}
    for r in range(args.rounds):
        for name in (("now", "before", "table") if r % 2 == 0 else ("table", "before", "now")):
            sim, y0 = sims[name]
            if name == "before":
                with before:
                    res = run(sim, y0, args.steps, args.skip, modules[name])
            else:
                res = run(sim, y0, args.steps, args.skip, modules[name])
            print(f"round {r}: {name:6s} CPU {res['cpu_ms_per_step']:.2f} ms/step, wall {res['wall_ms_per_step']:.2f}"
                  f" (load {res['load_average_1min']:.1f})", flush=True)
            if name not in best or res["cpu_ms_per_step"] < best[name]["cpu_ms_per_step"]:
                best[name] = res
    now, old = best["now"], best["before"]
    mu_n = sims["now"][0].scenario.contact.mu * np.abs(now["forces"][..., 2]).max()
    force_change = float(np.abs(now["forces"] - old["forces"]).max() / mu_n)
    fields_change = field_change(now["fields"], old["fields"])
    rows = []
    for name in ("now", "before", "table"):
        r = best[name]
        rows.append([name, r["cpu_ms_per_step"], r["wall_ms_per_step"], r.get("search_gap_ms", "-"),
                     r.get("norm_ms", "-"), r.get("tang_ms", "-"), r.get("norm_iterations", "-"),
                     r.get("tang_newton", "-"), r.get("tang_gmres", "-")])
    print()
    print_table(["configuration", "CPU ms/step", "wall ms/step", "search+gap ms", "NORM ms", "TANG ms",
                 "NORM its", "TANG Newton", "TANG GMRES"], rows)
    table_cpu = best["table"]["cpu_ms_per_step"]
    print(f"now / before (CPU per step): {now['cpu_ms_per_step'] / old['cpu_ms_per_step']:.2f}; exact part "
          f"(over the table run) now {now['cpu_ms_per_step'] - table_cpu:.2f}, before "
          f"{old['cpu_ms_per_step'] - table_cpu:.2f} ms/step CPU (ratio "
          f"{(now['cpu_ms_per_step'] - table_cpu) / (old['cpu_ms_per_step'] - table_cpu):.2f}); forces now vs "
          f"before: max {force_change:.1e} μN; recorded patch fields (last {FIELDS_KEPT} steps): max {fields_change:.1e}"
          " of their largest value")

    parts = Parts()
    sim, y0 = sims["now"]
    res = run(sim, y0, args.steps, args.skip, modules["now"], parts)
    prow, pjson = parts_table(parts, res["steps"], res["cpu_ms_per_step"])
    print(f"\n'now' by part, CPU per step with the wrappers: {res['cpu_ms_per_step']:.2f} ms "
          f"(load {res['load_average_1min']:.1f}); each part exclusive of the parts it calls")
    print_table(["part", "CPU ms/step", "calls/step", "CPU µs/call"], prow)
    print(f"load average (1, 5, 15 min): {', '.join(f'{v:.2f}' for v in load_start)} at the start, "
          f"{', '.join(f'{v:.2f}' for v in os.getloadavg())} at the end")
    for r in best.values():
        r.pop("forces", None)
        r.pop("fields", None)
    path = write_json(args.name, {"configs": best, "before_commit": args.base,
                                  "force_change_now_vs_before_of_mu_n": force_change,
                                  "patch_field_change_now_vs_before": fields_change,
                                  "parts_now": {"cpu_ms_per_step_with_wrappers": res["cpu_ms_per_step"],
                                                "parts": pjson},
                                  "steps": args.steps, "skip": args.skip, "rounds": args.rounds,
                                  "load_average_at_start": list(load_start),
                                  "load_average_at_end": list(os.getloadavg()),
                                  "target_ms_per_step": 3.5})
    print(f"written: {path}")


if __name__ == "__main__":
    main()
