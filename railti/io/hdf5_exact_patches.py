"""The exact wheelsets' contact patches in a ``railti run`` HDF5 file: ``/contact/exact_patch``,
NORM's and TANG's per-element fields themselves, at the steps of ``[output] patch_every``.

Their grids differ from patch to patch and grow during a run, so they are stored as netCDF
(CF) contiguous ragged arrays, no padding: dimension ``patch`` (one record per loaded patch and
recorded step) and dimension ``element`` (the elements of every record, one after the other,
each record's nx × ny grid in C order, index i·ny + j). Per record: ``time`` [s], ``step``,
``wheel`` (the wheel's name), ``name`` (p1, p2, … of that wheel at that step), ``nx``, ``ny``,
``x0``, ``y0`` (the corner of element (0, 0)), ``dx``, ``dy`` [m] (element centres x0 + (i + ½)
dx, y0 + (j + ½) dy in the contact plane from the patch's reference point: x along the track, y
towards the track's left), ``offset_y`` [m] (its place across the rail), ``element_count`` (CF's
count variable, ``sample_dimension = "element"``), ``normal_force``, ``fx``, ``fy`` [N]. Per
element: ``pressure`` [Pa] (NORM), ``traction_x``, ``traction_y`` [Pa], ``slip_x``, ``slip_y``
[m/s], ``state`` (0 exterior, 1 adhesion, 2 slip), ``power_density`` [W/m2] (TANG) and ``gap``
[m] (the undeformed distance); with [temperature] ``temperature`` and ``temperature_rail``
[degC] per element; with [temperature] / [subsurface] per record the maxima of ``railti
wheelset``'s /patch (:func:`railti.io.hdf5_patch.maxima_variables`: ``max_temperature_wheel``,
…, ``max_von_mises``, its depth, …, ``fi_sub``; ``fi_surf`` NaN: NORM's patches have no ellipse).
"""

from __future__ import annotations

import h5py
import numpy as np

from railti.io.hdf5_patch import patch_maxima

#: per-element datasets: (name, PatchFields field, units, dtype)
ELEMENT_FIELDS = (("pressure", "pressure", "Pa", "f8"), ("traction_x", "px", "Pa", "f8"),
                  ("traction_y", "py", "Pa", "f8"), ("slip_x", "sx", "m/s", "f8"), ("slip_y", "sy", "m/s", "f8"),
                  ("state", "state", "1 (0 exterior, 1 adhesion, 2 slip)", "i1"),
                  ("power_density", "power_density", "W/m2", "f8"), ("gap", "gap", "m", "f8"))
#: with [temperature]: the wheel's and the rail's surface temperature (the rail's in PatchFields.extra)
TEMPERATURE_FIELDS = (("temperature", "temperature", "degC", "f8"),
                      ("temperature_rail", "temperature_rail", "degC", "f8"))
#: per-record datasets: (name, units, dtype)
RECORD_FIELDS = (("time", "s", "f8"), ("step", "1", "i8"), ("nx", "1", "i4"), ("ny", "1", "i4"),
                 ("x0", "m", "f8"), ("y0", "m", "f8"), ("dx", "m", "f8"), ("dy", "m", "f8"),
                 ("offset_y", "m", "f8"), ("element_count", "1", "i8"), ("normal_force", "N", "f8"),
                 ("fx", "N", "f8"), ("fy", "N", "f8"))


class ExactPatchWriter:
    """Appends the exact patches to ``/contact/exact_patch`` of the open file ``f`` (module
    docstring); :meth:`add` buffers one step, :meth:`write` appends the buffer."""

    def __init__(self, f: h5py.File, temperature: bool = False, maxima: list[tuple[str, str]] = ()):
        """``temperature``: write the temperature fields; ``maxima``: (variable, units) of the
        per-record maxima (:func:`railti.io.hdf5_patch.maxima_variables`)."""
        self.element_fields = ELEMENT_FIELDS + (TEMPERATURE_FIELDS if temperature else ())
        self.record_fields = RECORD_FIELDS + tuple((name, units, "f8") for name, units in maxima)
        g = f.require_group("contact").create_group("exact_patch")
        g.attrs["long_name"] = "exact wheelsets' NORM/TANG patches (CF contiguous ragged arrays)"
        self.group = g
        for name in ("patch", "element"):
            ds = g.create_dataset(name, shape=(0,), maxshape=(None,), dtype="i8", chunks=(4096,))
            ds.make_scale(name)
        self._ds: dict[str, h5py.Dataset] = {}
        text = h5py.string_dtype()
        for name, units, dtype in self.record_fields + (("wheel", None, text), ("name", None, text)):
            self._new(name, "patch", units, dtype, 256)
        self._ds["element_count"].attrs["sample_dimension"] = "element"
        for name, _field, units, dtype in self.element_fields:
            self._new(name, "element", units, dtype, 16384)
        self._maxima = [name for name, _units in maxima]
        self._records: list[dict] = []
        self._elements: dict[str, list[np.ndarray]] = {name: [] for name, *_ in self.element_fields}

    def _new(self, name: str, dim: str, units, dtype, chunk: int) -> None:
        ds = self.group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(chunk,),
                                       compression="gzip", compression_opts=4)
        if units is not None:
            ds.attrs["units"] = units
        ds.dims[0].attach_scale(self.group[dim])
        self._ds[name] = ds

    def add(self, time: float, step: int, patches: list[tuple[str, object]]) -> None:
        """The patches (wheel name, PatchFields) of one recorded step."""
        for wheel, p in patches:
            g = p.grid
            self._records.append(dict(time=time, step=step, nx=g.nx, ny=g.ny, x0=g.x0, y0=g.y0, dx=g.dx, dy=g.dy,
                                      offset_y=p.extra.get("offset", (0.0, 0.0))[1], element_count=g.nx * g.ny,
                                      normal_force=p.normal_force, fx=p.fx, fy=p.fy, wheel=wheel, name=p.name))
            if self._maxima:
                values = patch_maxima(p)
                self._records[-1].update({name: values[name] for name in self._maxima})
            for name, field, _units, dtype in self.element_fields:
                v = p.extra.get(field) if field == "temperature_rail" else getattr(p, field)
                self._elements[name].append(np.zeros(g.size, dtype=dtype) if v is None
                                            else np.asarray(v, dtype=dtype).reshape(-1))

    @property
    def pending_bytes(self) -> int:
        return sum(a.nbytes for arrays in self._elements.values() for a in arrays) + 128 * len(self._records)

    def write(self) -> None:
        """Append the buffered records and elements."""
        if not self._records:
            return
        n0 = self._ds["time"].shape[0]
        m = len(self._records)
        for name in self._records[0]:
            ds = self._ds[name]
            ds.resize((n0 + m,))
            ds[n0:] = [r[name] for r in self._records]
        e0 = self._ds["pressure"].shape[0]
        for name, arrays in self._elements.items():
            block = np.concatenate(arrays)
            ds = self._ds[name]
            ds.resize((e0 + block.size,))
            ds[e0:] = block
        for dim, n in (("patch", n0 + m), ("element", e0 + block.size)):
            scale = self.group[dim]
            start = scale.shape[0]
            scale.resize((n,))
            scale[start:] = np.arange(start, n)
        self._records = []
        self._elements = {name: [] for name in self._elements}
