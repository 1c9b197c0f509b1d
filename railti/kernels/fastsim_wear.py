"""FASTSIM with the wear law in its march: the totals of :func:`railti.kernels.fastsim_strips.fastsim`
and, per element, the depth rate [m/s] of a wear law (:mod:`railti.kernels.wear_laws`),
computed where the march computes the element's slip, in one launch for a batch.

Nothing else per element is stored: the run's wear needs the depth rate only, and seven
stores per element (the grid kernels) cost 2.5 times the march itself. The march is that of
the totals-only kernels (:func:`railti.kernels.fastsim_strips.march`, compiled once per
pressure shape when it has a law), so the totals are theirs (to rounding: a different
compiled kernel). Its cost over the totals-only march, on the run-sized batch of
benchmarks/bench_wear.py: per slipping element the law's arithmetic (a square root for
Archard's |s|, the regimes for USFD), one store through a running flat index and one sum
(none for energy, whose volume is the patch power's); Archard +11 %, USFD +3 %, energy ±0 of
the launch (README, the wear speed section).
"""

import numpy as np  # no "from __future__ import annotations": Taichi reads the annotations

from railti.kernels import BoundLaunch, runtime
from railti.kernels.fastsim_strips import (C_NX, C_NY, C_TOTALS, N_PARAMS, SERIAL_ELEMENTS, checked_batch, march,
                                          packed_buffer)
from railti.kernels.wear_laws import LAW

ti = runtime()


def _kernels(law: int):
    """The serial and the parallel kernel of one law (``law`` a compile-time constant of
    their bodies, so that :class:`~railti.kernels.BoundLaunch` binds them: it takes no
    templates)."""

    @ti.kernel
    def serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2), coef: ti.types.ndarray(dtype=ti.f64, ndim=1),
               depth: ti.types.ndarray(dtype=ti.f64, ndim=1), worn: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        ti.loop_config(serialize=True)
        for p in range(buf.shape[0]):
            worn[p] = march(p, buf, False, buf, law, coef, depth)

    @ti.kernel
    def parallel(buf: ti.types.ndarray(dtype=ti.f64, ndim=2), coef: ti.types.ndarray(dtype=ti.f64, ndim=1),
                 depth: ti.types.ndarray(dtype=ti.f64, ndim=1), worn: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        for p in range(buf.shape[0]):
            worn[p] = march(p, buf, False, buf, law, coef, depth)

    return serial, parallel


_KERNELS = {code: _kernels(code) for code in range(1, len(LAW))}


class _Launch:
    """The fixed arrays of one (law, coefficient count, batch size, grid) and the launcher
    bound to them (:class:`railti.kernels.BoundLaunch`: a launch costs as much as the march
    of a run-sized batch otherwise)."""

    def __init__(self, law: int, n_coef: int, buf: np.ndarray, nx: int, ny: int, serial: bool):
        n = buf.shape[0]
        self.buf, self.coef = buf, np.zeros(n_coef)
        self.depth, self.worn = np.zeros((n, nx, ny)), np.zeros(n)
        one, pool = _KERNELS[law]
        # the kernels index the depth rates flat (one running index per strip: fewer
        # instructions per store than three indices)
        self.launch = BoundLaunch(one if serial else pool, buf, self.coef, self.depth.reshape(-1), self.worn)


_LAUNCH: dict = {}   # (law, len(coef), n, nx, ny, serial) -> its _Launch, the newest LAUNCHES kept
#: batch shapes whose arrays are kept (a run's wear recorder calls with as many batch sizes as
#: its samples have patches in contact: each kept one holds n·nx·ny doubles)
LAUNCHES = 8


def fastsim_wear(params: np.ndarray, nx: int, ny: int, law: int, coef: np.ndarray, serial: bool | None = None):
    """FASTSIM of a batch with the wear law ``law`` (a code of :data:`LAW`, not 0) of
    coefficients ``coef`` (1-D float64, its layout in :mod:`railti.kernels.wear_laws`).

    params: (n, N_PARAMS), the columns of :data:`railti.kernels.fastsim_strips.PARAMS`.
    Returns ``(totals, depth_rate, worn)``: totals (n, N_TOTALS) as
    :func:`~railti.kernels.fastsim_strips.fastsim` returns them, depth_rate (n, nx, ny) [m/s]
    per element ([i, j] = [x, y]; zero unless the element slips) and worn (n,): per patch
    the volume rate Σ rate·dA [m³/s]. depth_rate and worn are buffers of this batch shape
    and law, overwritten by its next call (copy to keep). ``serial``: one thread (True), the
    thread pool (False), or by the batch's size (None, as :func:`~railti.kernels.fastsim_strips.fastsim`)."""
    params, nx, ny = checked_batch(params, nx, ny)
    if not 0 < law < len(LAW):
        raise ValueError(f"wear law code must be one of 1 … {len(LAW) - 1} ({LAW[1:]}), got {law!r}")
    n = params.shape[0]
    buf = packed_buffer(n)
    if serial is None:
        serial = n * nx * ny < SERIAL_ELEMENTS
    key = (law, len(coef), n, nx, ny, bool(serial))
    run = _LAUNCH.get(key)
    if run is None or run.buf is not buf:
        if len(_LAUNCH) >= LAUNCHES:
            del _LAUNCH[next(iter(_LAUNCH))]
        run = _LAUNCH[key] = _Launch(law, len(coef), buf, nx, ny, bool(serial))
    buf[:, :N_PARAMS] = params
    buf[:, C_NX] = nx
    buf[:, C_NY] = ny
    run.coef[:] = coef
    run.depth.fill(0.0)
    if n:
        run.launch()
    return buf[:, C_TOTALS:].copy(), run.depth, run.worn
