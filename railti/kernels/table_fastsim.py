"""FASTSIM on the patches of the table contact and the per-wheel sums, in one serial launch.

After the table kernels (:mod:`railti.kernels.contact_table`) have written the patch rows
``pk`` (a, b, creepages, N) and the Hertz approaches, :class:`railti.model.wheel_rail.tabulated.TabulatedContact`
used to take the patches in contact out in NumPy, build FASTSIM's parameter rows (Kalker's
flexibilities from a look-up of 1/C in a/b, :func:`railti.model.contact.tangential.fastsim._fill_rows`),
launch FASTSIM, write the forces back and launch the per-wheel sums: ≈ 35 µs of Python and two
launches per evaluation, four evaluations per time step. This kernel does the same per patch,
term by term, and then the sums (:func:`railti.kernels.wheel_sums.sum_wheel`):

* a patch in contact (Hertz approach > 0): g = a/b, 1/C11, 1/C22, 1/C23 linearly interpolated
  in g on Kalker's table at ν (``np.interp``'s rule: the interval with ratio_j ≤ g < ratio_{j+1},
  slope (f_{j+1} − f_j)/(ratio_{j+1} − ratio_j) times (g − ratio_j) plus f_j, the end values
  outside), L1 = (a / C11) · 8/(3G), L2 = (a / C22) · 8/(3G), L3 = (a √g / C23) · π/(4G)
  (Kalker's simplified theory, CONTACT's MATER = 3; blended in FASTSIM's march where the
  theory says so), the FASTSIM row of
  :data:`railti.kernels.fastsim_strips.COLUMN` and :func:`railti.kernels.fastsim_strips.solve_row`:
  its Fx, Fy, Mz into ``pk`` and its frictional power into ``power``;
* a patch not in contact: zero forces and power.

A patch whose g lies outside the table (a/b or b/a below 0.1: Kalker's asymptotes hold there,
which the Python formulation evaluates) sets ``settings[SETTINGS.outside]`` to 1; the caller
then solves that evaluation's tangential problem in Python instead (the kernel's forces are not
used).

Arrays (float64, C-contiguous): ``pk`` (nw, 2, P, len(PATCH_ROW)), ``approach`` (nw, 2, P),
``trig`` (nw, 2, P, len(TRIG)) as :mod:`railti.kernels.contact_table` writes them; out:
``sums`` (nw, 2, len(wheel_sums.OUT)), ``pick`` (nw, 2, len(PATCH_ROW)) as
:mod:`railti.kernels.wheel_sums`, ``power`` (nw, 2, P) [W]; ``work`` (nw · 2 · P,
fastsim_strips.ROW) FASTSIM's packed rows (row (i · 2 + c) · P + p); ``kalker`` (len(KALKER), n)
the table at ν (rows :data:`KALKER`); ``settings`` (len(SETTINGS),), the columns :data:`SETTINGS`:
μ, V [m/s], the grid nx, ny, its extent sx, sy (times a, b), the traction bound (0 parabolic,
1 elliptic), FASTSIM's offset, scaled and blend, 8/(3G), π/(4G) [1/Pa], the table's range lo, hi of a/b, and the flag ``outside``
written by the kernel.

Friction laws (the :func:`_tangential_sums_law` and :func:`_evaluate_law` launches, which take
two more arrays; the Coulomb launches above compile none of it): ``law`` (len(LAW),), the
columns :data:`LAW`, and ``memory`` (2, nw · 2 · P) [-]. Per patch in contact, as CONTACT's
FASTSIM takes a law (``fastsim_params`` in its m_solvpt.f90;
:mod:`railti.model.contact.tangential.fastsim_friction`): μ(s_R) at the rigid slip velocity
s_R = V √(ξ² + η²) of CONTACT's slip-velocity law ``kind`` (1 linear, 2 rational, 3
exponential; 0: Coulomb, settings' μ), μ = μ_k + f1 h(s/s_h1) + f2 h(s/s_h2)
(:class:`railti.model.contact.friction.SlipVelocityLaw`); with a memory distance d_c > 0
(CONTACT's MEMDST, MEM_S0) μ relaxes from the patch's μ of the previous step, ``memory[0,
row]`` (< 0: none, the steady μ(s_R)), over the step dt: μ = θ μ_before + (1 − θ) μ(s_R), θ =
d_c / (d_c + dt max(s_R, s_0)); each evaluation writes its μ to ``memory[1, row]`` (μ_s for a
patch out of contact: material entering is fresh), which the caller makes the next step's
``memory[0]``. The flexibilities are blended with μ_s (CONTACT's ``simpflex`` with
``fric%fstat()``), and with k0 > 0 the modified FASTSIM's slope reduction divides them by
k = k0 (α∞ + (1 − α∞)/(1 + β ε)), ε = G π a_e b_e k0 C11 w / (4 μ N)
(:mod:`railti.model.contact.tangential.fastsim_slope`): a_e, b_e the equivalent ellipse of the
grid's contact elements (their count n_in, the extent in elements along x and y, the same for
every patch of a fixed grid over ±scale·(a, b)), C11 from 1/C11 interpolated in a_e/b_e (an
a_e/b_e outside the table sets ``outside``), w = √(ξ² + ν²), ν = η + φ a_e (η where |ν| < |η|).
A profile (Coulomb μ across the rail profile: K > 0 points (y_r [m], μ) after the row's LAW
columns, ``np.interp``'s rule) gives strip j of a patch μ(y_r) at y_r = y_rail + s_c y_j cos γ
(s_c = +1 on the left wheel, −1 on the right: the table's tangent axis t₂ points to +y of the
track on both, the rail coordinate towards the field side); ``strip_mu`` (nw · 2 · P, ny)
holds each strip's μ (the law's μ on every strip otherwise), which the march takes as its
traction bound (:func:`railti.kernels.fastsim_strips.march`); the patch's μ is then their
mean (CONTACT's f_eff, the slope reduction's), the flexibilities blended with the first's.
"""

import math

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, Columns, runtime
from railti.kernels.contact_table import PATCH_ROW, TRIG, geometry_of, normal_of
from railti.kernels.fastsim_strips import COLUMN as FASTSIM
from railti.kernels.fastsim_strips import ROW, _blend, march, solve_row
from railti.kernels.wheel_sums import OUT, sum_wheel

ti = runtime()

KALKER = Columns(("ratio", "r11", "r22", "r23", "s11", "s22", "s23"))
SETTINGS = Columns(("mu", "speed", "nx", "ny", "sx", "sy", "bound", "offset", "scaled", "blend", "k12", "k3", "lo",
                    "hi", "outside"))
#: the friction law's row (module docstring): the law's kind (0 Coulomb, 1 linear, 2 rational,
#: 3 exponential), μ_k, (f, s_h [m/s]) of its two terms (f2 = 0: one term), μ_s, the memory
#: distance d_c [m] (0: none) and velocity s_0 [m/s], the time step dt [s]; the slope
#: reduction's k0 (0: none), α∞, β, the grid's contact elements n_in and their extent along x
#: and y [elements], G [Pa]; the number K of a profile's points (0: none), whose (y_r [m], μ)
#: pairs follow the row (len(LAW) + 2K values in all)
LAW = Columns(("kind", "kinetic", "f1", "h1", "f2", "h2", "static", "memory", "velocity", "dt", "k0", "alpha",
               "beta", "n_in", "length", "width", "G", "n_profile"))
#: the codes of column ``kind``
LAW_KINDS = {"coulomb": 0, "linear": 1, "rational": 2, "exponential": 3}
_LN2 = math.log(2.0)
_PROFILE = len(LAW)     # the profile's first column in the law row


@ti.func
def _interval(kalker: ti.template(), g: float):
    """(j, (g − ratio_j) · slope_j for the three coefficients) of ``np.interp``'s rule, or j = −1
    below the table and j = n − 1 at or above its end (the end values hold there)."""
    n = kalker.shape[1]
    j = -1
    step = ti.Vector([0.0, 0.0, 0.0])
    if g >= kalker[KALKER.ratio, n - 1]:
        j = n - 1
    elif g > kalker[KALKER.ratio, 0]:
        lo, hi = 0, n - 1            # ratio[lo] <= g < ratio[hi]
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if kalker[KALKER.ratio, mid] <= g:
                lo = mid
            else:
                hi = mid
        j = lo
        for k in ti.static(range(3)):
            step[k] = kalker[KALKER.s11 + k, lo] * (g - kalker[KALKER.ratio, lo])
    return j, step


@ti.func
def _step_of(row, pk: ti.template(), approach: ti.template(), work: ti.template(), kalker: ti.template(),
             settings: ti.template()):
    """Loop 1 of the tangential part (see :func:`_tangential_sums`), row ``row`` of ``work``."""
    P = pk.shape[2]
    i, c, p = row // (2 * P), (row // P) % 2, row % P
    if row == 0:
        settings[SETTINGS.outside] = 0.0
    if approach[i, c, p] > 0.0:
        g = pk[i, c, p, PATCH_ROW.a] / pk[i, c, p, PATCH_ROW.b]
        if not (g >= settings[SETTINGS.lo] and g <= settings[SETTINGS.hi]):
            settings[SETTINGS.outside] = 1.0
        j, step = _interval(kalker, g)
        work[row, FASTSIM.nx] = ti.cast(j, ti.f64)
        for k in ti.static(range(3)):
            work[row, FASTSIM.L1 + k] = step[k]


@ti.func
def _pack_of(row, pk: ti.template(), approach: ti.template(), work: ti.template(), kalker: ti.template(),
             settings: ti.template()):
    """Loop 2: the FASTSIM row of patch row ``row`` but for the constants of its flexibilities."""
    P = pk.shape[2]
    i, c, p = row // (2 * P), (row // P) % 2, row % P
    if approach[i, c, p] > 0.0:
        a, b = pk[i, c, p, PATCH_ROW.a], pk[i, c, p, PATCH_ROW.b]
        j = ti.cast(work[row, FASTSIM.nx], ti.i32)
        r = ti.Vector([0.0, 0.0, 0.0])
        for k in ti.static(range(3)):
            if j < 0:
                r[k] = kalker[KALKER.r11 + k, 0]
            else:
                r[k] = work[row, FASTSIM.L1 + k] + kalker[KALKER.r11 + k, j]
        work[row, FASTSIM.a] = a
        work[row, FASTSIM.b] = b
        work[row, FASTSIM.N] = pk[i, c, p, PATCH_ROW.normal]
        work[row, FASTSIM.xi] = pk[i, c, p, PATCH_ROW.xi]
        work[row, FASTSIM.eta] = pk[i, c, p, PATCH_ROW.eta]
        work[row, FASTSIM.phi] = pk[i, c, p, PATCH_ROW.phi]
        work[row, FASTSIM.mu] = settings[SETTINGS.mu]
        work[row, FASTSIM.V] = settings[SETTINGS.speed]
        work[row, FASTSIM.sx] = settings[SETTINGS.sx]
        work[row, FASTSIM.sy] = settings[SETTINGS.sy]
        work[row, FASTSIM.bound] = settings[SETTINGS.bound]
        work[row, FASTSIM.offset] = settings[SETTINGS.offset]
        work[row, FASTSIM.scaled] = settings[SETTINGS.scaled]
        work[row, FASTSIM.blend] = settings[SETTINGS.blend]
        work[row, FASTSIM.L1] = a * r[0]        # times 8/(3G), 8/(3G), π/(4G) in the next loop
        work[row, FASTSIM.L2] = a * r[1]
        work[row, FASTSIM.L3] = (a * ti.sqrt(a / b)) * r[2]
        work[row, FASTSIM.nx] = settings[SETTINGS.nx]
        work[row, FASTSIM.ny] = settings[SETTINGS.ny]


@ti.func
def _term(kind, second: ti.template(), f, r):
    """One term f h(r) of a slip-velocity law of code ``kind`` (:data:`LAW_KINDS`), r = s / s_h,
    as :meth:`railti.model.contact.friction.SlipVelocityLaw.mu` evaluates it (the rational
    law's second term f / (1 + r²))."""
    h = 0.0
    if kind == 1:
        h = f * ti.max(0.0, 1.0 - 0.5 * r)
    elif kind == 2:
        d = 1.0 + r
        if ti.static(second):
            d = 1.0 + r * r
        h = f / d
    else:
        h = f * ti.exp(-_LN2 * r)
    return h


@ti.func
def _slope(row, work: ti.template(), kalker: ti.template(), settings: ti.template(), law: ti.template(), mu):
    """The slope reduction factor k of patch row ``row`` (module docstring) at the march's μ."""
    a, b = work[row, FASTSIM.a], work[row, FASTSIM.b]
    dx = 2.0 * work[row, FASTSIM.sx] * a / work[row, FASTSIM.nx]
    dy = 2.0 * work[row, FASTSIM.sy] * b / work[row, FASTSIM.ny]
    r = ti.sqrt(dx * dy * law[LAW.n_in] / math.pi)
    length, width = dx * law[LAW.length], dy * law[LAW.width]
    a_e, b_e = r * ti.sqrt(length / width), r * ti.sqrt(width / length)
    g = a_e / b_e
    if not (g >= settings[SETTINGS.lo] and g <= settings[SETTINGS.hi]):
        settings[SETTINGS.outside] = 1.0
    j, step = _interval(kalker, g)
    inverse = kalker[KALKER.r11, 0]
    if j >= 0:
        inverse = step[0] + kalker[KALKER.r11, j]
    C11 = 1.0 / inverse
    xi, eta, phi = work[row, FASTSIM.xi], work[row, FASTSIM.eta], work[row, FASTSIM.phi]
    nu_phi = eta + phi * a_e
    if ti.abs(nu_phi) < ti.abs(eta):
        nu_phi = eta
    w = ti.sqrt(xi * xi + nu_phi * nu_phi)
    k0, alpha = law[LAW.k0], law[LAW.alpha]
    eps = law[LAW.G] * math.pi * a_e * b_e * k0 * C11 * w / (4.0 * mu * work[row, FASTSIM.N])
    return k0 * (alpha + (1.0 - alpha) / (1.0 + law[LAW.beta] * eps))


@ti.func
def _profile_mu(law: ti.template(), y):
    """μ of the profile in the law row (its K points after LAW) at the rail coordinate y [m],
    ``np.interp``'s rule (the end values beyond the ends)."""
    base = _PROFILE
    last = base + 2 * (ti.cast(law[LAW.n_profile], ti.i32) - 1)
    mu = law[base + 1]
    if y >= law[last]:
        mu = law[last + 1]
    elif y > law[base]:
        k = base
        while law[k + 2] <= y:
            k += 2
        mu = (law[k + 3] - law[k + 1]) / (law[k + 2] - law[k]) * (y - law[k]) + law[k + 1]
    return mu


@ti.func
def law_of(row, pk: ti.template(), trig: ti.template(), work: ti.template(), kalker: ti.template(),
           settings: ti.template(), law: ti.template(), memory: ti.template(), strip_mu: ti.template()):
    """The friction law on patch row ``row`` of ``work`` (packed, its flexibilities final):
    its μ (module docstring) into the row and ``memory[1, row]`` and each strip's into
    ``strip_mu[row, j]`` (a profile: μ(y_r) at the strip's rail coordinate), its flexibilities
    blended with μ_s (a profile: its first strip's μ) and divided by the slope reduction k."""
    P = pk.shape[2]
    i, c, p = row // (2 * P), (row // P) % 2, row % P
    xi, eta = work[row, FASTSIM.xi], work[row, FASTSIM.eta]
    s = settings[SETTINGS.speed] * ti.sqrt(xi * xi + eta * eta)
    kind = ti.cast(law[LAW.kind], ti.i32)
    ny = ti.cast(work[row, FASTSIM.ny], ti.i32)
    mu = settings[SETTINGS.mu]
    blend_mu = law[LAW.static]
    if kind > 0:
        mu = law[LAW.kinetic] + _term(kind, False, law[LAW.f1], s / law[LAW.h1])
        mu += _term(kind, True, law[LAW.f2], s / law[LAW.h2])
        before = memory[0, row]
        if law[LAW.memory] > 0.0 and before >= 0.0:
            theta = law[LAW.memory] / (law[LAW.memory] + law[LAW.dt] * ti.max(s, law[LAW.velocity]))
            mu = theta * before + (1.0 - theta) * mu
    if law[LAW.n_profile] > 0.0:    # strip j at y_r = y_rail + s_c y_j cos γ (s_c: +1 left, −1 right)
        b = work[row, FASTSIM.b]
        sy = work[row, FASTSIM.sy]
        dy = 2.0 * sy * b / ny
        along = (1.0 - 2.0 * c) * trig[i, c, p, TRIG.n_z]
        total = 0.0
        for j in range(ny):
            m = _profile_mu(law, pk[i, c, p, PATCH_ROW.y_rail] + along * (-sy * b + (j + 0.5) * dy))
            strip_mu[row, j] = m
            total += m
        blend_mu = strip_mu[row, 0]
        mu = total / ny
    else:
        for j in range(ny):
            strip_mu[row, j] = mu
    memory[1, row] = mu
    work[row, FASTSIM.mu] = mu
    L1, L2, L3 = work[row, FASTSIM.L1], work[row, FASTSIM.L2], work[row, FASTSIM.L3]
    if work[row, FASTSIM.blend] > 0.5:
        L1, L2, L3 = _blend(L1, L2, L3, work[row, FASTSIM.a], work[row, FASTSIM.b], work[row, FASTSIM.N],
                            blend_mu, xi, eta, work[row, FASTSIM.phi])
        work[row, FASTSIM.blend] = 0.0
    if law[LAW.k0] > 0.0:
        k = _slope(row, work, kalker, settings, law, mu)
        L1, L2, L3 = L1 / k, L2 / k, L3 / k
    work[row, FASTSIM.L1] = L1
    work[row, FASTSIM.L2] = L2
    work[row, FASTSIM.L3] = L3


@ti.func
def _solve_with(i, pk: ti.template(), approach: ti.template(), trig: ti.template(), sums: ti.template(),
                pick: ti.template(), power: ti.template(), work: ti.template(), settings: ti.template(),
                with_law: ti.template(), kalker: ti.template(), law: ti.template(), memory: ti.template(),
                strip_mu: ti.template()):
    """:func:`_solve_of`, with the friction law (:func:`law_of`) where ``with_law``
    (compile-time; without it nothing of the law is compiled)."""
    P = pk.shape[2]
    for c in range(2):
        for p in range(P):
            fx, fy, mz, pw = 0.0, 0.0, 0.0, 0.0
            row = (i * 2 + c) * P + p
            if approach[i, c, p] > 0.0:
                work[row, FASTSIM.L1] *= settings[SETTINGS.k12]
                work[row, FASTSIM.L2] *= settings[SETTINGS.k12]
                work[row, FASTSIM.L3] *= settings[SETTINGS.k3]
                if ti.static(with_law):
                    law_of(row, pk, trig, work, kalker, settings, law, memory, strip_mu)
                    march(row, work, False, work, 0, work, work, strip_mu)
                else:
                    solve_row(row, work, False, work)
                fx, fy = work[row, FASTSIM.fx], work[row, FASTSIM.fy]
                mz, pw = work[row, FASTSIM.mz], work[row, FASTSIM.power]
            elif ti.static(with_law):
                memory[1, row] = law[LAW.static]
            pk[i, c, p, PATCH_ROW.fx] = fx
            pk[i, c, p, PATCH_ROW.fy] = fy
            pk[i, c, p, PATCH_ROW.mz] = mz
            power[i, c, p] = pw
        sum_wheel(i, c, pk, approach, trig, sums, pick)


@ti.func
def _solve_of(i, pk: ti.template(), approach: ti.template(), trig: ti.template(), sums: ti.template(),
              pick: ti.template(), power: ti.template(), work: ti.template(), settings: ti.template()):
    """Loop 3: FASTSIM of wheelset i's patches in contact, their forces and power, its wheels' sums."""
    _solve_with(i, pk, approach, trig, sums, pick, power, work, settings, False, settings, settings, settings,
                settings)


@ti.func
def _solve_law_of(i, pk: ti.template(), approach: ti.template(), trig: ti.template(), sums: ti.template(),
                  pick: ti.template(), power: ti.template(), work: ti.template(), kalker: ti.template(),
                  settings: ti.template(), law: ti.template(), memory: ti.template(), strip_mu: ti.template()):
    """Loop 3 with the friction law ``law``, its ``memory`` and the strips' μ ``strip_mu``
    (module docstring)."""
    _solve_with(i, pk, approach, trig, sums, pick, power, work, settings, True, kalker, law, memory, strip_mu)


@ti.kernel
def _tangential_sums(pk: ti.types.ndarray(dtype=ti.f64, ndim=4), approach: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     trig: ti.types.ndarray(dtype=ti.f64, ndim=4), sums: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     pick: ti.types.ndarray(dtype=ti.f64, ndim=3), power: ti.types.ndarray(dtype=ti.f64, ndim=3),
                     work: ti.types.ndarray(dtype=ti.f64, ndim=2), kalker: ti.types.ndarray(dtype=ti.f64, ndim=2),
                     settings: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    # Three top-level loops, run one after the other (Taichi's offloaded tasks). The first
    # stores the interpolation's step (g − ratio_j) · slope_j, the second adds the node value
    # f_j and multiplies by a, the third by the constants 8/(3G), π/(4G) and marches: task
    # boundaries between the steps, so that fast math can neither fuse a multiply and an add
    # nor regroup the products (a · 8/(3G) shared by L1 and L2), and the flexibilities are
    # those of the NumPy formulation to the bit.
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _step_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _pack_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for i in range(pk.shape[0]):
        _solve_of(i, pk, approach, trig, sums, pick, power, work, settings)


@ti.kernel
def _evaluate(table: ti.types.ndarray(dtype=ti.f64, ndim=4), wheels: ti.types.ndarray(dtype=ti.f64, ndim=3),
              patches: ti.types.ndarray(dtype=ti.f64, ndim=4), pk: ti.types.ndarray(dtype=ti.f64, ndim=4),
              approach: ti.types.ndarray(dtype=ti.f64, ndim=3), trig: ti.types.ndarray(dtype=ti.f64, ndim=4),
              sums: ti.types.ndarray(dtype=ti.f64, ndim=3), pick: ti.types.ndarray(dtype=ti.f64, ndim=3),
              power: ti.types.ndarray(dtype=ti.f64, ndim=3), work: ti.types.ndarray(dtype=ti.f64, ndim=2),
              kalker: ti.types.ndarray(dtype=ti.f64, ndim=2), settings: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    # The table kernels' two loops (contact_table._geometry, _normal: nothing between them
    # when no surface irregularity is given) and the three of _tangential_sums, each its own
    # task as in those kernels.
    ti.loop_config(serialize=True)
    for i in range(wheels.shape[0]):
        geometry_of(i, table, wheels, pk, approach, trig, patches)
    ti.loop_config(serialize=True)
    for i in range(wheels.shape[0]):
        normal_of(i, wheels, patches, trig, approach, pk)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _step_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _pack_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for i in range(pk.shape[0]):
        _solve_of(i, pk, approach, trig, sums, pick, power, work, settings)


@ti.kernel
def _tangential_sums_law(pk: ti.types.ndarray(dtype=ti.f64, ndim=4), approach: ti.types.ndarray(dtype=ti.f64, ndim=3),
                         trig: ti.types.ndarray(dtype=ti.f64, ndim=4), sums: ti.types.ndarray(dtype=ti.f64, ndim=3),
                         pick: ti.types.ndarray(dtype=ti.f64, ndim=3), power: ti.types.ndarray(dtype=ti.f64, ndim=3),
                         work: ti.types.ndarray(dtype=ti.f64, ndim=2), kalker: ti.types.ndarray(dtype=ti.f64, ndim=2),
                         settings: ti.types.ndarray(dtype=ti.f64, ndim=1), law: ti.types.ndarray(dtype=ti.f64, ndim=1),
                         memory: ti.types.ndarray(dtype=ti.f64, ndim=2), strip_mu: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    # _tangential_sums with the friction law in its third loop
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _step_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _pack_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for i in range(pk.shape[0]):
        _solve_law_of(i, pk, approach, trig, sums, pick, power, work, kalker, settings, law, memory, strip_mu)


@ti.kernel
def _evaluate_law(table: ti.types.ndarray(dtype=ti.f64, ndim=4), wheels: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  patches: ti.types.ndarray(dtype=ti.f64, ndim=4), pk: ti.types.ndarray(dtype=ti.f64, ndim=4),
                  approach: ti.types.ndarray(dtype=ti.f64, ndim=3), trig: ti.types.ndarray(dtype=ti.f64, ndim=4),
                  sums: ti.types.ndarray(dtype=ti.f64, ndim=3), pick: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  power: ti.types.ndarray(dtype=ti.f64, ndim=3), work: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  kalker: ti.types.ndarray(dtype=ti.f64, ndim=2), settings: ti.types.ndarray(dtype=ti.f64, ndim=1),
                  law: ti.types.ndarray(dtype=ti.f64, ndim=1), memory: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  strip_mu: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    # _evaluate with the friction law in its last loop
    ti.loop_config(serialize=True)
    for i in range(wheels.shape[0]):
        geometry_of(i, table, wheels, pk, approach, trig, patches)
    ti.loop_config(serialize=True)
    for i in range(wheels.shape[0]):
        normal_of(i, wheels, patches, trig, approach, pk)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _step_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for row in range(work.shape[0]):
        _pack_of(row, pk, approach, work, kalker, settings)
    ti.loop_config(serialize=True)
    for i in range(pk.shape[0]):
        _solve_law_of(i, pk, approach, trig, sums, pick, power, work, kalker, settings, law, memory, strip_mu)


class TableFastsim:
    """The bound launch of :func:`_tangential_sums` on the buffers ``pk``, ``approach``,
    ``trig``, ``sums``, ``pick``, ``power`` (see the module docstring; the caller's, e.g.
    those of :class:`railti.kernels.wheel_sums.WheelSums`) with its own ``work``, ``kalker``
    and ``settings``. ``ratios`` (n,) and ``inverse`` (≥ 3, n) Kalker's table at ν (a/b and 1/C11,
    1/C22, 1/C23 …; :func:`railti.model.contact.tangential.kalker.table_at_nu`), ``lo``, ``hi``
    the range of a/b where it holds; G [Pa]; mu; grid (nx, ny); scale (sx, sy); bound 0.0
    parabolic or 1.0 elliptic; offset, scaled, blend: FASTSIM's columns of those names (the
    spin's lateral slip at x + offset·dx, 1.0: p̂ from the grid sum, 1.0: CONTACT's blended
    flexibilities; :data:`railti.kernels.fastsim_strips.PARAMS`). ``__call__(speed)`` launches; returns False when a patch's a/b
    left the table (module docstring: the outputs are then not to be used). ``contact``: the
    :class:`railti.kernels.contact_table.TableContact` writing ``pk``, ``approach``, ``trig``,
    for :meth:`evaluate` (the whole evaluation in one launch). ``law`` (len(LAW) + 2K,),
    ``memory`` (2, nw · 2 · P) and ``strip_mu`` (nw · 2 · P, ny), the caller's (module
    docstring), or None: Coulomb μ (the launches without the law's code)."""

    def __init__(self, pk, approach, trig, sums, pick, power, *, ratios, inverse, lo: float, hi: float,
                 G: float, mu: float, grid: tuple[int, int], scale: tuple[float, float], bound: float,
                 offset: float = 0.5, scaled: float = 1.0, blend: float = 0.0, contact=None, law=None,
                 memory=None, strip_mu=None):
        nw, _, P, _ = pk.shape
        if sums.shape != (nw, 2, len(OUT)) or pick.shape != (nw, 2, len(PATCH_ROW)) or power.shape != (nw, 2, P) \
                or trig.shape != (nw, 2, P, len(TRIG)) or approach.shape != (nw, 2, P) or P != 2:
            raise ValueError("table FASTSIM buffers: shapes do not match")
        self.work = np.zeros((nw * 2 * P, ROW))
        # the slopes as np.interp divides them (a kernel may multiply by a reciprocal instead)
        slopes = np.zeros((3, ratios.size))
        slopes[:, :-1] = (inverse[:3, 1:] - inverse[:3, :-1]) / (ratios[1:] - ratios[:-1])
        self.kalker = np.ascontiguousarray(np.vstack([ratios, inverse[:3], slopes]), dtype=np.float64)
        self.settings = np.zeros(len(SETTINGS))
        S = SETTINGS
        self.settings[[S.mu, S.nx, S.ny, S.sx, S.sy, S.bound, S.offset, S.scaled, S.blend, S.k12, S.k3, S.lo, S.hi]] = \
            [mu, grid[0], grid[1], scale[0], scale[1], bound, offset, scaled, blend, 8.0 / (3.0 * G),
             np.pi / (4.0 * G), lo, hi]
        extra, tangential, whole = (), _tangential_sums, _evaluate
        if law is not None:
            if law.ndim != 1 or law.size != len(LAW) + 2 * int(law[LAW.n_profile]) or memory is None \
                    or memory.shape != (2, nw * 2 * P) or strip_mu is None or strip_mu.shape != (nw * 2 * P, grid[1]):
                raise ValueError("table FASTSIM friction law: shapes do not match")
            extra, tangential, whole = (law, memory, strip_mu), _tangential_sums_law, _evaluate_law
        self._launch = BoundLaunch(tangential, pk, approach, trig, sums, pick, power, self.work, self.kalker,
                                   self.settings, *extra)
        self._whole = None
        if contact is not None:
            self._whole = BoundLaunch(whole, contact.table, contact.wheels, contact.patches, pk, approach, trig,
                                      sums, pick, power, self.work, self.kalker, self.settings, *extra)

    def __call__(self, speed: float) -> bool:
        self.settings[SETTINGS.speed] = speed
        self._launch()
        return self.settings[SETTINGS.outside] == 0.0

    def evaluate(self, speed: float) -> bool:
        """The table kernels' :meth:`~railti.kernels.contact_table.TableContact.geometry` and
        :meth:`~railti.kernels.contact_table.TableContact.normal` of ``contact`` (with nothing
        to add between them: no surface irregularity) and then :meth:`__call__`, in one launch;
        returns as :meth:`__call__`."""
        self.settings[SETTINGS.speed] = speed
        self._whole()
        return self.settings[SETTINGS.outside] == 0.0
