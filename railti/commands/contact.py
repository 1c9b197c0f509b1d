"""Solve one wheel-rail contact problem described in a TOML case file (SI units).

Normal problem by Hertz; tangential problem by Kalker's linear theory, Vermeulen-Johnson,
Shen-Hedrick-Elkins, FASTSIM (as CONTACT runs it by default: flexibility = "blended",
spin_offset = "dx/6"; fx / fy prescribed solves for xi / eta) or FASTRIP; or method = "exact": NORM and TANG of Kalker's exact theory on
the grid (problem = "steady" or "shift"; creepage, shift = [wx, wy] or prescribed fx / fy), or
NORM alone with problem = "none" (pressure, approach, pmax, elements in contact). Example case (tractcurv of CONTACT, one creepage):

    [material]
    E = 2.1e11
    nu = 0.28
    [geometry]
    type = "quadratic"      # h = A x^2 + B y^2; or type = "ellipse" with a, b [m]
    A = 0.8                 # 1/m
    a_over_b = 0.5          # or B = ... [1/m]
    [grid]
    nx = 48
    ny = 44
    [normal]
    force = 106700.0        # N; or approach = ... [m]
    [tangential]
    problem = "steady"      # "none" | "steady"
    method = "fastsim"      # {methods}
    creepage = [1e-3, 0.0, 0.0]   # xi, eta [-], phi [1/m]
    mu = 0.33
    speed = 10.0            # m/s
    [wear]                  # optional (grid methods, steady): wear per element
    law = "archard"         # "archard" | "usfd" | "energy" (railti/io/wear_table.py)
    k = 1e-4
    hardness = 2.8e9        # Pa

With [wear] the results add "wear": {"law", "volume_rate" [m^3/s], "max_depth_rate" [m/s]};
--out adds /wear (the depth rate per element [m/s]), --rerun its map (patch/wear_rate_um_s/p1).

--json prints one strict JSON object (no NaN/Infinity). A non-finite result (e.g. an
overflow for extreme inputs) is a solver failure (exit status 3), not output. Before solving:
--out and --rerun must not be the case file or each other and their folders must exist;
--rerun needs a grid method ({grid_methods}, problem other than "none").

[subsurface] adds the subsurface stresses below the patch (in the wheel, tension positive) at
the grid's element centres and the given depths: depths = [0.0, 1e-3, ...] [m] (or z_max [m]
and nz; x = [...], y = [...] [m] for other points than the element centres), k [Pa] the
shear yield stress for Ekberg's fatigue indices. --json then has a
"subsurface" object (max_von_mises, max_tresca, max_shear and their depths, …, "fatigue":
fi_surf, fi_sub, traction_coefficient, load_factor), --out the fields in /subsurface.
[[stage]] tables (each force [N], optionally shift = [wx, wy] [m]; problem = "shift", method =
"exact", no [normal] load) make a sequence of load stages, each from the last one's tractions
(CONTACT's spence35: `railti contact spence35`); the results are the last stage's, --json adds
"stages" (per stage force, approach, pmax, fx, fy, element counts, outer passes), --out /stages.
[grid] x0, y0, dx, dy [m] (all four) give the grid explicitly (CONTACT's XL, YL, DX, DY;
method "exact") instead of nx × ny over ±scale of the Hertz ellipse.
[temperature] (steady rolling, FASTSIM or exact) adds the surface temperatures of wheel and
rail from the frictional power (bulk [°C], conductivity, density, heat_capacity, each a
number or [wheel, rail]): "temperature" in --json, /temperature in --out, a map in --rerun.
"""

from railti.model.contact.tangential import THEORIES, help_list, names

HELP = f"solve one contact problem (Hertz; {help_list()})"
if __doc__:  # the method lists from the registry (absent under python -OO)
    __doc__ = __doc__.replace("{methods}", " | ".join(f'"{name}"' for name in THEORIES)).replace(
        "{grid_methods}", " or ".join(names(grid_result=True)))
MAX_REPEAT = 10_000    # --repeat: timings of one problem


def add_arguments(parser) -> None:
    parser.add_argument("case", help="TOML case file")
    parser.add_argument("--json", action="store_true", help="print one JSON object (SI) and nothing else")
    parser.add_argument("--out", metavar="FILE.h5", help="write inputs, results and grids to HDF5")
    parser.add_argument("--repeat", type=int, default=1, metavar="N",
                        help=f"solve N times (1 … {MAX_REPEAT}) after a warm-up solve; elapsed_s is the median")
    parser.add_argument("--rerun", metavar="FILE.rrd",
                        help="write pressure, traction and adhesion/slip maps as a Rerun recording")
    parser.add_argument("--force", action="store_true",
                        help="replace output files that exist (a file another process is writing is never replaced)")


def run(args) -> int:
    from railti.commands._checks import claim_outputs
    from railti.errors import InputError

    if not 1 <= args.repeat <= MAX_REPEAT:
        raise InputError(f"--repeat must lie within 1 … {MAX_REPEAT}, got {args.repeat} (a median "
                         "of more timings is no better, and takes hours for the exact method)")
    rerun = getattr(args, "rerun", None)
    claim = claim_outputs({"the case": args.case}, {"--out": args.out, "--rerun": rerun},
                          force=getattr(args, "force", False))
    with claim:                                   # held until written
        return _solve(args, rerun)


def _solve(args, rerun) -> int:
    """Solve the case of ``args`` and write its outputs (checked and claimed by :func:`run`)."""
    import statistics
    import time

    from railti.commands._checks import print_json
    from railti.errors import InputError
    from railti.io.contact_case import GRID_METHODS, load_contact_case
    from railti.model.contact.friction import Friction, friction_summary
    from railti.model.contact.patch_fields import from_case

    case = load_contact_case(args.case)
    t = case.tangential
    if rerun and not t.on_grid:
        method = "hertz (problem = \"none\")" if t.problem == "none" else t.method
        raise InputError(f"--rerun needs a grid method ({' or '.join(GRID_METHODS)}; with problem = "
                         f"\"none\": method = \"exact\"), the case uses {method}")
    result, stages = _solve_once(case)  # warm-up: compiles kernels, not timed
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        result, stages = _solve_once(case)
        times.append(time.perf_counter() - start)
    out = result.scalars()
    if stages is not None:
        out["stages"] = stages
    out["elapsed_s"] = statistics.median(times)
    if t.problem != "none":
        out["friction"] = friction_summary(t.friction or Friction.of(t.mu))
        out["friction"]["iterations"] = getattr(result.solution, "friction_iterations", 0)
        law = getattr(t.friction, "law", None)
        if t.method == "fastsim" and law is not None:   # FASTSIM's one μ: at the rigid slip velocity
            from railti.model.contact.tangential.fastsim_friction import rigid_slip_velocity

            out["friction"]["mu_rigid_slip"] = float(law.mu(rigid_slip_velocity(result.creepage, t.speed))[0])
    check_finite(result)
    field = None
    if case.subsurface is not None:
        from railti.model.contact.single import solve_subsurface, subsurface_summary

        start = time.perf_counter()
        field = solve_subsurface(case, result)
        check_finite_field(field.stress, "subsurface stresses")
        out["subsurface"] = subsurface_summary(case, result, field)
        out["subsurface"]["elapsed_s"] = time.perf_counter() - start
    temperature = None
    if case.temperature is not None:
        from railti.model.contact.single import solve_temperature

        start = time.perf_counter()
        temperature = solve_temperature(case, result)
        check_finite_field(temperature.wheel, "surface temperature")
        out["temperature"] = temperature.summary()
        out["temperature"]["elapsed_s"] = time.perf_counter() - start
    wear = None
    if case.wear is not None:
        from railti.model.wear.fields import from_result

        wear = case.wear.evaluate(from_result(result, t.speed))
        out["wear"] = wear.scalars()
    if args.out:
        from railti.io.hdf5_contact import write_contact_result

        write_contact_result(args.out, case, result, field, temperature,
                             patch=from_case(case, result) if result.x is not None else None, stages=stages)
        if wear is not None:
            from railti.io.hdf5_wear import write_patch_wear

            write_patch_wear(args.out, wear, result.x, result.y)
    if rerun:
        from railti.io.rerun_contact import write_contact_recording

        write_contact_recording(rerun, from_case(case, result, temperature, wear), scalars=out,
                                subsurface=field)
    if args.json:
        print_json(out)
    else:
        print(format_table(out))
        for written in (args.out, rerun):
            if written:
                print(f"written: {written}")
    return 0


def _solve_once(case):
    """(ContactResult, None) of a case, or of a case of load stages ([[stage]]) the last
    stage's result and the per-stage summaries (:func:`railti.model.contact.stages.solve_stages`)."""
    from railti.model.contact.single import solve_case

    if case.stages:
        from railti.model.contact.stages import solve_stages

        return solve_stages(case)
    return solve_case(case), None


def check_finite(result) -> None:
    """SolverError naming the quantities of ``result`` (ContactResult) that are NaN or
    infinite: scalars and the pressure / traction grids [Pa]."""
    import numpy as np

    from railti.commands._checks import non_finite_fields
    from railti.errors import SolverError

    bad = non_finite_fields(result.scalars())
    for name in ("pressure", "px", "py"):
        grid = getattr(result, name)
        if grid is not None and not np.all(np.isfinite(grid)):
            bad.append(f"{name} grid ({int(np.sum(~np.isfinite(grid)))} non-finite elements)")
    if bad:
        raise SolverError(f"{result.method}: non-finite result: {', '.join(bad)} (inputs outside the "
                          "range of floating point? check the material and geometry)")


def check_finite_field(values, what: str) -> None:
    """SolverError when the array ``values`` of the result ``what`` has non-finite entries."""
    import numpy as np

    from railti.errors import SolverError

    bad = int(np.sum(~np.isfinite(values)))
    if bad:
        raise SolverError(f"{what}: {bad} non-finite values (inputs outside the range of floating "
                          "point? check the material and the load)")


def format_table(out: dict) -> str:
    """A readable two-column table of the scalar results."""
    rows = [
        ("method", out["method"], ""),
        ("normal force", f"{out['normal_force']:.6g}", "N"),
        ("approach", f"{out['approach']:.6g}", "m"),
        ("semi-axes a, b", f"{out['a']:.6g}, {out['b']:.6g}", "m"),
        ("p0 (Hertz)", f"{out['p0']:.6g}", "Pa"),
        ("pmax", f"{out['pmax']:.6g}", "Pa"),
        ("creepage xi, eta, phi", ", ".join(f"{c:.6g}" for c in out["creepage"]), "-, -, 1/m"),
        ("Fx, Fy", f"{out['fx']:.6g}, {out['fy']:.6g}", "N"),
        ("Mz", f"{out['mz']:.6g}", "N m"),
        ("frictional power", f"{out['frictional_power']:.6g}", "W"),
    ]
    if out.get("L1") is not None:
        rows.append(("flexibilities L1, L2, L3", f"{out['L1']:.4g}, {out['L2']:.4g}, {out['L3']:.4g}", "m^3/N"))
    if out.get("a_equivalent") is not None:
        rows.append(("equivalent ellipse a, b", f"{out['a_equivalent']:.6g}, {out['b_equivalent']:.6g}", "m"))
    if out.get("shift") is not None:
        rows.append(("shift x, y", ", ".join(f"{v:.6g}" for v in out["shift"]), "m"))
    if out["n_contact"] is not None and out["n_adhesion"] is None:
        rows.append(("elements in contact", f"{out['n_contact']}", ""))
    elif out["n_contact"] is not None:
        rows.append(("elements contact/adhesion/slip",
                     f"{out['n_contact']}/{out['n_adhesion']}/{out['n_slip']}", ""))
    if out.get("outer_iterations") is not None:
        rows.append(("outer passes NORM <-> TANG", f"{out['outer_iterations']}", ""))
    if out.get("stages"):
        rows.append(("load stages", f"{len(out['stages'])} (the results above: the last)", ""))
        for st in out["stages"]:
            outer = f", {st['outer_iterations']} passes" if "outer_iterations" in st else ""
            rows.append((f"  stage {st['stage']}", f"N {st['force']:.4g}, approach {st['approach']:.4g}, "
                                                   f"pmax {st['pmax']:.4g}, Fx {st['fx']:.4g}, "
                                                   f"{st['n_contact']}/{st['n_adhesion']}/{st['n_slip']}{outer}",
                         "N, m, Pa, N"))
    sub = out.get("subsurface")
    if sub is not None:
        for key, label in (("max_von_mises", "max von Mises"), ("max_tresca", "max Tresca s1-s3")):
            rows.append((label, f"{sub[key]:.6g} at z = {sub[key + '_depth']:.4g} m", "Pa"))
        rows.append(("max shear", f"{sub['max_shear']:.6g} at z = {sub['max_shear_depth']:.4g} m", "Pa"))
        fatigue = sub.get("fatigue")
        if fatigue is not None:
            rows.append(("shakedown point mu, p0/k",
                         f"{fatigue['traction_coefficient']:.4g}, {fatigue['load_factor']:.4g}", ""))
            rows.append(("FI_surf, FI_sub", f"{fatigue['fi_surf']:.4g}, {fatigue['fi_sub']:.4g}", ""))
        rows.append(("subsurface time", f"{sub['elapsed_s'] * 1e3:.3g}", "ms"))
    temp = out.get("temperature")
    if temp is not None:
        rows.append(("max temperature wheel, rail", f"{temp['max_wheel']:.4g}, {temp['max_rail']:.4g}", "°C"))
        rows.append(("max flash temperature rise", f"{temp['max_flash']:.4g}", "K"))
    if "wear" in out:
        w = out["wear"]
        rows += [(f"wear ({w['law']}): volume rate", f"{w['volume_rate']:.6g}", "m^3/s"),
                 ("wear: max depth rate", f"{w['max_depth_rate']:.6g}", "m/s")]
    fric = out.get("friction")
    if fric is not None and fric["law"] == "temperature":
        rows.append(("friction law", f"temperature: mu {fric['mu_reference']:.4g} -> "
                                     f"{fric['mu_reference'] + fric['d_mu']:.4g} above {fric['t_ref']:.4g} °C, "
                                     f"{fric['iterations']} outer iterations", ""))
    elif fric is not None and "mu_rigid_slip" in fric:
        rows.append(("friction law", f"{fric['law']}: mu {fric['mu_static']:.4g} -> {fric['mu_kinetic']:.4g}, "
                                     f"FASTSIM: mu {fric['mu_rigid_slip']:.4g} at the rigid slip velocity", ""))
    elif fric is not None and fric["law"] != "coulomb":
        rows.append(("friction law", f"{fric['law']}: mu {fric['mu_static']:.4g} -> {fric['mu_kinetic']:.4g}, "
                                     f"{fric['iterations']} outer iterations", ""))
    elif fric is not None and "mu_profile" in fric:
        rows.append(("friction", f"mu_profile of {len(fric['mu_profile'])} points", ""))
    rows.append(("solve time", f"{out['elapsed_s'] * 1e3:.3g}", "ms"))
    width = max(len(r[0]) for r in rows)
    return "\n".join(f"{name:<{width}}  {value} {unit}".rstrip() for name, value, unit in rows)
