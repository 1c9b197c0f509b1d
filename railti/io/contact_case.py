"""The TOML case of ``railti contact``: one contact problem, CONTACT's single-problem mode.

All values SI. Sections and keys (everything else is rejected by name):

    [material]            E or G, and nu (both bodies); or [material.wheel] / [material.rail]
    [geometry]            type = "quadratic": A and (B or a_over_b) [1/m]
                          type = "ellipse":   a, b [m] (curvatures follow from N or δ)
                          type = "line": 2-D line contact (CONTACT's MY = 1): A [1/m] (h = A x²,
                          A = 1/(2R)) and length [m] (CONTACT's DY, the strip along y); [normal]
                          force is the force on the whole length (force per length = force /
                          length), no approach; the grid is nx × 1 over ±scale·a of Hertz's
                          line contact; needs method "exact" (problem "none" or tangential)
    [grid]                nx, ny, scale (or scale = [sx, sy]); default 40 × 40 over 1.1 × (a, b);
                          or explicitly x0, y0 [m] (the corner of element (0, 0)) and dx, dy [m]
                          (CONTACT's XL, YL, DX, DY; method "exact"), the quadratic gap on it
    [normal]              force [N] or approach [m] (none with [[stage]])
    [[stage]]             load stages (CONTACT's sequence, e.g. spence35): force [N], optional
                          shift = [wx, wy] [m] (default [tangential] shift); problem = "shift",
                          method "exact"; each stage from the last one's tractions
                          (railti.model.contact.stages), at most STAGES_MAX

Plausibility bounds (InputError naming the key, value and bound otherwise):

* the Hertz ellipse's a/b within :data:`AXIS_RATIO_LIMITS` (1e-3 … 1e3), whether given as
  ``a_over_b``, as the ellipse ``a``, ``b`` or following from curvatures ``A``, ``B``: Kalker's
  table covers 0.1 … 10 and his slender-ellipse asymptotes beyond; the Hertz eccentricity
  solve starts from a table up to a curvature ratio of 1e6 (a/b ≈ 7000);
* ``approach`` within :data:`APPROACH_LIMITS` (1e-9 … 1e-3 m) and ``force`` within
  :data:`FORCE_LIMITS` (1e-6 … 1e8 N): a 1 nm approach is below any surface roughness, 1 mm
  (ten times a heavy-haul wheel's) and 10⁸ N (10 000 t) are far beyond any wheel–rail contact
  and beyond small-strain elasticity, on which Hertz and the half-space solvers rest;
* a prescribed ellipse's ``a``, ``b`` within :data:`SEMI_AXIS_LIMITS` (1 µm … 100 mm), the
  semi-axes Hertz solves for within :data:`HERTZ_AXIS_LIMITS` (1 µm … 1 m) and its p0 <=
  :data:`P0_LIMIT` (1e11 Pa, half of steel's E: a pressure no elastic half-space carries), so
  that a length in mm typed for m, or a modulus in MPa for Pa, is an error naming the key;
* ``E``, ``G`` within :data:`~railti.model.materials.MODULUS_LIMITS` (1e6 … 1.2e12 Pa) and
  ``nu`` within 0 … 0.5;
* the grid at most :data:`GRID_MAX_ELEMENTS` (512 × 512) elements;
* the grid of FASTSIM / exact: ``nx``, ``ny`` >= 4 (FASTSIM integrates each strip along x,
  NORM/TANG need a few elements across the patch), ``scale`` within 1 … 10: the grid spans
  ±scale·(a, b) of the Hertz ellipse, so a scale below 1 truncates the patch (FASTSIM cuts
  it silently, NORM squeezes it) and one above 10 leaves < 1 % of the elements in contact.
    [tangential]          problem = "none" | "steady" | "shift" (shift: method "exact");
                          problem = "none": the normal problem alone, method = "hertz"
                          (default) or "exact" (NORM on the [grid], CONTACT's normal mode);
                          method; creepage = [ξ, η, φ [1/m]]; mu; speed [m/s];
                          traction_bound; flexibility = "blended" (CONTACT's) | "three" |
                          "weighted", spin_offset = "dx/6" (CONTACT's) | "dx/2", pressure_scale =
                          "grid" | "analytic" (CONTACT's p̂) (FASTSIM; FASTRIP all but the bound);
                          FASTRIP: strip_traction = "mean" | "centre" (CONTACT's);
                          fx / fy [N] prescribed (exact, FASTSIM: the creepage component solved
                          for; exact: the shift's); exact only: shift = [wx, wy] [m];
                          exact, steady only: chi [°] the rolling direction (CONTACT's CHI:
                          0 towards +x, the default, or 180 towards −x);
                          exact only, dissimilar materials (K ≠ 0): max_outer (1 … 100,
                          default 10) passes of the NORM ↔ TANG outer loop (1: Johnson's
                          approximation) to outer_tol (default 1e-6, CONTACT's criterion
                          |Pk − Pk−1| ≤ 5 outer_tol |Pk|);
                          exact only: friction_law = "coulomb" (default, mu) | "linear" |
                          "rational" | "exponential" (CONTACT's slip-velocity laws: mu_kinetic,
                          f1, slip_half1 [m/s], optional f2, slip_half2, memory_distance [m],
                          memory_velocity [m/s]) | "temperature" (CONTACT's L = 6, steady: mu_reference,
                          t_ref [°C], d_mu, dt_heat [K], the memory keys; needs [temperature]) or
                          mu_profile = [[y [m], mu], ...] (μ per element column)
    [subsurface]          the subsurface stresses (model/contact/subsurface.py) at the grid's
                          element centres: depths = [z, ...] [m] (each 0 … DEPTH_LIMIT, at most
                          DEPTHS_MAX) or z_max [m] and nz (nz depths 0 … z_max); optional
                          x = [...], y = [...] [m] (both: those points instead of the element
                          centres, at most POINTS_MAX in all); k [Pa] the
                          yield stress in shear (optional: the fatigue indices). Needs the
                          pressure on a grid: problem = "none" (the Hertz pressure sampled on
                          [grid]) or a grid method (its pressure and tractions).
    [temperature]         surface temperatures (model/contact/temperature.py), steady rolling
                          with a grid method: bulk [°C] (default 20), conductivity [W/(m K)]
                          (default 50), density [kg/m³] (7850), heat_capacity [J/(kg K)] (450)
                          — steel, Ertz & Knothe 2002 —, each a number (both bodies) or
                          [wheel, rail].
    [wear]                optional: the wear law of the patch (:mod:`railti.io.wear_table`);
                          needs a grid method and problem = "steady" (a shift has no time
                          scale, so no slip velocity)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from railti.errors import InputError
from railti.io.toml_table import REQUIRED, Table, parse_toml, read_toml
from railti.io.wear_table import read_wear
from railti.model.contact.friction import (
    MU_LIMITS,
    SLIP_LAWS,
    FrictionLaw,
    FrictionProfile,
    SlipVelocityLaw,
    TemperatureLaw,
)
from railti.model.contact.tangential import THEORIES, names
from railti.model.materials import MODULUS_LIMITS, NU_LIMITS, ContactMaterial, Material
from railti.model.wear import WearLaw

PROBLEMS = ("none", "steady", "shift")
NORMAL_METHODS = ("hertz", "exact")   # problem = "none": Hertz, or NORM on the grid
AXIS_RATIO_LIMITS = (1.0e-3, 1.0e3)   # a/b of the Hertz ellipse
APPROACH_LIMITS = (1.0e-9, 1.0e-3)    # m
FORCE_LIMITS = (1.0e-6, 1.0e8)        # N
SCALE_LIMITS = (1.0, 10.0)            # grid half-widths over the Hertz semi-axes
GRID_MIN = 4                          # elements along x and along y
LINE_LENGTH_LIMITS = (1.0e-3, 100.0)  # m, the length of a line contact (CONTACT's DY)
OUTER_TOL_LIMITS = (1.0e-12, 1.0e-2)  # outer_tol: below 1e-12 rounding, above 1 % no answer
METHODS = tuple(THEORIES)               # the registered tangential theories
GRID_METHODS = names(grid_result=True)  # the methods whose result has pressure/traction grids
SHIFT_METHODS = tuple(name for name, t in THEORIES.items() if "shift" in t.problems)
GRID_MAX_ELEMENTS = 512 * 512         # nx * ny: NORM + TANG take ~1 min and ~1 GB there
SEMI_AXIS_LIMITS = (1.0e-6, 0.1)      # m, a and b of a prescribed ellipse
HERTZ_AXIS_LIMITS = (1.0e-6, 1.0)     # m, a and b of the ellipse Hertz solves for
P0_LIMIT = 1.0e11                     # Pa, Hertz p0: E/2 of steel, far beyond yield (~1e9)
DEPTH_LIMIT = 0.1                     # m, a subsurface depth (patches are mm, their field ~ their size)
DEPTHS_MAX = 256                      # depths of [subsurface]: one FFT convolution each
SHEAR_YIELD_LIMITS = (1.0e6, 1.0e10)  # Pa, k of [subsurface]: rail steels 300-600 MPa
POINTS_MAX = 100_000                  # x × y × depths of [subsurface] points (direct sums)
ELEMENT_SIZE_LIMITS = (1.0e-7, 1.0e-2)  # m, dx and dy of an explicit [grid]
STAGES_MAX = 1000                     # [[stage]] tables of a case: each a NORM ↔ TANG solve


@dataclass(frozen=True)
class Geometry:
    """Undeformed distance h = A x² + B y² (``quadratic``) or a prescribed ellipse a, b."""

    kind: str
    A: float | None = None
    B: float | None = None
    a_over_b: float | None = None
    a: float | None = None
    b: float | None = None
    length: float | None = None       # line: the length of the line along y [m]


@dataclass(frozen=True)
class Grid:
    """Potential contact grid: nx × ny elements over ±scale_x·a, ±scale_y·b."""

    nx: int = 40
    ny: int = 40
    scale: tuple[float, float] = (1.1, 1.1)
    # an explicit grid (CONTACT's XL, YL, DX, DY), all four or none: corner of element (0, 0)
    # and element size [m]; the quadratic gap on it, ``scale`` not used
    x0: float | None = None
    y0: float | None = None
    dx: float | None = None
    dy: float | None = None

    @property
    def explicit(self) -> bool:
        return self.dx is not None


@dataclass(frozen=True)
class Tangential:
    problem: str = "none"
    method: str = "fastsim"
    creepage: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mu: float | None = None                 # required with a tangential problem
    speed: float = 1.0
    traction_bound: str = "parabolic"
    flexibility: str = "blended"              # FASTSIM, FASTRIP (their case_options)
    spin_offset: str = "dx/6"
    pressure_scale: str = "grid"
    strip_traction: str = "mean"              # FASTRIP
    shift: tuple[float, float] | None = None  # exact, problem "shift": rigid shift [m]
    fx: float | None = None                  # exact, FASTSIM: prescribed forces [N]
    fy: float | None = None
    friction: FrictionLaw | None = None      # exact: friction_law / mu_profile (else Coulomb mu)
    chi: float = 0.0                         # exact, steady: rolling direction [°], 0 or 180
    max_outer: int | None = None             # exact, K ≠ 0: outer loop passes (None: default)
    outer_tol: float | None = None
    slope_reduction: tuple[float, float, float] | None = None   # FASTSIM: (k0, alpha_inf, beta)

    @property
    def on_grid(self) -> bool:
        """True when the case is solved on its grid: a grid theory, or NORM alone (problem
        "none", method "exact")."""
        return self.method in GRID_METHODS


@dataclass(frozen=True)
class Subsurface:
    """[subsurface]: the depths [m] of the stress field and the shear yield stress k [Pa]."""

    depths: tuple[float, ...]
    k: float | None = None
    x: tuple[float, ...] | None = None     # points instead of the element centres [m]
    y: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Temperature:
    """[temperature]: the wheel's and the rail's thermal constants (ThermalBody fields)."""

    wheel: "object"
    rail: "object"


@dataclass(frozen=True)
class ContactCase:
    material: ContactMaterial
    geometry: Geometry
    grid: Grid
    normal_force: float | None
    approach: float | None
    tangential: Tangential
    text: str = field(default="", repr=False)
    source: str = ""
    subsurface: Subsurface | None = None
    temperature: Temperature | None = None
    wear: WearLaw | None = None
    stages: tuple[Stage, ...] = ()      # [[stage]]: load stages of a shift problem (the last's N above)


@dataclass(frozen=True)
class Stage:
    """One [[stage]] of a sequence of shift problems: the normal force [N] and the rigid
    shift (wx, wy) [m] of that stage (each stage from the last one's tractions)."""

    force: float
    shift: tuple[float, float]


def load_contact_case(path: str | Path) -> ContactCase:
    """Read and check a contact case file — a path, or the bare name of a case shipped with
    railti (:func:`packaged_cases`, e.g. ``tractcurv_exact.toml`` or ``tractcurv_exact``; a file
    of that name in the working folder comes first); raises InputError naming the problem."""
    spec, path = str(path), Path(path)
    if not path.exists() and path.name == spec:
        if not _packaged(path.name).is_file() and _packaged(path.name + ".toml").is_file():
            path = Path(path.name + ".toml")  # a shipped case by its name alone ("bentall")
        if not _packaged(path.name).is_file():
            raise InputError(f"{path}: no such file, nor a case shipped with railti "
                             f"({', '.join(packaged_cases())})")
        path = _packaged(path.name)
    data, text = read_toml(path)
    return contact_case_from_dict(data, text=text, source=str(path))


def _packaged(name: str) -> Path:
    return Path(str(resources.files("railti") / "data" / "cases" / name))


def packaged_cases() -> list[str]:
    """File names of the contact cases shipped with railti (``railti/data/cases``)."""
    return sorted(p.name for p in _packaged("").iterdir() if p.suffix == ".toml")


def contact_case_from_text(text: str, source: str = "<string>") -> ContactCase:
    return contact_case_from_dict(parse_toml(text, source), text=text, source=source)


def read_material(table: Table, *, nu=REQUIRED, G=None) -> Material:
    """One body's elastic constants from a table: ``nu`` and exactly one of ``E`` and ``G``
    [Pa]. ``nu`` and ``G`` are the defaults for files that may leave them out (required when
    REQUIRED / None)."""
    nu = table.number("nu", nu, ge=NU_LIMITS[0], lt=NU_LIMITS[1],
                      why="Poisson's ratio: steels 0.28; Kalker's coefficients cover 0 … 0.5")
    has_E, has_G = table.has("E"), table.has("G")
    if has_E and has_G or not (has_E or has_G or G is not None):
        raise table.error("E", "give exactly one of E (Young's modulus) and G (shear modulus)")
    lo, hi = MODULUS_LIMITS
    why = "elastic modulus [Pa], plausible from rubber (1e6) to diamond (1.2e12); steel: E 2.1e11"
    if has_E:
        return Material.from_E_nu(table.number("E", ge=lo, le=hi, why=why), nu)
    return Material.from_G_nu(table.number("G", G, ge=lo, le=hi, why=why), nu)


def _materials(top: Table) -> ContactMaterial:
    table = top.table("material")
    if not table.data:
        return ContactMaterial.steel()
    if table.has("wheel") or table.has("rail"):
        wheel_t, rail_t = table.table("wheel", required=True), table.table("rail", required=True)
        wheel, rail = read_material(wheel_t), read_material(rail_t)
        wheel_t.done()
        rail_t.done()
    else:
        wheel = rail = read_material(table)
    table.done()
    return ContactMaterial.of(wheel, rail)


def _geometry(top: Table) -> Geometry:
    t = top.table("geometry", required=True)
    kind = t.string("type", "quadratic", choices=("quadratic", "ellipse", "line"))
    if kind == "line":
        geometry = Geometry(kind, A=t.number("A", gt=0.0, why="curvature 1/(2R) of the line contact"),
                            length=t.number("length", ge=LINE_LENGTH_LIMITS[0], le=LINE_LENGTH_LIMITS[1],
                                            why="length of the line along y [m] (CONTACT's DY), "
                                                "far beyond the contact's half-width"))
    elif kind == "quadratic":
        A = t.number("A", gt=0.0, why="curvature must be positive for a Hertzian contact")
        if t.has("B") == t.has("a_over_b"):
            raise t.error("B", "give exactly one of B [1/m] and a_over_b")
        lo, hi = AXIS_RATIO_LIMITS
        geometry = Geometry(kind, A=A, B=t.number("B", None, gt=0.0,
                                                  why="curvature must be positive for a Hertzian contact"),
                            a_over_b=t.number("a_over_b", None, ge=lo, le=hi,
                                              why="semi-axis ratio of the Hertz ellipse"))
        if geometry.B is not None:
            _check_axis_ratio(t, "B", _ratio_of_curvatures(A, geometry.B),
                              f"curvatures A = {A:g}, B = {geometry.B:g} 1/m give")
    else:
        geometry = Geometry(kind, a=t.number("a", gt=0.0), b=t.number("b", gt=0.0))
        _check_axis_ratio(t, "b", geometry.a / geometry.b,
                          f"a = {geometry.a:g} m, b = {geometry.b:g} m give")
        lo, hi = SEMI_AXIS_LIMITS
        for key in ("a", "b"):
            t.check_number(key, getattr(geometry, key), ge=lo, le=hi,
                           why="semi-axis [m], plausible 1 µm … 100 mm; wheel-rail patches are 2-10 mm")
    t.done()
    return geometry


def _ratio_of_curvatures(A: float, B: float) -> float:
    """a/b of the Hertz ellipse of curvatures A (along x), B [1/m] (the larger curvature's
    axis is the shorter one). For a curvature ratio beyond 1e7, whose ellipse (a/b or b/a
    > 9000; 9785 at 1e7) is far outside AXIS_RATIO_LIMITS, 0.0 (A > B) or inf (B > A)."""
    from railti.model.contact.normal.hertz import axis_ratio_from_curvatures

    if max(A / B, B / A) > 1e7:
        return 0.0 if A > B else math.inf
    g = axis_ratio_from_curvatures(A, B)  # short/long
    return g if A > B else 1.0 / g


def _check_axis_ratio(t: Table, key: str, ratio: float, what: str) -> None:
    lo, hi = AXIS_RATIO_LIMITS
    if not lo <= ratio <= hi:
        got = {0.0: "an a/b below 1/9000", math.inf: "an a/b above 9000"}.get(ratio, f"a/b = {ratio:.3g}")
        raise t.error(key, f"{what} {got} for the Hertz ellipse; it must lie within "
                           f"{lo:g} … {hi:g} (Kalker's creepage coefficients and the Hertz "
                           "solution are not made for slenderer ellipses)")


def _grid(top: Table, line: bool = False) -> Grid:
    """[grid]; a line contact has ny = 1 (one strip along y)."""
    t = top.table("grid")
    scale = t.raw("scale", 1.1)
    lo, hi = SCALE_LIMITS
    why = ("the grid spans ±scale·(a, b) of the Hertz ellipse: below 1 it cuts off the "
           "contact patch, above 10 few elements lie in it")
    if isinstance(scale, (int, float)) and not isinstance(scale, bool):
        scale = (t.check_number("scale", scale, ge=lo, le=hi, why=why),) * 2
    else:
        scale = t.numbers("scale", length=2)
        for value in scale:
            t.check_number("scale", value, ge=lo, le=hi, why=why)
    nx = t.integer("nx", 40, ge=GRID_MIN, le=4096)
    ny = t.integer("ny", 1, ge=1, le=1) if line else t.integer("ny", 40, ge=GRID_MIN, le=4096)
    grid = Grid(nx=nx, ny=ny, scale=tuple(scale), **_explicit_grid(t, line))
    if grid.nx * grid.ny > GRID_MAX_ELEMENTS:
        raise t.error("nx", f"{grid.nx} × {grid.ny} = {grid.nx * grid.ny} elements; at most "
                            f"{GRID_MAX_ELEMENTS} (512 × 512: NORM and TANG take about a minute "
                            "and a GB there, and a contact patch is resolved with far fewer)")
    t.done()
    return grid


def _explicit_grid(t: Table, line: bool) -> dict:
    """x0, y0, dx, dy [m] of an explicit grid ([grid], all four or none; CONTACT's XL, YL,
    DX, DY): the corner of element (0, 0) within ±DEPTH_LIMIT, the element size within
    ELEMENT_SIZE_LIMITS; not with ``scale`` nor a line contact."""
    keys = ("x0", "y0", "dx", "dy")
    given = [key for key in keys if t.has(key)]
    if not given:
        return {}
    if len(given) < len(keys):
        missing = [key for key in keys if key not in given]
        raise t.error(missing[0], f"an explicit grid needs x0, y0, dx and dy [m]; {', '.join(given)} "
                                  f"given, {', '.join(missing)} missing")
    if t.has("scale"):
        raise t.error("scale", "is the grid's extent over the Hertz ellipse; not used with an explicit "
                               "grid (x0, y0, dx, dy)")
    if line:
        raise t.error("dx", "an explicit grid is not available for a line contact ([geometry] type = \"line\")")
    lo, hi = ELEMENT_SIZE_LIMITS
    out = {key: t.number(key, ge=lo, le=hi, why=f"element size [m], {lo:g} … {hi:g} m") for key in ("dx", "dy")}
    out.update({key: t.number(key, ge=-DEPTH_LIMIT, le=DEPTH_LIMIT,
                              why=f"corner of the grid [m] from the origin of the gap, within ±{DEPTH_LIMIT:g} m")
                for key in ("x0", "y0")})
    return out


def _theory_options(t: Table, method: str) -> dict:
    """The method's own keys (its ``case_options``, e.g. FASTSIM's traction_bound and
    flexibility), each with its choices and the first as default; another method's keys are
    rejected (and listed as known keys of the table)."""
    own = THEORIES[method].case_options
    for name, other in THEORIES.items():
        if name != method:
            t.unused([key for key in other.case_options if key not in own],
                     f"is a {other.title} setting; not used by method {method!r}")
    return {key: t.string(key, choices[0], choices=choices) for key, choices in own.items()}


def _shift(t: Table) -> tuple[float, float] | None:
    """shift = [wx, wy] [m], each within ±APPROACH_LIMITS[1] (a rigid shift of 10 mm is far
    beyond any partial-slip problem: full slip sets in at micrometres)."""
    shift = t.numbers("shift", None, length=2)
    for value in shift or ():
        t.check_number("shift", value, ge=-APPROACH_LIMITS[1], le=APPROACH_LIMITS[1],
                       why="rigid shift [m]; full slip sets in at micrometres")
    return shift


def _tangential(top: Table) -> Tangential:
    t = top.table("tangential")
    if t.data and not t.has("problem"):
        raise t.error("problem", f"is required in [tangential] (one of {', '.join(map(repr, PROBLEMS))})")
    problem = t.string("problem", "none", choices=PROBLEMS)
    if problem == "none":
        method = t.string("method", "hertz", choices=NORMAL_METHODS)
        t.done()
        return Tangential(problem="none", method=method)
    method = t.string("method", "fastsim", choices=METHODS)
    if problem == "shift" and method not in SHIFT_METHODS:
        raise t.error("problem", "the shift problem needs " + " or ".join(f"method = \"{m}\"" for m in SHIFT_METHODS))
    exact = {}
    forces = [name for name, theory in THEORIES.items() if theory.prescribed_forces]
    if THEORIES[method].prescribed_forces:
        lo, hi = -FORCE_LIMITS[1], FORCE_LIMITS[1]
        exact = dict(fx=t.number("fx", None, ge=lo, le=hi, why="prescribed force [N]"),
                     fy=t.number("fy", None, ge=lo, le=hi, why="prescribed force [N]"))
    else:
        t.unused(("fx", "fy"), f"is a prescribed force of method {' or '.join(map(repr, forces))}; "
                               f"not used by method {method!r}")
    if method in SHIFT_METHODS and problem == "shift":
        exact["shift"] = _shift(t)
    else:
        if method in SHIFT_METHODS:
            exact["shift"] = None
        t.unused(("shift",), "is the rigid shift of problem = \"shift\"; not used by problem "
                             f"{problem!r} with method {method!r}")
    friction = _friction_law(t, method, problem, exact)
    exact.update(_exact_options(t, method, problem))
    needs_creepage = problem == "steady" and exact.get("fx") is None and exact.get("fy") is None
    if problem == "shift" and exact["shift"] is None and exact.get("fx") is None and exact.get("fy") is None:
        raise t.error("shift", "give shift = [wx, wy] [m] or a prescribed force fx / fy [N]")
    result = Tangential(
        problem=problem,
        method=method,
        creepage=t.numbers("creepage", None if not needs_creepage else REQUIRED, length=3) or (0.0, 0.0, 0.0),
        mu=friction.static if friction is not None else
        t.number("mu", gt=MU_LIMITS[0],
                 why="a friction coefficient cannot be negative, and a "
                     "frictionless contact carries no tangential force: for "
                     "the normal problem alone give problem = \"none\""),
        friction=friction,
        speed=t.number("speed", 1.0 if problem == "shift" else REQUIRED, gt=0.0, why="rolling speed"),
        **_theory_options(t, method),
        **exact,
        **_slope_reduction(t, method),
    )
    t.done()
    return result


def _slope_reduction(t: Table, method: str) -> dict:
    """FASTSIM's slope_reduction = [k0, alpha_inf, beta] (the modified FASTSIM, CONTACT's
    K0_MF, ALFAMF, BETAMF; :mod:`railti.model.contact.tangential.fastsim_slope`)."""
    if method != "fastsim":
        t.unused(("slope_reduction",), f"is a setting of method \"fastsim\"; not used by method {method!r}")
        return {}
    if not t.has("slope_reduction"):
        return {}
    k0, alpha, beta = t.numbers("slope_reduction", length=3)
    t.check_number("slope_reduction", k0, gt=0.0, le=1.0, why="k0, the initial slope's reduction")
    t.check_number("slope_reduction", alpha, ge=0.0, le=1.0, why="alpha_inf = k_inf / k0")
    t.check_number("slope_reduction", beta, ge=0.0, le=1.0e6, why="beta, the creepage multiplier")
    return {"slope_reduction": (k0, alpha, beta)}


def _exact_options(t: Table, method: str, problem: str) -> dict:
    """chi (steady rolling) and the outer loop's max_outer / outer_tol of method "exact"."""
    if method != "exact":
        t.unused(("chi", "max_outer", "outer_tol"), "is a setting of method \"exact\"; not used "
                                                    f"by method {method!r}")
        return {}
    out = {}
    if problem == "steady":
        chi = t.number("chi", 0.0, why="rolling direction [°]: 0 (towards +x) or 180 (towards −x)")
        if chi not in (0.0, 180.0):
            raise t.error("chi", f"= {chi:g}: steady rolling supports the rolling directions 0 "
                                 "(towards +x) and 180 (towards −x) only, as CONTACT's steady solvers")
        out["chi"] = chi
    else:
        t.unused(("chi",), f"is the rolling direction of problem = \"steady\"; not used by problem {problem!r}")
    out["max_outer"] = t.integer("max_outer", None, ge=1, le=100)
    lo, hi = OUTER_TOL_LIMITS
    out["outer_tol"] = t.number("outer_tol", None, ge=lo, le=hi,
                                why="relative change of the tractions between outer passes")
    return out


#: the keys of a slip-velocity law (CONTACT's FKIN, FLIN1/FRAT1/FEXP1, SABSH1, …, MEMDST,
#: MEM_S0 in SI: velocities in m/s, the memory distance in m)
LAW_KEYS = ("mu_kinetic", "f1", "slip_half1", "f2", "slip_half2", "memory_distance", "memory_velocity")
#: the keys of the temperature law (CONTACT's L = 6: FREF, TREF, DFHEAT, DTHEAT)
HEAT_KEYS = ("mu_reference", "t_ref", "d_mu", "dt_heat")
FRICTION_LAWS = ("coulomb",) + SLIP_LAWS + ("temperature",)
#: temperatures [°C] accepted for t_ref and the range dt_heat [K]
HEAT_LIMITS = (-100.0, 1500.0)
#: the largest halving velocity [m/s] accepted (CONTACT's default 10 m/s means "no effect"),
#: memory distance [m] (a relaxation over 1 m is no memory of the patch, a few mm long)
SLIP_HALF_LIMIT = 100.0
MEMORY_LIMIT = 1.0


def read_friction_law(t: Table, method: str, *, with_mu: bool = False,
                      fastsim_memory: bool = False) -> FrictionLaw | None:
    """The friction-law keys of table ``t`` (those of [tangential], module docstring) for a
    steady-rolling solve with tangential ``method`` and no prescribed forces (the wheelset
    case's and the scenario's [contact]); None for plain Coulomb (the key mu). with_mu: the
    table's mu is another setting beside the law; fastsim_memory: FASTSIM takes a memory
    distance (the run's, from step to step)."""
    return _friction_law(t, method, "steady", {}, with_mu=with_mu, fastsim_memory=fastsim_memory)


def _friction_law(t: Table, method: str, problem: str, exact: dict, *, with_mu: bool = False,
                  fastsim_memory: bool = False) -> FrictionLaw | None:
    """friction_law (a slip-velocity law, CONTACT's L = 2–4) or mu_profile = [[y, mu], …]
    [m, -]; None for plain Coulomb (the key mu). Both only with method "exact" (TANG), not with
    prescribed forces; a law not with the shift problem (no slip velocity)."""
    kind = t.string("friction_law", "coulomb", choices=FRICTION_LAWS)
    profile = t.raw("mu_profile", None)
    if kind == "coulomb":
        t.unused(LAW_KEYS, "is a parameter of a slip-velocity friction_law; not used with "
                           "friction_law = \"coulomb\"")
    if kind != "temperature":
        t.unused(HEAT_KEYS, "is a parameter of friction_law = \"temperature\"")
    else:
        t.unused(LAW_KEYS[:5], "is a parameter of a slip-velocity friction_law, not of \"temperature\"")
    if kind == "coulomb" and profile is None:
        return None
    key = "mu_profile" if kind == "coulomb" else "friction_law"
    if method not in ("exact", "fastsim"):
        raise t.error(key, f"only method \"exact\" (TANG) and \"fastsim\" solve a varying friction "
                           f"coefficient; the case uses method {method!r}")
    if method == "fastsim" and kind == "temperature":
        raise t.error(key, "temperature-dependent friction is not supported for FASTSIM (as in CONTACT, "
                           "whose input check refuses L = 6 with its FASTSIM, m_sinput.f90); use method "
                           "\"exact\"")
    if method == "fastsim" and not fastsim_memory and t.has("memory_distance") \
            and t.number("memory_distance", ge=0.0) > 0.0:
        raise t.error("memory_distance", "FASTSIM takes the steady μ of the patch's rigid slip "
                                         "velocity (as CONTACT's FASTSIM: no friction memory); give 0 "
                                         "or use method \"exact\"")
    if (exact.get("fx") is not None or exact.get("fy") is not None) and (method == "exact" or kind == "coulomb"):
        raise t.error(key, "prescribed forces (fx / fy) with a varying friction coefficient: not "
                           "supported; give the creepage")
    if not with_mu:
        t.unused(("mu",), f"is the Coulomb coefficient; {key} gives the friction here")
    if kind != "coulomb":
        if profile is not None:
            raise t.error("mu_profile", f"with friction_law = {kind!r}: not supported (give one)")
        if problem == "shift":
            raise t.error("friction_law", "a slip-velocity law needs a rolling problem; a shift has "
                                          "no slip velocity")
        memory = dict(memory_distance=t.number("memory_distance", 0.0, ge=0.0, le=MEMORY_LIMIT,
                                               why="friction memory distance d_c [m]"),
                      memory_velocity=t.number("memory_velocity", 0.01, gt=0.0, le=SLIP_HALF_LIMIT,
                                               why="friction memory background velocity s_0 [m/s]"))
        if kind == "temperature":
            ref = t.number("mu_reference", gt=0.0, le=MU_LIMITS[1], why="friction coefficient below t_ref")
            d_mu = t.number("d_mu", ge=-ref, le=MU_LIMITS[1] - ref,
                            why="change of the friction coefficient at high temperature (mu_reference + "
                                "d_mu within 0 … 2)")
            if ref + d_mu <= 0.0:
                raise t.error("d_mu", "mu_reference + d_mu must be > 0 (TANG bounds the traction by mu p_n)")
            law = TemperatureLaw(ref, t.number("t_ref", ge=HEAT_LIMITS[0], le=HEAT_LIMITS[1],
                                               why="temperature [°C] where the friction starts to change"),
                                 d_mu, t.number("dt_heat", gt=0.0, le=HEAT_LIMITS[1] - HEAT_LIMITS[0],
                                                why="temperature range [K] of the change"),
                                 **memory)
            return FrictionLaw.make(law)
        mu_k = t.number("mu_kinetic", gt=0.0, le=MU_LIMITS[1], why="friction coefficient at large slip velocity")
        terms = [(t.number("f1", ge=0.0, le=MU_LIMITS[1], why="size of the law's first term"),
                  t.number("slip_half1", gt=0.0, le=SLIP_HALF_LIMIT, why="slip velocity [m/s] that halves the first term"))]
        if t.has("f2") or t.has("slip_half2"):
            terms.append((t.number("f2", ge=0.0, le=MU_LIMITS[1], why="size of the law's second term"),
                          t.number("slip_half2", gt=0.0, le=SLIP_HALF_LIMIT,
                                   why="slip velocity [m/s] that halves the second term")))
        if mu_k + sum(f for f, _ in terms) > MU_LIMITS[1]:
            raise t.error("f1", f"the static coefficient mu_kinetic + f1 + f2 exceeds {MU_LIMITS[1]:g}")
        return FrictionLaw.make(SlipVelocityLaw(kind, mu_k, tuple(terms), **memory))
    if not isinstance(profile, list) or not profile or not all(
            isinstance(row, list) and len(row) == 2 for row in profile):
        raise t.error("mu_profile", f"must be a list of pairs [y [m], mu], got {profile!r}")
    y = tuple(t.check_number("mu_profile", row[0], ge=-1.0, le=1.0, why="lateral position y [m]") for row in profile)
    mu = tuple(t.check_number("mu_profile", row[1], gt=MU_LIMITS[0], le=MU_LIMITS[1], why="friction coefficient")
               for row in profile)
    if any(b <= a for a, b in zip(y, y[1:])):
        raise t.error("mu_profile", "the y values must be strictly increasing")
    return FrictionLaw.make(profile=FrictionProfile(y, mu))


def _subsurface(top: Table, tangential: Tangential) -> Subsurface | None:
    """[subsurface] (module docstring), or None without it."""
    if not top.has("subsurface"):
        return None
    t = top.table("subsurface")
    if tangential.problem != "none" and tangential.method not in GRID_METHODS:
        raise t.error("depths", f"the subsurface stresses need the pressure on a grid: problem = "
                                f"\"none\" (Hertz) or a grid method ({', '.join(GRID_METHODS)}), "
                                f"the case uses method {tangential.method!r}")
    return read_subsurface(t)


def read_subsurface(t: Table, points: bool = True) -> Subsurface:
    """The depths [m], shear yield stress k [Pa] and (``points``: allowed) the points x, y [m]
    of a [subsurface] table ``t``; also ``railti wheelset``'s [subsurface] (no points)."""
    why = (f"depth below the surface [m], 0 … {DEPTH_LIMIT:g} m: a patch's field reaches a few "
           "semi-axes (mm) deep")
    if t.has("depths") == (t.has("z_max") or t.has("nz")):
        raise t.error("depths", "give either depths = [z, ...] [m] or z_max [m] and nz")
    if t.has("depths"):
        depths = t.numbers("depths")
        if not 1 <= len(depths) <= DEPTHS_MAX:
            raise t.error("depths", f"{len(depths)} depths; give 1 … {DEPTHS_MAX}")
        for z in depths:
            t.check_number("depths", z, ge=0.0, le=DEPTH_LIMIT, why=why)
        depths = tuple(sorted(set(depths)))
    else:
        z_max = t.number("z_max", gt=0.0, le=DEPTH_LIMIT, why=why)
        nz = t.integer("nz", ge=2, le=DEPTHS_MAX)
        depths = tuple(z_max * i / (nz - 1) for i in range(nz))
    if not points:
        t.unused(("x", "y"), "is not a key of this [subsurface]: the stresses are at the element centres")
    points = {}
    if t.has("x") != t.has("y"):
        raise t.error("x" if not t.has("x") else "y", "give both x = [...] and y = [...] [m], or neither "
                                                     "(the element centres)")
    for key in ("x", "y"):
        values = t.numbers(key, None)
        if values is not None:
            if not 1 <= len(values) <= DEPTHS_MAX:
                raise t.error(key, f"{len(values)} points; give 1 … {DEPTHS_MAX}")
            for value in values:
                t.check_number(key, value, ge=-DEPTH_LIMIT, le=DEPTH_LIMIT,
                               why=f"a point of the contact plane [m], within ±{DEPTH_LIMIT:g} m")
            points[key] = tuple(sorted(set(values)))
    if points and len(points["x"]) * len(points["y"]) * len(depths) > POINTS_MAX:
        raise t.error("x", f"{len(points['x'])} × {len(points['y'])} × {len(depths)} points; at most "
                           f"{POINTS_MAX} (each is summed over every element directly)")
    lo, hi = SHEAR_YIELD_LIMITS
    k = t.number("k", None, ge=lo, le=hi, why="yield stress in shear [Pa]; rail and wheel "
                                                "steels 300e6 … 600e6 Pa")
    t.done()
    return Subsurface(depths, k, **points)


THERMAL_KEYS = {  # key: (default, bounds, why)
    "bulk": (20.0, (-100.0, 1000.0), "bulk temperature [°C]: -100 … 1000 °C"),
    "conductivity": (50.0, (1.0, 500.0), "thermal conductivity [W/(m K)]: steels 40 … 60"),
    "density": (7850.0, (1000.0, 25000.0), "density [kg/m³]: steel 7850"),
    "heat_capacity": (450.0, (100.0, 5000.0), "specific heat capacity [J/(kg K)]: steel 450"),
}


def _temperature(top: Table, tangential: Tangential) -> Temperature | None:
    """[temperature] (module docstring), or None without it."""
    if not top.has("temperature"):
        return None
    t = top.table("temperature")
    if tangential.problem != "steady" or tangential.method not in GRID_METHODS:
        raise t.error("bulk", "the surface temperature needs the frictional power on a grid: "
                              f"problem = \"steady\" with a grid method ({', '.join(GRID_METHODS)})")
    return read_temperature(t)


def read_temperature(t: Table) -> Temperature:
    """The thermal constants of a [temperature] table ``t`` (THERMAL_KEYS: each a number for
    both bodies or [wheel, rail]); also ``railti wheelset``'s [temperature]."""
    from railti.model.contact.temperature import ThermalBody

    values = {}
    for key, (default, (lo, hi), why) in THERMAL_KEYS.items():
        raw = t.raw(key, default)
        if isinstance(raw, (int, float)) and not isinstance(raw, bool):
            pair = (t.check_number(key, raw, ge=lo, le=hi, why=why),) * 2
        else:
            pair = t.numbers(key, length=2)
            for value in pair:
                t.check_number(key, value, ge=lo, le=hi, why=why)
        values[key] = pair
    t.done()
    return Temperature(*(ThermalBody(**{key: values[key][n] for key in THERMAL_KEYS}) for n in (0, 1)))


def _heat_bodies(top: Table, tangential: Tangential, temperature: Temperature | None) -> Tangential:
    """The tangential settings with the temperature friction law given [temperature]'s bodies."""
    from dataclasses import replace

    law = getattr(tangential.friction, "law", None)
    if not isinstance(law, TemperatureLaw):
        return tangential
    if temperature is None:
        raise top.table("tangential").error(
            "friction_law", "\"temperature\" needs a [temperature] table (the bodies' thermal "
                            "constants; an empty one takes steel at 20 °C)")
    law = replace(law, wheel=temperature.wheel, rail=temperature.rail)
    return replace(tangential, friction=FrictionLaw.make(law))


def contact_case_from_dict(data: dict, *, text: str = "", source: str = "") -> ContactCase:
    top = Table(data, "", source)
    material = _materials(top)
    geometry = _geometry(top)
    grid = _grid(top, line=geometry.kind == "line")
    if top.has("stage"):
        return _staged_case(top, material, geometry, grid, text, source)
    normal = top.table("normal", required=True)
    if normal.has("force") == normal.has("approach"):
        raise normal.error("force", "give exactly one of force [N] and approach [m]")
    force = normal.number("force", None, ge=FORCE_LIMITS[0], le=FORCE_LIMITS[1],
                          why="normal force [N], plausible within 1e-6 … 1e8 N: 1e8 N is "
                              "10 000 t, far beyond small-strain elastic contact")
    approach = normal.number("approach", None, ge=APPROACH_LIMITS[0], le=APPROACH_LIMITS[1],
                             why="approach of the bodies [m], plausible within 1e-9 … 1e-2 m: 1 nm "
                                 "is below any surface roughness, 10 mm far beyond "
                                 "small-strain elastic contact")
    if geometry.kind == "line" and approach is not None:
        raise normal.error("approach", "a line contact ([geometry] type = \"line\") takes the "
                                       "force [N] on its length; its approach is not defined by "
                                       "the contact alone")
    normal.done()
    tangential = _tangential(top)
    if geometry.kind == "line" and not tangential.on_grid:
        raise top.table("geometry").error("type", "\"line\" needs the grid method: method = "
                                                  "\"exact\" (problem = \"none\" or a tangential problem)")
    subsurface = _subsurface(top, tangential)
    temperature = _temperature(top, tangential)
    wear = read_wear(top, Path(source).parent if source and not source.startswith("<") else None)
    if wear is not None and (tangential.problem != "steady" or tangential.method not in GRID_METHODS):
        used = (f'problem = "{tangential.problem}"' if tangential.problem != "steady"
                else f"method {tangential.method!r}")
        raise top.table("wear").error("law", "wear needs the slip of every element: a grid method "
                                      f"({', '.join(GRID_METHODS)}) with problem = \"steady\", "
                                      f"the case has {used}")
    tangential = _heat_bodies(top, tangential, temperature)
    top.done()
    if top.has("grid") and subsurface is None and not tangential.on_grid:
        raise top.error("grid", f"section is used only by the grid methods ({', '.join(GRID_METHODS)}; "
                                "with problem = \"none\": method = \"exact\") and by [subsurface]")
    if grid.explicit and tangential.method != "exact":
        raise top.table("grid").error("dx", "an explicit grid (x0, y0, dx, dy) is the grid of NORM and TANG: "
                                            "method = \"exact\"")
    case = ContactCase(material=material, geometry=geometry, grid=grid, normal_force=force,
                       approach=approach, tangential=tangential, text=text, source=source,
                       subsurface=subsurface, temperature=temperature, wear=wear)
    _check_hertz(case, normal)
    return case


def _staged_case(top: Table, material, geometry: Geometry, grid: Grid, text: str, source: str) -> ContactCase:
    """A case of [[stage]] tables (CONTACT's sequence of load stages, e.g. its spence35):
    each stage a shift problem (method "exact", problem "shift") with its own ``force`` [N]
    and, optionally, ``shift`` = [wx, wy] [m] (default [tangential] shift, else none), from
    the tractions of the stage before (the first from the unloaded state); the load comes from
    the stages, so [normal] gives none; on one grid for all stages (explicit, or over ±scale ×
    the last stage's Hertz ellipse). [subsurface], [temperature] and [wear] are single-stage
    tables (not with stages)."""
    from dataclasses import replace

    if geometry.kind == "line":
        raise top.table("geometry").error("type", "load stages ([[stage]]) are 3-D shift problems; not a line contact")
    normal = top.table("normal")
    for key in ("force", "approach"):
        if normal.has(key):
            raise normal.error(key, "the load is given per [[stage]] (force [N]); leave it out of [normal]")
    normal.done()
    tangential = _tangential(top)
    t = top.table("tangential")
    if tangential.problem != "shift" or tangential.method != "exact":
        raise t.error("problem", "load stages ([[stage]]) are shift problems: problem = \"shift\", method = \"exact\"")
    if tangential.fx is not None or tangential.fy is not None:
        raise t.error("fx" if tangential.fx is not None else "fy",
                      "prescribed forces are not available with load stages ([[stage]]): give shifts")
    for name in ("subsurface", "temperature", "wear"):
        if top.has(name):
            raise top.error(name, "is a single-stage table; not available with load stages ([[stage]])")
    tables = top.tables("stage")
    if not 1 <= len(tables) <= STAGES_MAX:
        raise top.error("stage", f"{len(tables)} stages; give 1 … {STAGES_MAX}")
    stages = []
    for st in tables:
        force = st.number("force", ge=FORCE_LIMITS[0], le=FORCE_LIMITS[1], why="normal force of the stage [N]")
        shift = _shift(st) or tangential.shift or (0.0, 0.0)
        st.done()
        stages.append((st, Stage(force=force, shift=tuple(shift))))
    top.done()
    case = ContactCase(material=material, geometry=geometry, grid=grid, normal_force=stages[-1][1].force,
                       approach=None, tangential=tangential, text=text, source=source,
                       stages=tuple(stage for _t, stage in stages))
    for st, stage in stages:
        _check_hertz(replace(case, normal_force=stage.force), st)
    return case


def _check_hertz(case: ContactCase, normal: Table) -> None:
    """The Hertz solution of a case within plausibility: semi-axes within
    HERTZ_AXIS_LIMITS and p0 <= P0_LIMIT (InputError naming the prescribed force or approach
    otherwise): a length in mm typed for m or a modulus in MPa for Pa gives factors of 1e3 …
    1e9 beyond them."""
    from railti.model.contact.single import solve_hertz

    h = solve_hertz(case)
    key = "force" if case.normal_force is not None else "approach"
    given = (f"force = {case.normal_force:g} N" if key == "force" else f"approach = {case.approach:g} m")
    lo, hi = HERTZ_AXIS_LIMITS
    if not (lo <= h.a <= hi and lo <= h.b <= hi):
        raise normal.error(key, f"{given} gives a Hertz ellipse of a = {h.a:.3g} m, b = {h.b:.3g} m, "
                                f"outside the plausible {lo:g} … {hi:g} m (wheel-rail patches "
                                "are 2-10 mm): check the units of the geometry and the load")
    if not h.p0 <= P0_LIMIT:
        raise normal.error(key, f"{given} gives a Hertz pressure p0 = {h.p0:.3g} Pa on the "
                                f"{h.a:.3g} × {h.b:.3g} m ellipse, above {P0_LIMIT:g} Pa (half of "
                                "steel's E, a hundred times its yield stress): check the units of "
                                "the geometry and the load")
