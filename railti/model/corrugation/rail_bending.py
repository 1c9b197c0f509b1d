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
one-way as in the wheelset passage, and :class:`BendingCreepage` adds it for the corrugation.

:class:`BendingCreepage` is the run's contact model with it: each evaluation reads, for every
wheel, ψ̇ of its rail in its track window at the wheelset's track distance (the nodal slope
velocities interpolated linearly, carried over the step by Newmark's predictor ψ̇ + τ ψ̈ as the
rails' displacement is, :class:`~railti.model.run.simulation.RailState`), and hands the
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


class BendingCreepage:
    """The contact model ``inner`` of the Simulation ``sim`` with the rails' bending creepage
    (module docstring), the rail top ``head_height`` e [m] above the neutral axis; every other
    attribute is ``inner``'s (read and written through)."""

    _OWN = ("inner", "sim", "head_height", "_dofs", "_lateral")

    def __init__(self, inner, sim, head_height: float):
        object.__setattr__(self, "inner", inner)
        object.__setattr__(self, "sim", sim)
        object.__setattr__(self, "head_height", float(head_height))
        object.__setattr__(self, "_dofs", (None, None))
        # m: the wheels' contact points from the wheelset centre across (left > 0), nominal
        object.__setattr__(self, "_lateral", 2.0 * sim.wheel_track.rail_origin)

    def __getattr__(self, name):
        if name == "evaluate_step":
            inner_step = getattr(self.inner, "evaluate_step")        # AttributeError when it has none
            return lambda kin, step: inner_step(self.shifted(kin), step)
        return getattr(self.inner, name)

    def __setattr__(self, name, value):
        if name in self._OWN:
            object.__setattr__(self, name, value)
        else:
            setattr(self.inner, name, value)

    def evaluate(self, kin):
        return self.inner.evaluate(self.shifted(kin))

    def _slope_dofs(self, mesh) -> np.ndarray:
        """(2, nodes) global indices of the slope ψ of each rail (0 right, 1 left) of ``mesh``."""
        held, dofs = self._dofs
        if held is not mesh:
            nodes = np.arange(mesh.nodes)
            dofs = np.stack([mesh.rail_dof(rail, nodes, PSI_V) for rail in (0, 1)])
            object.__setattr__(self, "_dofs", (mesh, dofs))
        return dofs

    def slope_rates(self, kin) -> np.ndarray:
        """ψ̇ (nw, 2) [rad/s] of the rail under each wheel (left first) at the wheelsets' track
        distances at ``kin.time`` (module docstring); zeros without flexible rails or at the start."""
        sim = self.sim
        rails = sim.rails
        out = np.zeros((kin.position.shape[0], 2))
        if not sim.tracks or rails.static or rails.disp is None:
            return out
        tau = kin.time - rails.t0
        lam = rails.lam(kin)
        sides = np.asarray(RAIL_OF_WHEEL)
        for model, (idx, _rails, _wheels) in zip(sim.tracks, rails.group_index()):
            dofs = self._slope_dofs(model.mesh)
            u = model.local_positions(lam[idx]) / model.mesh.element_length
            e = np.minimum(u.astype(np.intp), model.mesh.nodes - 2)
            t = (u - e)[:, None]
            v, a = model.v, model.a
            before = dofs[sides[None, :], e[:, None]]             # (k, 2): the node before, after
            after = dofs[sides[None, :], e[:, None] + 1]
            out[idx] = (1.0 - t) * (v[before] + tau * a[before]) + t * (v[after] + tau * a[after])
        return out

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
