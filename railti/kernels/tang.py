"""Element-wise parts of TANG that run along strips (x lines), as Taichi kernels.

:func:`strip_sum_from_leading_edge` inverts the backward difference (D p)_i = p_i − p_{i+1}
along x inside the runs of a mask: p_i = Σ_{k ≥ i, same run} q_k. It is the transport part of
the steady-rolling preconditioner (the analogue of FASTSIM's strip integration); the sum along
each strip is serial. Several fields (e.g. p_x and p_y stacked) go in one launch. Strips run
in parallel only from _PARALLEL_SIZE elements on: below it the thread pool's wake-up costs more
than the sums (as for FASTSIM), and a serial launch does not wait for a busy second core.
"""

import numpy as np

from railti.kernels import Relaunch, runtime

ti = runtime()

_PARALLEL_SIZE = 200_000


@ti.func
def _strip(q: ti.template(), mask: ti.template(), out: ti.template(), f: int, j: int):
    nx = q.shape[1]
    acc = 0.0
    for k in range(nx):
        i = nx - 1 - k
        if mask[i, j] != 0:
            acc += q[f, i, j]
            out[f, i, j] = acc
        else:
            acc = 0.0
            out[f, i, j] = 0.0


@ti.kernel
def _strip_sum_parallel(q: ti.types.ndarray(dtype=ti.f64, ndim=3),
                        mask: ti.types.ndarray(dtype=ti.i8, ndim=2),
                        out: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    ny = q.shape[2]
    for s in range(q.shape[0] * ny):
        _strip(q, mask, out, s // ny, s % ny)


@ti.kernel
def _strip_sum_serial(q: ti.types.ndarray(dtype=ti.f64, ndim=3),
                      mask: ti.types.ndarray(dtype=ti.i8, ndim=2),
                      out: ti.types.ndarray(dtype=ti.f64, ndim=3)):
    ny = q.shape[2]
    ti.loop_config(serialize=True)
    for s in range(q.shape[0] * ny):
        _strip(q, mask, out, s // ny, s % ny)


_LAUNCH = {False: Relaunch(_strip_sum_serial), True: Relaunch(_strip_sum_parallel)}


def strip_sum_from_leading_edge(q: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Reverse cumulative sum of q along x within each run of ``mask`` (nx, ny); 0 outside.
    q: (nx, ny), or a stack (k, nx, ny) of fields sharing the mask; returns q's shape."""
    q = np.ascontiguousarray(q, dtype=np.float64)
    m = np.ascontiguousarray(mask, dtype=np.int8)
    stacked = q if q.ndim == 3 else q[None]
    if stacked.ndim != 3 or stacked.shape[1:] != m.shape or m.ndim != 2:
        raise ValueError(f"q {q.shape} must be (nx, ny) or (k, nx, ny) with the mask's shape {m.shape}")
    out = np.empty_like(stacked)
    _LAUNCH[stacked.size >= _PARALLEL_SIZE](stacked, m, out)  # ~7 µs instead of ~45 through
    # Taichi's call, ~50 times per TANG solve
    return out if q.ndim == 3 else out[0]


def strip_sum_numpy(q: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """NumPy reference of :func:`strip_sum_from_leading_edge` on one (nx, ny) field (test oracle)."""
    out = np.zeros_like(q, dtype=np.float64)
    acc = np.zeros(q.shape[1])
    for i in range(q.shape[0] - 1, -1, -1):
        acc = np.where(mask[i], acc + q[i], 0.0)
        out[i] = acc
    return out
