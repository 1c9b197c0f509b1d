"""Corrugation growth on a rail section over many wheel passages (paper §7).

Without CASE the built-in case runs (railti/data/corrugation/default.toml): a braked wheelset
(ξ = +0.002, DESIGN.md §3) at 27 m/s over three sleeper bays of ballasted track with an initial roughness at the ISO 3095
limit, FASTSIM contact and the frictional-power wear law ([campaign] tangential = "exact":
NORM + transient TANG instead). The case's keys:
railti/io/corrugation_case.py (and the README's corrugation section).

Each update: one passage per speed of the mix on the flexible track with discrete sleepers,
the rail's wear map, scaled by the passages of the update (chosen so that the largest change
of the roughness stays below [campaign] max_depth_increment), filtered, added to N_irr.

The passages of an update, one per speed of the traffic mix ([campaign] speeds and weights),
are independent pieces: with several speeds they run on the executor seam of ``railti sweep``
(--executor local, the default: a spawn process pool of --workers processes, at most one per
speed; --executor dask --scheduler tcp://HOST:PORT: a Dask cluster), with results equal to a
run in this process (--workers 1, or a single speed) to rounding.

--rerun F.rrd records the roughness along the rail, the band levels and the traffic [MGT] over
the updates (the timeline "update") and the pressure and slip maps of each update's last passage.
--out F.h5 writes every update (N_irr, wear, passages, the one-third-octave level spectrum in
dB re 1 µm, the growth rate per band) and is the checkpoint: --resume F.h5 continues a killed
campaign from its last completed update (the case is the file's own) and ends as an
uninterrupted run would. --json prints {"speed" [m/s], "pinned_pinned_frequency" [Hz],
"pinned_pinned_wavelength" [m] (per speed), "band_wavelength" [m], "growth_rate" (per update,
per band; "growth_rate_unit": dB per 1000 passages), "peak_wavelength" [m] (the band of the
largest growth over the campaign), "levels" [dB re 1 µm], "updates", "passages", "elapsed_s",
"passage" ("wheelset" or "vehicle": the whole vehicle of railti run, [vehicle]),
"executor" (where the passages ran), "creepage" (per speed: ξ, η, φ [1/m]), "wheel_load" (per
speed: the passage's static wheel load [N]), "curvatures" (per speed: its Hertz contact's A, B
[1/m]), "curve" (null on
tangent track, else its keys and per speed the wheel's steady curving state: creepage, Q, Y
[N], lateral_offset [m], yaw [rad]), "axle_mass" [kg], "tonnage_mgt" (the traffic run [MGT]),
"target_tonnage_mgt" (null without [campaign] tonnage_mgt)}.
"""

HELP = "corrugation growth campaign: roughness growth on a rail section over many passages"


def add_arguments(parser) -> None:
    parser.add_argument("case", nargs="?", help="TOML case file (default: built-in case)")
    parser.add_argument("--out", metavar="F.h5", help="write the campaign (and its checkpoint) to an HDF5 file")
    parser.add_argument("--resume", metavar="F.h5", help="continue the campaign of this file (its case)")
    parser.add_argument("--rerun", metavar="F.rrd", help="Rerun recording: roughness, band levels and traffic over the "
                        "updates, pressure and slip maps of each update's last passage")
    parser.add_argument("--plot", metavar="FILE.png", help="level spectrum per update, growth rate vs wavelength")
    parser.add_argument("--force", action="store_true",
                        help="replace output files that exist (a file another process is writing is never replaced)")
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI) and nothing else")
    from railti.sweep.executors import add_executor_arguments

    add_executor_arguments(parser, "local worker processes for the speeds of the traffic mix "
                                   "(default: one per core, at most one per speed; 1: in this process)")


def run(args) -> int:
    from contextlib import ExitStack

    from railti.commands._checks import check_outputs
    from railti.errors import InputError
    from railti.io.output_lock import OutputClaim, OutputLock
    from railti.io.plot_output import check_figure_path
    from railti.sweep.executors import spec_of_args

    spec = spec_of_args(args)
    if args.resume and (args.case or args.out):
        raise InputError("--resume continues the campaign of its file with that file's case: "
                         "give neither a CASE nor --out with it")
    plot_path = None
    if args.plot:
        check_outputs({"the case": args.case, "--resume": args.resume}, {"--plot": args.plot, "--out": args.out})
        plot_path = check_figure_path(args.plot)
    check_outputs({"the case": args.case, "--resume": args.resume},
                  {"--out": args.out, "--rerun": args.rerun, "--plot": plot_path})

    with ExitStack() as held:      # the outputs claimed (and the resumed file locked) until written
        held.enter_context(OutputClaim({"--out": args.out, "--rerun": args.rerun},   # a figure is replaced
                                       force=getattr(args, "force", False)))
        if args.resume:
            lock = OutputLock(args.resume, "--resume")
            lock.acquire()
            held.callback(lock.release)
        return _campaign(args, plot_path, spec, held)


def _passages(spec, case, held):
    """Who runs an update's passages (:mod:`railti.model.corrugation.traffic`): None (the
    campaign's own model, in this process) when one local worker would run them all, else the
    executor of ``spec`` opened in ``held`` (closed when the command ends)."""
    from railti.model.corrugation.traffic import OnExecutor
    from railti.sweep.executors import cores, open_executor

    if spec.kind == "local" and min(spec.workers or cores(), len(case.speeds)) == 1:
        return None
    opened = held.enter_context(open_executor(spec, len(case.speeds)))
    return OnExecutor(case, opened.executor, opened.threads, opened.description)


def _campaign(args, plot_path, spec, held) -> int:
    """Run (or resume) the campaign of ``args``, its outputs checked and claimed by :func:`run`."""
    import math
    import sys
    import time
    from importlib import resources
    from pathlib import Path

    import numpy as np

    from railti.commands._checks import print_json
    from railti.io.corrugation_case import corrugation_case_from_table
    from railti.io.corrugation_hdf5 import CorrugationWriter, reopen, resume
    from railti.io.toml_table import Table, parse_toml, read_toml
    from railti.model.corrugation.campaign import GROWTH_RATE_UNIT, Campaign

    writer = None
    base = None
    if args.resume:
        text, state, done_records = resume(args.resume)
        source = f"{args.resume} (its case)"
    elif args.case:
        _, text = read_toml(args.case)
        source, base = args.case, Path(args.case).resolve().parent
    else:
        source = "corrugation/default.toml (built-in)"
        text = resources.files("railti.data").joinpath("corrugation/default.toml").read_text("utf-8")
    case = corrugation_case_from_table(Table(parse_toml(text, source), "", source), base)
    passages = _passages(spec, case, held)
    campaign = Campaign(case, passages)
    if args.resume:
        writer = reopen(args.resume, text, campaign, campaign.start(), done_records)
        if campaign.done(state):
            print(f"railti corrugation: {args.resume} is complete ({state.update} updates, "
                  f"{state.passages} passages)", file=sys.stderr)
    else:
        state = campaign.start()
        if args.out:
            writer = CorrugationWriter.create(args.out, text, campaign, state)

    initial_levels = campaign.levels(state.roughness) if not args.resume else None
    recording = None
    if args.rerun:
        from railti.io.corrugation_rerun import CorrugationRecording

        slots = ("p1", "p2") if case.setup.vehicle is not None else ("p1",)
        recording = CorrugationRecording(args.rerun, campaign.x, case.bands, slots)
        recording.add(state.update, campaign.running_line(state.roughness), campaign.levels(state.roughness))
    records = []
    start = time.perf_counter()
    first, first_passages = state.update, state.passages
    quiet = args.json
    target = case.target_passages

    def on_update(record):
        records.append(record)
        if writer is not None:
            writer.add(record)
        if recording is not None:
            recording.add(record.update, campaign.running_line(record.roughness), record.levels,
                          campaign.last_contact, case.tonnage(record.total_passages))
        if not quiet:
            done = record.update - first
            updates_left = case.updates - record.update
            head = f"update {record.update}/{case.updates}"
            if target is not None:        # the updates still needed at this update's pace
                per_update = (record.total_passages - first_passages) / done
                updates_left = min(updates_left, math.ceil((target - record.total_passages) / per_update))
                head = (f"update {record.update}: {case.tonnage(record.total_passages):.4g} of "
                        f"{case.tonnage(target):.4g} MGT")
            left = (time.perf_counter() - start) / done * updates_left
            k = int(np.argmax(record.growth_rate))
            print(f"{head}: {record.passages} passages "
                  f"({record.total_passages} in all), fastest growth {record.growth_rate[k]:+.3g} "
                  f"{GROWTH_RATE_UNIT} at {100 * case.bands[k]:.2f} cm; "
                  f"{record.elapsed:.1f} s, about {left:.0f} s left", flush=True)

    try:
        state = campaign.run(state, on_update)
    finally:
        if recording is not None:
            recording.close()
        if writer is not None:      # every update of the file: a resumed campaign's earlier ones too
            levels_all = np.array(writer.f["/updates/levels"])
            growth_all = np.array(writer.f["/updates/growth_rate"])
            writer.close()
        else:
            levels_all = np.array([r.levels for r in records])
            growth_all = np.array([r.growth_rate for r in records])
    elapsed = time.perf_counter() - start
    if initial_levels is None:
        import h5py
        with h5py.File(args.resume, "r") as g:
            initial_levels = np.array(g["/initial/levels"])
    peak = float(case.bands[int(np.argmax(growth_all.sum(axis=0)))]) if len(growth_all) else None
    f_pp = campaign.pinned_pinned_frequency
    if plot_path:
        from railti.io.corrugation_plot import plot_campaign
        plot_campaign(plot_path, case.bands, initial_levels, levels_all, growth_all, case.speeds, f_pp)
    if args.json:
        print_json({
            "speed": list(case.speeds), "weights": case.weight_fractions.tolist(),
            "passage": "wheelset" if case.setup.vehicle is None else "vehicle",
            "pinned_pinned_frequency": f_pp,
            "pinned_pinned_wavelength": [v / f_pp for v in case.speeds],
            "band_wavelength": case.bands.tolist(), "levels": levels_all.tolist(),
            "growth_rate": growth_all.tolist(), "growth_rate_unit": GROWTH_RATE_UNIT,
            "peak_wavelength": peak, "updates": state.update, "passages": state.passages,
            "elapsed_s": elapsed, "executor": campaign.passages.description,
            "creepage": [list(case.creepage_at(i)) for i in range(len(case.speeds))],
            "wheel_load": [case.static_contact(i).load for i in range(len(case.speeds))],
            "curvatures": [[case.static_contact(i).A, case.static_contact(i).B] for i in range(len(case.speeds))],
            "curve": None if case.curve is None else {**case.curve.as_dict(),
                                                     "states": [c.as_dict() for c in case.curving]},
            "axle_mass": case.axle_mass, "tonnage_mgt": case.tonnage(state.passages),
            "target_tonnage_mgt": None if target is None else case.tonnage(target)})
        return 0
    print(f"pinned-pinned frequency {f_pp:.0f} Hz: V/f_pp = "
          + ", ".join(f"{100 * v / f_pp:.2f} cm at {v:g} m/s" for v in case.speeds))
    if peak is not None:
        print(f"{state.update} updates, {state.passages} passages; largest growth in the "
              f"{100 * peak:.2f} cm band; {elapsed:.1f} s")
    print(f"  traffic: {case.tonnage(state.passages):.4g} MGT ({case.axle_mass:g} kg per axle passage); "
          f"passages: {campaign.passages.description}")
    if case.setup.vehicle is not None:
        vs = case.setup.vehicle
        print(f"  passage: the whole vehicle ({vs.vehicle or 'the Manchester coach'}), every wheel's wear on the "
              f"{vs.rail} rail; steady state of wheelset {vs.wheelset}: "
              + ", ".join(f"Q = {case.static_contact(i).load / 1e3:.1f} kN, (ξ, η, φ) = "
                          + ", ".join(f"{v:.3g}" for v in case.creepage_at(i)) + f" at {v:g} m/s"
                          for i, v in enumerate(case.speeds)))
    if case.curve is not None:
        print(f"  curve R = {case.curve.radius:g} m, wheelset {case.curve.wheelset}, {case.curve.rail} rail: "
              + ", ".join(f"(ξ, η, φ) = ({c.creepage[0]:.3g}, {c.creepage[1]:.3g}, {c.creepage[2]:.3g} 1/m) "
                          f"at {c.speed:g} m/s" for c in case.curving))
    if args.out or args.resume:
        print(f"  file: {args.out or args.resume}")
    if plot_path:
        print(f"  plot: {plot_path}")
    if args.rerun:
        print(f"  rerun: {args.rerun}")
    return 0

