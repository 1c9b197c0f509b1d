"""The RK4 stages of ``railti run`` with the table contact on fixed buffers, with little Python.

A stage is f(t, y) of the vehicle with its wheel–rail contact
(:meth:`railti.model.vehicle.multibody.Vehicle.rhs`): the wheelsets' kinematics, the rails
at each wheel (:meth:`railti.model.run.simulation.RailState.into`), the table contact
(:meth:`railti.model.wheel_rail.tabulated.TabulatedContact.evaluate`) and the vehicle's
right-hand side. The general path spends most of a stage in Python around ≈ 50 µs of
compiled work (about 60 NumPy calls and the objects between the steps). :class:`FusedStage`
is the same f as four bound launches on the buffers of those steps with about a dozen small
NumPy calls between them (the state and the rails' state copied in, ω, ẏ copied out):

1. the kinematics kernel (the cosines and sines of the angles NumPy's, as the general path
   takes them), then ω = R u_ω in NumPy (the general path's ``to_global``);
2. the contact's inputs and the rails (:mod:`railti.kernels.stage_inputs`);
3. the table contact's one-launch evaluation (:func:`railti.kernels.table_fastsim._evaluate`:
   look-up, Hertz, FASTSIM, the per-wheel sums);
4. the wheels' forces copied from the sums into the vehicle's buffer and its right-hand side
   (:mod:`railti.kernels.vehicle_rhs`).

The launches are the general path's own kernels but the second, which does NumPy's
operations one by one, so the numbers are the general path's to the bit
(tests/test_fused_stage.py compares runs step by step). One launch for all of it was tried:
its FASTSIM march, compiled within the larger kernel, rounded differently in the last bit.

Where the launches cannot take a model or a state the stage is left to the general path
(:func:`fused_rhs` returns None, or one stage falls back, counted in
``FusedStage.fallbacks``): a theory or option other than FASTSIM on its fixed grid with
Coulomb friction (``TabulatedContact.stage_buffers``), wheel out-of-roundness, exact contact
on a wheelset, rails given by another provider than a
:class:`~railti.model.run.simulation.RailState`; and per stage, a contact inside a rail
corrugation's support (its provider is Python), an ellipse outside Kalker's table (the
Python batch), a Cardan angle at ±90° (the general path raises).
"""

from __future__ import annotations

import time

import numpy as np

from railti.model.vehicle.rigid_body import to_global
from railti.model.wheel_rail.tabulated import SUPPORT_MARGIN, WHEEL_OUT


class FusedStage:
    """f(t, y) → ẏ (a fresh array) of ``vehicle`` with the table ``contact`` and the rails
    ``rails`` (a RailState), as ``vehicle.rhs(contact)`` computes it (module docstring); build
    it with :func:`fused_rhs`. ``fallbacks`` counts the stages left to the general path."""

    def __init__(self, vehicle, contact, rails):
        from railti.kernels.stage_inputs import STAGE
        from railti.kernels.vehicle_rhs import H_ERROR, H_EXTRA_TORQUE, H_HAS_CONTACT

        self.vehicle, self.contact, self.rails = vehicle, contact, rails
        self.general = vehicle.rhs(contact)
        self._rhs = vehicle._fast_rhs()
        self._spin, self._design_x = vehicle._wheelset_index()
        self._S = STAGE
        self._slots = (H_ERROR, H_HAS_CONTACT, H_EXTRA_TORQUE)
        self._kernel = None          # the contact's TableContact the launches were built on
        self.fallbacks = 0

    def _build(self) -> bool:
        """The launches on the contact's current buffers; False where they cannot take it."""
        from railti.kernels.stage_inputs import StageInputs

        nw = self._design_x.size
        found = self.contact.stage_buffers(nw)
        if found is None:
            return False
        arrays, self._omega_in = found
        rails, contact, rhs, S = self.rails, self.contact, self._rhs, self._S
        wheels, sums = arrays[1], arrays[6]
        # a wheelset within SUPPORT_MARGIN of a corrugated section: its contacts (≤ cm from
        # its centre) may be inside, the provider's test after the contact's launch decides
        margin = SUPPORT_MARGIN
        near = [] if contact.rail_irregularity is None else \
            [(s0 - margin, s0 + length + margin) for s0, length in contact.rail_support]
        self._inputs = StageInputs(rhs.buffer, wheels, self._design_x,
                                   rails._spacing if rails.irregular else 1.0,
                                   rails._pairs if rails.irregular else np.zeros((1, 2, 8)), near)
        self._pairs = rails._pairs if rails.irregular else None
        st = self._inputs.stage
        st[S.speed], st[S.inv_speed] = self.vehicle.speed, 1.0 / self.vehicle.speed
        st[S.last_u] = rails._last_u if rails.irregular else 0.0
        st[S.irregular] = 1.0 if rails.irregular else 0.0
        self._whole = contact._fused
        self._surfaces = contact.rail_irregularity is not None
        # the wheels' force, moment, point in the sums' buffer and the vehicle's contact inputs (a
        # kernel copying them before the right-hand side would compile its body a second time: ≈ 3 s)
        self._copies = tuple(zip(rhs._contact, (sums[..., WHEEL_OUT.span(a, b)] for a, b in
                                                (("fx", "fz"), ("mx", "mz"), ("x", "z")))))
        # the kinematics' rotations R (nw, 3, 3) in a copy of its output, as the general path reads them
        self._kin = np.empty_like(rhs._kin)
        self._R = self._kin[:, 6:15].reshape(nw, 3, 3)
        self._kernel = contact._kernel
        return True

    def __call__(self, t: float, y: np.ndarray) -> np.ndarray:
        if not self._ready():
            return self.general(t, y)
        t0 = time.perf_counter()
        veh, rhs = self.vehicle, self._rhs
        # 1. kinematics (Vehicle.wheelset_kinematics), ω in NumPy
        self._kin[...] = rhs.kinematics_in_place(y, veh.frames(t))
        self._omega_in[...] = to_global(self._R, np.take(y, self._spin))
        # 2., 3.: the contact
        if not self._contact(t):
            self.fallbacks += 1
            return self.general(t, y)
        # 4. the vehicle
        for view, value in self._copies:
            view[...] = value
        buf = rhs.buffer
        error, has_contact, extra = self._slots
        buf[has_contact], buf[extra] = 1.0, 0.0
        rhs._launch()
        if buf[error] != 0.0:
            self.fallbacks += 1
            return self.general(t, y)
        out = rhs._out.copy()
        self.contact.stage_done(time.perf_counter() - t0)
        return out

    def end_of_step(self, t: float, y: np.ndarray):
        """(the wheelsets' kinematics, the contact forces) at (t, y) as
        ``vehicle.wheelset_kinematics(t, y)`` and ``contact.evaluate`` of it give them (the
        end of a step: its forces load the rails and are the next step's first stage), with
        the contact by steps 2 and 3 of the module docstring; ``contact.last`` their detail."""
        kin = self.vehicle.wheelset_kinematics(t, y)
        if not self._ready():
            return kin, self.contact.evaluate(kin)
        t0 = time.perf_counter()
        self._omega_in[...] = kin.omega
        if not self._contact(t):
            self.fallbacks += 1
            return kin, self.contact.evaluate(kin)
        return kin, self.contact.forces_done(time.perf_counter() - t0)

    def _ready(self) -> bool:
        """The launches built on the contact's current buffers (False: they cannot take it)."""
        kernel = self.contact._kernel
        return (kernel is not None and kernel is self._kernel) or self._build()

    def _contact(self, t: float) -> bool:
        """Steps 2 and 3 (module docstring) after the kinematics' launch and ω; False where
        the general path has to evaluate the contact instead."""
        contact, rails, S, inputs = self.contact, self.rails, self._S, self._inputs
        st = inputs.stage
        st[S.station0] = self.vehicle.start + self.vehicle.speed * t
        st[S.static] = 1.0 if rails.static else 0.0
        if rails.irregular and rails._pairs is not self._pairs:     # the start's scaled irregularities
            inputs.rebind(rails._pairs)
            self._pairs = rails._pairs
        if rails.disp is None:
            st[S.has_rails] = 0.0
        else:
            tau = t - rails.t0
            st[S.tau], st[S.accel], st[S.has_rails] = tau, 0.25 * tau * tau, 1.0
            inputs.disp[...] = rails.disp
            inputs.vel[...] = rails.vel
            inputs.acc[...] = rails.acc
        contact._pending = contact._last = None          # the buffers are about to change
        inputs()
        return self._whole.evaluate(self.vehicle.speed) and not (self._surfaces and st[S.near] != 0.0
                                                                  and contact._surfaces_touched())


def fused_rhs(sim) -> FusedStage | None:
    """The fused f(t, y) of the Simulation ``sim``'s RK4 stages, or None where the fused
    launches cannot take its contact model or rails (module docstring: the general path
    ``sim.vehicle.rhs(sim.contact)`` then)."""
    from railti.model.run.simulation import RailState
    from railti.model.vehicle.multibody import Vehicle
    from railti.model.wheel_rail.tabulated import TabulatedContact

    veh, contact, rails = sim.vehicle, sim.contact, sim.rails
    # a Vehicle subclass may change the kinematics, frames or right-hand side (e.g. the
    # corrugation passage's braked LoadedVehicle): the launches know only Vehicle's own
    if type(veh) is not Vehicle or type(contact) is not TabulatedContact or type(rails) is not RailState \
            or contact.rails is not rails or not veh.wheelsets.size or not veh.speed > 0.0:
        return None
    if contact.stage_buffers(veh.wheelsets.size) is None:
        return None
    return FusedStage(veh, contact, rails)
