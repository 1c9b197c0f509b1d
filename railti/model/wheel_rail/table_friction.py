"""The friction law of the run's table patches (Hertz + FASTSIM, :mod:`railti.model.wheel_rail.tabulated`):
CONTACT's slip-velocity laws as its FASTSIM takes them, with a memory from time step to time
step, and the modified FASTSIM's slope reduction.

Per patch in contact (:mod:`railti.model.contact.tangential.fastsim_friction`): μ(s_R) of the
law at the patch's rigid slip velocity s_R = V √(ξ² + η²) [m/s], the flexibilities blended
with μ_s. CONTACT's FASTSIM has no memory (it solves one steady problem); a run is a sequence
of them, and with a memory distance d_c > 0 [m] (CONTACT's MEMDST, MEM_S0) the patch's μ
relaxes as CONTACT relaxes an element's in a transient TANG step (m_stang.f90), here one μ
per patch slot over the time step dt: μ = θ μ_before + (1 − θ) μ(s_R), θ = d_c / (d_c + dt
max(s_R, s_0)), μ_before the slot's μ at the end of the previous step (a convex combination:
μ stays within μ_k … μ_s). The run's first evaluations take the steady μ(s_R) (the start is
steady rolling: the fixed point of the relaxation); a slot out of contact at the end of a
step enters again with μ_s (fresh material). Every evaluation of a step (the Runge–Kutta
stages, the end of the step, a corrected one) relaxes from the same μ_before; :meth:`commit`
after the step's last evaluation makes its μ the next step's.

``slope_reduction`` (k0, α∞, β): the modified FASTSIM (:mod:`railti.model.contact.tangential.fastsim_slope`)
at the march's μ, with Coulomb μ as with a law. μ across the rail profile
(:class:`~railti.model.contact.friction.FrictionAcrossProfile`, ``mu_profile``): Coulomb μ per
strip at its rail coordinate (:mod:`railti.kernels.table_fastsim`'s profile).

The recorders that solve the run's patches again (the wear maps, the patch fields) take the
same friction through :func:`recorder_rows` and :func:`recorder_grids`.

The kernel (:mod:`railti.kernels.table_fastsim`, its ``law`` row and ``memory`` buffer) and
:meth:`TableFriction.solve`, the NumPy formulation with FASTSIM's batch (the fallback where an
ellipse leaves Kalker's table, and the reference path), share the state held here.
"""

from __future__ import annotations

import numpy as np

from railti.errors import InputError
from railti.kernels.contact_table import PATCH_ROW
from railti.kernels.table_fastsim import LAW, LAW_KINDS
from railti.model.contact.friction import Friction, FrictionAcrossProfile, FrictionLaw, SlipVelocityLaw
from railti.model.contact.problem import Ellipse
from railti.model.contact.tangential import fastsim, fastsim_friction, fastsim_slope


def law_of(friction: Friction) -> SlipVelocityLaw | None:
    """The slip-velocity law of ``friction``, None for Coulomb μ or μ across the rail profile
    (:class:`~railti.model.contact.friction.FrictionAcrossProfile`); InputError for what the
    table patches' FASTSIM does not take (a patch's own profile, the temperature law, μ_s ≠ μ_k)."""
    if isinstance(friction, FrictionAcrossProfile):
        return None
    if not isinstance(friction, FrictionLaw):
        friction.coulomb  # noqa: B018 -- one coefficient (InputError when μ_s != μ_k)
        return None
    law = friction.law
    if not isinstance(law, SlipVelocityLaw):
        # the profile and the temperature law: refused, with CONTACT's reason for the latter
        fastsim_friction.check(friction, "the run's FASTSIM", profile=False)
        raise InputError("the run's FASTSIM: this friction law is not supported")
    return law


class TableFriction:
    """The state of the table patches' friction law (module docstring). ``friction`` a
    :class:`~railti.model.contact.friction.Friction` (Coulomb μ: only with a slope reduction),
    a FrictionLaw with a slip-velocity law or a
    :class:`~railti.model.contact.friction.FrictionAcrossProfile` (μ per strip); time_step dt [s] (> 0 with a memory); grid (nx,
    ny) and scale (sx, sy) of the FASTSIM grid over ±scale·(a, b); G [Pa]; slope_reduction
    (k0, α∞, β) or None; slots_per_wheel P (the table's patch slots). ``law`` (len(LAW) + 2K,)
    the kernel's row; ``memory`` (2, nw · 2 · P) and ``strip_mu`` (nw · 2 · P, ny) after
    :meth:`ensure`."""

    def __init__(self, friction: Friction, *, time_step: float | None, grid: tuple[int, int],
                 scale: tuple[float, float], G: float, slope_reduction=None, slots_per_wheel: int = 2):
        self.friction = friction
        self.slots_per_wheel = int(slots_per_wheel)
        self.slip_law = law_of(friction)
        self.static = friction.static
        self.slope_reduction = None if slope_reduction is None else fastsim_slope.check(slope_reduction)
        law = self.slip_law
        self.remembers = law is not None and law.memory_distance > 0.0
        if self.remembers and not (time_step is not None and time_step > 0.0):
            raise InputError(f"friction memory_distance = {law.memory_distance:g} m needs the run's time step")
        self.dt = float(time_step) if time_step is not None else 0.0
        row = np.zeros(len(LAW))
        row[LAW.static], row[LAW.dt], row[LAW.G] = self.static, self.dt, G
        row[LAW.h1] = row[LAW.h2] = 1.0       # a missing term: f = 0
        if law is not None:
            row[LAW.kind], row[LAW.kinetic] = LAW_KINDS[law.kind], law.kinetic
            for k, (f, h) in enumerate(law.terms):
                row[LAW.f1 + 2 * k], row[LAW.h1 + 2 * k] = f, h
            row[LAW.memory], row[LAW.velocity] = law.memory_distance, law.memory_velocity
        if self.slope_reduction is not None:
            row[LAW.k0], row[LAW.alpha], row[LAW.beta] = self.slope_reduction
            row[LAW.n_in], row[LAW.length], row[LAW.width] = _grid_contact_elements(grid, scale)
        self.profile = friction if isinstance(friction, FrictionAcrossProfile) else None
        if self.profile is not None:
            row[LAW.n_profile] = len(self.profile.y)
            row = np.concatenate([row, np.ravel(np.column_stack([self.profile.y, self.profile.values]))])
        self.law = row
        self.grid, self.scale = tuple(grid), tuple(scale)
        self.memory = np.zeros((2, 0))
        self.strip_mu = np.zeros((0, self.grid[1]))

    def ensure(self, slots: int) -> np.ndarray:
        """``memory`` for ``slots`` patch slots (nw · 2 · P; a new one, without memory, when
        their number changes)."""
        if self.memory.shape[1] != slots:
            self.memory = np.full((2, slots), -1.0)
            self.strip_mu = np.zeros((slots, self.grid[1]))
        return self.memory

    def forget(self) -> None:
        """No memory: the next evaluations take the steady μ(s_R) (a run's start)."""
        self.memory[...] = -1.0

    def commit(self) -> None:
        """The last evaluation's μ becomes the memory of the next step's (module docstring)."""
        if self.remembers:
            self.memory[0] = self.memory[1]

    def patch_mu(self, rows: np.ndarray, creepage: np.ndarray, speed: float) -> np.ndarray | float:
        """μ (k,) of the patches in contact at the flat slot indices ``rows`` (k,) with
        creepages (k, 3) at V [m/s] (Coulomb: μ); writes ``memory[1]`` (μ_s where not in
        contact)."""
        law = self.slip_law
        self.memory[1] = self.static
        if law is None:
            return self.static
        s = fastsim_friction.rigid_slip_velocity(creepage, speed)
        mu = law.mu(s)
        if self.remembers:
            before = self.memory[0, rows]
            mu = np.where(before >= 0.0, law.relax(before, s, self.dt), mu)
        self.memory[1, rows] = mu
        return mu

    def strips(self, y_rail: float, side: float, cos_gamma: float, b: float, ny: int | None = None,
               scale=None) -> np.ndarray:
        """μ (ny,) of the strips of a patch at rail coordinate ``y_rail`` [m] with semi-axis b
        [m] on wheel ``side`` (+1 left, −1 right: its tangent axis towards the field side or
        the track centre), strip j at y_r = y_rail + side · y_j cos γ; ny strips over
        ±scale·b (default: the run's grid)."""
        ny = self.grid[1] if ny is None else ny
        _x, y = fastsim.element_centres(1.0, b, 1, ny, self.scale if scale is None else scale)
        return np.interp(y_rail + side * cos_gamma * y, self.profile.y, self.profile.values)

    def grids(self, pick: dict, slots: np.ndarray, speed: float, material, *, grid: tuple[int, int],
              scale: tuple[float, float], **options):
        """FASTSIM with its grids of the picked patches (``pick``: columns of
        TabulatedContact's patch_geometry (k,), ``slots`` (k,) their slot indices) on a
        recorder's nx × ny ``grid`` over ±scale·(a, b), μ per strip of the profile: (totals (k,
        len(TOTALS)), grids :class:`~railti.kernels.fastsim_strips.FastsimGrids` (k, nx, ny))
        as FASTSIM's kernel function gives them."""
        from railti.kernels.fastsim_strips import TOTALS, FastsimGrids

        nx, ny = grid
        fields = {name: np.zeros((len(slots), nx, ny)) for name in FastsimGrids._fields}
        totals = np.zeros((len(slots), len(TOTALS)))
        for k, slot in enumerate(np.asarray(slots)):
            side = 1.0 - 2.0 * ((int(slot) // self.slots_per_wheel) % 2)
            a, b, N = (float(pick[name][k]) for name in ("a", "b", "normal"))
            mu = self.strips(float(pick["y_rail"][k]), side, float(np.cos(pick["contact_angle"][k])), b, ny, scale)
            f = fastsim.solve(Ellipse(a, b, N), pick["creepage"][k], mu, speed, material.G, material.nu, nx=nx,
                              ny=ny, scale=scale, slope_reduction=self.slope_reduction, store_tractions=True,
                              **options)
            for name, value in (("px", f.px), ("py", f.py), ("state", f.state), ("sx", f.sx), ("sy", f.sy),
                                ("power", f.power_density), ("pressure", f.pressure)):
                fields[name][k] = value
            totals[k, [TOTALS.fx, TOTALS.fy, TOTALS.mz, TOTALS.power, TOTALS.n_contact, TOTALS.n_adhesion]] = (
                f.fx, f.fy, f.mz, f.frictional_power, f.n_contact, f.n_adhesion)
        fields["state"] = fields["state"].astype(np.int32)
        return totals, FastsimGrids(**fields)

    def solve(self, rows, patches: np.ndarray, speed: float, material, options: dict) -> np.ndarray:
        """FASTSIM (:mod:`railti.model.contact.tangential.fastsim`, its ``options`` the
        theory's: bound, flexibility, spin_offset, pressure_scale) on the patches in contact at
        slots ``rows`` (k,) (of 2 · P per wheelset), their table rows ``patches`` (k,
        len(PATCH_ROW)) at V [m/s], with this friction: (k, 6) as FASTSIM's batch."""
        R = PATCH_ROW
        a, b, N = patches[:, R.a], patches[:, R.b], patches[:, R.normal]
        creepage = patches[:, R.xi:R.phi + 1]
        nx, ny = self.grid
        if self.profile is None:
            mu = self.patch_mu(rows, creepage, speed)
            return fastsim.solve_batch(a, b, N, creepage, mu, speed, material.G, material.nu, nx=nx, ny=ny,
                                       scale=self.scale, mu_blend=self.static,
                                       slope_reduction=self.slope_reduction, **options)
        self.memory[1] = self.static
        out = np.empty((len(rows), 6))
        for k, (slot, row) in enumerate(zip(rows, patches)):
            side = 1.0 - 2.0 * ((slot // self.slots_per_wheel) % 2)
            mu = self.strips(row[R.y_rail], side, np.cos(row[R.contact_angle]), row[R.b])
            f = fastsim.solve(Ellipse(row[R.a], row[R.b], row[R.normal]), row[R.xi:R.phi + 1], mu, speed,
                              material.G, material.nu, nx=nx, ny=ny, scale=self.scale,
                              slope_reduction=self.slope_reduction, store_tractions=True, **options)
            self.memory[1, slot] = float(mu.mean())
            out[k] = (f.fx, f.fy, f.mz, f.frictional_power, f.n_contact, f.n_adhesion)
        return out


    def rows(self, a, b, normal_force, creepage, mu, speed: float, material, *, grid: tuple[int, int],
             scale: tuple[float, float], **options) -> np.ndarray:
        """FASTSIM's parameter rows (:func:`railti.model.contact.tangential.fastsim.patch_rows`,
        its ``options``) of patches solved again on a recorder's nx × ny ``grid`` over ±scale·(a,
        b) with the μ (k,) each had in the run's evaluation (``mu``: TabulatedContact's
        ``patch_geometry()["mu"]``, or a number): the flexibilities blended with μ_s and
        slope-reduced as the run's."""
        slope = None
        if self.slope_reduction is not None:
            a_e, b_e = np.array([fastsim_slope.grid_ellipse(float(ak), float(bk), grid[0], grid[1], scale)
                                 for ak, bk in zip(np.atleast_1d(a), np.atleast_1d(b))]).reshape(-1, 2).T
            slope = fastsim_slope.factor(self.slope_reduction, a_e, b_e, creepage, mu, normal_force, material.G,
                                         material.nu)
        return fastsim.patch_rows(a, b, normal_force, creepage, mu, speed, material.G, material.nu, scale=scale,
                                  mu_blend=self.static, slope=slope, **options)


def _grid_contact_elements(grid: tuple[int, int], scale: tuple[float, float]) -> tuple[int, int, int]:
    """(count, extent along x, extent along y) [elements] of the contact elements of the nx ×
    ny grid over ±scale·(a, b) (those whose centre lies inside the ellipse: the same for every
    a, b), as :func:`railti.model.contact.tangential.fastsim_slope.grid_ellipse` counts them."""
    nx, ny = grid
    x, y = fastsim.element_centres(1.0, 1.0, nx, ny, scale)
    inside = x[:, None] ** 2 + y[None, :] ** 2 < 1.0
    ix, iy = np.nonzero(inside)
    if not ix.size:
        raise InputError(f"FASTSIM grid {nx} x {ny} over ±{scale} of the ellipse: no element inside it")
    return int(inside.sum()), int(ix.max() - ix.min() + 1), int(iy.max() - iy.min() + 1)


def recorder_rows(table, a, b, normal_force, creepage, mu, speed: float, *, grid: tuple[int, int],
                  scale: tuple[float, float] = (1.0, 1.0), **options) -> np.ndarray:
    """FASTSIM's parameter rows for the run's patches solved again by a recorder on its
    ``grid`` (:func:`railti.model.contact.tangential.fastsim.patch_rows` and its ``options``)
    with the friction of ``table`` (a TabulatedContact): ``mu`` (k,) the patches' μ of the
    evaluation (its patch_geometry's "mu") with a friction law, else ignored (its Coulomb
    ``mu``)."""
    state, m = table.friction, table.material
    if state is None:
        return fastsim.patch_rows(a, b, normal_force, creepage, table.mu, speed, m.G, m.nu, scale=scale, **options)
    return state.rows(a, b, normal_force, creepage, table.mu if mu is None else mu, speed, m, grid=grid,
                      scale=scale, **options)


def recorder_grids(table, pick: dict, slots: np.ndarray, speed: float, *, grid: tuple[int, int],
                   scale: tuple[float, float] = (1.0, 1.0), **options):
    """FASTSIM with its grids ((totals (k, len(TOTALS)), FastsimGrids (k, nx, ny)), as
    :func:`railti.kernels.fastsim_strips.fastsim` with ``store_tractions``) of the patches
    ``pick`` (``table``'s patch_geometry columns at the slot indices ``slots`` (k,)) on a
    recorder's ``grid``, with the friction of ``table`` (:func:`recorder_rows`; μ across the
    rail profile: per strip, one patch at a time)."""
    state = table.friction
    if state is not None and state.profile is not None:
        return state.grids(pick, slots, speed, table.material, grid=grid, scale=scale, **options)
    from railti.kernels.fastsim_strips import fastsim as kernel

    rows = recorder_rows(table, pick["a"], pick["b"], pick["normal"], pick["creepage"], pick.get("mu"), speed,
                         grid=grid, scale=scale, **options)
    return kernel(rows, *grid, store_tractions=True)
