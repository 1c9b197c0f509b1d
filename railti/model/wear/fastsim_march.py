"""The wear of a FASTSIM batch with the law evaluated in the march (issue 17's speed item).

:func:`fastsim_wear` solves FASTSIM on a batch of patches and returns, with the totals, the
:class:`~railti.model.wear.base.PatchWear` of a wear law: where the law has a march form
(:meth:`~railti.model.wear.base.WearLaw.march_form`: Archard with k or a wear map, USFD,
energy) the kernel evaluates it per element as it computes the slip
(:mod:`railti.kernels.fastsim_wear`) and stores the depth rate only; otherwise the kernel
stores the per-element grids and the law evaluates them
(:func:`railti.model.wear.fields.from_fastsim`). Both give the same wear to rounding
(tests/test_wear_march.py).
"""

from __future__ import annotations

import math

import numpy as np

from railti.errors import SolverError
from railti.model.wear.base import PatchWear, WearLaw


def fastsim_wear(rows: np.ndarray, nx: int, ny: int, law: WearLaw) -> tuple[np.ndarray, PatchWear]:
    """FASTSIM of the batch of parameter rows ``rows`` (n, 14)
    (:func:`railti.model.contact.tangential.fastsim.patch_rows`) on nx × ny grids and the wear
    of ``law``: ``(totals, wear)``, totals (n, 7) as :func:`railti.kernels.fastsim_strips.fastsim`
    returns them, wear with depth_rate (n, nx, ny) [m/s], volume_rate (n,) [m³/s] and
    max_depth_rate (n,) [m/s] (the volumes summed by the kernel in its march; the arrays the
    caller's). A non-finite wear volume is a SolverError."""
    form = _march_form(law)
    if form is None:
        from railti.kernels.fastsim_strips import fastsim
        from railti.model.wear.fields import from_fastsim

        totals, grids = fastsim(rows, nx, ny, store_tractions=True)
        return totals, law.evaluate(from_fastsim(rows, totals, grids, nx, ny))
    totals, rate, worn = _kernel()(rows, nx, ny, *form)
    volume = worn.copy()
    if not math.isfinite(volume.sum()):
        raise SolverError(f"wear law {law.name!r}: the wear volume is not finite (NaN or inf in FASTSIM's march)")
    rate = rate.copy()
    return totals, PatchWear(law.name, rate, volume, rate.max(axis=(1, 2)) if rate.size else np.zeros(len(rate)))


_KERNEL = []


def _kernel():
    """:func:`railti.kernels.fastsim_wear.fastsim_wear`, imported at the first call (not with
    this module: it imports Taichi; an import statement per call costs microseconds)."""
    if not _KERNEL:
        from railti.kernels.fastsim_wear import fastsim_wear

        _KERNEL.append(fastsim_wear)
    return _KERNEL[0]


def _march_form(law: WearLaw):
    """law.march_form(), once per law object (the laws are frozen: kept in its __dict__)."""
    cache = vars(law)
    if "_march_form" not in cache:
        cache["_march_form"] = law.march_form()
    return cache["_march_form"]
