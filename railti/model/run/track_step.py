"""The track part of a run's time step as one compiled launch for all track windows.

Per step, :class:`~railti.model.run.simulation.Simulation` loads each window with its
wheels' contact forces (``rail_point_loads``), advances it by one Newmark step
(:meth:`~railti.model.track.dynamics.TrackModel.step`), checks the wheel–rail interface's gain
bound (:meth:`~railti.model.run.coupling.Interface.after_track_step`) and, after the window's
advance to its bogie, samples the rails at the wheels for the next step
(:meth:`~railti.model.run.simulation.RailState.sample`): ≈ 70 NumPy, SciPy and LAPACK calls
for two windows. :class:`FusedTrack` does the loads, the Newmark steps of all windows, the
sampling and the gain bound in one launch of :mod:`railti.kernels.track_step` on fixed
buffers (the windows' states become rows of one array; their own methods keep working on
them), the same formulas to rounding. The sample is taken before the window's advance and
the interface's check of the step, and used only where neither changed the state: a step
whose window moves by a bay (once in ≈ 200 steps at 30 m/s) or that the implicit coupling
corrects is sampled by the reference path after them. The interface takes the bound and
computes nothing more unless it exceeds its threshold.

Where it does not apply (:func:`unsupported`: windows that do not share one banded
factorisation, the SuperLU solver of the benchmark) or a step's inputs are not finite or
leave a window, the reference path runs instead (its errors are those of the run).
"""

from __future__ import annotations

import numpy as np

from railti.kernels.track_step import CONTACT, NOT_FINITE, PARAMS, TrackStep


def unsupported(sim) -> str | None:
    """Why the fused path cannot take ``sim``'s track windows (None: it can)."""
    tracks = sim.tracks
    if not tracks:
        return "no flexible track"
    first = tracks[0]
    if any(m.solver != "banded" for m in tracks):
        return "a window solves with SuperLU"
    if any(m._key != first._key for m in tracks):
        return "the windows differ in mesh or parameters"
    return None


class FusedTrack:
    """The fused track step of one :class:`~railti.model.run.simulation.Simulation` (module
    docstring). :meth:`step` before the interface's check, :meth:`publish` after the
    windows' advance when neither moved nor corrected them."""

    def __init__(self, sim):
        self.sim = sim
        self._tracks = None       # the list of windows the buffers are bound to ...
        self._dt = None           # ... and the time step [s] of their factorisation
        self._kernel = None
        self._interface = None    # the Interface whose gain-bound factors the buffers hold
        self.steps = 0            # steps taken by the launch
        self.published = 0        # ... whose sample was the rails' state
        self.bound = None         # the last step's largest interface gain bound (None: not computed)

    def _bind(self) -> None:
        """Buffers and the launch for the simulation's present windows (new after each
        ``initial_state``) and time step: their states become the rows of one array."""
        sim = self.sim
        tracks, dt = sim.tracks, sim.dt
        for m in tracks:
            if m._dt != dt:
                m._factorise(dt)
        first = tracks[0]
        mesh, lu = first.mesh, first._lu
        state = np.zeros((len(tracks), first.state.size))
        for w, m in enumerate(tracks):
            state[w] = m._x
            m._x = state[w]
        a0, a1, a2 = first._c
        params = {"a0": a0, "a1": a1, "a2": a2, "half_dt": 0.5 * dt, "element_length": mesh.element_length,
                  "length": mesh.length, "head_height": sim.scenario.track.params.rail.head_height,
                  "rail_origin": sim.wheel_track.rail_origin}
        dofs, coeffs = mesh._row_tables((0, 1, 2, 3))
        nodes = sim.table.argument
        self._kernel = TrackStep(state, first.matrices.M, first.matrices.C, lu.perm, lu.factor, lu.inverse, dofs,
                                 coeffs, np.asarray(sim.groups), params, nodes[1:-1], np.zeros((nodes.size - 1, 2)))
        self._interface = None
        self._tracks, self._dt = tracks, dt

    def step(self, kin, forces) -> bool:
        """The windows' Newmark steps under ``forces`` (the end-of-step contact at ``kin``) and
        the rails sampled at the wheels into the kernel's buffer; False where the step's inputs
        are not finite or a wheel is outside its window (nothing changed: take the reference
        path)."""
        sim = self.sim
        if sim.tracks is not self._tracks or sim.dt != self._dt:
            self._bind()
        g = self._kernel
        for w, m in enumerate(self._tracks):
            g.origin[w] = m.origin
        np.add(kin.station, kin.position[:, 0], out=g.lam)
        wheels = g.wheels
        wheels[..., 0:3] = forces.force
        wheels[..., 3] = forces.point[..., 1]
        disp = sim.rails.disp
        wheels[..., 4] = 0.0 if disp is None else disp[..., 1]
        interface, detail = sim.interface, sim.contact.last
        bounded = interface is not None and detail is not None and detail.argument is not None
        if bounded:
            if interface is not self._interface:      # a new run: its factors of the bound
                g.params[PARAMS.g_zz], g.params[PARAMS.g_yy] = interface._largest_compliance(g.lam)
                g.allowed[...] = interface._allowed
                self._interface = interface
            c = g.contact
            c[..., CONTACT.in_contact] = detail.in_contact
            c[..., CONTACT.normal] = detail.normal
            c[..., CONTACT.approach] = detail.approach
            c[..., CONTACT.argument] = detail.argument
        if not g():
            self.bound = None
            return False
        self.bound = float(g.bound[0]) if bounded and g.bound[0] < NOT_FINITE else None
        dt = sim.dt
        for m in self._tracks:
            m.time += dt
        self.steps += 1
        return True

    def publish(self, t: float) -> None:
        """The sample of the last :meth:`step` as the rails' state at time t (new arrays, as
        :meth:`~railti.model.run.simulation.RailState.sample` gives them)."""
        out = self._kernel.sample.copy()
        rails = self.sim.rails
        rails.t0, rails.disp, rails.vel, rails.acc = t, out[0], out[1], out[2]
        self.published += 1
