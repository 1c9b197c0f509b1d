"""The rails' bending creepage in the vehicle passage: the rail head's longitudinal velocity in
every wheel's longitudinal creepage, as the wheelset passage has it.

A rail bending in its vertical plane turns its sections by ψ ≈ ∂w/∂x (w the vertical
displacement, up); plane sections stay plane, so its top, e above the neutral axis, moves
along the track at −e·ψ̇. The wheel's creepage is its slip relative to that surface, so
ξ = ξ_rigid + e·ψ̇/V (V the speed; :func:`bending_creepage`) — the wheelset passage's
``rail_bending_creepage`` (:mod:`railti.model.corrugation.passage`, ψ̇ linear between the
nodes of the rail's slope degree of freedom, :meth:`~railti.model.corrugation.track_section
.VerticalTrack.slope_rate`). ``railti run`` leaves the rails' elastic velocity out of its
creepages (:mod:`railti.model.run.simulation`: the lateral creep damping on the rail mass would
make its explicit coupling unstable); this longitudinal part loads no rail degree of freedom
(the rails take the wheels' vertical and lateral forces and the roll moment, not Fx), so it is
one-way as in the wheelset passage, and :class:`RailBending` adds it for the corrugation.

:class:`RailBending` gives the run's contact the kinematics with it: each evaluation reads, for every
wheel, ψ̇ of its rail in its track window at the wheelset's track distance (the nodal slope
velocities interpolated linearly, read once per step where the wheels stood at the rails'
sample and carried over the step by Newmark's predictor ψ̇ + τ ψ̈, as the rails' displacement
is, :class:`~railti.model.run.simulation.RailState`), and hands the
contact the kinematics of a wheelset whose wheels move by e·ψ̇ more along the track than they
do: a translation by the mean of its two wheels' and a yaw rate by their difference over the
wheels' lateral distance. For the creepages this is the rail surface's motion seen from the
wheel; the yaw rate also turns the spin by its difference (Δφ = −Δ(e·ψ̇/V)/(2 b), b the half
distance of the contact points, ≈ 1e-4 1/m at Δξ = 1e-4 against a tread spin of ≈ 0.05 1/m).
Where the rails are held static (the start) nothing is added.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from railti.model.run.coupling import RAIL_OF_WHEEL
from railti.model.track.fe import PSI_V


def bending_creepage(slope_rate: np.ndarray, head_height: float, speed: float) -> np.ndarray:
    """Δξ = e·ψ̇/V [-] of the slope rates ψ̇ [rad/s] (any shape), the rail top e [m] above the
    neutral axis, at speed V [m/s] (module docstring)."""
    return head_height * np.asarray(slope_rate, dtype=float) / speed


class RailBending:
    """The rails' bending creepage of the Simulation ``sim`` (module docstring), the rail top
    ``head_height`` e [m] above the neutral axis: :meth:`shifted` turns the vehicle's
    wheelset kinematics into those the contact sees (the passage's vehicle,
    :class:`~railti.model.corrugation.braking.LoadedVehicle`, hands every contact evaluation
    these)."""

    def __init__(self, sim, head_height: float):
        self.sim = sim
        self.head_height = float(head_height)
        self._dofs = (None, None)
        self._sample = (None, None, None)       # (the rails' sample it was read at, ψ̇, ψ̈)
        # m: the wheels' contact points across, left minus right (nominal: the rails' distance)
        self._lateral = 2.0 * sim.wheel_track.rail_origin

    def _slope_dofs(self, mesh) -> np.ndarray:
        """(2, nodes) global indices of the slope ψ of each rail (0 right, 1 left) of ``mesh``."""
        held, dofs = self._dofs
        if held is not mesh:
            nodes = np.arange(mesh.nodes)
            dofs = np.stack([mesh.rail_dof(rail, nodes, PSI_V) for rail in (0, 1)])
            self._dofs = (mesh, dofs)
        return dofs

    def slope_rates(self, kin) -> np.ndarray:
        """ψ̇ (nw, 2) [rad/s] of the rail under each wheel (left first) at ``kin.time``: ψ̇ and ψ̈
        sampled where the wheelsets were at the rails' last sample (t₀, :meth:`~railti.model
        .run.simulation.RailState.sample`; once per sample) and carried over by ψ̇ + (t − t₀) ψ̈,
        as the rails' displacement is; zeros without flexible rails or at the start."""
        sim = self.sim
        rails = sim.rails
        if not sim.tracks or rails.static or rails.disp is None:
            return np.zeros((kin.position.shape[0], 2))
        tau = kin.time - rails.t0
        if self._sample[0] is not rails.disp:                  # a new sample: read the windows
            self._sample = (rails.disp, *self._sampled(rails.lam(kin) - kin.speed * tau))
        _, rate, acceleration = self._sample
        return rate + tau * acceleration

    def _sampled(self, lam: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ψ̇, ψ̈) (nw, 2) of the rails under the wheels of wheelsets at track distances ``lam``
        (nw,) [m], linear between the nodes."""
        sim = self.sim
        rate, acceleration = np.zeros((lam.size, 2)), np.zeros((lam.size, 2))
        sides = np.asarray(RAIL_OF_WHEEL)
        for model, (idx, _rails, _wheels) in zip(sim.tracks, sim.rails.group_index()):
            dofs = self._slope_dofs(model.mesh)
            u = model.local_positions(lam[idx]) / model.mesh.element_length
            e = np.minimum(u.astype(np.intp), model.mesh.nodes - 2)
            t = (u - e)[:, None]
            before = dofs[sides[None, :], e[:, None]]             # (k, 2): the node before, after
            after = dofs[sides[None, :], e[:, None] + 1]
            for out, field in ((rate, model.v), (acceleration, model.a)):
                out[idx] = (1.0 - t) * field[before] + t * field[after]
        return rate, acceleration

    def shifted(self, kin):
        """``kin`` with each wheel moving e·ψ̇ more along the track (module docstring)."""
        rates = self.slope_rates(kin)
        if not rates.any():
            return kin
        dv = self.head_height * rates                         # (nw, 2) m/s: left, right
        velocity = kin.velocity_abs.copy()
        omega = kin.omega.copy()
        velocity[:, 0] += 0.5 * (dv[:, 0] + dv[:, 1])
        omega[:, 2] -= (dv[:, 0] - dv[:, 1]) / self._lateral
        return replace(kin, velocity_abs=velocity, omega=omega)
