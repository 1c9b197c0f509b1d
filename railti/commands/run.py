"""Run a vehicle over a track: the coupled vehicle–track–contact simulation (SI units).

Without a scenario file, runs the built-in default: the Manchester benchmark coach at
30 m/s over 100 m of tangent track with ERRI low-level irregularities and a 5 m corrugated
section (60 mm wavelength, 20 µm amplitude), Hertz + FASTSIM contact, flexible track.
See railti/data/scenarios/default.toml for every key.

Outputs: an HDF5 file (--out) with /time, /vehicle/q, /vehicle/qd, /contact/force,
/contact/creepage, /contact/position, /contact/normal, /contact/y_over_q,
/contact/in_contact, /contact/patch/pressure (every [output] patch_every steps),
/contact/frictional_power (per patch), /rail/deflection, and with a [wear] table the rails' and
wheels' wear maps under /wear (railti/model/run/wear.py; the JSON adds "wear"), with
[temperature] / [subsurface] each recorded patch's surface temperatures of both bodies and the
subsurface maxima (/contact/patch/temperature, max_*, …, and in /contact/exact_patch; only on
the recorded steps); a Rerun recording (--rerun FILE.rrd, every --rerun-every steps; open it
with `rerun FILE.rrd`); and a run summary: the assessment after EN 14363:2016
(railti.model.run.evaluation: ΣY_2m against Prud'homme, Y/Q against Nadal with the wheel
profile's flange angle, ΔQ/Q0, quasi-static forces in curves, car-body accelerations,
suspension, contact positions; maxima after [run] settling_distance with their time and
distance), the maximum Y/Q and pressure over every step, lift-off and derailment flags, the
set-up (tables and the start) and the wall time per simulated second. `railti show FILE.h5`
prints it again from the HDF5 file.

Progress: a bar when standard output is a terminal; otherwise (a log, CI) one line on
standard error every PROGRESS_SECONDS (5 s): steps, distance, elapsed and remaining time.

--json prints one strict JSON object (no NaN/Infinity). Undefined values are null:
wall_time_per_simulated_second when no time was simulated (a run stopped at step 0), max_y_over_q,
max_y_over_q_wheel and max_pressure_pa when no step was evaluated. An output file that is the
scenario file, --out and --rerun naming the same file, or an output in a missing folder, is
refused before any set-up; so is an output that exists (unless --force) or that another run is
writing (a lock file FILE.lock beside it names that run). A full disk ends the run with exit
status 4 and a one-line message; the HDF5 file then holds every block of steps written before.
SIGTERM stops the run as Ctrl-C does (outputs closed, exit status 143; 130 for Ctrl-C).
"""

HELP = "coupled vehicle-track-contact simulation of a scenario (HDF5 / Rerun outputs)"


def add_arguments(parser) -> None:
    from railti.io.run_outputs import RUN_OUTPUTS

    parser.add_argument("scenario", nargs="?", help="scenario TOML file (default: the built-in scenario)")
    for output in RUN_OUTPUTS:
        parser.add_argument(output.option, metavar=output.metavar, help=output.help)
        for s in output.settings:
            parser.add_argument(s.option, metavar=s.metavar, type=int, default=None, help=s.help)
    parser.add_argument("--force", action="store_true",
                        help="replace output files that exist (a file another run is writing is never replaced)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI) and nothing else")


def run(args) -> int:
    from railti.commands._checks import claim_outputs
    from railti.io.run_outputs import RUN_OUTPUTS

    for output in RUN_OUTPUTS:
        output.check_settings(args)
    paths = {output.option: output.path(args) for output in RUN_OUTPUTS}
    with claim_outputs({"the scenario": args.scenario}, paths, force=args.force):  # until closed
        return _run(args)


def _run(args) -> int:
    import sys

    from railti.commands._checks import print_json
    from railti.io.run_outputs import RUN_OUTPUTS
    from railti.io.scenario_file import load_scenario
    from railti.model.run.observer import Observers
    from railti.model.run.simulation import Simulation

    scenario = load_scenario(args.scenario)
    sim = Simulation(scenario)
    # the run opens the recorders and closes them, also when it stops early
    recorders = [output.recorder_for(args) for output in RUN_OUTPUTS if output.path(args)]
    wear = None
    if scenario.wear is not None:   # after the HDF5 recorder: it adds /wear once that has closed
        from railti.model.run.wear import WearRecorder

        wear = WearRecorder(scenario.wear, args.out)
        recorders.append(wear)
    recorders = Observers(recorders)
    bar = sys.stdout.isatty() and not args.json
    summary = _run_with_progress(sim, recorders) if bar else sim.run(recorders, ProgressLines(sim))
    out = summary_json(summary)
    out.update(scenario=scenario.name, source=scenario.source, time_step_s=sim.dt,
               step_limit_s=sim.step_limit, setup_s=sim.setup_seconds,
               outputs={output.key: output.path(args) for output in RUN_OUTPUTS})
    if wear is not None:
        out["wear"] = wear.summary()
    if summary.error is not None:
        out["exit_status"] = 3        # the status of the SolverError raised below
    if args.json:
        print_json(out)
    else:
        _print_summary(summary, sim, args)
    if summary.error is not None:
        raise sim.error
    return 0


def __getattr__(name: str):
    """``Hdf5Recorder`` lived here before :mod:`railti.io.hdf5_run` took it: imported on first
    use, so that old imports work and ``railti --help`` does not load h5py."""
    if name == "Hdf5Recorder":
        from railti.io.hdf5_run import Hdf5Recorder

        return Hdf5Recorder
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# -- progress and summary --------------------------------------------------------------------

def summary_json(summary) -> dict:
    """``summary.as_dict()`` with the undefined values as None: the wall time per simulated
    second of a run that simulated no time (it is wall / 0), and the maxima over steps (Y/Q starts at -inf,
    the pressure at 0) when no step was evaluated."""
    out = summary.as_dict()
    if not summary.simulated_time > 0.0:
        out["wall_time_per_simulated_second"] = None
    if summary.max_y_over_q == float("-inf"):       # no step evaluated: the maxima are undefined
        out.update(max_y_over_q=None, max_y_over_q_wheel=None, max_pressure_pa=None)
    return out


def _run_with_progress(sim, observer):
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    n = sim.scenario.n_steps
    dt, v = sim.dt, sim.vehicle.speed
    with Progress(TextColumn("[bold]railti run"), BarColumn(), TextColumn("{task.fields[info]}"),
                  TimeRemainingColumn(), transient=True) as bar:
        task = bar.add_task("run", total=n, info="set-up (contact tables, equilibrium)")

        def progress(k, total, wall):
            if k % 50 and k != total:
                return
            t = k * dt
            bar.update(task, completed=k,
                       info=f"{t * v:7.2f} m  {v:.1f} m/s  {wall / t:6.1f} s wall per simulated s")

        return sim.run(observer, progress)


PROGRESS_SECONDS = 5.0


class ProgressLines:
    """``progress(step, n_steps, wall)`` of :meth:`Simulation.run` for a standard output that
    is not a terminal: one line on standard error every :data:`PROGRESS_SECONDS` of wall time
    (and at the last step) with the steps, the distance, the elapsed and the remaining time
    (at the pace so far)."""

    def __init__(self, sim, stream=None, every: float | None = None):
        import sys

        self.sim = sim
        self.stream = stream or sys.stderr
        self.every = PROGRESS_SECONDS if every is None else every
        self.next = self.every

    def __call__(self, k: int, total: int, wall: float) -> None:
        if wall < self.next and k != total:
            return
        self.next = wall + self.every
        sim = self.sim
        left = wall / k * (total - k) if k else float("nan")
        print(f"railti run: step {k}/{total} ({100.0 * k / total:.0f} %), {k * sim.dt * sim.vehicle.speed:.2f} "
              f"of {total * sim.dt * sim.vehicle.speed:.2f} m, {wall:.0f} s elapsed, about {left:.0f} s left",
              file=self.stream, flush=True)


def _print_summary(summary, sim, args) -> None:
    from rich.console import Console
    from rich.table import Table

    from railti.commands._summary import evaluation_rows

    s = summary
    table = Table(title=f"railti run: {sim.scenario.name}", show_header=False)
    table.add_row("simulated", f"{s.distance:.2f} m, {s.simulated_time:.4g} s, {s.steps} steps of {sim.dt:.3g} s")
    for label, text in evaluation_rows(s.evaluation):
        table.add_row(label, text)
    flag = "[red]ABOVE[/red]" if s.derailment else "below"
    if s.max_y_over_q == float("-inf"):
        table.add_row("max Y/Q, every step", f"no step evaluated; Nadal limit {s.nadal_limit:.3f}")
    else:
        table.add_row("max Y/Q, every step", f"{s.max_y_over_q:.3f} ({s.max_y_over_q_wheel}; unfiltered, the start "
                                             f"included); Nadal limit {s.nadal_limit:.3f}: {flag}")
    exact = sim.scenario.contact.exact_wheelsets
    if exact:
        c = sim.scenario.contact
        table.add_row("exact contact", f"NORM + transient TANG on wheelset(s) {', '.join(str(i + 1) for i in exact)}, "
                                       f"{c.exact_element_size * 1e3:g} mm elements, {c.exact_substeps} TANG step(s) "
                                       "per time step; the others from the table")
    table.add_row("max pressure", f"{s.max_pressure / 1e6:.0f} MPa (Hertz p0{'; NORM pmax on exact wheels' if exact else ''})")
    table.add_row("lift-off", f"yes, {s.lift_off_steps} steps" if s.lift_off else "no")
    table.add_row("derailment (Nadal)", "yes" if s.derailment else "no")
    table.add_row("wall time", f"{s.wall_time:.1f} s (+ {sim.setup_seconds:.1f} s set-up: contact tables and the "
                               "start); " + (f"{s.wall_per_simulated_second:.1f} s of wall time per simulated second"
                                             if s.simulated_time > 0 else "no time simulated"))
    table.add_row("by stage", ", ".join(f"{k} {v:.1f} s" for k, v in s.stages.items()))
    if s.start:
        table.add_row("start (in set-up)", s.start)
    if sim.step_limit:
        table.add_row("step limits", ", ".join(f"{k} {v:.3g}" for k, v in sim.step_limit.items()))
    from railti.io.run_outputs import RUN_OUTPUTS

    for output in RUN_OUTPUTS:
        if output.path(args):
            table.add_row(output.label, output.summary(output.path(args)))
    if s.error:
        table.add_row("[red]stopped[/red]", s.error)
    Console().print(table)
