"""The passages of one update, one per speed of the traffic mix: in this process, or as
independent pieces on an executor (issue 19: a campaign's independent pieces through the seam
of ``railti sweep``, :mod:`railti.sweep.executors`).

Within an update the speeds' passages are independent: each rolls over the same roughness
line and returns its own wear map. :class:`InProcess` runs them one after another on the
campaign's :class:`~railti.model.corrugation.passage.PassageModel`; :class:`OnExecutor`
submits one task per speed (:func:`passage_task`) to any ``concurrent.futures.Executor`` — a
local spawn pool or a Dask client's executor — and collects them in the mix's order, so the
campaign sums the weighted maps in the same order either way. A worker builds the passage
model of a case once (its track factorisation per speed is kept across updates) and keeps the
last case only.
"""

from __future__ import annotations

import hashlib
import pickle
import threading
from concurrent.futures import BrokenExecutor
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from railti.errors import SolverError
from railti.model.corrugation.passage import PassageModel, passage_model


@dataclass
class SpeedPassage:
    """One passage at one speed: ``depth`` (nx, ny) [m] its wear on the map's cells,
    ``force_rms`` [N] the rms of the contact force's fluctuation over the section,
    ``contact`` the ContactResult of its last step in contact (None: never in contact; a
    vehicle passage: its followed wheel's patches, a list of PatchFields)."""

    depth: np.ndarray
    force_rms: float
    contact: object = None


def run_speed(model: PassageModel, case, index: int, line: np.ndarray) -> SpeedPassage:
    """One passage of ``case`` (a CorrugationCase) at its speed ``index`` (with that speed's
    creepage, wheel load and curvatures) over the roughness ``line`` (nx,) [m] on ``model`` (the case's passage model)."""
    wear_map = case.new_map()
    result = model.run(case.speeds[index], line, wear_map, case.creepage_at(index), case.contact_at(index))
    on = (result.x >= 0) & (result.x <= case.setup.section_length)
    return SpeedPassage(wear_map.depth, float(np.std(result.force[on])), model.last_contact)


class InProcess:
    """The speeds' passages one after another in this process, on ``model``."""

    description = "in this process"

    def __init__(self, case, model: PassageModel):
        self.case = case
        self.model = model

    def run(self, line: np.ndarray) -> list[SpeedPassage]:
        return [run_speed(self.model, self.case, i, line) for i in range(len(self.case.speeds))]


class OnExecutor:
    """The speeds' passages as tasks of ``executor`` (a ``concurrent.futures.Executor`` whose
    workers import railti: a spawn pool or a Dask executor); ``threads``: each worker's thread
    count to set before its first passage (None: leave the worker's own)."""

    def __init__(self, case, executor, threads: int | None = None, description: str = "an executor"):
        self.case = case
        self.executor = executor
        self.threads = threads
        self.description = description
        self.key = hashlib.sha256(pickle.dumps(case)).hexdigest()

    def run(self, line: np.ndarray) -> list[SpeedPassage]:
        """The passages over ``line`` (nx,) [m], in the mix's order. SolverError when a worker
        died (a local worker killed, a Dask worker lost too often): the campaign's file holds
        its completed updates, and ``--resume`` continues from them."""
        line = np.asarray(line, float)
        try:
            futures = [self.executor.submit(passage_task, self.key, self.case, i, line, self.threads)
                       for i in range(len(self.case.speeds))]
            return [f.result() for f in futures]
        except BrokenExecutor as exc:
            raise SolverError(f"corrugation: a passage worker ({self.description}) died: {exc}; "
                              "--resume continues from the last completed update") from None
        except Exception as exc:
            if type(exc).__name__ != "KilledWorker":          # Dask's (distributed is optional)
                raise
            raise SolverError(f"corrugation: Dask lost the workers of a passage ({exc}); "
                              "--resume continues from the last completed update") from None


#: the per-element fields of a ContactResult (:class:`~railti.model.contact.problem.ContactResult`)
FIELDS = ("pressure", "px", "py", "state", "sx", "sy", "power_density")


def portable(result):
    """A copy of the ContactResult ``result`` (or None) that pickles: its per-element fields
    read now, the theory's own solution object (closures, warm-start state) left out; a
    vehicle passage's list of PatchFields pickles as it is."""
    if result is None or isinstance(result, list):
        return result
    return replace(result, solution=None, fields=partial(dict, {n: getattr(result, n) for n in FIELDS}))


_LOCK = threading.Lock()           # one passage at a time per process (Taichi takes one thread)
_MODEL: dict[str, PassageModel] = {}


def passage_task(key: str, case, index: int, line: np.ndarray, threads: int | None = None) -> SpeedPassage:
    """What a worker runs: the passage of ``case`` (identified by ``key``) at its speed
    ``index`` over ``line`` (nx,) [m]; its passage model is built on the first call with this
    key."""
    from railti.sweep.worker import dask_worker_threads, limit_threads

    with _LOCK:
        threads = threads if threads is not None else dask_worker_threads()
        if threads is not None:
            limit_threads(threads)
        model = _MODEL.get(key)
        if model is None:
            _MODEL.clear()
            model = _MODEL[key] = passage_model(case.setup)
        done = run_speed(model, case, index, line)
        done.contact = portable(done.contact)
        return done
