"""Wear over a run (``railti run`` with ``[wear]``): an observer that accumulates the rails'
and the wheels' wear maps (paper §7; :mod:`railti.model.wear.maps`).

Every ``every`` steps (the scenario's ``[wear] every``) it takes the contact patches of the
step's end (:meth:`TabulatedContact.patch_geometry
<railti.model.wheel_rail.tabulated.TabulatedContact.patch_geometry>`: the Hertz ellipses, the
creepages, where on the profiles and along the track they lie), solves FASTSIM on them again
with the wear law evaluated in its march (:mod:`railti.kernels.fastsim_wear`: the same theory,
grid and flexibilities as the run's, which keeps only the totals on its hot path; the kernel
stores each element's depth rate and sums each patch's volume rate) and deposits the worn
volume of the next ``every`` steps — the rate held over them, the patch swept over the
distance V·dt·every it rolls — on

* the rail maps, one per rail (``rail_left``, ``rail_right``): x along the track over the run
  section (the contacts' track distances at the first sample, less half a metre, to the end
  of the run and half a metre beyond) × y across the rail profile;
* the wheel maps, one per wheel (``wheel_<name>``): α around × y across the wheel profile.

With ``exact_wheelsets`` (:class:`~railti.model.wheel_rail.exact_wheelsets.ExactContact`) the
table's patches of those wheelsets are left out and their exact patches taken instead: the
law on TANG's elements of the step (:func:`railti.model.wear.fields.from_result`: its slip
velocity and traction, of the last substep), each patch on its own NORM/TANG grid at its
reference point (track distance, rail and wheel profile coordinates, the wheel's material
angle there).

The table's patches of :data:`BATCH` samples are held and then solved and deposited together
(one FASTSIM launch, one deposit launch; the rest at the end of the run): the maps are
complete after :meth:`WearRecorder.close` (or :meth:`WearRecorder.summary`). The recorder
counts the wall time and this thread's CPU time it takes (``seconds``, ``cpu_seconds``: its
kernels are serial, on this thread), the measure of its cost on a loaded machine
(benchmarks/bench_wear.py).

The deposit is conservative (what lands on a map is what the patch wore); the volume worn and
the volume the maps received are counted per body. Sampling every N steps is a sample-and-hold
of the wear rate: exact for a steady patch, and a smoothing over V·dt·N of the track for a
varying one (choose N so that V·dt·N stays below the features of interest: the default 10
steps of 1e-4 s at 30 m/s smooth over 3 cm, the rail maps' default cells are 1 cm along and
the wheel maps' 360 cells 8 mm around a 0.46 m wheel). With ``path`` (the run's HDF5 file,
written by its own recorder, which closes first) the maps go to ``/wear/...``
(:func:`railti.io.hdf5_wear.write_wear_maps`) when the run closes.

The patches' frictional power is in the run's time series (``contact/frictional_power``,
:mod:`railti.io.run_series`) with or without ``[wear]``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from railti.errors import InputError, SolverError

MARGIN = 0.5    # m of rail map before the first contact and beyond the last
#: samples of the table's patches held, then solved (FASTSIM) and deposited in one launch each:
#: a launch and its Python set-up cost as much as the march of one sample's patches (40 rather
#: than 10: the recorder's CPU time sampling every step 0.28 s instead of 0.35 s per 1000 steps
#: of the default run, benchmarks/bench_wear.py; the held rates are 40 × 16 patches × nx·ny
#: doubles, 2 MB for 20 × 20)
BATCH = 40


class WearRecorder:
    """The observer of module docstring. ``settings``: the scenario's
    :class:`railti.io.wear_table.RunWear`; ``path``: the HDF5 file to add ``/wear`` to at
    the end (None: keep the maps in memory only)."""

    def __init__(self, settings, path=None):
        self.settings, self.path = settings, path
        self.law = settings.law
        self.rails: list = []
        self.wheels: list = []
        self.worn = {"rail": np.zeros(2), "wheel": None}     # m³ worn, per body
        self.samples = 0
        self.seconds = 0.0       # wall time [s] in add and close
        self.cpu_seconds = 0.0   # this thread's CPU time [s] in add and close
        self._on = None          # the patch slots of the cached deposit rows (bytes of their indices)
        self._pending: list = []  # samples of the table's patches not yet solved: (geometry, in contact, t)

    # -- the observer ------------------------------------------------------------------
    def open(self, sim) -> None:
        from railti.model.contact.tangential import theory
        from railti.model.wear.maps import WheelWearMap
        from railti.model.wheel_rail.exact_wheelsets import ExactContact
        from railti.model.wheel_rail.tabulated import TabulatedContact

        self.exact = sim.contact if isinstance(sim.contact, ExactContact) else None
        self.table = sim.contact.tabulated if self.exact is not None else sim.contact
        if not isinstance(self.table, TabulatedContact) or self.table.tangential != "fastsim":
            raise InputError("[wear] needs the run's tabulated Hertz + FASTSIM contact "
                             "([contact] tangential = \"fastsim\")")
        self.sim = sim
        c, s = sim.scenario.contact, self.settings
        self.grid = tuple(c.fastsim_grid)
        method = theory("fastsim", grid=self.grid)
        self.bound, self.flexibility = method.options["traction_bound"], method.options["flexibility"]
        self.spin_offset, self.pressure_scale = method.options["spin_offset"], method.options["pressure_scale"]
        self.mu, self.G, self.nu = self.table.mu, sim.material.G, sim.material.nu
        # the table's patches of the exact wheelsets are not theirs: masked out of its samples
        self.tabulated = None if self.exact is None else np.ones(len(sim.wheel_names) // 2, dtype=bool)
        if self.exact is not None:
            self.tabulated[list(self.exact.settings.wheelsets)] = False
        self.interval = sim.dt * s.every
        track = sim.wheel_track
        wheel = track.wheel
        self.names = list(sim.wheel_names)
        self.form = self.law.march_form()      # the law in FASTSIM's march (kernels/wear_laws.py)
        if self.form is None:
            raise InputError(f"[wear] law {self.law.name!r} has no form in FASTSIM's march")
        first = WheelWearMap(wheel, track.nominal_radius, s.wheel_cells, *wheel.y_range, s.wheel_dy)
        self.wheels = [first] + [first.blank_copy() for _ in self.names[1:]]
        self.worn["wheel"] = np.zeros(len(self.names))
        self.rails = []

    def _rail_maps(self, x: np.ndarray) -> None:
        from railti.model.wear.maps import RailWearMap

        rail, s = self.sim.wheel_track.rail, self.settings
        from railti.model.wear.maps import WearMapSet

        x0 = float(np.min(x)) - MARGIN
        x1 = float(np.max(x)) + self.sim.scenario.run.distance + MARGIN
        left = RailWearMap(rail, x0, x1, s.rail_dx, *rail.y_range, s.rail_dy)
        self.rails = [left, left.blank_copy()]
        self.maps = WearMapSet(self.rails + self.wheels)     # map 0, 1 the rails, 2 + w wheel w

    def add(self, record) -> None:
        if record.step % self.settings.every:
            return
        t0, c0 = time.perf_counter(), time.thread_time()
        g = self.table.patch_geometry()
        if g is None:
            return
        if not self.rails:
            self._rail_maps(g["x"])
        contact = g["in_contact"]
        if self.tabulated is not None:
            contact = contact & self.tabulated[:, None, None]
        self._pending.append((g, contact.reshape(-1), record.time))
        if len(self._pending) >= BATCH:
            self._flush()
        if self.exact is not None:
            self._deposit_exact()
        self.samples += 1
        self.seconds += time.perf_counter() - t0
        self.cpu_seconds += time.thread_time() - c0

    def close(self, completed: bool) -> None:
        t0, c0 = time.perf_counter(), time.thread_time()
        self._flush()
        self.seconds += time.perf_counter() - t0
        self.cpu_seconds += time.thread_time() - c0
        if self.path is None or not self.rails:
            return
        import h5py

        from railti.io.hdf5_wear import write_wear_maps

        maps = {"rail_left": self.rails[0], "rail_right": self.rails[1]}
        maps.update({f"wheel_{name}": m for name, m in zip(self.names, self.wheels)})
        with h5py.File(self.path, "a") as f:
            write_wear_maps(f, self.law.name, maps)
            f["wear"].attrs["every_steps"] = self.settings.every
            f["wear"].attrs["completed"] = bool(completed)

    # -- the wear of one sample --------------------------------------------------------
    def _flush(self) -> None:
        """Solve and deposit the table's patches of the samples held (:data:`BATCH` at most):
        one FASTSIM launch and one deposit launch for all of them."""
        if not self._pending:
            return
        from railti.kernels.fastsim_wear import fastsim_wear
        from railti.model.wheel_rail.table_friction import recorder_rows

        pending, self._pending = self._pending, []
        slots = pending[0][1].size                      # nw · 2 · P patch slots per sample
        on = np.flatnonzero(np.concatenate([contact for _g, contact, _t in pending]))
        if not on.size:
            return

        def take(name, width=()):
            return np.concatenate([g[name].reshape((-1,) + width) for g, _c, _t in pending])[on]

        V = self.sim.vehicle.speed
        nx, ny = self.grid
        a, b = take("a"), take("b")
        # the run's friction: a friction law's μ of each patch (table_friction.recorder_rows)
        rows = recorder_rows(self.table, a, b, take("normal"), take("creepage", (3,)),
                             take("mu") if "mu" in pending[0][0] else None, V, grid=self.grid,
                             bound=self.bound, flexibility=self.flexibility,
                             spin_offset=self.spin_offset, pressure_scale=self.pressure_scale)
        # one thread: a batch's few hundred µs of march gain nothing from the pool, whose
        # threads on a loaded machine were measured to take 13 ms to all get the CPU
        _totals, rate, worn = fastsim_wear(rows, nx, ny, *self.form, serial=True)
        if not math.isfinite(worn.sum()):
            t = pending[int(on[np.flatnonzero(~np.isfinite(worn))[0]] // slots)][2]
            raise SolverError(f"[wear] {self.law.name}: the wear volume is not finite at t = "
                              f"{t:.6g} s (NaN or inf in FASTSIM's march)")
        n = on.size
        key = on.tobytes()
        if key != self._on:   # rows 0 … n−1 on the rails, n … 2n−1 on the wheels, patch k twice
            P = pending[0][0]["a"].shape[2]
            slot = on % slots
            self._on, self._side, self._wheel = key, (slot // P) % 2, slot // P
            self._rows = self.maps.rows(np.concatenate([self._side, 2 + self._wheel]), np.tile(np.arange(n), 2))
        dx, dy = 2.0 * a / nx, 2.0 * b / ny
        factor = dx * dy * self.interval
        travel = V * self.interval
        gamma = take("contact_angle")
        rails, wheels = slice(0, n), slice(n, 2 * n)
        self._rows.fill(-a, dx, -b, dy, take("x"), 1.0, take("y_rail"), gamma, travel, factor, part=rails)
        self._rows.fill(-a, dx, -b, dy, take("alpha"), 1.0 / take("rolling_radius"), take("y_wheel"), gamma,
                        travel, factor, part=wheels)
        self.maps.deposit(self._rows, rate)
        worn = worn * self.interval
        self.worn["rail"] += np.bincount(self._side, worn, minlength=2)
        self.worn["wheel"] += np.bincount(self._wheel, worn, minlength=self.worn["wheel"].size)

    def _deposit_exact(self) -> None:
        """The wear of the exact wheelsets' patches (NORM + transient TANG, the last TANG step
        of this time step: its slip velocity per element) on the same maps, one launch; the
        patches' grids differ in shape, so their volumes are zero-padded to the largest."""
        from railti.model.wear.fields import from_result
        from railti.model.wheel_rail.exact_wheelsets import loaded_patches

        rates, rows = [], []
        for (i, c), wheel in self.exact.exact.items():
            for st in loaded_patches(wheel.patches)[0]:
                if st.tangential is None:
                    continue
                rates.append(self.law.evaluate(from_result(st.tangential, st.speed)).depth_rate)
                g = st.grid
                alpha = math.fmod(wheel.pitch - 0.5 * math.pi + st.x_ref / st.rolling_radius, 2.0 * math.pi)
                rows.append((2 * i + c, c, g.x0, g.dx, g.y0, g.dy, wheel.station + st.x_ref, alpha,
                             st.rolling_radius, st.y_rail, st.y_wheel, st.contact_angle, g.element_area))
        if not rates:
            return
        nx = max(r.shape[0] for r in rates)
        ny = max(r.shape[1] for r in rates)
        rate = np.zeros((len(rates), nx, ny))
        for k, r in enumerate(rates):
            rate[k, :r.shape[0], :r.shape[1]] = r
        wheel, side, x0, dx, y0, dy, x, alpha, radius, y_rail, y_wheel, gamma, area = np.array(rows).T
        wheel, side = wheel.astype(np.intp), side.astype(np.intp)
        n = len(rates)
        patch = np.tile(np.arange(n), 2)
        two = (lambda v: np.concatenate([v, v]))
        self.maps.add_many(np.concatenate([side, 2 + wheel]), patch, rate, two(x0), two(dx), two(y0), two(dy),
                           np.concatenate([x, alpha]), np.concatenate([np.ones(n), 1.0 / radius]),
                           np.concatenate([y_rail, y_wheel]), two(gamma), self.sim.vehicle.speed * self.interval,
                           factor=two(area * self.interval))
        worn = rate.sum(axis=(1, 2)) * area * self.interval
        self.worn["rail"] += np.bincount(side, worn, minlength=2)
        self.worn["wheel"] += np.bincount(wheel, worn, minlength=self.worn["wheel"].size)

    # -- results -----------------------------------------------------------------------
    def summary(self) -> dict:
        """JSON-ready (SI): the law, samples, per rail and per wheel the volume worn [m³], the
        volume on its map [m³] (less what fell off a rail map's ends) and the deepest cell [m]."""
        self._flush()

        def body(m, worn):
            return {"volume_worn": float(worn), "volume_on_map": m.volume(), "max_depth": float(m.depth.max())}

        return {"law": self.law.name, "samples": self.samples, "every_steps": self.settings.every,
                "seconds": self.seconds,
                "rails": {name: body(m, w) for name, m, w in zip(("left", "right"), self.rails, self.worn["rail"])},
                "wheels": {name: body(m, w) for name, m, w in zip(self.names, self.wheels, self.worn["wheel"])}}
