"""Benchmark of a corrugation passage (issue 18): one wheel over 1 m of rail at 0.5 mm
elements (2000 steps) with FASTSIM (target ≤ 5 s on 2 cores) and with the exact transient
contact, NORM + TANG (target ≤ 60 s); beside them, in the same process, the FASTSIM solves of
the same 2000 patches alone (the contact's share of a step). JIT warm-up excluded (a short
passage of each first). Then the growth rates of one update of a small case (one bay, 1 mm
elements, 27 m/s), FASTSIM and exact side by side (issue 18: reported, not asserted; with the
contact filter on the force, the default), and the built-in case (`railti corrugation` without
a file: its 6 updates in this process, target ≤ 5 min), and one passage of the whole vehicle
(`passage = "vehicle"`: the Manchester coach of railti run over the built-in case's section,
FASTSIM on every wheel, 5e-5 s steps; its set-up — contact table, track windows, steady
start — apart). The load average (1 min) is printed
before and after each measurement, and the process's CPU time beside the wall time (all its
threads): the machine is shared.

    PYTHONPATH=. python benchmarks/bench_corrugation.py
    PYTHONPATH=. python benchmarks/bench_corrugation.py --compare [BRAKING_N]   # vehicle vs wheelset growth
"""

from __future__ import annotations

import os
import time
from dataclasses import replace
from importlib import resources

from _common import machine, print_table, write_json
from railti.io.corrugation_case import corrugation_case_from_table
from railti.io.toml_table import Table, parse_toml
from railti.model.contact.problem import ContactProblem, Ellipse, Kinematics

CASE = """
[campaign]
speeds = [27.0]
element_size = 5.0e-4
[section]
bays = 2
margin_bays = 6
run_in = 0.0
[roughness]
source = "spectrum"
[wear]
law = "energy"
coefficient = 1.0e-13
"""

SMALL = """
[campaign]
speeds = [27.0]
tangential = "METHOD"
element_size = 1.0e-3
cutoff_wavelength = 4.0e-3
[section]
bays = 1
margin_bays = 4
run_in = 0.3
taper_length = 0.05
[roughness]
seed = 2
[wear]
law = "energy"
coefficient = 1.0e-13
"""


def load() -> float:
    """The 1-minute load average now."""
    return os.getloadavg()[0]


def whole_vehicle(text: str, vehicle: str = "") -> str:
    """The built-in case as a whole-vehicle passage: its [wheel] and creepage (the wheelset
    passage's) out, passage = "vehicle" and a [vehicle] table (plus ``vehicle``'s lines) in;
    the band's half width out (the map then covers every patch of the followed wheel)."""
    head, rest = text.split("[wheel]")
    _, wear = rest.split("[wear]")
    head = head.replace("creepage = [0.002, 0.0, 0.0]\n", 'passage = "vehicle"\n').replace(
        "band_half_width = 8.0e-3\n", "")
    return head + f"[vehicle]\ntime_step = 5.0e-5\n{vehicle}\n[wear]" + wear


def matched_wheelset(text: str, state) -> str:
    """The built-in case's wheelset passage with the vehicle passage's followed wheel's steady
    state: its load Q (the sprung mass that gives it with the unsprung 900 kg), creepage
    (ξ, η, φ) and patch curvatures (as a wheel radius and crown radius: A = 1/(2 R_w),
    B = 1/(2 R_c))."""
    g = 9.81
    sprung = state.contact.load / g - 900.0
    xi, eta, phi = state.creepage
    text = text.replace("creepage = [0.002, 0.0, 0.0]", f"creepage = [{xi!r}, {eta!r}, {phi!r}]")
    text = text.replace("sprung_mass = 7255.0", f"sprung_mass = {sprung!r}")
    text = text.replace("radius = 0.46\n", f"radius = {0.5 / state.contact.A!r}\n")
    return text.replace("rail_crown_radius = 0.3", f"rail_crown_radius = {0.5 / state.contact.B!r}")


def compare_passages(braking: float) -> None:
    """One update of the built-in case with each passage model side by side (README: vehicle
    against wheelset growth): the wheelset passage as built in (80 kN, ξ = +0.002), the whole
    vehicle braked by ``braking`` [N] (FASTSIM on every wheel, the bending creepage, the band
    over every patch), and the wheelset passage with the vehicle's followed wheel's steady
    load, creepage and patch curvatures. Growth in dB per 1000 passages (a vehicle passage is
    four wheels on the followed rail) and the band of the largest growth."""
    import numpy as np

    from railti.model.corrugation.campaign import Campaign

    text = resources.files("railti.data").joinpath("corrugation/default.toml").read_text("utf-8")
    out, rows = {}, []
    vehicle = Campaign(corrugation_case_from_table(Table(parse_toml(
        whole_vehicle(text, f"braking_force = {braking!r}\n"), "vehicle"), "", "vehicle")))
    state = vehicle.model.state(27.0)
    cases = {"wheelset (built-in)": text, "wheelset (vehicle's wheel)": matched_wheelset(text, state)}
    for name, case_text in cases.items():
        c = Campaign(corrugation_case_from_table(Table(parse_toml(case_text, name), "", name)))
        t0 = time.perf_counter()
        _, record = c.step(c.start())
        out[name] = {"growth_rate": record.growth_rate.tolist(), "passages": record.passages,
                     "seconds": time.perf_counter() - t0, "bands": c.case.bands.tolist()}
    t0 = time.perf_counter()
    _, record = vehicle.step(vehicle.start())
    out["vehicle"] = {"growth_rate": record.growth_rate.tolist(), "passages": record.passages,
                      "seconds": time.perf_counter() - t0, "bands": vehicle.case.bands.tolist(),
                      "braking_force": braking, "steady_creepage": list(state.creepage), "Q": state.contact.load,
                      "band": list(vehicle.case.band)}
    bands = np.array(out["vehicle"]["bands"])
    names = list(out)
    for k, b in enumerate(bands):
        rows.append([f"{100 * b:.2f}"] + [f"{out[n]['growth_rate'][k]:+.4f}" for n in names])
    rows.append(["peak [cm]"] + [f"{100 * bands[int(np.argmax(out[n]['growth_rate']))]:.2f}" for n in names])
    rows.append(["passages"] + [str(out[n]["passages"]) for n in names])
    print(f"vehicle: braking {braking:g} N, followed wheel Q = {state.contact.load:.0f} N, steady creepage "
          f"{tuple(round(c, 6) for c in state.creepage)}, band {vehicle.case.band}; load {load():.1f}")
    print_table(["band [cm]"] + [f"{n} [dB/1000 passages]" for n in names], rows)
    write_json("bench_corrugation_compare", {"machine": machine(), **out})


def main() -> None:
    from railti.model.corrugation.campaign import Campaign

    case = corrugation_case_from_table(Table(parse_toml(CASE, "bench"), "", "bench"))
    # 1 m of the 1.2 m section: run_out past 1 m is cut by the length of the run
    setup = case.setup
    case = replace(case, setup=replace(setup, section_length=1.0, run_out=0.0), initial=case.initial[:2000])
    campaign = Campaign(case)
    line = campaign.running_line(campaign.start().roughness)
    model = campaign.model
    model.run(27.0, line, case.new_map())                  # warm-up: JIT, factorisation
    loads = {"fastsim": [load()]}
    cpu = {}
    t0, c0 = time.perf_counter(), time.process_time()
    result = model.run(27.0, line, case.new_map())
    passage, cpu["fastsim"] = time.perf_counter() - t0, time.process_time() - c0
    loads["fastsim"].append(load())
    steps = len(result.force)

    h1 = model.hertz
    kin = Kinematics(creepage=setup.creepage, speed=27.0)
    t0 = time.perf_counter()
    for N in result.force:
        s = (N / setup.wheel.load) ** (1 / 3)
        res = setup.theory.solve(ContactProblem(Ellipse(h1.a * s, h1.b * s, N, h1.A, h1.B), setup.material,
                                                setup.friction, kin))
        res.sx                                              # the slip the wear law reads
    contact = time.perf_counter() - t0

    exact_case = corrugation_case_from_table(Table(parse_toml(CASE.replace(
        "element_size", 'tangential = "exact"\nelement_size'), "bench"), "", "bench"))
    exact_case = replace(exact_case, setup=replace(exact_case.setup, section_length=1.0, run_out=0.0),
                         initial=exact_case.initial[:2000])
    exact_model = Campaign(exact_case).model
    warm = replace(exact_case.setup, section_length=0.01)
    type(exact_model)(warm).run(27.0, line[:20], replace(exact_case, setup=warm).new_map())
    loads["exact"] = [load()]
    t0, c0 = time.perf_counter(), time.process_time()
    exact_model.run(27.0, line, exact_case.new_map())
    exact, cpu["exact"] = time.perf_counter() - t0, time.process_time() - c0
    loads["exact"].append(load())

    text = resources.files("railti.data").joinpath("corrugation/default.toml").read_text("utf-8")
    builtin = Campaign(corrugation_case_from_table(Table(parse_toml(text, "built-in"), "", "built-in")))
    loads["builtin"] = [load()]
    t0, c0 = time.perf_counter(), time.process_time()
    final = builtin.run(builtin.start())
    builtin_s, cpu["builtin"] = time.perf_counter() - t0, time.process_time() - c0
    loads["builtin"].append(load())

    vehicle_text = whole_vehicle(text)
    loads["vehicle_setup"] = [load()]
    t0, c0 = time.perf_counter(), time.process_time()
    vehicle = Campaign(corrugation_case_from_table(Table(parse_toml(vehicle_text, "vehicle"), "", "vehicle")))
    vehicle_setup_s, cpu["vehicle_setup"] = time.perf_counter() - t0, time.process_time() - c0
    loads["vehicle_setup"].append(load())
    vline = vehicle.running_line(vehicle.start().roughness)
    loads["vehicle"] = [load()]
    t0, c0 = time.perf_counter(), time.process_time()
    vresult = vehicle.model.run(27.0, vline, vehicle.case.new_map())
    vehicle_s, cpu["vehicle"] = time.perf_counter() - t0, time.process_time() - c0
    loads["vehicle"].append(load())
    vsteps = len(vresult.force)

    def at(name):
        return f"{loads[name][0]:.1f} → {loads[name][1]:.1f}"

    rows = [["passage, FASTSIM + wear (1 m, 0.5 mm)", steps, f"{passage:.2f}", f"{cpu['fastsim']:.2f}",
             f"{1e3 * passage / steps:.3f}", "<= 5 s", at("fastsim")],
            ["FASTSIM solves alone (same patches)", steps, f"{contact:.2f}", "", f"{1e3 * contact / steps:.3f}", "", ""],
            ["passage, NORM + transient TANG + wear", steps, f"{exact:.2f}", f"{cpu['exact']:.2f}",
             f"{1e3 * exact / steps:.3f}", "<= 60 s", at("exact")],
            [f"built-in case ({final.update} updates, {final.passages} passages)", "", f"{builtin_s:.1f}",
             f"{cpu['builtin']:.1f}", "", "<= 300 s", at("builtin")],
            ["vehicle passage: set-up (table, windows, steady start)", "", f"{vehicle_setup_s:.1f}",
             f"{cpu['vehicle_setup']:.1f}", "", "", at("vehicle_setup")],
            ["vehicle passage (coach, FASTSIM, 5e-5 s)", vsteps, f"{vehicle_s:.1f}", f"{cpu['vehicle']:.1f}",
             f"{1e3 * vehicle_s / vsteps:.3f}", "", at("vehicle")]]
    print_table(["what", "steps", "wall [s]", "cpu [s]", "per step [ms]", "target", "load average"], rows)

    side = {}
    for method in ("fastsim", "exact"):
        small = corrugation_case_from_table(Table(parse_toml(SMALL.replace("METHOD", method), "bench"), "", "bench"))
        c = Campaign(small)
        _, record = c.step(c.start())
        side[method] = record.growth_rate
    print()
    print_table(["band [cm]", "FASTSIM [dB/1000 passages]", "exact [dB/1000 passages]"],
                [[f"{100 * b:.2f}", f"{f:+.4f}", f"{e:+.4f}"] for b, f, e in zip(small.bands, side["fastsim"], side["exact"])])
    write_json("bench_corrugation", {"machine": machine(), "steps": steps, "passage_s": passage,
                                     "fastsim_alone_s": contact, "exact_passage_s": exact,
                                     "element_size": 5e-4, "speed": 27.0, "builtin_case_s": builtin_s,
                                     "builtin_passages": final.passages, "load_average": loads, "cpu_s": cpu,
                                     "vehicle_setup_s": vehicle_setup_s, "vehicle_passage_s": vehicle_s,
                                     "vehicle_steps": vsteps,
                                     "side_by_side": {"band_wavelength": small.bands.tolist(),
                                                      "fastsim": side["fastsim"].tolist(),
                                                      "exact": side["exact"].tolist()}})


if __name__ == "__main__":
    import sys

    if "--compare" in sys.argv:          # vehicle against wheelset growth (README), braking [N] after it
        args = sys.argv[sys.argv.index("--compare") + 1:]
        compare_passages(float(args[0]) if args else 44482.0)
    else:
        main()
