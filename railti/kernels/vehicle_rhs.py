"""The vehicle's right-hand side ẏ = f(t, y, contact forces) in one serial Taichi launch.

This is :meth:`railti.model.vehicle.multibody.Vehicle.derivative_reference` (Newton–Euler of n rigid
bodies in their track frames, paper §6, with the connection elements of
:mod:`railti.model.vehicle.suspension`) fused into one kernel: poses of the bodies and of their track
frames, bushings (linear springs, bump stops with free play, piecewise-linear force tables,
viscous damping, preload, rotational stiffness and damping through the z-x-y relative angles),
line dampers (optionally with series stiffness, whose elongation is an internal state), the
wheel–rail forces, running resistance and traction torques, then Euler's equations with the
full inertia tensor and the gyroscopic term. The formulas are those of the NumPy reference,
term by term; the tests compare the two on random states (``tests/test_vehicle_kernel.py``).

Why one launch: a vehicle has a handful of bodies and tens of elements, so the work is a few
thousand flops and the cost is Python and launch overhead: a Taichi launch has a fixed cost
and one per ndarray argument, and a top-level parallel loop adds the thread pool's wake-up
(docs/DESIGN.md §4 has the figures). So the kernel takes **one** float64 buffer and runs
serially on the calling thread (its only top-level loop has one iteration and is serialised).
The buffer is fixed, so the wrapper relaunches it through :class:`railti.kernels.BoundLaunch`
(a kept launch context instead of Taichi's per-call argument checks).

Buffer layout (float64, 1-D): a header of :data:`HEADER` slots (counts, offsets of the
sections, scalars; the names ``H_*`` below), then the sections

* bodies, :data:`BODY_STRIDE` per body: mass [kg], J (3×3, row-major) [kg m²], J⁻¹;
* bushings, :data:`BUSH_STRIDE` each: end indices a, b (extended: bodies 0..n−1, track frames
  n..2n−1), attachment points relative to the CoG in body axes ρ_a, ρ_b [m], stiffness,
  damping, clearance, stop stiffness, rotational stiffness, rotational damping, preload
  (three values each, SI), a rotational flag, then per axis the offset and length of its
  force table (length 0: none);
* tables: per table the m deflections [m] followed by the m forces [N];
* dampers, :data:`DAMP_STRIDE` each: ends a, b, ρ_a, ρ_b, damping [N s/m], free length L₀ [m],
  series stiffness [N/m], index of its internal state (−1: rigid mountings);
* wheelsets, :data:`WS_STRIDE` each: body index, parent body (−1: none), rolling radius [m],
  given traction torque [N m];
* inputs written by the caller before each launch: the state y; the n track frames as six
  blocks (origin n×3, rotation n×9 row-major, velocity, acceleration, angular velocity,
  angular acceleration, n×3 each, global axes); the wheel–rail force, moment and point
  (nw×2×3 each, in the wheelsets' track frames);
* scratch: poses of the 2n extended points (position, rotation, velocity, angular velocity:
  18 per point) and their force and moment sums (6 per point);
* output: ẏ (the state's size);
* output of the second kernel, :func:`_wheelset_kinematics` (same buffer, same inputs but
  the contact): :data:`KIN_STRIDE` values per wheelset (see
  :meth:`VehicleRhs.wheelset_kinematics`), then its input cos, sin of (φ, θ, ψ) (6 per wheelset).

The flag ``H_ERROR`` is set to 1 when a Cardan roll angle (of a body relative to its frame or
of a rotational bushing's B relative to its A) reaches ±90°: the caller raises then.
"""

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, runtime

ti = runtime()

# -- header slots --------------------------------------------------------------------------
(H_N, H_NB, H_ND, H_NW, H_NZ, H_SIZE, H_BODY, H_BUSH, H_DAMP, H_WS, H_Y, H_FRAMES, H_CONTACT,
 H_POSE, H_FM, H_OUT, H_HAS_CONTACT, H_EXTRA_TORQUE, H_ERROR, H_CAR, H_SPEED, H_GRAVITY,
 H_RES_KIND, H_RES_DENSITY, H_RES_CD, H_RES_AREA, H_DAVIS_A, H_DAVIS_B, H_DAVIS_C, H_TRACTION,
 H_HOLD_K, H_HOLD_D, H_KIN) = range(33)
HEADER = 33

BODY_STRIDE = 19
BUSH_STRIDE = 36
DAMP_STRIDE = 12
WS_STRIDE = 4
POSE_STRIDE = 18
KIN_STRIDE = 27   # per wheelset: position, angles, rotation (9), velocity, velocity_abs, omega, frame_omega

RESISTANCE_KINDS = {None: 0, "quadratic": 1, "davis": 2}
TRACTION_CODES = {None: 0, "balance": 1, "hold": 2, "given": 3}
FRAME_FIELDS = ("origin", "rotation", "velocity", "acceleration", "omega", "alpha")
SINGULAR_COS = 1e-6  # |cos φ| below which the z-x-y Cardan angles are singular (as the reference)


# -- small 3-D helpers ------------------------------------------------------------------------
@ti.func
def _i(buf: ti.template(), k):
    return ti.cast(buf[k], ti.i32)


@ti.func
def _vec(buf: ti.template(), o):
    return ti.Vector([buf[o], buf[o + 1], buf[o + 2]], dt=ti.f64)


@ti.func
def _mat(buf: ti.template(), o):
    return ti.Matrix([[buf[o], buf[o + 1], buf[o + 2]],
                      [buf[o + 3], buf[o + 4], buf[o + 5]],
                      [buf[o + 6], buf[o + 7], buf[o + 8]]], dt=ti.f64)


@ti.func
def _put_vec(buf: ti.template(), o, v):
    for k in ti.static(range(3)):
        buf[o + k] = v[k]


@ti.func
def _add_vec(buf: ti.template(), o, v):
    for k in ti.static(range(3)):
        buf[o + k] += v[k]


@ti.func
def _put_mat(buf: ti.template(), o, m):
    for r in ti.static(range(3)):
        for c in ti.static(range(3)):
            buf[o + 3 * r + c] = m[r, c]


@ti.func
def _rotation_zxy(ang):
    """R = R_z(ψ) R_x(φ) R_y(θ) for (φ, θ, ψ) (railti.model.vehicle.rigid_body.rotation_zxy)."""
    cf, sf = ti.cos(ang[0]), ti.sin(ang[0])
    ct, st = ti.cos(ang[1]), ti.sin(ang[1])
    cp, sp = ti.cos(ang[2]), ti.sin(ang[2])
    return ti.Matrix([[cp * ct - sp * sf * st, -sp * cf, cp * st + sp * sf * ct],
                      [sp * ct + cp * sf * st, cp * cf, sp * st - cp * sf * ct],
                      [-cf * st, sf, cf * ct]], dt=ti.f64)


@ti.func
def _angles_zxy(R):
    """Inverse of _rotation_zxy: (φ, θ, ψ), |φ| ≤ π/2."""
    return ti.Vector([ti.asin(ti.min(ti.max(R[2, 1], -1.0), 1.0)),
                      ti.atan2(-R[2, 0], R[2, 2]),
                      ti.atan2(-R[0, 1], R[1, 1])], dt=ti.f64)


@ti.func
def _angle_rates(buf: ti.template(), ang, w):
    """(φ̇, θ̇, ψ̇) from the relative angular velocity in body axes; flags a singular roll."""
    cf = ti.cos(ang[0])
    if ti.abs(cf) < SINGULAR_COS:
        buf[H_ERROR] = 1.0
    sf = ti.sin(ang[0])
    ct, st = ti.cos(ang[1]), ti.sin(ang[1])
    phi_dot = ct * w[0] + st * w[2]
    psi_dot = (ct * w[2] - st * w[0]) / cf
    theta_dot = w[1] - sf * psi_dot
    return ti.Vector([phi_dot, theta_dot, psi_dot], dt=ti.f64)


@ti.func
def _inverse_transpose_rate(ang, g):
    """E(φ, θ)⁻ᵀ g (railti.model.vehicle.suspension._inverse_transpose_rate)."""
    cf, tf = ti.cos(ang[0]), ti.tan(ang[0])
    ct, st = ti.cos(ang[1]), ti.sin(ang[1])
    return ti.Vector([ct * g[0] + st * tf * g[1] - st / cf * g[2], g[1],
                      st * g[0] - ct * tf * g[1] + ct / cf * g[2]], dt=ti.f64)


@ti.func
def _sign(x):
    s = 0.0
    if x > 0.0:
        s = 1.0
    elif x < 0.0:
        s = -1.0
    return s


@ti.func
def _table_value(buf: ti.template(), o, m, d):
    """Piecewise-linear force of a table of m knots at o (deflections, then forces),
    extrapolated with the end slopes (railti.model.vehicle.suspension.ForceTable.value)."""
    j = 0
    for s in range(1, m - 1):
        if buf[o + s] <= d:
            j = s
    x0, x1 = buf[o + j], buf[o + j + 1]
    y0, y1 = buf[o + m + j], buf[o + m + j + 1]
    return y0 + (d - x0) * (y1 - y0) / (x1 - x0)


# -- the right-hand side ----------------------------------------------------------------------
@ti.func
def _poses(buf: ti.template()):
    """Global kinematics of the n bodies and their n track frames, relative to the car body's
    frame origin; zeroes the force and moment sums."""
    n = _i(buf, H_N)
    y, fr, pose, fm = _i(buf, H_Y), _i(buf, H_FRAMES), _i(buf, H_POSE), _i(buf, H_FM)
    ref = _vec(buf, fr + 3 * _i(buf, H_CAR))
    for i in range(n):
        q, u = y + 6 * i, y + 6 * n + 6 * i
        A = _mat(buf, fr + 3 * n + 9 * i)
        origin = _vec(buf, fr + 3 * i) - ref
        f_vel, f_omega = _vec(buf, fr + 12 * n + 3 * i), _vec(buf, fr + 18 * n + 3 * i)
        R = A @ _rotation_zxy(_vec(buf, q + 3))
        Ar = A @ _vec(buf, q)
        o = pose + POSE_STRIDE * i
        _put_vec(buf, o, origin + Ar)
        _put_mat(buf, o + 3, R)
        _put_vec(buf, o + 12, f_vel + f_omega.cross(Ar) + A @ _vec(buf, u))
        _put_vec(buf, o + 15, R @ _vec(buf, u + 3))
        g = pose + POSE_STRIDE * (n + i)
        _put_vec(buf, g, origin)
        _put_mat(buf, g + 3, A)
        _put_vec(buf, g + 12, f_vel)
        _put_vec(buf, g + 15, f_omega)
    for k in range(12 * n):
        buf[fm + k] = 0.0


@ti.func
def _attachment(buf: ti.template(), p, o):
    """Pose of the point at p (CoG position, rotation, angular velocity) and the global
    position and velocity of its attachment point ρ (body axes, at o)."""
    pos, R, om = _vec(buf, p), _mat(buf, p + 3), _vec(buf, p + 15)
    arm = R @ _vec(buf, o)
    return pos, R, om, pos + arm, _vec(buf, p + 12) + om.cross(arm)


@ti.func
def _bushings(buf: ti.template()):
    pose, fm = _i(buf, H_POSE), _i(buf, H_FM)
    for e in range(_i(buf, H_NB)):
        o = _i(buf, H_BUSH) + BUSH_STRIDE * e
        ia, ib = _i(buf, o), _i(buf, o + 1)
        pos_a, Ra, om_a, Pa, Va = _attachment(buf, pose + POSE_STRIDE * ia, o + 2)
        pos_b, Rb, om_b, Pb, Vb = _attachment(buf, pose + POSE_STRIDE * ib, o + 5)
        d = Ra.transpose() @ (Pb - Pa)
        d_dot = Ra.transpose() @ (Vb - (Va + om_a.cross(Pb - Pa)))
        k, c, gap = _vec(buf, o + 8), _vec(buf, o + 11), _vec(buf, o + 14)
        k_stop, preload = _vec(buf, o + 17), _vec(buf, o + 26)
        f = ti.Vector([0.0, 0.0, 0.0], dt=ti.f64)
        for a in ti.static(range(3)):
            excess = ti.max(ti.abs(d[a]) - gap[a], 0.0)
            f[a] = k[a] * d[a] + k_stop[a] * _sign(d[a]) * excess - preload[a]
            m = _i(buf, o + 33 + a)
            if m > 0:
                f[a] += _table_value(buf, _i(buf, o + 30 + a), m, d[a])
        f_b = -(Ra @ (f + c * d_dot))
        m_b = (Pb - pos_b).cross(f_b)
        m_a = (Pb - pos_a).cross(-f_b)
        if buf[o + 29] > 0.5:
            alpha = _angles_zxy(Ra.transpose() @ Rb)
            alpha_dot = _angle_rates(buf, alpha, Rb.transpose() @ (om_b - om_a))
            grad = _vec(buf, o + 20) * alpha + _vec(buf, o + 23) * alpha_dot
            couple = -(Rb @ _inverse_transpose_rate(alpha, grad))
            m_b += couple
            m_a -= couple
        _add_vec(buf, fm + 6 * ib, f_b)
        _add_vec(buf, fm + 6 * ia, -f_b)
        _add_vec(buf, fm + 6 * ib + 3, m_b)
        _add_vec(buf, fm + 6 * ia + 3, m_a)


@ti.func
def _dampers(buf: ti.template()):
    pose, fm, y, out = _i(buf, H_POSE), _i(buf, H_FM), _i(buf, H_Y), _i(buf, H_OUT)
    z0 = 12 * _i(buf, H_N)
    for e in range(_i(buf, H_ND)):
        o = _i(buf, H_DAMP) + DAMP_STRIDE * e
        ia, ib = _i(buf, o), _i(buf, o + 1)
        pos_a, Ra, om_a, Pa, Va = _attachment(buf, pose + POSE_STRIDE * ia, o + 2)
        pos_b, Rb, om_b, Pb, Vb = _attachment(buf, pose + POSE_STRIDE * ib, o + 5)
        delta = Pb - Pa
        length = delta.norm()
        unit = delta / length
        damping = buf[o + 8]
        tension = damping * unit.dot(Vb - Va)
        s = _i(buf, o + 11)
        if s >= 0:
            tension = buf[o + 10] * (length - buf[o + 9] - buf[y + z0 + s])
            buf[out + z0 + s] = tension / damping
        f_b = -tension * unit
        _add_vec(buf, fm + 6 * ib, f_b)
        _add_vec(buf, fm + 6 * ia, -f_b)
        _add_vec(buf, fm + 6 * ib + 3, (Pb - pos_b).cross(f_b))
        _add_vec(buf, fm + 6 * ia + 3, (Pa - pos_a).cross(-f_b))


@ti.func
def _contact(buf: ti.template()):
    """Wheel–rail forces (in the wheelsets' track frames) onto the wheelsets' CoGs."""
    n, nw = _i(buf, H_N), _i(buf, H_NW)
    fr, con, pose, fm = _i(buf, H_FRAMES), _i(buf, H_CONTACT), _i(buf, H_POSE), _i(buf, H_FM)
    ref = _vec(buf, fr + 3 * _i(buf, H_CAR))
    for k in range(nw):
        w = _i(buf, _i(buf, H_WS) + WS_STRIDE * k)
        A = _mat(buf, fr + 3 * n + 9 * w)
        origin = _vec(buf, fr + 3 * w) - ref
        pos = _vec(buf, pose + POSE_STRIDE * w)
        force = ti.Vector([0.0, 0.0, 0.0], dt=ti.f64)
        moment = ti.Vector([0.0, 0.0, 0.0], dt=ti.f64)
        for side in ti.static(range(2)):
            c = con + 6 * k + 3 * side
            f_g = A @ _vec(buf, c)
            m_g = A @ _vec(buf, c + 6 * nw)
            arm = origin + A @ _vec(buf, c + 12 * nw) - pos
            force += f_g
            moment += arm.cross(f_g) + m_g
        _add_vec(buf, fm + 6 * w, force)
        _add_vec(buf, fm + 6 * w + 3, moment)


@ti.func
def _longitudinal(buf: ti.template()):
    """Running resistance on the car body and traction torques (Vehicle._add_longitudinal)."""
    n, nw, car = _i(buf, H_N), _i(buf, H_NW), _i(buf, H_CAR)
    y, fr, pose, fm = _i(buf, H_Y), _i(buf, H_FRAMES), _i(buf, H_POSE), _i(buf, H_FM)
    v = buf[H_SPEED] + buf[y + 6 * n + 6 * car]
    kind = _i(buf, H_RES_KIND)
    resist = 0.0
    if kind == 1:
        resist = 0.5 * buf[H_RES_DENSITY] * buf[H_RES_CD] * buf[H_RES_AREA] * v * ti.abs(v)
    elif kind == 2 and v != 0.0:
        resist = _sign(v) * (buf[H_DAVIS_A] + buf[H_DAVIS_B] * ti.abs(v) + buf[H_DAVIS_C] * v * v)
    A = _mat(buf, fr + 3 * n + 9 * car)
    _add_vec(buf, fm + 6 * car, -resist * ti.Vector([A[0, 0], A[1, 0], A[2, 0]], dt=ti.f64))
    mode = _i(buf, H_TRACTION)
    share = resist
    if mode == 2:
        share -= buf[H_HOLD_K] * buf[y + 6 * car] + buf[H_HOLD_D] * buf[y + 6 * n + 6 * car]
    for k in range(nw):
        o = _i(buf, H_WS) + WS_STRIDE * k
        w, parent = _i(buf, o), _i(buf, o + 1)
        torque = 0.0
        if mode == 1 or mode == 2:
            torque = share / nw * buf[o + 2]
        elif mode == 3:
            torque = buf[o + 3]
        torque += buf[H_EXTRA_TORQUE]
        R = _mat(buf, pose + POSE_STRIDE * w + 3)
        axle = torque * ti.Vector([R[0, 1], R[1, 1], R[2, 1]], dt=ti.f64)
        _add_vec(buf, fm + 6 * w + 3, axle)
        if parent >= 0:
            _add_vec(buf, fm + 6 * parent + 3, -axle)


@ti.func
def _newton_euler(buf: ti.template()):
    """q̇ and u̇ of every body (RigidBodies.derivatives), written to the output."""
    n = _i(buf, H_N)
    y, fr, pose, fm, out, body = _i(buf, H_Y), _i(buf, H_FRAMES), _i(buf, H_POSE), _i(buf, H_FM), \
        _i(buf, H_OUT), _i(buf, H_BODY)
    gravity = ti.Vector([0.0, 0.0, -buf[H_GRAVITY]], dt=ti.f64)
    for i in range(n):
        q, u = y + 6 * i, y + 6 * n + 6 * i
        r, angles, rd, Omega = _vec(buf, q), _vec(buf, q + 3), _vec(buf, u), _vec(buf, u + 3)
        A = _mat(buf, fr + 3 * n + 9 * i)
        Rrel = _rotation_zxy(angles)
        w = A.transpose() @ _vec(buf, fr + 18 * n + 3 * i)
        a = A.transpose() @ _vec(buf, fr + 21 * n + 3 * i)
        rates = _angle_rates(buf, angles, Omega - Rrel.transpose() @ w)
        o = body + BODY_STRIDE * i
        mass, J, J_inv = buf[o], _mat(buf, o + 1), _mat(buf, o + 10)
        specific = _vec(buf, fm + 6 * i) / mass + gravity - _vec(buf, fr + 15 * n + 3 * i)
        rdd = A.transpose() @ specific - 2.0 * w.cross(rd) - a.cross(r) - w.cross(w.cross(r))
        R = _mat(buf, pose + POSE_STRIDE * i + 3)
        M_body = R.transpose() @ _vec(buf, fm + 6 * i + 3)
        Omega_dot = J_inv @ (M_body - Omega.cross(J @ Omega))
        _put_vec(buf, out + 6 * i, rd)
        _put_vec(buf, out + 6 * i + 3, rates)
        _put_vec(buf, out + 6 * n + 6 * i, rdd)
        _put_vec(buf, out + 6 * n + 6 * i + 3, Omega_dot)


@ti.kernel
def _vehicle_rhs(buf: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    ti.loop_config(serialize=True)
    for _ in range(1):
        buf[H_ERROR] = 0.0
        _poses(buf)
        _bushings(buf)
        _dampers(buf)
        if buf[H_HAS_CONTACT] > 0.5:
            _contact(buf)
        _longitudinal(buf)
        _newton_euler(buf)


@ti.kernel
def _wheelset_kinematics(buf: ti.types.ndarray(dtype=ti.f64, ndim=1)):
    """The wheelsets' kinematics in their track frames (VehicleRhs.wheelset_kinematics):
    rotation R = R_zxy(angles) from the cosines and sines the caller wrote after the output
    (NumPy's: the spin angle grows to hundreds of radians, where ti.cos and np.cos may
    differ in the last bit, and the run would then drift from the NumPy formulation), frame angular velocity w = Aᵀ ω_A, absolute velocity
    Aᵀ v_A + w × r + ṙ, absolute angular velocity R u_ω."""
    ti.loop_config(serialize=True)
    for _ in range(1):
        n, nw = _i(buf, H_N), _i(buf, H_NW)
        y, fr, ws, kin = _i(buf, H_Y), _i(buf, H_FRAMES), _i(buf, H_WS), _i(buf, H_KIN)
        for k in range(nw):
            i = _i(buf, ws + WS_STRIDE * k)
            q, u = y + 6 * i, y + 6 * n + 6 * i
            At = _mat(buf, fr + 3 * n + 9 * i).transpose()
            ang = _vec(buf, q + 3)
            cs = kin + KIN_STRIDE * nw + 6 * k           # cos, sin of (φ, θ, ψ), given
            cf, ct, cp = buf[cs], buf[cs + 1], buf[cs + 2]
            sf, st, sp = buf[cs + 3], buf[cs + 4], buf[cs + 5]
            R = ti.Matrix([[cp * ct - sp * sf * st, -sp * cf, cp * st + sp * sf * ct],
                           [sp * ct + cp * sf * st, cp * cf, sp * st - cp * sf * ct],
                           [-cf * st, sf, cf * ct]], dt=ti.f64)
            w_frame = At @ _vec(buf, fr + 18 * n + 3 * i)
            r, rd = _vec(buf, q), _vec(buf, u)
            o = kin + KIN_STRIDE * k
            _put_vec(buf, o, r)
            _put_vec(buf, o + 3, ang)
            _put_mat(buf, o + 6, R)
            _put_vec(buf, o + 15, rd)
            _put_vec(buf, o + 18, At @ _vec(buf, fr + 12 * n + 3 * i) + w_frame.cross(r) + rd)
            _put_vec(buf, o + 21, R @ _vec(buf, u + 3))
            _put_vec(buf, o + 24, w_frame)


# -- the wrapper --------------------------------------------------------------------------------
class VehicleRhs:
    """The packed vehicle and its one-launch right-hand side (see the module docstring).

    Bodies: ``mass`` (n,) [kg], ``inertia`` and ``inverse_inertia`` (n, 3, 3), ``gravity`` g
    [m/s²] along −Z. Bushings (m rows): ends ``b_a``, ``b_b`` (extended indices), ``b_rho_a``,
    ``b_rho_b`` (m, 3) and the (m, 3) arrays ``k``, ``c``, ``gap``, ``k_stop``, ``k_rot``,
    ``c_rot``, ``preload``, ``has_rot`` (m,) bool; ``tables``: list of (row, axis, deflections,
    forces). Dampers: ``d_a``, ``d_b``, ``d_rho_a``, ``d_rho_b``, ``d_c``, ``d_length0``,
    ``d_ks`` and ``series`` (bool). Wheelsets: ``wheelsets`` body indices, ``parents`` (−1:
    none), ``rolling_radius`` [m], ``torques`` given per wheelset [N m] (traction ``"given"``).
    ``car_body``, ``speed`` [m/s], ``resistance`` (kind, density, c_d, area, (a, b, c)) or None,
    ``traction`` one of None, "balance", "hold", "given", ``hold`` (stiffness, damping).
    """

    def __init__(self, *, mass, inertia, inverse_inertia, gravity, bushings, tables, dampers,
                 wheelsets, parents, rolling_radius, torques, car_body, speed, resistance,
                 traction, hold):
        n = int(np.size(mass))
        nb, nd, nw = len(bushings["b_a"]), len(dampers["d_a"]), int(np.size(wheelsets))
        nz = int(np.count_nonzero(dampers["series"]))
        self.n, self.nw, self.size = n, nw, 12 * n + nz
        n_table = sum(2 * len(x) for _, _, x, _ in tables)
        sections = [("body", BODY_STRIDE * n), ("bush", BUSH_STRIDE * nb), ("table", n_table),
                    ("damp", DAMP_STRIDE * nd), ("ws", WS_STRIDE * nw), ("y", self.size),
                    ("frames", 24 * n), ("contact", 18 * nw), ("pose", POSE_STRIDE * 2 * n),
                    ("fm", 12 * n), ("out", self.size), ("kin", (KIN_STRIDE + 6) * nw)]
        offsets, total = {}, HEADER
        for name, length in sections:
            offsets[name], total = total, total + length
        buf = self.buffer = np.zeros(total)
        self.offsets = offsets
        head = {H_N: n, H_NB: nb, H_ND: nd, H_NW: nw, H_NZ: nz, H_SIZE: self.size,
                H_BODY: offsets["body"], H_BUSH: offsets["bush"], H_DAMP: offsets["damp"],
                H_WS: offsets["ws"], H_Y: offsets["y"], H_FRAMES: offsets["frames"],
                H_CONTACT: offsets["contact"], H_POSE: offsets["pose"], H_FM: offsets["fm"],
                H_OUT: offsets["out"], H_KIN: offsets["kin"], H_CAR: car_body, H_SPEED: speed, H_GRAVITY: gravity,
                H_TRACTION: TRACTION_CODES[traction], H_HOLD_K: hold[0], H_HOLD_D: hold[1]}
        if resistance is not None:
            kind, density, cd, area, davis = resistance
            head.update({H_RES_KIND: RESISTANCE_KINDS[kind], H_RES_DENSITY: density, H_RES_CD: cd,
                         H_RES_AREA: area, H_DAVIS_A: davis[0], H_DAVIS_B: davis[1], H_DAVIS_C: davis[2]})
        for slot, value in head.items():
            buf[slot] = value
        body = buf[offsets["body"]:offsets["body"] + BODY_STRIDE * n].reshape(n, BODY_STRIDE)
        body[:, 0] = mass
        body[:, 1:10] = np.reshape(inertia, (n, 9))
        body[:, 10:19] = np.reshape(inverse_inertia, (n, 9))
        bush = buf[offsets["bush"]:offsets["bush"] + BUSH_STRIDE * nb].reshape(nb, BUSH_STRIDE)
        bush[:, 0], bush[:, 1] = bushings["b_a"], bushings["b_b"]
        for col, key in zip(range(2, 29, 3), ("b_rho_a", "b_rho_b", "k", "c", "gap", "k_stop",
                                               "k_rot", "c_rot", "preload")):
            bush[:, col:col + 3] = bushings[key]
        bush[:, 29] = bushings["has_rot"]
        at = offsets["table"]
        for row, axis, x, f in tables:
            m = len(x)
            buf[at:at + m], buf[at + m:at + 2 * m] = x, f
            bush[row, 30 + axis], bush[row, 33 + axis] = at, m
            at += 2 * m
        damp = buf[offsets["damp"]:offsets["damp"] + DAMP_STRIDE * nd].reshape(nd, DAMP_STRIDE)
        damp[:, 0], damp[:, 1] = dampers["d_a"], dampers["d_b"]
        damp[:, 2:5], damp[:, 5:8] = dampers["d_rho_a"], dampers["d_rho_b"]
        damp[:, 8], damp[:, 9], damp[:, 10] = dampers["d_c"], dampers["d_length0"], dampers["d_ks"]
        series = np.asarray(dampers["series"], dtype=bool)
        damp[:, 11] = -1.0
        damp[series, 11] = np.arange(nz)
        ws = buf[offsets["ws"]:offsets["ws"] + WS_STRIDE * nw].reshape(nw, WS_STRIDE)
        ws[:, 0], ws[:, 1], ws[:, 2] = wheelsets, parents, rolling_radius
        ws[:, 3] = 0.0 if torques is None else torques
        # views of the inputs and of the output
        self._y = buf[offsets["y"]:offsets["y"] + self.size]
        fr = offsets["frames"]
        self._frames = [buf[fr + 3 * n * a:fr + 3 * n * b].reshape((n, 3, 3) if b - a == 3 else (n, 3))
                        for a, b in ((0, 1), (1, 4), (4, 5), (5, 6), (6, 7), (7, 8))]
        c = offsets["contact"]
        self._contact = [buf[c + 6 * nw * k:c + 6 * nw * (k + 1)].reshape(nw, 2, 3) for k in range(3)]
        self._out = buf[offsets["out"]:offsets["out"] + self.size]
        self._kin = buf[offsets["kin"]:offsets["kin"] + KIN_STRIDE * nw].reshape(nw, KIN_STRIDE)
        trig = offsets["kin"] + KIN_STRIDE * nw
        self._kin_trig = buf[trig:trig + 6 * nw].reshape(nw, 6)
        self._wheelsets = np.asarray(wheelsets, dtype=int).reshape(-1)
        # the wheelsets' Cardan angles in y (nw, 3): one take instead of a reshape and a gather
        self._angle_index = 6 * self._wheelsets[:, None] + 3 + np.arange(3)
        self._last_frames = None
        self._launch = BoundLaunch(_vehicle_rhs, buf)
        self._launch_kinematics = BoundLaunch(_wheelset_kinematics, buf)

    def __call__(self, y, frames, contact=None, extra_torque: float = 0.0) -> np.ndarray:
        """ẏ (size,) for the state y (size,), the frames (an object with the arrays origin,
        rotation, velocity, acceleration, omega, alpha, as FrameState; not modified between
        calls: the same object is not copied in again) and the wheel–rail (force, moment,
        point) or None. Raises ArithmeticError when a Cardan roll angle reaches ±90°."""
        buf = self.buffer
        self._inputs(y, frames)
        if contact is not None and self.nw:
            for view, value in zip(self._contact, contact):
                view[...] = value
            buf[H_HAS_CONTACT] = 1.0
        else:
            buf[H_HAS_CONTACT] = 0.0
        buf[H_EXTRA_TORQUE] = extra_torque
        self._launch()
        if buf[H_ERROR] != 0.0:
            raise ArithmeticError("roll angle reached ±90°, where Cardan angles z-x-y are singular")
        return self._out.copy()

    def _inputs(self, y, frames) -> None:
        self._y[:] = y
        if frames is not self._last_frames:        # the same frames object: already in place
            for view, name in zip(self._frames, FRAME_FIELDS):
                view[...] = getattr(frames, name)
            self._last_frames = frames

    def wheelset_kinematics(self, y, frames) -> np.ndarray:
        """(nw, KIN_STRIDE) per wheelset, in its track frame: position (0:3) [m], angles
        (3:6) [rad], rotation relative to the frame (6:15, row-major), velocity relative to the
        frame (15:18) and absolute (18:21) [m/s], absolute angular velocity (21:24) and the
        frame's (24:27) [rad/s] (:meth:`railti.model.vehicle.multibody.Vehicle.wheelset_kinematics`),
        for the state y and the frames (as in :meth:`__call__`). A fresh array."""
        return self.kinematics_in_place(y, frames).copy()

    def kinematics_in_place(self, y, frames) -> np.ndarray:
        """:meth:`wheelset_kinematics` in the buffer: its (nw, KIN_STRIDE) view, overwritten
        by the next call."""
        self._inputs(y, frames)
        angles = self._y.take(self._angle_index)
        np.cos(angles, out=self._kin_trig[:, 0:3])
        np.sin(angles, out=self._kin_trig[:, 3:6])
        self._launch_kinematics()
        return self._kin
