"""The table contact's inputs of one RK4 stage of ``railti run``, in one serial launch: the
wheelsets' kinematics copied into the contact's buffer and the rails seen by each wheel.

Between the kinematics kernel (:mod:`railti.kernels.vehicle_rhs`) and the table contact's
one-launch evaluation (:func:`railti.kernels.table_fastsim._evaluate`) the general path
(``TabulatedContact.evaluate``) copies the kinematics into the contact's ``wheels`` buffer and
computes the rails at each wheel (:meth:`railti.model.run.simulation.RailState.into`: the
design irregularities interpolated at the wheelset's track distance, Newmark's predictor of
the flexible rails) in ≈ 25 NumPy calls. This kernel does the same operations, each NumPy
operation in a top-level loop of its own with its result stored: the compiler (fast math:
it may fuse a multiply and an add, regroup sums, replace a division by a multiplication with
the reciprocal) does not carry a value from one loop into the next through the arrays, so
every rounding happens as NumPy's does and the inputs are the general path's to the bit
(tests/test_fused_stage.py); the divisor of u = λ / spacing is read from each wheelset's own
row (no reciprocal shared between iterations). The angular velocity ω is not written here
(the caller's NumPy ``R u_ω``: a sum of products).

Arrays (float64, C-contiguous): ``vbuf`` the vehicle's buffer, its kinematics section written
by the kinematics launch; ``wheels`` the table contact's (:data:`railti.kernels.contact_table.WHEEL`);
``stage`` (len(STAGE),) the scalars :data:`STAGE`, written by the caller; ``rail`` (nw,
len(RAIL)) per wheelset the columns :data:`RAIL` (design x and the irregularities' spacing,
written once, the rails' state at the step's start, written by the caller, and scratch);
``pairs`` (n − 1, 2, 8) the irregularities' interpolation table of ``RailState`` (per interval
its values and slopes at both nodes: dy left, right, dz left, right, their slopes in that order).
"""

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, Columns, runtime
from railti.kernels.contact_table import WHEEL
from railti.kernels.vehicle_rhs import H_KIN, KIN_STRIDE

ti = runtime()

#: the stage's scalars: start + v t [m] of the wheelsets' stations, τ = t − t0 [s] and
#: (0.25 τ) τ [s²] of the rails' predictor, 1.0 where the rails' state is given (has_rails),
#: where the design irregularities are (irregular), where their rates are left out (static);
#: the largest interval coordinate of the irregularities' table, V [m/s], 1/V; ``near``,
#: written by the kernel: 1.0 where a wheelset's track distance λ lies within one of the
#: intervals ``near`` (the rail irregularity's supports widened by a margin)
STAGE = Columns(("station0", "tau", "accel", "has_rails", "irregular", "static", "last_u", "speed", "inv_speed",
                 "near"))
_E = ("dy_l", "dy_r", "dz_l", "dz_r", "vy_l", "vy_r", "vz_l", "vz_r")      # a pairs row's columns
_R = ("zl", "yl", "zr", "yr")                                             # (2, 2) flat: wheel, (vertical, lateral)
#: per wheelset: design x [m], the irregularities' spacing [m] (the divisor of each row),
#: λ, u, w, 1 − w, the interval k (as a float), the two nodes' products and their sum, the rails'
#: displacement, velocity, acceleration at the step's start, τ v, (0.25 τ²) a and the predictor
RAIL = Columns(("design_x", "spacing", "lam", "u", "w", "one_minus_w", "k")
               + tuple(f"p0_{e}" for e in _E) + tuple(f"p1_{e}" for e in _E) + tuple(f"v_{e}" for e in _E)
               + tuple(f"{a}_{r}" for a in ("disp", "vel", "acc", "tv", "ca", "d") for r in _R))
_P0, _P1, _V = RAIL.p0_dy_l, RAIL.p1_dy_l, RAIL.v_dy_l
_DISP, _VEL, _ACC, _TV, _CA, _D = RAIL.disp_zl, RAIL.vel_zl, RAIL.acc_zl, RAIL.tv_zl, RAIL.ca_zl, RAIL.d_zl


@ti.kernel
def _stage_inputs(vbuf: ti.types.ndarray(dtype=ti.f64, ndim=1), wheels: ti.types.ndarray(dtype=ti.f64, ndim=3),
                  stage: ti.types.ndarray(dtype=ti.f64, ndim=1), rail: ti.types.ndarray(dtype=ti.f64, ndim=2),
                  pairs: ti.types.ndarray(dtype=ti.f64, ndim=3), near: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    # the contact's inputs from the kinematics (ω: the caller's) and its header
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        o = ti.cast(vbuf[H_KIN], ti.i32) + KIN_STRIDE * i
        for k in ti.static(range(3)):
            wheels[i, 0, WHEEL.x + k] = vbuf[o + k]
            wheels[i, 0, WHEEL.roll + k] = vbuf[o + 3 + k]
            wheels[i, 0, WHEEL.vx + k] = vbuf[o + 18 + k]
        wheels[i, 0, WHEEL.station] = stage[STAGE.station0] + rail[i, RAIL.design_x]
        if i == 0:
            wheels[0, 0, WHEEL.speed] = stage[STAGE.speed]
            wheels[0, 0, WHEEL.inv_speed] = stage[STAGE.inv_speed]
            wheels[0, 0, WHEEL.surfaces] = 0.0
    # RailState.into, one NumPy operation per loop
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        rail[i, RAIL.lam] = wheels[i, 0, WHEEL.station] + wheels[i, 0, WHEEL.x]
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        rail[i, RAIL.u] = rail[i, RAIL.lam] / rail[i, RAIL.spacing]
        if i == 0:
            stage[STAGE.near] = 0.0
        for s in range(near.shape[0]):
            if not (rail[i, RAIL.lam] <= near[s, 0] or rail[i, RAIL.lam] >= near[s, 1]):
                stage[STAGE.near] = 1.0
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        u = ti.min(ti.max(rail[i, RAIL.u], 0.0), stage[STAGE.last_u])
        k = ti.min(ti.max(ti.cast(u, ti.i32), 0), pairs.shape[0] - 1)     # the bound: never out of the table
        rail[i, RAIL.k] = ti.cast(k, ti.f64)
        rail[i, RAIL.w] = u - ti.cast(k, ti.f64)
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        rail[i, RAIL.one_minus_w] = 1.0 - rail[i, RAIL.w]
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        k = ti.cast(rail[i, RAIL.k], ti.i32)
        for e in ti.static(range(8)):
            rail[i, _P0 + e] = pairs[k, 0, e] * rail[i, RAIL.one_minus_w]
            rail[i, _P1 + e] = pairs[k, 1, e] * rail[i, RAIL.w]
        for r in ti.static(range(4)):
            rail[i, _TV + r] = stage[STAGE.tau] * rail[i, _VEL + r]
            rail[i, _CA + r] = stage[STAGE.accel] * rail[i, _ACC + r]
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        for e in ti.static(range(8)):
            rail[i, _V + e] = rail[i, _P0 + e] + rail[i, _P1 + e]
        for r in ti.static(range(4)):
            rail[i, _D + r] = rail[i, _DISP + r] + rail[i, _TV + r]
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        for r in ti.static(range(4)):
            rail[i, _D + r] = rail[i, _D + r] + rail[i, _CA + r]
        irregular = stage[STAGE.irregular] != 0.0
        moving = stage[STAGE.static] == 0.0
        for c in ti.static(range(2)):
            dy, dz, vy, vz = 0.0, 0.0, 0.0, 0.0
            if irregular:
                dy, dz = rail[i, _V + c], rail[i, _V + 2 + c]
                if moving:
                    vy = stage[STAGE.speed] * rail[i, _V + 4 + c]
                    vz = stage[STAGE.speed] * rail[i, _V + 6 + c]
            wheels[i, c, WHEEL.rail_dy] = dy
            wheels[i, c, WHEEL.rail_dz] = dz
            wheels[i, c, WHEEL.rail_vy] = vy
            wheels[i, c, WHEEL.rail_vz] = vz
    ti.loop_config(serialize=True)
    for i in range(rail.shape[0]):
        if stage[STAGE.has_rails] != 0.0:
            for c in ti.static(range(2)):
                wheels[i, c, WHEEL.rail_dz] = wheels[i, c, WHEEL.rail_dz] + rail[i, _D + 2 * c]
                wheels[i, c, WHEEL.rail_dy] = wheels[i, c, WHEEL.rail_dy] + rail[i, _D + 2 * c + 1]


class StageInputs:
    """The bound launch of :func:`_stage_inputs` on the vehicle's buffer ``vbuf``, the table
    contact's ``wheels`` and its own ``stage`` and ``rail`` (nw rows: ``design_x`` (nw,) [m]
    and the irregularities' ``spacing`` [m] written here; ``disp``, ``vel``, ``acc`` (nw, 2, 2)
    its views of the rails' state, for the caller), ``pairs`` and ``near`` (k, 2) [m] the
    intervals (lower, upper) of the flag ``near`` (finite: fast math; none: never near); ``rebind(pairs)`` takes a
    new irregularities' table (a new launch context). ``__call__()`` launches."""

    def __init__(self, vbuf, wheels, design_x, spacing: float, pairs, near=()):
        nw = int(np.size(design_x))
        self.vbuf, self.wheels = vbuf, wheels
        self.stage = np.zeros(len(STAGE))
        self.rail = np.zeros((nw, len(RAIL)))
        self.rail[:, RAIL.design_x] = design_x
        self.rail[:, RAIL.spacing] = spacing
        self.disp, self.vel, self.acc = (self.rail[:, o:o + 4].reshape(nw, 2, 2) for o in (_DISP, _VEL, _ACC))
        near = np.asarray(near, dtype=np.float64).reshape(-1, 2)
        self.near = np.ascontiguousarray(near if near.size else np.zeros((1, 2)))      # (0, 0): never near
        self.pairs = self.launch = None
        self.rebind(pairs)

    def rebind(self, pairs) -> None:
        self.pairs = np.ascontiguousarray(pairs, dtype=np.float64)
        self.launch = BoundLaunch(_stage_inputs, self.vbuf, self.wheels, self.stage, self.rail, self.pairs,
                                  self.near)

    def __call__(self) -> None:
        self.launch()
