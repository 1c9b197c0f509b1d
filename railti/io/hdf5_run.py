"""HDF5 recorder of a time-stepping run: one file, datasets growing along their time axes,
laid out as netCDF-4 (``xarray.open_dataset(path, group="contact", engine="h5netcdf")``).

Every series is declared up front (:class:`~railti.io.run_series.Series`: name, shape of one
step, units, axis names and coordinates, time axis); :meth:`RunWriter.append` extends all series
of one time axis by a block of rows and :meth:`RunWriter.flush` makes the rows written so far
durable.

Layout: one group per series folder (``contact/force`` is ``force`` in ``/contact``). Each time
axis (``/time``, ``/patch_time`` [s]) is a coordinate variable at the root, hard-linked into
every group whose series use it, so that a group opened alone has its time coordinate; the
other axes are coordinate variables of their group (``wheel``: the wheel names, components) or
dimensions without values. A series marked ``coordinate`` is listed in the ``coordinates``
attribute of the others (``distance`` at the root: of every group's series on its time axis,
and hard-linked into those groups). Datasets are chunked along time (a chunk is a block of rows,
written whole) and gzip-compressed at level 1; a chunk of several rows is byte-shuffled first (the
default run's float64 series then take 81 % of their raw size instead of 92 % at level 4 unshuffled,
in half the CPU time; the patch maps, a row per chunk and mostly zeros, deflate to 27 % as they
are, and shuffled to 36 %); each has a ``units`` attribute. Root attributes:
``input_toml``, ``railti_version``, ``kind``; :meth:`RunWriter.close` adds ``completed_steps``
(the rows of ``/time``) when the run completed.

A killed writer (SIGKILL) leaves a file that a plain ``h5py.File(path)`` opens, holding every
block flushed before the kill: the file is in the HDF5 1.8 format (no "open for write" flag,
:mod:`railti.io.hdf5_results`), a flush writes all metadata, and between flushes nothing on
disk refers to rows written since (new rows go to new chunks); only a kill during a block's
write and flush can leave it damaged (1 in 40 kills of a writer that does nothing but write). A reader may open the file
while the run goes on and sees the flushed blocks (a read that meets a flush can fail: retry).
A disk too full for the next
block stops the writer before it writes (:class:`~railti.errors.OutputError` naming the file
and the rows it holds); so does a write the system refuses.

:class:`Hdf5Recorder` writes the series of ``railti run`` (:mod:`railti.io.run_series`) as an
observer of the run (:mod:`railti.model.run.observer`).
"""

from __future__ import annotations

import errno
import os
import time as _time
from dataclasses import replace
from pathlib import Path

import h5py
import numpy as np

from railti.errors import InputError, OutputError
from railti.io.hdf5_results import LIBVER, attach, coordinate, dimension, write_provenance
from railti.io.run_series import RunSchema, Series

__all__ = ["Hdf5Recorder", "RunWriter", "Series"]

#: bytes reserved beyond a block's raw size: the metadata of the block and of closing the file
MARGIN_BYTES = 256 << 10



class RunWriter:
    """Append-only HDF5 recorder of ``series``. Use as a context manager; see the module
    docstring. ``chunk_steps``: rows per chunk of the series on the ``time`` axis (the other
    time axes get chunks of about the same size in bytes, at least one row)."""

    def __init__(self, path: str | Path, series: list[Series], *, input_text: str = "",
                 kind: str = "run", attrs: dict | None = None, chunk_steps: int = 100):
        self.path = Path(path)
        try:
            # no HDF5 file lock: readers may look during the run (the output lock of
            # railti.io.output_lock keeps a second writer away)
            self._file = h5py.File(self.path, "w", libver=LIBVER, locking=False)
        except OSError as exc:
            raise InputError(f"{self.path}: cannot create HDF5 file ({exc})") from None
        f = self._file
        write_provenance(f, input_text, kind)
        for key, value in (attrs or {}).items():
            f.attrs[key] = value
        self._series: dict[str, Series] = {}
        self._datasets: dict[str, h5py.Dataset] = {}
        self._time: dict[str, h5py.Dataset] = {}
        self.rows: dict[str, int] = {}          # committed rows of each time axis
        self._failed = False
        scales: dict[tuple[str, str], tuple[h5py.Dataset, Series]] = {}
        for s in series:
            if len(s.axes) not in (0, len(s.shape)):
                raise ValueError(f"series {s.name}: {len(s.axes)} axis names for shape {s.shape}")
            if len(s.axes) < len(s.shape):
                s = replace(s, axes=tuple(f"{s.name.rpartition('/')[2]}_{k}" for k in range(len(s.shape))))
            if s.time not in self._time:
                self._time[s.time] = coordinate(f, s.time, np.zeros(0), "s", maxshape=(None,),
                                                chunks=(chunk_steps,))
                self.rows[s.time] = 0
            group_name, _, leaf = s.name.rpartition("/")
            group = f.require_group(group_name) if group_name else f
            row_bytes = np.dtype(s.dtype).itemsize * int(np.prod(s.shape, dtype=int))
            rows = chunk_steps if s.time == "time" else max(1, min(chunk_steps, (1 << 16) // max(row_bytes, 1)))
            ds = group.create_dataset(leaf, shape=(0, *s.shape), maxshape=(None, *s.shape), dtype=s.dtype,
                                      chunks=(rows, *s.shape), compression="gzip", compression_opts=1,
                                      shuffle=rows > 1 and np.dtype(s.dtype).itemsize > 1)
            ds.attrs["units"] = s.units
            if s.long_name:
                ds.attrs["long_name"] = s.long_name
            axes = [self._time_in(group, s.time)]
            for axis, n in zip(s.axes, s.shape):
                axes.append(self._axis(group, s, axis, n, scales))
            attach(ds, axes)
            self._series[s.name], self._datasets[s.name] = s, ds
        self._link_coordinates()
        self._flushed = _time.monotonic()

    # -- layout ------------------------------------------------------------------------------
    def _time_in(self, group: h5py.Group, axis: str) -> h5py.Dataset:
        """The time axis ``axis`` seen from ``group`` (hard-linked there from the root)."""
        if group.name != "/" and axis not in group:
            group[axis] = self._time[axis]
        return self._time[axis]

    @staticmethod
    def _axis(group, s: Series, axis: str, n: int, scales: dict) -> h5py.Dataset:
        """The dimension scale of ``axis`` in ``group``: created by the first series that uses
        it, checked against the others (same length, same coordinates)."""
        key = (group.name, axis)
        values = s.coords.get(axis)
        if key in scales:
            scale, first = scales[key]
            same = scale.shape == (n,) and (values is None) == (axis not in first.coords) and (
                values is None or np.array_equal(np.asarray(values).astype(str),
                                                 np.asarray(first.coords[axis]).astype(str)))
            if not same:
                raise ValueError(f"series {s.name} and {first.name}: axis {axis!r} differs (length or "
                                 "coordinates); give one of them another axis name")
            return scale
        if values is not None:
            if len(values) != n:
                raise ValueError(f"series {s.name}: {len(values)} coordinates for axis {axis!r} of length {n}")
            scale = coordinate(group, axis, values)
        else:
            scale = dimension(group, axis, n)
        scales[key] = (scale, s)
        return scale

    def _link_coordinates(self) -> None:
        """The ``coordinates`` attribute of every data series (see the module docstring)."""
        coords = [s for s in self._series.values() if s.coordinate]
        for s in self._series.values():
            if s.coordinate:
                continue
            group_name = s.name.rpartition("/")[0]
            names = []
            for c in coords:
                c_group, _, c_leaf = c.name.rpartition("/")
                if c.time != s.time or c_group not in ("", group_name) or not set(c.axes) <= set(s.axes):
                    continue
                if c_group == "" and group_name:
                    group = self._file[group_name]
                    if c_leaf not in group:
                        group[c_leaf] = self._datasets[c.name]
                names.append(c_leaf)
            if names:
                self._datasets[s.name].attrs["coordinates"] = " ".join(names)
        root = [c.name for c in coords if "/" not in c.name]
        if root:       # xarray reads a root's own coordinates from this global attribute
            self._file.attrs["coordinates"] = " ".join(root)

    # -- writing -----------------------------------------------------------------------------
    def append(self, times, values: dict[str, np.ndarray], axis: str = "time") -> None:
        """Add m rows to every series of time axis ``axis``: ``times`` (m,) [s], ``values``
        {name: (m, *shape)} for each of them (all of them: no padding)."""
        expected = {name for name, s in self._series.items() if s.time == axis}
        if set(values) != expected:
            raise KeyError(f"time axis {axis!r}: undeclared series {sorted(set(values) - expected)}, "
                           f"missing {sorted(expected - set(values))}")
        if self._failed:
            raise OutputError(f"{self.path}: an earlier write failed; nothing more is written")
        times = np.atleast_1d(np.asarray(times, dtype=float))
        m, n0 = times.shape[0], self.rows[axis]
        blocks = {name: np.asarray(v).reshape(m, *self._series[name].shape) for name, v in values.items()}
        self._check_room(times.nbytes + sum(b.nbytes for b in blocks.values()))
        try:
            for name, block in blocks.items():
                ds = self._datasets[name]
                ds.id.set_extent((n0 + m, *self._series[name].shape))     # = ds.resize, without its checks
                ds[n0:] = block
            time = self._time[axis]
            time.id.set_extent((n0 + m,))
            time[n0:] = times
        except (OSError, RuntimeError) as exc:        # h5py: OSError or RuntimeError, errno unset
            raise self._write_failed(exc) from None
        self.rows[axis] = n0 + m

    def append_step(self, t: float, values: dict[str, np.ndarray], axis: str = "time") -> None:
        """One row of every series of ``axis`` (see :meth:`append`): values of shape (*shape)."""
        self.append([t], {name: np.asarray(v)[None] for name, v in values.items()}, axis)

    def flush(self) -> None:
        """Make every appended row durable (metadata and data on disk)."""
        if self._failed:
            return
        try:
            self._file.flush()
        except (OSError, RuntimeError) as exc:
            raise self._write_failed(exc) from None
        self._flushed = _time.monotonic()

    @property
    def failed(self) -> bool:
        """True after a write failed or was refused (nothing more is written)."""
        return self._failed

    def seconds_since_flush(self) -> float:
        return _time.monotonic() - self._flushed

    def _check_room(self, nbytes: int) -> None:
        """Reserve on the device the room of a write of ``nbytes`` (a block's raw size, more
        than it takes compressed) and of its metadata (``MARGIN_BYTES``) before HDF5 writes it:
        OutputError, with the file intact, when the device or the process's file-size limit
        (RLIMIT_FSIZE) cannot take it. A write HDF5 cannot finish leaves a file it cannot close;
        a reservation (posix_fallocate beyond HDF5's end of file) cannot be taken away by
        another process filling the device meanwhile."""
        need = nbytes + MARGIN_BYTES
        fd = self._file.id.get_vfd_handle()
        end = self._file.id.get_filesize()
        try:
            os.posix_fallocate(fd, end, need)
        except OSError as exc:
            if exc.errno in (errno.EOPNOTSUPP, errno.EINVAL, errno.ENOSYS):
                return          # a file system without reservations: HDF5 writes unprotected
            self._failed = True
            raise OutputError(f"{self.path}: no room for the next block ({exc.strerror}: it needs "
                              f"{need / 2**20:.2f} MiB); {self._holds()}") from None

    def _write_failed(self, exc: Exception) -> OutputError:
        """The error of a write the system refused although the room check passed (another
        process filled the device meanwhile): HDF5 may have written part of its metadata."""
        self._failed = True
        n = self.rows.get("time", 0)
        return OutputError(f"{self.path}: cannot be written ({_reason(exc)}) after {n} time rows; the file "
                           "may be damaged (the device filled up during the write)")

    def _holds(self) -> str:
        n = self.rows.get("time", 0)
        if not n:
            return "the file holds no time step"
        last = float(self._time["time"][n - 1]) if self._file.id.valid else float("nan")
        return f"the file holds the first {n} time rows (to t = {last:.6g} s), readable"

    def close(self, *, completed: bool = True) -> None:
        """Close the file; ``completed`` writes the ``completed_steps`` attribute. Rows of a
        block an exception interrupted are cut off (every series ends at its axis' committed
        rows). After a failed write the file is closed as it is."""
        f = self._file
        if not f.id.valid:
            return
        try:
            if not self._failed:
                for name, s in self._series.items():
                    ds, n = self._datasets[name], self.rows[s.time]
                    if ds.shape[0] != n:
                        ds.resize((n, *ds.shape[1:]))
                for axis, time in self._time.items():
                    if time.shape[0] != self.rows[axis]:
                        time.resize((self.rows[axis],))
                if completed:
                    f.attrs["completed_steps"] = self.rows.get("time", 0)
        finally:
            try:
                f.close()
            except (OSError, RuntimeError):
                if not self._failed:
                    raise

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(completed=exc_type is None)


def _reason(exc: Exception) -> str:
    """The system's reason of an h5py OSError (h5py puts it in the message, errno unset)."""
    text = str(exc)
    for reason in ("No space left on device", "File too large", "Disk quota exceeded"):
        if reason in text:
            return reason
    return getattr(exc, "strerror", None) or text.split("(")[0].strip()


class Hdf5Recorder:
    """The run's series (:class:`~railti.io.run_series.RunSchema`) in an HDF5 file at ``path``,
    as an observer of :meth:`Simulation.run <railti.model.run.simulation.Simulation.run>`:
    the rows of each time axis buffered (:class:`_Rows`) and written in blocks (``BLOCK`` rows
    of ``time``, or what ``FLUSH_SECONDS`` of wall time gave), each followed by a flush: a
    killed run keeps every block written.

    ``open(sim)`` creates the file (given ``sim`` here, it is opened at once, for driving
    ``add`` and ``close`` by hand); ``close(completed)`` writes the last block and, when
    completed, the ``completed_steps`` attribute."""

    BLOCK = 100
    FLUSH_SECONDS = 5.0

    def __init__(self, path, sim=None):
        self.path = path
        self.writer = None
        if sim is not None:
            self.open(sim)

    def open(self, sim) -> None:
        if self.writer is not None:
            raise RuntimeError(f"{self.path}: HDF5 recorder already opened (one file per run)")
        self.schema = RunSchema(sim)
        self.writer = RunWriter(self.path, self.schema.series, input_text=sim.scenario.text,
                                kind="railti run", attrs=self.schema.attrs, chunk_steps=self.BLOCK)
        cadence, series = self.schema.cadence, {s.name: s for s in self.schema.series}
        self._rows = {axis: _Rows([(series[name], value) for name, value in columns],
                                  -(-self.BLOCK * cadence["time"] // cadence[axis]) + 1)
                      for axis, columns in self.schema.columns.items() if columns}
        self._due = [(axis, cadence[axis]) for axis in self._rows]
        exact = sim.scenario.contact.exact_wheelsets
        self._exact = None
        if exact:           # their NORM/TANG patches, ragged (railti.io.hdf5_exact_patches)
            from railti.io.hdf5_exact_patches import ExactPatchWriter

            from railti.io.run_series import patch_maxima_variables

            self._exact = ExactPatchWriter(self.writer._file, getattr(sim.scenario, "temperature", None) is not None,
                                           patch_maxima_variables(sim))
            self._exact_wheels = [2 * i + c for i in exact for c in (0, 1) if i < sim.nw]
            self._names = list(sim.wheel_names)
            self._patch_every = cadence["patch_time"]

    def add(self, record) -> None:
        step = record.step
        if self._exact is not None and step % self._patch_every == 0:
            patches = record.patches()
            self._exact.add(record.time, step,
                            [(self._names[w], p) for w in self._exact_wheels for p in patches[w]])
        for axis, every in self._due:
            if step % every == 0:
                self._rows[axis].add(record)
        if self._rows["time"].n >= self.BLOCK or self.writer.seconds_since_flush() > self.FLUSH_SECONDS:
            self._write()

    def _write(self) -> None:
        """Append the buffered rows of every time axis, one block each, and flush. The room
        of the whole block (every axis, the exact patches) is reserved first, so that a full
        device stops the writer between blocks, not between the axes of one."""
        need = self._exact.pending_bytes if self._exact is not None else 0
        self.writer._check_room(need + sum(rows.nbytes for rows in self._rows.values()))
        for axis, rows in self._rows.items():
            if rows.n:
                times, block = rows.take()
                self.writer.append(times, block, axis)
        if self._exact is not None:
            self._exact.write()
        self.writer.flush()

    def close(self, completed: bool = True) -> None:
        if self.writer is None:
            return
        try:
            if not self.writer.failed:
                self._write()
        finally:
            self.writer.close(completed=completed)


class _Rows:
    """The rows of one time axis since the last block, in preallocated arrays (one per
    series, its dtype; grown when full): ``add(record)`` copies each series' value of the
    record into its next row, :meth:`take` hands the rows over (views, valid until the next
    ``add``) and starts the next block."""

    def __init__(self, columns: list[tuple[Series, object]], capacity: int):
        self._columns = [(s.name, value) for s, value in columns]
        self._shapes = {s.name: (s.shape, s.dtype) for s, _ in columns}
        self.n = 0
        self._allocate(max(capacity, 1))

    def _allocate(self, capacity: int) -> None:
        old = getattr(self, "arrays", None)
        self.times = np.zeros(capacity) if old is None else np.concatenate([self.times, np.zeros(capacity - self.times.size)])
        self.arrays = {name: np.zeros((capacity, *shape), dtype=dtype) for name, (shape, dtype) in self._shapes.items()}
        if old is not None:
            for name, a in old.items():
                self.arrays[name][:self.n] = a[:self.n]

    def add(self, record) -> None:
        k = self.n
        if k == self.times.size:
            self._allocate(2 * k)
        self.times[k] = record.time
        for name, value in self._columns:
            self.arrays[name][k] = value(record)
        self.n = k + 1

    @property
    def nbytes(self) -> int:
        """Raw bytes of the rows held (times included)."""
        return self.n * (8 + sum(a[0].nbytes for a in self.arrays.values()))

    def take(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        n, self.n = self.n, 0
        return self.times[:n], {name: a[:n] for name, a in self.arrays.items()}
