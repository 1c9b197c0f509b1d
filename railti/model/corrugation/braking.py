"""A braked or driven vehicle for the corrugation's vehicle passage: brake (or traction) torques
on the wheelsets, balanced by the vehicle's deceleration or a drawbar, at a speed held.

The run's frames move at the constant speed V (:mod:`railti.model.vehicle.multibody`). A
vehicle braked by the force F_b [N] at the rails (> 0 braking, < 0 traction: a driven vehicle)
decelerates at a = F_b / M (M the vehicle's mass); over a passage (≈ 1 s) the speed is held at
V and the deceleration enters as its d'Alembert force: every body's frame accelerates by −a
along the track, so each body carries m_i·a forward (the car body's through the secondary
suspension, the bogies' through the primary, with the pitch moments of their heights: the
braking's load transfer). Each wheelset gets the brake torque −F_b·r/n (equal shares, the
nominal rolling radius r, n wheelsets), so the creep forces at its wheels sum to F_b/n
against the travel; the part of a real brake torque that decelerates the wheelset's own
spin (I_y·a/r) is left out with the spin's deceleration. A drawbar force F_d [N] (a hauled
load, ``tractive_force``) acts backwards on the car body's centre of gravity and every
wheelset gets the traction torque F_d·r/n that balances it. Both are written into the bodies'
frames (the frame acceleration of body i gains −a − F_d/m_i·[i = car body] along the track:
the force m_i·(a …) in Newton's law, :meth:`LoadedVehicle.derivative`) and the common torque
of :meth:`~railti.model.vehicle.multibody.Vehicle.derivative`, scaled by :attr:`share`.

Why the start needs the share: from the design position the run's steady start
(:mod:`railti.model.run.start`, stage ``tangent``) fails with 40 kN or more (measured on the
Manchester coach: the first Newton steps, led by the longitudinal residual of the whole force,
lift wheelset 3 off its rails, whose contact then has no stiffness left; residual ≈ 103 kN in
wheelset_3.vz after 300 steps). :meth:`LoadedVehicle.initial_state` (the start's design
position) is therefore the steady state on level rigid track under the whole load, found by
continuation in :attr:`share` from the unloaded steady state
(:func:`railti.model.run.start.continuation`); the stage then starts from it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from railti.model.vehicle.multibody import Vehicle


class LoadedVehicle(Vehicle):
    """A :class:`~railti.model.vehicle.multibody.Vehicle` with the longitudinal load of the
    module docstring: :meth:`load` sets it, :attr:`share` (0 … 1) scales it, :attr:`start_contact`
    (the run's contact model) lets :meth:`initial_state` find the loaded start; with
    :attr:`rail_bending` (a :class:`~railti.model.corrugation.rail_bending.RailBending`) its
    wheelset kinematics, which every contact evaluation of the run takes, carry the rails'
    bending creepage."""

    share = 1.0
    rail_bending = None
    start_contact = None
    _torque = 0.0                 # N m per wheelset at share 1 (traction > 0)
    _acceleration = None          # (n,) m/s² along the track added to each body's frame at share 1
    _frames = (None, None, None)  # (frames, share, the loaded frames) of the last call

    def load(self, braking_force: float, drawbar_force: float) -> None:
        """Brake by ``braking_force`` F_b [N] at the rails (< 0: traction) and haul
        ``drawbar_force`` F_d [N] (≥ 0) on the car body (module docstring)."""
        mass = self.total_mass()
        n = self.wheelsets.size
        r = float(np.mean(self.rolling_radius))
        self._torque = (drawbar_force - braking_force) * r / n
        acc = np.full(self.n, -braking_force / mass)
        acc[self.car_body] += drawbar_force / self.bodies.mass[self.car_body]
        self._acceleration = acc if np.any(acc) else None
        self._frames = (None, None, None)

    @property
    def loaded(self) -> bool:
        return self._acceleration is not None or self._torque != 0.0

    def _loaded_frames(self, frames):
        """``frames`` with each body's acceleration changed by share × :attr:`_acceleration`
        along its track tangent (the last result kept: an RK4 stage asks twice)."""
        last, share, out = self._frames
        if last is frames and share == self.share:
            return out
        extra = (self.share * self._acceleration)[:, None] * frames.rotation[:, :, 0]
        out = replace(frames, acceleration=frames.acceleration + extra)
        self._frames = (frames, self.share, out)
        return out

    def derivative(self, t, y, contact=None, extra_torque: float = 0.0, frames=None):
        """:meth:`Vehicle.derivative` with the load (module docstring) at :attr:`share`."""
        if not self.loaded or self.share == 0.0:
            return super().derivative(t, y, contact, extra_torque, frames)
        frames = self.frames(t) if frames is None else frames
        if self._acceleration is not None:
            frames = self._loaded_frames(frames)
        return super().derivative(t, y, contact, extra_torque + self.share * self._torque, frames)

    def wheelset_kinematics(self, t, y, frames=None):
        """:meth:`Vehicle.wheelset_kinematics`, with :attr:`rail_bending`'s shift where given."""
        kin = super().wheelset_kinematics(t, y, frames)
        return kin if self.rail_bending is None else self.rail_bending.shifted(kin)

    def initial_state(self) -> np.ndarray:
        """The design position (:meth:`Vehicle.initial_state`); loaded and with a
        :attr:`start_contact`: the steady state there under the whole load on the current path
        (level tangent track in the run's start), by continuation in :attr:`share` from the
        unloaded steady state (module docstring)."""
        from railti.model.run.start import continuation, newton

        y = super().initial_state()
        if not self.loaded or self.start_contact is None:
            return y
        contact = self.start_contact

        def apply(s):
            self.share = s

        try:
            apply(0.0)
            problem = self.steady_problem(contact, y)
            result = newton(problem, self.wheelsets)
            if not result.converged:
                return y                 # the start's own stage says why
            y, _ = continuation(self, contact, problem.assemble(result.x), apply, lambda y0, s: y0,
                                "under the braking or drawbar force")
        finally:
            apply(1.0)
        return y
