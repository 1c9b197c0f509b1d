"""The wheel–rail interface of a run on the flexible track: its loop gain, the implicit
correction of a step where that gain is high, and the checks that stop a run whose interface
dynamics the time step does not resolve.

Why (measured on the R = 300 m, 150 mm cant, 24.4 m/s case of ``benchmarks/bench_curve.py``):
in the staggered scheme of :mod:`railti.model.run.simulation` the contact force at the end of
a step is computed with the rails' Newmark *predictor* and only then loads the rails, so a
rail displacement Δr changes the next force by J Δr (J = dF/dr, the contact's stiffness
with respect to the rail displacement it sees, (vertical, lateral)) and the rail answers
within the same step by G ΔF (G the rail top's compliance in one Newmark step,
:meth:`~railti.model.track.dynamics.TrackModel.step_compliance`): the error is multiplied
by the loop gain, the eigenvalues of −G J, every step. For a mass on a spring this is
(ω Δt)² / 4 and the limit |gain| ≤ 1 is the ω Δt ≤ 2 of
:func:`~railti.model.run.simulation.staggered_limit`. At Δt = 1e-4 s the default track
meets a vertical load with an effective step mass dt²/(4 G) of 21 kg and a lateral load at
the rail top (rail beam plus its roll about the foot) with only 5.8 kg. A tread contact
(Hertz dN/dδ ≈ 1.3e9 N/m) gives a gain of about −0.14. But between the table nodes that span
the fast slide of the flanging wheel's contact from the flange root (35°) onto the flank
(70°) — 15 µm of shift at 6.26 mm, spread by the table's linear interpolation over one
0.25 mm step — the wheel's normal approach changes by 11 µm per µm of its own rail's lateral
displacement (rigid kinematics would say sin γ ≤ 1), dFz/dy_rail = 2e10 N/m, and the gain
is −4.1: the error doubles in sign-alternating steps within a millisecond, the wheel bounces
off its rail (lift-off in 60–70 % of the steps). At Δt = 2.5e-5 s G is 12× smaller
(the largest gain of the 2.5e-5 s run: 0.25): hence the 4× smaller step curves needed. The vehicle's side is harmless:
the wheelset (1813 kg) on the same 2e10 N/m gives ω Δt = 0.33 for RK4.

The implicit correction (``[track.flexible] coupling = "implicit"``, the default). A cheap
bound first, every step: k (G_zz + G_yy S) per loaded wheel, k = 3N/(2δ) its Hertz
stiffness, S the table's largest sensitivity of a patch's approach to the wheel's lateral
shift in its current interval (:func:`lateral_sensitivity`), G_zz, G_yy the window's largest
step compliances (on tangent track about 0.2, at most 0.64 in 2 m of the default scenario).
Where it exceeds :data:`GAIN_CHECK`, J by forward differences of the contact (two
evaluations, all such wheels at once), G at each wheel and the exact gain; where that
exceeds :data:`GAIN_IMPLICIT`, the end-of-step force f of those wheels is
solved with the rails' own answer, Φ(f) = F(r(f)) − f = 0, r(f + Δf) = r(f) − G Δf, by
Newton's iteration (I + J G) Δf = Φ: the first Φ from J and the rails' Newmark correction,
the rails' step redone with each Δf as extra end loads
(:meth:`~railti.model.track.dynamics.TrackModel.add_to_step`: exact, Newmark is linear in
its end load), the contact evaluated on the corrected rails for the next Φ; up to
:data:`NEWTON_ITERATIONS`, until |Φ| < :data:`NEWTON_TOL` of the static wheel load (one
iteration in most steps). The last evaluation's forces are recorded and start the next
step. Elsewhere nothing changes (tangent track: the bound stays below GAIN_CHECK). Not with
exact contact on a wheelset (its once-per-step NORM/TANG would be solved again): there the
staggered check applies.

What it does not do: resolve the interface. Where a flanging wheel is pinned at the table
node of the slide (its shift stays within a few µm of 6.25 mm while the wheelset and the rail
move outwards together, the contact a stiff wall), the interface's own frequency,
√(2e10 N/m / 5.8 kg) ≈ 9 kHz, is far beyond 1/Δt at 1e-4 s: the solution there is stable
but its force (1 ms means) departs from the converged one by up to ~50 % for some
milliseconds; 5e-5 s converges (README, Coupled run).

Checks (:class:`Interface`): with the staggered coupling (or exact contact), a wheel whose
bound exceeds :data:`GAIN_CHECK` has its exact gain computed (J and G as above) and a gain
above 1 stops the run with a :class:`~railti.errors.SolverError` naming the wheel, the gain
and a time step that brings it to :data:`GAIN_IMPLICIT`; in any coupling, a wheel that lifts
off :data:`BOUNCES` times within :data:`BOUNCE_STEPS` steps (a contact that bounces at the
step rate: its dynamics are not resolved) stops the run likewise.
"""

from __future__ import annotations

import math

import numpy as np

from railti.errors import SolverError
from railti.model.track.dynamics import PointLoads
from railti.model.track.fe import RAILS_RIGHT_FIRST
from railti.model.vehicle.multibody import WHEEL_SIGNS, WHEELS_LEFT_FIRST
from railti.model.wheel_rail.tabulated import TABLE_COLUMNS as T

GAIN_CHECK = 1.0      # a wheel's exact gain is computed where its bound exceeds this
GAIN_IMPLICIT = 0.5   # ... and its step corrected where that exceeds this (staggered: stable below 1)
# the bound's allowance for what lateral_sensitivity leaves out (terms in the loaded wheel's
# offset from the table's configuration: ≤ 0.04 measured on the curve's start state)
SENSITIVITY_MARGIN = 0.05
FD_STEP = 1.0e-7      # m: the rail displacement of the finite-difference Jacobian (δ ≈ 60 µm)
NEWTON_ITERATIONS = 3  # at most, per corrected step
NEWTON_TOL = 0.01     # |Φ| below this fraction of the mean static wheel load ends them
BOUNCES = 3           # lift-offs of one wheel ...
BOUNCE_STEPS = 20     # ... within this many steps (a bounce of ≤ 10 steps: not resolved)
# the track model's rail under each wheel (wheels left first, rails right first)
RAIL_OF_WHEEL = [RAILS_RIGHT_FIRST.index(side) for side in WHEELS_LEFT_FIRST]


def lateral_sensitivity(table) -> np.ndarray:
    """(n − 1, 2) per table interval and wheel: the largest |∂δ_k/∂w| over the wheel's
    existing patches k, at the interval's two nodes, of the table's approach formula
    (:mod:`railti.model.wheel_rail.tabulated`) at the tabulated configuration,
    ∂δ/∂w = z_t' cos γ + φ_t' (e cos γ + s sin γ (z_k − z_t)) + s sin γ (1 − y_t') − g_k',
    with the interval's chord slopes (the linear interpolation's, per unit of the table's
    argument p = w + datum · φ) of centre height z_t, roll φ_t, the centre's shift y_t and
    gap g_k; w the wheel's shift relative to its rail, so that this is also the sensitivity
    to the rail's own lateral displacement. Rigid kinematics bounds it by sin γ ≤ 1 where the
    geometry is resolved; a fast contact slide spread over one table interval gives more."""
    p_nodes, roll, z, y = table.argument, table.roll, table.vertical, table.lateral
    p = table.patches                                                 # (n, 2, P, columns)
    dp = np.diff(p_nodes)
    dz = (np.diff(z) / dp)[:, None, None]
    droll = (np.diff(roll) / dp)[:, None, None]
    dy = (np.diff(y) / dp)[:, None, None]
    dgap = np.diff(p[..., T.gap], axis=0) / dp[:, None, None]
    s = WHEEL_SIGNS[None, :, None]
    out = np.zeros((dp.size, 2))
    for end in (slice(None, -1), slice(1, None)):
        g = p[end][..., T.contact_angle]
        arm = p[end][..., T.point_y] - y[end, None, None]
        rel_z = p[end][..., T.point_z] - z[end, None, None]
        lever = arm * np.cos(g) + s * np.sin(g) * rel_z
        sens = np.abs(dz * np.cos(g) + droll * lever + s * np.sin(g) * (1.0 - dy) - dgap)
        exists = p[end][..., T.cap] > 0.0
        out = np.maximum(out, np.max(np.where(exists, sens, 0.0), axis=-1))
    return out


class Interface:
    """The interface of one :class:`~railti.model.run.simulation.Simulation` (module docstring).

    ``implicit``: correct high-gain steps (else only check them). Call :meth:`after_track_step`
    after the windows' Newmark steps of a time step and before they move; :meth:`check_bounce`
    with each step's contact detail."""

    def __init__(self, sim, implicit: bool):
        self.sim = sim
        self.implicit = implicit
        self.sensitivity = lateral_sensitivity(sim.table)
        self._allowed = self.sensitivity + SENSITIVITY_MARGIN      # the bound's factor of G_yy
        self._sides = np.arange(2)[None, :]
        self._upper = sim.table.argument[1:-1]
        self._g_max = None           # (G_zz, G_yy) the window's largest, for the time step
        self.corrected_steps = 0
        self.checked_steps = 0       # steps whose exact gain was computed (the bound was high)
        self.max_bound = 0.0         # the largest gain bound of the run
        self.max_gain = 0.0          # the largest exact gain computed in the run
        self._lift_steps = [[] for _ in range(2 * sim.nw)]
        self.iterations = 0          # Newton iterations of the run
        self.max_residual = 0.0      # [N] the largest |Φ| a corrected step ended with
        self._was = None

    # -- the gain -----------------------------------------------------------------------
    def _largest_compliance(self, lam: np.ndarray) -> tuple[float, float]:
        """(G_zz, G_yy) [m/N]: the largest over one sleeper bay around each window's wheels
        (lam (nw,) [m] their distances), for the time step (computed once)."""
        if self._g_max is None:
            sim = self.sim
            head = sim.scenario.track.params.rail.head_height
            gz = gy = 0.0
            for model, (idx, _, _) in zip(sim.tracks, sim.rails.group_index()):
                x = (lam[idx][:, None] + model.mesh.spacing * np.linspace(-0.5, 0.5, 9)).ravel()
                G = model.step_compliance(np.zeros(x.size, dtype=np.intp), x, np.zeros(x.size), head_height=head)
                gz, gy = max(gz, float(G[:, 0, 0].max())), max(gy, float(G[:, 1, 1].max()))
            self._g_max = (gz, gy)
        return self._g_max

    def gain_bound(self, detail, lam: np.ndarray, interval: np.ndarray) -> np.ndarray:
        """(nw, 2) the bound k (G_zz + G_yy (S + :data:`SENSITIVITY_MARGIN`)) of each wheel's loop gain (0 where lifted off);
        lam (nw,) [m] the wheelsets' distances, interval (nw, 2) each wheel's table interval."""
        gz, gy = self._largest_compliance(lam)
        k = np.where(detail.in_contact, 1.5 * detail.normal / np.maximum(detail.approach, 1e-12), 0.0)
        return k * (gz + gy * self._allowed[interval, self._sides])

    # -- one step -----------------------------------------------------------------------
    def after_track_step(self, k: int, t: float, kin, forces, largest: float | None = None):
        """After the windows' Newmark steps with ``forces`` (the end-of-step contact from the
        rails' predictor): the contact forces on the corrected rails where the step was
        corrected (:meth:`_solve`), else None; SolverError where the staggered coupling is
        unstable at a wheel. ``largest``: the largest gain bound of the wheels where the caller
        has it (the fused track step computes it, :mod:`railti.model.run.track_step`; the same
        formula to rounding), else None."""
        if largest is not None and largest <= GAIN_CHECK:
            self.max_bound = max(self.max_bound, largest)
            return None
        sim = self.sim
        detail = sim.contact.last
        if detail.argument is None:
            return None
        lam = sim.rails.lam(kin)
        interval = np.searchsorted(self._upper, detail.argument)
        bound = self.gain_bound(detail, lam, interval)
        largest = float(bound.max())
        self.max_bound = max(self.max_bound, largest)
        if largest <= GAIN_CHECK:            # (NaN goes on: its wheels are no candidates)
            return None
        candidates = bound > GAIN_CHECK
        if not candidates.any():
            return None
        wheels = np.argwhere(candidates)                              # (m, 2): wheelset, wheel
        ws, wh = wheels[:, 0], wheels[:, 1]
        self.checked_steps += 1
        J = self._jacobian(kin, forces, wheels)
        G, r_new, arms = self._rails_at(wheels, lam, forces)
        gain = np.max(np.abs(np.linalg.eigvals(-G @ J[:, [2, 1], :])), axis=-1)     # (m,)
        self.max_gain = max(self.max_gain, float(gain.max()))
        if not self.implicit:
            if gain.max() > 1.0:
                i = int(np.argmax(gain))
                raise self._unstable(k, t, wheels[i], float(gain[i]))
            return None
        high = gain > GAIN_IMPLICIT
        if not high.any():
            return None
        return self._solve(kin, forces, wheels[high], lam, J[high], G[high], r_new[high], arms[high])

    def _solve(self, kin, forces, wheels, lam, J, G, r_new, arms):
        """Newton's iteration on the end-of-step forces f of the wheels (m, 2) whose rails
        carry them: Φ(f) = F(r(f)) − f = 0 with r(f) the rails' answer, r(f + Δf) = r(f) −
        G Δf (vertical, lateral); per wheel (I + J G) Δf = Φ, the first Φ from J and the
        rails' Newmark correction, the next from evaluating the contact on the corrected
        rails, J again at each iterate. Up to :data:`NEWTON_ITERATIONS`, until |Φ| <
        :data:`NEWTON_TOL` × the mean static wheel load. Returns the contact forces on the
        corrected rails (the last evaluation; its detail is ``contact.last``)."""
        sim = self.sim
        rails, contact = sim.rails, sim.contact
        ws, wh = wheels[:, 0], wheels[:, 1]
        tau = kin.time - rails.t0
        r_pred = (rails.disp + tau * rails.vel + 0.25 * tau * tau * rails.acc)[ws, wh]
        applied = forces.force[ws, wh].copy()
        residual = np.einsum("mij,mj->mi", J, r_new - r_pred)
        tol = NEWTON_TOL * float(np.mean(sim.static_loads()))
        for it in range(NEWTON_ITERATIONS):
            Jzy = J[:, [2, 1], :]                                      # rows Fz, Fy
            df_zy = np.linalg.solve(np.eye(2)[None] + Jzy @ G, residual[:, [2, 1], None])[..., 0]
            df = np.empty_like(residual)
            df[:, 2], df[:, 1] = df_zy[:, 0], df_zy[:, 1]
            df[:, 0] = residual[:, 0] - np.einsum("mj,mjk,mk->m", J[:, 0, :], G, df_zy)
            self._load(wheels, lam, arms, df)
            applied += df
            rails.sample(kin.time, lam)
            forces = contact.evaluate(kin)
            residual = forces.force[ws, wh] - applied
            self.iterations += 1
            if np.max(np.abs(residual[:, 1:])) < tol or it == NEWTON_ITERATIONS - 1:
                break
            J = self._jacobian(kin, forces, wheels)
        self.corrected_steps += 1
        self.max_residual = max(self.max_residual, float(np.max(np.abs(residual[:, 1:]))))
        return forces

    def _load(self, wheels, lam, arms, df) -> None:
        """The rails' steps redone with the extra end loads −df (m, 3) [N] at the wheels."""
        sim = self.sim
        head = sim.scenario.track.params.rail.head_height
        coeff = np.stack([-df[:, 0], -df[:, 1], -df[:, 2], -arms * df[:, 2] + head * df[:, 1]], axis=1)
        ws, wh = wheels[:, 0], wheels[:, 1]
        groups = np.asarray(sim.groups)[ws]
        rail_of = np.asarray(RAIL_OF_WHEEL)[wh]
        for g, model in enumerate(sim.tracks):
            on = groups == g
            if on.any():
                model.add_to_step(PointLoads(rail_of[on], lam[ws[on]], coeff[on]))

    def _jacobian(self, kin, forces, wheels) -> np.ndarray:
        """J (m, 3, 2) dF_wheel/dr [N/m] at the wheels (m, 2) (rows Fx, Fy, Fz; columns the
        vertical and lateral rail displacement the contact sees): forward differences of
        :data:`FD_STEP`, all wheels in one evaluation per column, of the table contact (with
        exact contact its table's, from a base evaluation of its own); the contact's detail
        is left as it was."""
        rails = self.sim.rails
        contact = getattr(self.sim.contact, "tabulated", self.sim.contact)
        kept = contact.last
        ws, wh = wheels[:, 0], wheels[:, 1]
        f0 = (forces if contact is self.sim.contact else contact.evaluate(kin)).force[ws, wh]
        J = np.empty((ws.size, 3, 2))
        for comp in (0, 1):
            rails.disp[ws, wh, comp] += FD_STEP
            try:
                J[:, :, comp] = (contact.evaluate(kin).force[ws, wh] - f0) / FD_STEP
            finally:
                rails.disp[ws, wh, comp] -= FD_STEP
        contact.last = kept
        return J

    def _rails_at(self, wheels, lam, forces):
        """At the wheels (m, 2): G (m, 2, 2) [m/N] their rails' step compliance, the rails as
        the windows' Newmark steps left them (m, 2) (vertical, lateral) [m] and the arms (m,)
        [m] of the vertical loads about the rails' roll axes."""
        sim = self.sim
        ws, wh = wheels[:, 0], wheels[:, 1]
        head = sim.scenario.track.params.rail.head_height
        axis_y = WHEEL_SIGNS[wh] * sim.wheel_track.rail_origin + sim.rails.disp[ws, wh, 1]
        arms = forces.point[ws, wh, 1] - axis_y
        lam = lam[ws]
        G = np.empty((ws.size, 2, 2))
        r_new = np.empty((ws.size, 2))
        rail_of = np.asarray(RAIL_OF_WHEEL)[wh]
        groups = np.asarray(sim.groups)[ws]
        for g, model in enumerate(sim.tracks):
            on = groups == g
            if on.any():
                G[on] = model.step_compliance(rail_of[on], lam[on], arms[on], head_height=head)
                r_new[on] = model.rail_top_states(rail_of[on], lam[on], head_height=head)[0]
        return G, r_new, arms

    # -- checks -------------------------------------------------------------------------
    def _unstable(self, k: int, t: float, wheel, gain: float) -> SolverError:
        sim = self.sim
        name = sim.wheel_names[2 * int(wheel[0]) + int(wheel[1])]
        dt = sim.dt
        suggest = dt * math.sqrt(GAIN_IMPLICIT / gain)
        alternative = ('; the implicit coupling does not act with [contact] exact_wheelsets'
                       if sim.scenario.contact.exact_wheelsets else ' or [track.flexible] coupling = "implicit"')
        return SolverError(
            f"step {k} (t = {t:.6g} s): the staggered wheel–rail coupling is unstable at wheel {name}: "
            f"loop gain {gain:.3g} > 1 (its contact stiffness with respect to its rail's displacement "
            f"against the rail's compliance within one time step); use time_step <= {suggest:.2g} s (for this "
            f"gain; it grows with the wheel's load and flange contact){alternative}", iterations=k)

    def check_bounce(self, k: int, t: float, in_contact: np.ndarray) -> None:
        """SolverError when a wheel has lifted off :data:`BOUNCES` times within
        :data:`BOUNCE_STEPS` steps; ``in_contact`` (nw, 2) of step k."""
        now = in_contact.reshape(-1)
        was, self._was = self._was, now.copy()
        if was is None:
            return
        lifted = was & ~now
        if not lifted.any():
            return
        for i in np.flatnonzero(lifted):
            steps = self._lift_steps[i]
            steps.append(k)
            while steps and steps[0] <= k - BOUNCE_STEPS:
                steps.pop(0)
            if len(steps) >= BOUNCES:
                sim = self.sim
                gain = f"; the largest interface loop gain computed was {self.max_gain:.3g}" if self.max_gain else ""
                raise SolverError(
                    f"step {k} (t = {t:.6g} s): wheel {sim.wheel_names[i]} lifted off {len(steps)} times within "
                    f"{BOUNCE_STEPS} steps ({BOUNCE_STEPS * sim.dt * 1e3:.3g} ms): the wheel–rail contact bounces at "
                    f"the time step, its dynamics are not resolved{gain}; use time_step <= {0.25 * sim.dt:.2g} s",
                    iterations=k)
