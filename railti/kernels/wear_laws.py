"""Wear laws inside FASTSIM's march: the depth rate of a slipping element from what the march
has just computed (:func:`railti.kernels.fastsim_strips.march`).

A law is a compile-time code of :data:`LAW` and a float64 coefficient vector ``coef`` (1-D)
laid out per law as below; the Python side that builds them is each law's
:meth:`railti.model.wear.base.WearLaw.march_form` (the formulas are those of
:mod:`railti.model.wear`, written here in the same order of operations so that the results
agree to rounding). Inputs per element: the pressure p [Pa], the traction tx [Pa] along x,
the slip velocity vx, vy [m/s], the frictional power density q [W/m²] and the rolling
speed V [m/s].

* ``archard``     ḣ = (k/H)·p·|s|;                         coef = [k/H]
* ``archard_map`` ḣ = (k(p, |s|)/H)·p·|s|, k on rectangles of a band partition;
                  coef = [H, relative, n_p, n_v, p_from (n_p), v_from (n_v), k (n_p·n_v, C order)],
                  ``relative`` 1 when the pressure bands are in units of H
* ``usfd``        ḣ = K(q/V·to_N_mm2)·scale·V, K the three regimes with the severe plateau
                  kept up to the catastrophic line (:mod:`railti.model.wear.usfd`);
                  coef = [scale, mild_slope, mild_end, severe_rate, severe_end,
                  catastrophic_slope, catastrophic_offset, to_N_mm2]
* ``energy``      ḣ = c·max(q, 0);                         coef = [c]
* ``energy_x``    ḣ = c·max(−tx·vx, 0) (the longitudinal work only); coef = [c]
"""

from railti.kernels import Columns, runtime

ti = runtime()

#: the law codes (``LAW.archard`` == 1 …; 0: no law)
LAW = Columns(("none", "archard", "archard_map", "usfd", "energy", "energy_x"))


@ti.func
def _band(coef: ti.template(), first, count, value):
    """Index of the last band lower bound coef[first + b] <= value (0 when none is)."""
    out = 0
    for b in range(count):
        if coef[first + b] <= value:
            out = b
    return out


@ti.func
def constants(law: ti.template(), coef: ti.template(), V):
    """The law's scalars of a patch rolling at V [m/s], read once before its march (reads of
    ``coef`` in the march would be repeated after every store: the output may alias it):
    a Vector of 8."""
    c = ti.Vector([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    if ti.static(law == LAW.usfd):
        # K·scale·V per unit K, x = q·(to_N_mm2 / V), then the regime bounds and lines
        c = ti.Vector([coef[0] * V, coef[7] / V, coef[1], coef[2], coef[3], coef[4], coef[5], coef[6]])
    elif ti.static(law == LAW.archard_map):
        c[0] = 1.0 / coef[0]
        c[1] = coef[1]
        c[2] = coef[2]
        c[3] = coef[3]
    elif ti.static(law != LAW.none):
        c[0] = coef[0]
    return c


def from_power(law: int) -> bool:
    """Whether the law's patch volume follows from the patch's frictional power alone
    (:func:`volume_from_power`; the march then sums no depth rates): ``energy``, whose rate is
    c·max(q, 0) with every element's q of one sign (that of the rolling speed: the march's
    slip is (V/dx)·L·(t − p_H), t a shrunk p_H), so that Σ c·max(q, 0) = c·max(Σ q, 0)."""
    return law == LAW.energy


@ti.func
def volume_from_power(law: ti.template(), c, power):
    """Σ rate over a patch's elements from their summed power density ``power`` [W/m²] for a
    law of :func:`from_power`."""
    return c[0] * ti.max(power, 0.0)


@ti.func
def depth_rate(law: ti.template(), c, coef: ti.template(), pressure, tx, vx, vy, power):
    """Depth rate [m/s] of one element under the law ``law`` (module docstring), ``c`` its
    :func:`constants`."""
    rate = 0.0
    if ti.static(law == LAW.archard):
        rate = c[0] * pressure * ti.sqrt(vx * vx + vy * vy)
    elif ti.static(law == LAW.archard_map):
        n_p = ti.cast(c[2], ti.i32)
        n_v = ti.cast(c[3], ti.i32)
        s = ti.sqrt(vx * vx + vy * vy)
        p = pressure
        if c[1] > 0.5:
            p = pressure * c[0]
        i = _band(coef, 4, n_p, p)
        j = _band(coef, 4 + n_p, n_v, s)
        rate = coef[4 + n_p + n_v + i * n_v + j] * c[0] * pressure * s
    elif ti.static(law == LAW.usfd):
        x = ti.max(power, 0.0) * c[1]
        K = c[4]
        if x < c[3]:
            K = c[2] * x
        elif x > c[5]:
            K = ti.max(c[4], c[6] * x + c[7])
        rate = K * c[0]
    elif ti.static(law == LAW.energy):
        rate = c[0] * ti.max(power, 0.0)
    elif ti.static(law == LAW.energy_x):
        rate = c[0] * ti.max(-(tx * vx), 0.0)
    return rate
