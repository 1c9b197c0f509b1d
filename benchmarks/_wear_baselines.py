"""Kernels that only benchmarks/bench_wear.py launches (not railti kernels). No
``from __future__ import annotations``: Taichi reads the annotations.

* :data:`split_serial` / :data:`split_parallel`: the totals-only FASTSIM compiled once per
  pressure shape, as the wear kernels compile their march
  (:func:`railti.kernels.fastsim_strips.march` with a law): the baseline that leaves the wear
  law's own cost. The project's solve does not split (its march is compiled into the run's
  fused kernels, whose compile time the split would double).
* :func:`fields_with_law`: the fields-producing FASTSIM (the grid kernel's seven channels) with
  a wear law in the same march (the march supports both): what the wear of ``railti contact``
  and ``railti wheelset`` would cost in their fields solve, which today is followed by the
  law's NumPy form instead (not wired: the FASTSIM theory builds those solves).
"""

from railti.kernels import runtime
from railti.kernels.fastsim_strips import COLUMN, _march, march
from railti.kernels.wear_laws import LAW

ti = runtime()


@ti.kernel
def split_serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    ti.loop_config(serialize=True)
    for p in range(buf.shape[0]):
        if buf[p, COLUMN.bound] > 0.5:
            _march(p, buf, False, buf, 0, buf, buf, 0, 1.0)
        else:
            _march(p, buf, False, buf, 0, buf, buf, 0, 0.0)


@ti.kernel
def split_parallel(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    for p in range(buf.shape[0]):
        if buf[p, COLUMN.bound] > 0.5:
            _march(p, buf, False, buf, 0, buf, buf, 0, 1.0)
        else:
            _march(p, buf, False, buf, 0, buf, buf, 0, 0.0)


def _fields_kernel(law: int):
    @ti.kernel
    def serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2), grid: ti.types.ndarray(dtype=ti.f64, ndim=4),
               coef: ti.types.ndarray(dtype=ti.f64, ndim=1), depth: ti.types.ndarray(dtype=ti.f64, ndim=1),
               worn: ti.types.ndarray(dtype=ti.f64, ndim=1)):
        ti.loop_config(serialize=True)
        for p in range(buf.shape[0]):
            worn[p] = march(p, buf, True, grid, law, coef, depth)

    return serial


FIELDS_WITH_LAW = {code: _fields_kernel(code) for code in range(1, len(LAW))}
