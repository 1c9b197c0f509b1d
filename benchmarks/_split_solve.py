"""The totals-only FASTSIM kernels compiled once per pressure shape, as the wear kernels compile
their march (:func:`railti.kernels.fastsim_strips.march` with a law): the baseline of
benchmarks/bench_wear.py that leaves the wear law's own cost. Not a railti kernel: the
project's solve does not split (its march is compiled into the run's fused kernels, whose
compile time the split would double). No ``from __future__ import annotations``: Taichi
reads the annotations."""

from railti.kernels import runtime
from railti.kernels.fastsim_strips import COLUMN, _march

ti = runtime()


@ti.kernel
def split_serial(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    ti.loop_config(serialize=True)
    for p in range(buf.shape[0]):
        if buf[p, COLUMN.bound] > 0.5:
            _march(p, buf, False, buf, 0, buf, buf, 1.0)
        else:
            _march(p, buf, False, buf, 0, buf, buf, 0.0)


@ti.kernel
def split_parallel(buf: ti.types.ndarray(dtype=ti.f64, ndim=2)):
    for p in range(buf.shape[0]):
        if buf[p, COLUMN.bound] > 0.5:
            _march(p, buf, False, buf, 0, buf, buf, 1.0)
        else:
            _march(p, buf, False, buf, 0, buf, buf, 0.0)
