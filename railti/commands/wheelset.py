"""Contact of a wheelset on a straight track: contact search, patches, creepages and forces
for each position of a TOML case (SI units). Without a case file, runs the built-in Manchester
contact benchmark A-2.2 (left wheel, 21 positions).

    [material]
    G = 8.2e10
    nu = 0.28
    [profiles]
    wheel = "S1002"            # built-in name, a profile file (.prw .prr .ban .whl .csv) or
    rail = "60E1"              # the bare name of a shipped one (MBench_UIC60_v3.prr); UIC60 = 60E1
    rail_inclination = 0.025   # rad; default 0.025 for a built-in rail, 0 for a file
    [track]
    gauge = 1.435
    gauge_height = 0.014
    cant = 0.0                 # m, left rail above the right (or cant_angle [rad]); cant_base
    [wheelset]
    flange_back_distance = 1.360
    flange_back_position = -0.070
    nominal_radius = 0.460
    [contact]
    normal = "hertz"           # "hertz" | "exact" (NORM on the gap grid) | "kpec" | "analyn"
                               # (fast non-Hertzian, on the gap grid; FASTSIM on their pressure)
    tangential = "fastsim"     # {methods} (exact: TANG, with a grid normal)
    mu = 0.3
    element_size = 2.0e-4
    spin = "uniform"           # TANG: the reference point's spin (CONTACT) or "local"
    combine_distance = 0.004   # m; exact normal: closer patches share one grid
    [wear]                     # optional (tangential "fastsim" or "exact"): wear per position
    law = "energy"             # "archard" | "usfd" | "energy" (railti/io/wear_table.py)
    coefficient = 1e-9         # m^3/J
    [[position]]
    lateral = 0.0              # m, + to the left
    yaw = 0.0                  # rad
    roll = 0.0                 # rad
    vertical_force = 10000.0   # N on each wheel; or vertical = ... [m]
    speed = 2.0                # m/s
    wheels = ["left", "right"]

Patch quantities are given in the wheel's contact frame with y towards the field side (for
the right wheel the mirror image of the left, as CONTACT reports it); force_track is the force
of the rail on the wheel in the track frame (x forward, y left, z up), force_level the same in
the level frame of a canted track (y horizontal, z up along the true vertical; equal to
force_track without cant). With cant, positions are in the (canted) track frame and
vertical_force acts along the true vertical.

With [wear], each wheel adds "wear": the law, its volume_rate [m^3/s], max_depth_rate [m/s],
per patch its scalars, the depth worn per wheel passage across the rail profile and per wheel
revolution across the wheel profile ({"y", "depth"} [m], cells of the element size, from the
first to the last worn cell); --rerun records them per position (<side>/wear/...).

With [temperature] (railti contact's keys: bulk [°C], conductivity, density, heat_capacity,
each a number or [wheel, rail]; tangential "fastsim" or "exact"), each patch adds
"temperature": max_wheel, max_rail [°C], max_flash [K], max_flash_at [m] (in its contact
frame), partition_wheel (null for a patch without contact elements); the fields go to --out (temperature, temperature_rail) and --rerun.

With [subsurface] (railti contact's depths = [...] [m] or z_max [m] and nz, k [Pa]; same
theories), each patch adds "subsurface": the maxima of the stresses below it in the wheel
(max_von_mises, max_tresca, max_sigma1 with _depth and _at [x, y, z] in its contact frame,
max_shear and its depth, min_sigma3) and, with k, "fatigue" (traction_coefficient,
load_factor, fi_surf — null without a Hertz ellipse —, fi_sub); "subsurface_depths" lists the
depths; --out has the maxima in /patch.

A case file needs at least one [[position]]. --json prints strict JSON (no NaN/Infinity; a
non-finite result is a solver failure, exit status 3); a, b are null for NORM's patches
(no ellipse). A contact at or beyond the flange tip (the flange on the rail top) or on the
rail head's field side is reported as a warning of its wheel ("warnings" in the JSON, a
"warning:" line in the table); an error of one position names it ([position[k]], from 0).
"""

import contextlib

from railti.model.contact.tangential import THEORIES

HELP = "wheelset on track: contact search, patches, creepages and forces per position"
if __doc__:  # the tangential methods from the registry (absent under python -OO)
    __doc__ = __doc__.replace("{methods}", " | ".join(f'"{name}"' for name in THEORIES))


def add_arguments(parser) -> None:
    parser.add_argument("case", nargs="?", help="TOML case file (default: Manchester A-2.2)")
    parser.add_argument("--json", action="store_true",
                        help="print one JSON object (SI) and nothing else")
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help="record gap, pressure and traction maps per position (Rerun)")
    parser.add_argument("--out", metavar="FILE.h5",
                        help="write the results of every position to an HDF5 (netCDF-4) file")
    parser.add_argument("--force", action="store_true",
                        help="replace output files that exist (a file another process is writing is never replaced)")


def run(args) -> int:
    from railti.commands._checks import claim_outputs
    from railti.io.wheelset_case import load_wheelset_case

    claim = claim_outputs({"the case": args.case}, {"--rerun": args.rerun, "--out": args.out},
                          force=getattr(args, "force", False))
    case = load_wheelset_case(args.case)
    with claim:                                   # held until written
        return _solve(args, case)


def _solve(args, case) -> int:
    """Solve the positions of ``case`` and write the outputs of ``args`` (checked and claimed
    by :func:`run`)."""
    import sys
    import time

    from railti.commands._checks import print_json
    from railti.errors import InputError
    from railti.model.wheel_rail.plausibility import contact_warnings

    track, settings = case.track(), case.settings()       # reads the profiles: their errors first
    if not case.positions:
        raise InputError(f"no [[position]] in {args.case}: nothing to solve (add at least one "
                         "[[position]] table with lateral and vertical_force or vertical)")
    out = {"positions": []}
    solved = []
    wear, worn = None, []
    if case.wear is not None:
        from railti.model.wear.wheelset import WheelsetWear

        wear = WheelsetWear(track, case.wear, case.material, settings.mu, case.element_size,
                            case.element_size)
    start = time.perf_counter()
    positions = case.positions
    if sys.stdout.isatty() and not args.json and len(positions) > 1:
        from rich.progress import track as progress

        positions = progress(positions, description="positions", transient=True)
    for k, pos in enumerate(positions):
        wheels = solve_position(case, track, settings, k, pos)
        solved.append((pos, wheels))
        entry = {"lateral": pos.lateral, "yaw": pos.yaw, "roll": pos.roll,
                 "wheels": {side: _wheel_json(res, contact_warnings(track, side, res.patches))
                            for side, res in wheels.items()}}
        if pos.longitudinal_force is not None:
            entry["pitch_rate"] = next(iter(wheels.values())).pitch_rate
            entry["longitudinal_force"] = pos.longitudinal_force
        if wear is not None:
            with at_position(case.source, k):
                worn.append({side: wear.wheel(res) for side, res in wheels.items()})
            for side, w in worn[-1].items():
                entry["wheels"][side]["wear"] = w.as_dict()
        out["positions"].append(entry)
    out["elapsed_s"] = time.perf_counter() - start
    out["settings"] = {"normal": settings.normal, "tangential": settings.tangential,
                       "mu": case.mu, "element_size": settings.element_size,
                       "cant_angle": case.cant_angle}
    if case.friction is not None:
        from railti.model.contact.friction import friction_summary

        out["settings"]["friction"] = friction_summary(case.friction)
    patches = None
    if args.rerun or args.out or case.temperature is not None or case.subsurface is not None:
        from railti.model.wheel_rail.recorded_patches import position_patches

        patches = [position_patches(track, case.material, settings, wheels, case.wear) for _pos, wheels in solved]
    if case.temperature is not None:
        _add_temperatures(out, solved, patches, case.temperature)
    if case.subsurface is not None:
        _add_subsurface(out, solved, patches, case)
    if args.rerun:
        from railti.io.rerun_wheelset import write_wheelset_recording

        write_wheelset_recording(args.rerun, solved, patches, worn or None)
    if args.out:
        from railti.io.hdf5_wheelset import write_wheelset_results

        write_wheelset_results(args.out, case.text, out, patches)
    if args.json:
        print_json(out)
    else:
        print(format_table(out))
        if args.rerun:
            print(f"recorded: {args.rerun}")
    return 0


def _add_temperatures(out: dict, solved: list, patches: list, temperature) -> None:
    """Each patch's surface temperatures ([temperature]) into its fields (``patches``, in place)
    and its maxima into the JSON ``out`` (per patch "temperature": ``railti contact``'s object)."""
    import time

    from railti.commands.contact import check_finite_field
    from railti.model.wheel_rail.patch_temperature import patch_temperatures

    start = time.perf_counter()
    for entry, (_pos, wheels), fields in zip(out["positions"], solved, patches):
        for side, temps in patch_temperatures(wheels, fields, temperature).items():
            for rec, t in zip(entry["wheels"][side]["patches"], temps):
                rec["temperature"] = None
                if t is None:
                    continue
                check_finite_field(t.wheel, "surface temperature")
                check_finite_field(t.rail, "surface temperature")
                rec["temperature"] = t.summary()
    out["temperature_elapsed_s"] = time.perf_counter() - start


def _add_subsurface(out: dict, solved: list, patches: list, case) -> None:
    """Each patch's subsurface maxima ([subsurface]) into the JSON ``out`` (per patch
    "subsurface": ``railti contact``'s object without the depths, which go to
    ``out["subsurface_depths"]``)."""
    import time

    from railti.model.wheel_rail.patch_subsurface import patch_subsurface

    start = time.perf_counter()
    for entry, (_pos, wheels), fields in zip(out["positions"], solved, patches):
        for side, maxima in patch_subsurface(wheels, fields, case.material, case.subsurface).items():
            for rec, m in zip(entry["wheels"][side]["patches"], maxima):
                rec["subsurface"] = m
    out["subsurface_depths"] = list(case.subsurface.depths)
    out["subsurface_elapsed_s"] = time.perf_counter() - start


def solve_position(case, track, settings, k: int, pos) -> dict:
    """The wheels' results ({side: WheelResult}) of ``pos``, the ``k``-th (0-based)
    [[position]] of the wheelset ``case`` on ``track`` with the contact ``settings``; an error
    names the position (:func:`at_position`)."""
    from railti.model.wheel_rail.forces import solve_wheelset
    from railti.model.wheel_rail.search import Motion, Pose

    pose = Pose(pos.lateral, pos.vertical or 0.0, pos.roll, pos.yaw)

    def at(pitch_rate):
        motion = Motion(pos.speed, pitch_rate, pos.lateral_velocity, 0.0, pos.roll_rate, pos.yaw_rate)
        return solve_wheelset(track, case.material, pose, motion, settings, vertical_force=pos.vertical_force,
                              wheels=pos.wheels, cant=case.cant_angle)

    with at_position(case.source, k):
        if pos.longitudinal_force is None:
            return at(pos.pitch_rate)
        from railti.model.wheel_rail.prescribed_force import solve_pitch_rate

        wheels, pitch_rate, _solves = solve_pitch_rate(at, pos.longitudinal_force, pos.speed,
                                                       track.nominal_radius, None, settings.mu)
        for res in wheels.values():
            res.pitch_rate = pitch_rate
        return wheels


@contextlib.contextmanager
def at_position(source: str, k: int):
    """Re-raise an InputError or SolverError of solving position ``k`` (0-based) of the case
    file ``source`` with the position named, as the case reader names its keys."""
    from railti.errors import InputError, SolverError

    try:
        yield
    except InputError as exc:
        raise InputError(f"{source}: [position[{k}]]: {exc}") from None
    except SolverError as exc:
        raise SolverError(f"{source}: [position[{k}]]: {exc}", residual=exc.residual,
                          iterations=exc.iterations) from None


def _wheel_json(res, warnings: list[str] = ()) -> dict:
    """One wheel's JSON: its patches (``a``, ``b`` null where the patch has no ellipse: NORM's
    patches of arbitrary shape), forces and the contact warnings."""
    patches = []
    for p in res.patches:
        patches.append({
            "y_rail": p.y_rail, "y_wheel": p.y_wheel, "contact_angle": p.contact_angle,
            "rolling_radius": p.rolling_radius, "creepage": [float(c) for c in p.creepage],
            "normal_force": p.normal_force, "fx": p.fx, "fs": p.fs, "mn": p.mn,
            "pmax": p.pmax, "n_contact": int(p.n_contact), "n_adhesion": int(p.n_adhesion),
            "a": p.a or None, "b": p.b or None, "penetration": p.penetration})
    return {"patches": patches, "force_track": [float(f) for f in res.force_track],
            "force_level": [float(f) for f in res.force_level], "vertical": res.vertical,
            "clearance": res.clearance, "warnings": list(warnings)}


def format_table(out: dict) -> str:
    """One line per patch: position, wheel, contact point, angle, creepages, forces; one per
    wheel lifted off the rail, with its clearance."""
    head = (f"{'y_ws':>6} {'yaw':>6} {'wheel':>5} | {'y_rail':>7} {'y_wheel':>7} {'angle':>7} "
            f"{'r':>8} | {'xi':>9} {'eta':>9} {'phi':>8} | {'FN':>7} {'FX':>7} {'FS':>7} "
            f"{'MN':>7} {'pmax':>6} {'ncon':>5}")
    units = (f"{'mm':>6} {'mrad':>6} {'':>5} | {'mm':>7} {'mm':>7} {'mrad':>7} {'mm':>8} | "
             f"{'-':>9} {'-':>9} {'1/m':>8} | {'N':>7} {'N':>7} {'N':>7} {'N m':>7} "
             f"{'MPa':>6} {'':>5}")
    lines = [head, units, "-" * len(head)]
    for pos in out["positions"]:
        for side, wheel in pos["wheels"].items():
            if wheel.get("clearance") is not None:
                lines.append(f"{pos['lateral'] * 1e3:6.2f} {pos['yaw'] * 1e3:6.2f} {side:>5} | "
                             f"no contact: lifted off the rail, "
                             f"{wheel['clearance'] * 1e3:.3f} mm of clearance")
            for p in wheel["patches"]:
                xi, eta, phi = p["creepage"]
                lines.append(
                    f"{pos['lateral'] * 1e3:6.2f} {pos['yaw'] * 1e3:6.2f} {side:>5} | "
                    f"{p['y_rail'] * 1e3:7.3f} {p['y_wheel'] * 1e3:7.3f} "
                    f"{p['contact_angle'] * 1e3:7.2f} {p['rolling_radius'] * 1e3:8.3f} | "
                    f"{xi:9.2e} {eta:9.2e} {phi:8.4f} | {p['normal_force']:7.0f} "
                    f"{p['fx']:7.0f} {p['fs']:7.0f} {p['mn']:7.3f} {p['pmax'] / 1e6:6.0f} "
                    f"{p['n_contact']:5d}")
                if p.get("temperature"):
                    t = p["temperature"]
                    lines.append(f"{'':>20}max temperature wheel, rail {t['max_wheel']:.4g}, "
                                 f"{t['max_rail']:.4g} °C; flash {t['max_flash']:.4g} K")
                if p.get("subsurface"):
                    sub = p["subsurface"]
                    fatigue = sub.get("fatigue")
                    fi = "" if fatigue is None else (
                        f"; FI_surf {_g(fatigue['fi_surf'])}, FI_sub {fatigue['fi_sub']:.4g}")
                    lines.append(f"{'':>20}max von Mises {sub['max_von_mises'] / 1e6:.4g} MPa at z = "
                                 f"{sub['max_von_mises_depth'] * 1e3:.3g} mm, max shear "
                                 f"{sub['max_shear'] / 1e6:.4g} MPa at z = {sub['max_shear_depth'] * 1e3:.3g} mm{fi}")
            lines.extend(f"{'':>20}warning: {w}" for w in wheel["warnings"])
            if "wear" in wheel:
                w = wheel["wear"]
                rail, whl = w["rail_depth_per_passage"]["depth"], w["wheel_depth_per_revolution"]["depth"]
                lines.append(f"{'':>20}wear ({w['law']}): {w['volume_rate']:.4g} m^3/s; max depth "
                             f"per passage on the rail {max(rail, default=0.0):.4g} m, per "
                             f"revolution on the wheel {max(whl, default=0.0):.4g} m")
        if "pitch_rate" in pos:
            lines.append(f"{'':>20}longitudinal force {pos['longitudinal_force']:g} N: pitch rate "
                         f"{pos['pitch_rate']:.8g} rad/s solved for")
    fric = out["settings"].get("friction")
    law = _friction_text(fric) if fric else f", mu {out['settings']['mu']:g}" if "mu" in out["settings"] else ""
    lines.append(f"elapsed {out['elapsed_s']:.3f} s; normal {out['settings']['normal']}, "
                 f"tangential {out['settings']['tangential']}{law}")
    return "\n".join(lines)


def _friction_text(fric: dict) -> str:
    """The summary line's friction (``--json``'s settings.friction)."""
    if fric["law"] == "temperature":
        return (f", friction temperature (mu {fric['mu_reference']:.4g} -> {fric['mu_reference'] + fric['d_mu']:.4g} "
                f"from {fric['t_ref']:g} to {fric['t_ref'] + fric['dt_heat']:g} °C)")
    if "mu_profile" in fric:
        (y0, _m0), (y1, _m1) = fric["mu_profile"][0], fric["mu_profile"][-1]
        mus = [mu for _y, mu in fric["mu_profile"]]
        return f", friction across the profile (mu {min(mus):.4g} … {max(mus):.4g} over y_rail {y0:g} … {y1:g} m)"
    return f", friction {fric['law']} (mu {fric['mu_static']:.4g} -> {fric['mu_kinetic']:.4g})"


def _g(value) -> str:
    """``value`` in 4 significant digits, or "-" for None."""
    return "-" if value is None else f"{value:.4g}"
