"""NORM against its FFT floor and against CONTACT's figures, with the NORM of an earlier
revision side by side.

The patch of CONTACT's ``tractcurv`` case (railti/data/cases/tractcurv.toml: a/b = 0.5,
106.7 kN, G = 82 GPa, the grid over ±1.1 × the semi-axes, force prescribed) on its own 48 × 44
grid and on 40², 80², 160², 320², 512² elements. Per grid, in one run and interleaved (one call
of each in turn, so a change of the machine's load hits all of them alike):

* railti's NORM: median wall time and CPU time of the process of a cold solve (no warm start)
  after a warm-up solve (JIT compilation, kernel spectra and work arrays are not timed), and
  its CG iterations;
* the FFT floor: iterations × one forward/backward real FFT pair of the zero-padded grid
  (SciPy's pocketfft, one thread, output arrays kept: the cheapest pair of the padded size) —
  the least an FFT-based CG with one product per iteration can cost;
* the baseline: NORM as of git revision ``--baseline`` (default 36d71cb, the end of session
  8), its three modules (kernels/norm_cg.py, kernels/convolution.py,
  model/contact/normal/norm.py) read from git into a package of their own;
* CONTACT's time for the same problem, as measured by others on this machine kind (issue 15:
  CONTACT rev 2707, gfortran + MKL, one thread, load average ≈ 2; none given for 512²).

With ``--busy`` each grid is timed again with a busy Python loop started by this script as a
second job on the 2-core machine. The load average is recorded with every row. The JSON also
records the BLAS thread pools (threadpoolctl) and NORM's CPU time at 160² with them limited to
one thread: NORM calls no BLAS, so the two agree (a BLAS call from 10 000 entries on would spin
the second thread: more CPU time with two). The growth exponents are fitted to the square
grids over the number of elements N (time ∝ N^k). The README's table is printed at the end
(markdown).

    .venv/bin/python benchmarks/bench_norm.py [--sizes 40 80 160] [--busy] [--no-baseline]

Writes benchmarks/results/bench_norm.json.
"""

from __future__ import annotations

import argparse
import contextlib
import statistics
import subprocess
import sys
import time
from importlib import resources

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from _common import print_table, write_json  # noqa: E402

from railti.io.contact_case import contact_case_from_text  # noqa: E402
from railti.kernels.convolution import padded_shape  # noqa: E402
from railti.model.contact.grid import Grid  # noqa: E402
from railti.model.contact.normal.norm import solve_normal  # noqa: E402
from railti.model.contact.single import solve_hertz  # noqa: E402

#: CONTACT's NORM times [ms] on this patch (issue 15, measured by others, not in this run)
CONTACT_MS = {(48, 44): 4.0, (40, 40): 2.25, (80, 80): 20.0, (160, 160): 60.0, (320, 320): 260.0}


def _interleaved(fns: dict, min_time: float, max_rounds: int = 400) -> dict:
    """Each fn's wall time [s] (median, minimum) and CPU time of the process [s] (median),
    called in turn (one call of each per round) for rounds filling ``min_time``, after one
    warm-up call each. On a machine with more runnable jobs than cores the wall time includes
    the waits for a core; the CPU time does not."""
    for fn in fns.values():
        fn()
    wall: dict = {k: [] for k in fns}
    cpu: dict = {k: [] for k in fns}
    start = time.perf_counter()
    rounds = 0
    while rounds < max_rounds and (time.perf_counter() - start < min_time or rounds < 3):
        for k, fn in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            fn()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
        rounds += 1
    return {k: {"median": statistics.median(wall[k]), "min": min(wall[k]),
                "cpu": statistics.median(cpu[k]), "repeats": rounds} for k in fns}


def _timed(fn, min_time: float, max_repeats: int = 200) -> dict:
    """:func:`_interleaved` of one function."""
    return _interleaved({"fn": fn}, min_time, max_repeats)["fn"]


def baseline_norm(rev: str, package: str = "_norm_baseline"):
    """The module ``norm`` of NORM as of git revision ``rev`` (its norm.py, norm_cg.py and
    convolution.py read with ``git show`` into ``package`` in a temporary directory, their
    imports of each other redirected there; everything else is the current railti's), or
    None with the reason when git or the revision is not at hand."""
    import importlib
    import tempfile
    from pathlib import Path

    files = {"norm_cg": "railti/kernels/norm_cg.py", "convolution": "railti/kernels/convolution.py",
             "norm": "railti/model/contact/normal/norm.py"}
    repo = Path(__file__).resolve().parent.parent
    root = Path(tempfile.mkdtemp(prefix="bench_norm_"))
    (root / package).mkdir()
    (root / package / "__init__.py").write_text("")
    for name, path in files.items():
        try:
            src = subprocess.run(["git", "-C", str(repo), "show", f"{rev}:{path}"], check=True,
                                 capture_output=True, text=True).stdout
        except (OSError, subprocess.CalledProcessError) as exc:
            return None, f"git show {rev}:{path}: {exc}"
        for module in ("norm_cg", "convolution"):
            src = src.replace(f"railti.kernels.{module}", f"{package}.{module}")
        src = src.replace("from railti.kernels import norm_cg", f"from {package} import norm_cg")
        (root / package / f"{name}.py").write_text(src)
    sys.path.insert(0, str(root))  # Taichi reads the kernels' source from these files
    return importlib.import_module(f"{package}.norm"), None


def fft_pair(shape: tuple[int, int]):
    """One forward/backward real 2-D FFT pair of the padded grid of ``shape``: pocketfft, one
    thread, into kept arrays, the inverse as its two axis passes in place (pocketfft's 2-D
    inverse first copies its input: ~9 ms more at 640² on this machine, fresh pages)."""
    from scipy.fft._pocketfft import pypocketfft as pocketfft

    mx, my = padded_shape(shape)
    a = np.random.default_rng(0).random((mx, my))
    spec = pocketfft.r2c(a, (0, 1), True, 0, None, 1)
    back = np.empty_like(a)

    def pair():
        pocketfft.r2c(a, (0, 1), True, 0, spec, 1)
        pocketfft.c2c(spec, (0,), False, 0, spec, 1)
        pocketfft.c2r(spec, (1,), my, False, 0, back, 1)
    return pair


class Load:
    """A busy Python loop in a second process while the context is open."""

    def __enter__(self):
        self.proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        time.sleep(0.2)
        return self

    def __exit__(self, *exc):
        self.proc.kill()
        self.proc.wait()


def blas_pools() -> list[dict]:
    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return []
    return [{k: pool.get(k) for k in ("user_api", "internal_api", "num_threads", "version")}
            for pool in threadpool_info()]


def measure(grid, gap, case, min_time: float, baseline=None) -> dict:
    """NORM now, the FFT floor of its own iterations and (``baseline``: a norm module) the
    baseline's NORM (``baseline_*`` keys), interleaved in one process."""
    from railti.model.contact.normal import norm

    def solve(module=norm):
        return module.solve_normal(grid, gap, case.material, force=case.normal_force)
    sol = solve()
    fns = {"now": solve, "pair": fft_pair(grid.shape)}
    if baseline is not None:
        old = solve(baseline)
        fns["baseline"] = lambda: solve(baseline)
    load = load_average()
    t = _interleaved(fns, min_time)
    now, f = t["now"], t["pair"]
    floor = sol.iterations * f["median"]
    out = {"norm_ms": now["median"] * 1e3, "norm_min_ms": now["min"] * 1e3, "norm_cpu_ms": now["cpu"] * 1e3,
           "repeats": now["repeats"], "fft_pair_ms": f["median"] * 1e3, "fft_pair_cpu_ms": f["cpu"] * 1e3,
           "floor_ms": floor * 1e3, "floor_cpu_ms": sol.iterations * f["cpu"] * 1e3,
           "ratio": now["median"] / floor, "ratio_cpu": now["cpu"] / (sol.iterations * f["cpu"]),
           "iterations": sol.iterations, "n_contact": sol.n_contact, "pmax_pa": sol.pmax,
           "approach_m": sol.approach, "load_average_1min": load}
    if baseline is not None:
        b = t["baseline"]
        out.update(baseline_norm_ms=b["median"] * 1e3, baseline_norm_cpu_ms=b["cpu"] * 1e3,
                   baseline_iterations=old.iterations, baseline_n_contact=old.n_contact,
                   baseline_same_contact=bool(np.array_equal(old.contact, sol.contact)),
                   baseline_max_pressure_difference_rel=float(np.abs(old.pressure - sol.pressure).max() / sol.pmax),
                   speed_up=b["median"] / now["median"], speed_up_cpu=b["cpu"] / now["cpu"])
    return out


def load_average() -> float:
    """The machine's 1-minute load average (runnable jobs; 2 cores here)."""
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def slope(sizes, times) -> float:
    return float(np.polyfit(np.log(np.asarray(sizes, dtype=float)), np.log(times), 1)[0])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[40, 80, 160, 320, 512])
    parser.add_argument("--no-own-grid", action="store_true", help="skip tractcurv's 48 × 44")
    parser.add_argument("--busy", action="store_true", help="also with a busy second process")
    parser.add_argument("--baseline", default="36d71cb", help="git revision of the baseline NORM")
    parser.add_argument("--no-baseline", action="store_true", help="without the baseline")
    parser.add_argument("--min-time", type=float, default=2.0, help="seconds of rounds per grid")
    parser.add_argument("--name", default="bench_norm", help="results/<name>.json")
    args = parser.parse_args(argv)

    baseline, why = (None, "not asked for") if args.no_baseline else baseline_norm(args.baseline)
    if baseline is None and not args.no_baseline:
        print(f"baseline left out: {why}")
    case = contact_case_from_text(resources.files("railti.data").joinpath("cases/tractcurv.toml").read_text(),
                                  "tractcurv.toml")
    hz = solve_hertz(case)
    sx, sy = case.grid.scale
    shapes = ([] if args.no_own_grid else [(case.grid.nx, case.grid.ny)]) + [(n, n) for n in args.sizes]
    modes = ["alone"] + (["busy"] if args.busy else [])
    load_start = load_average()
    rows = []
    for shape in shapes:
        grid = Grid.centred(sx * hz.a, sy * hz.b, *shape)
        gap = grid.quadratic_gap(hz.A, hz.B)
        row = {"nx": shape[0], "ny": shape[1], "elements": shape[0] * shape[1],
               "contact_ms_by_others": CONTACT_MS.get(shape)}
        for mode in modes:
            with (Load() if mode == "busy" else contextlib.nullcontext()):
                row[mode] = measure(grid, gap, case, args.min_time, baseline)
        rows.append(row)
        print(_line(row, modes), flush=True)

    blas = {"pools": blas_pools()}
    try:
        from threadpoolctl import threadpool_limits

        grid = Grid.centred(sx * hz.a, sy * hz.b, 160, 160)
        gap = grid.quadratic_gap(hz.A, hz.B)
        solve = lambda: solve_normal(grid, gap, case.material, force=case.normal_force)  # noqa: E731
        blas["norm_160_cpu_ms_default"] = _timed(solve, min(args.min_time, 1.0))["cpu"] * 1e3
        with threadpool_limits(limits=1):
            blas["norm_160_cpu_ms_blas_one_thread"] = _timed(solve, min(args.min_time, 1.0))["cpu"] * 1e3
    except ImportError:
        blas["note"] = "threadpoolctl not installed"

    square = [r for r in rows if r["nx"] == r["ny"] and 40 <= r["nx"] <= 512]
    fit = {}
    if len(square) >= 2:
        keys = ("norm_ms", "norm_cpu_ms", "floor_ms", "floor_cpu_ms") + (
            ("baseline_norm_ms", "baseline_norm_cpu_ms") if baseline else ())
        for mode in modes:
            for key in keys:
                fit[f"{key[:-3]}_exponent_{mode}"] = slope([r["elements"] for r in square],
                                                           [r[mode][key] for r in square])
    headers = ["grid", "mode", "NORM ms", "NORM CPU ms", "FFT floor ms", "ratio", "ratio CPU",
               "CONTACT ms (by others)", "CG its", "baseline CPU ms", "baseline its", "speed-up CPU"]
    table = [[f"{r['nx']}x{r['ny']}", mode, r[mode]["norm_ms"], r[mode]["norm_cpu_ms"], r[mode]["floor_ms"],
              r[mode]["ratio"], r[mode]["ratio_cpu"],
              "-" if r["contact_ms_by_others"] is None else r["contact_ms_by_others"],
              r[mode]["iterations"], r[mode].get("baseline_norm_cpu_ms", "-"), r[mode].get("baseline_iterations", "-"),
              r[mode].get("speed_up_cpu", "-")] for r in rows for mode in modes]
    print()
    print_table(headers, table)
    print("growth (N = elements, 40² to 512²):", ", ".join(f"{k} = {v:.2f}" for k, v in fit.items()))
    print("BLAS:", blas)
    load_end = load_average()
    print(f"load average (1 min): {load_start:.2f} at the start, {load_end:.2f} at the end")
    for mode in modes:
        print(f"\nREADME table, {mode}" + (" (with a busy second process)" if mode == "busy" else "") + ":")
        print(readme_table(rows, mode, baseline is not None, args.baseline))
    out = write_json(args.name, {
        "rows": rows, "fit": fit, "blas": blas, "load_average_at_start": load_start,
        "load_average_at_end": load_end, "baseline_revision": None if baseline is None else args.baseline,
        "contact_source": "issue 15: CONTACT rev 2707 (gfortran + MKL, one thread), measured by "
                          "others on this machine kind at load average ≈ 2; not measured here",
        "problem": {"case": "tractcurv", "force_N": case.normal_force, "grid_scale": [sx, sy]}})
    print(f"written: {out}")


def readme_table(rows: list[dict], mode: str, baseline: bool, rev: str) -> str:
    """The README's table of one mode (markdown): medians of the CPU time of the process (on a
    machine with more runnable jobs than cores the wall time mostly waits for a core; alone,
    a one-thread solve's CPU time is its wall time), the wall-clock ratio beside."""
    head = ["grid", "CONTACT (by others)", "railti NORM (CPU)", "FFT floor (CPU)", "ratio to floor",
            "ratio to CONTACT", "CG its"] + ([f"NORM at {rev} (CPU)"] if baseline else []) + [
            "wall: NORM / floor", "load"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        m, contact = r[mode], r["contact_ms_by_others"]
        cells = [f"{r['nx']}×{r['ny']}", "–" if contact is None else f"{contact:g} ms",
                 f"{m['norm_cpu_ms']:.3g} ms", f"{m['floor_cpu_ms']:.3g} ms", f"{m['ratio_cpu']:.2f}",
                 "–" if contact is None else f"{m['norm_cpu_ms'] / contact:.2f}", str(m["iterations"])]
        if baseline:
            cells.append(f"{m['baseline_norm_cpu_ms']:.3g} ms ({m['baseline_iterations']} its)")
        cells += [f"{m['norm_ms']:.3g} / {m['floor_ms']:.3g} ms = {m['ratio']:.2f}", f"{m['load_average_1min']:.1f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _line(row, modes):
    parts = [f"{row['nx']:>4}x{row['ny']:<4}"]
    for mode in modes:
        m = row[mode]
        parts.append(f"{mode}: NORM {m['norm_ms']:8.2f} ms (min {m['norm_min_ms']:.2f}, CPU "
                     f"{m['norm_cpu_ms']:.2f}), floor {m['floor_ms']:7.2f} ms (CPU {m['floor_cpu_ms']:.2f}), "
                     f"ratio {m['ratio']:.2f} (CPU {m['ratio_cpu']:.2f}), {m['iterations']} it"
                     + (f"; baseline {m['baseline_norm_ms']:.2f} ms (CPU {m['baseline_norm_cpu_ms']:.2f}), "
                        f"{m['baseline_iterations']} it, "
                        f"dp {m['baseline_max_pressure_difference_rel']:.1e} pmax, same contact "
                        f"{m['baseline_same_contact']}" if "baseline_norm_ms" in m else "")
                     + f", load {m['load_average_1min']:.1f}")
    contact = row["contact_ms_by_others"]
    parts.append(f"CONTACT {contact} ms" if contact is not None else "CONTACT -")
    return " | ".join(parts)


if __name__ == "__main__":
    main()
