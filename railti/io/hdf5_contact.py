"""HDF5 file of one contact solution (``railti contact CASE.toml --out FILE.h5``), SI units.

Layout: root attributes ``input_toml``, ``railti_version``, ``kind`` = "contact" and
``method``; ``/result/<name>`` the scalar results with a ``units`` attribute (normal_force,
approach, a, b, p0, pmax, fx, fy, mz, frictional_power, the element counts and the shift,
where defined) and ``/result/creepage`` on the coordinate ``/result/component`` (xi, eta, phi);
for a grid method ``/patch`` (:mod:`railti.io.hdf5_patch`): ``x``, ``y`` [m] (element centres,
coordinate variables) and the (nx, ny) maps ``pressure``, ``traction_x``, ``traction_y`` [Pa],
``slip_x``, ``slip_y`` [m/s], ``power_density`` [W/m2] and ``state`` (int8: 0 exterior,
1 adhesion, 2 slip) that the method gives, its ``theory``, element size ``dx``, ``dy`` and the
Hertz ``a``, ``b`` as attributes.
With [subsurface]: ``/subsurface/x``, ``y``, ``z`` [m] (dimension scales) and the (nx, ny, nz)
fields [Pa] ``sigma_xx`` … ``sigma_yz`` (tension positive, z the depth into the wheel) and the
derived ``hydrostatic``, ``von_mises``, ``sigma1`` … ``sigma3``, ``tresca``
(:func:`write_subsurface`). With [[stage]] (load stages): ``/stages`` (:func:`write_stages`).
With [temperature]: ``/temperature/x``, ``y`` [m] and the (nx, ny)
maps ``wheel``, ``rail`` [°C] and ``flash`` [K] (the frictional rise). Each group opens with
``xarray.open_dataset(path, group="result")`` (engine h5netcdf; :mod:`railti.io.hdf5_results`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railti.io.hdf5_patch import write_patch
from railti.io.hdf5_results import attach, coordinate, open_results, write_grid, write_scalar

UNITS = {"normal_force": "N", "approach": "m", "a": "m", "b": "m", "p0": "Pa", "pmax": "Pa",
         "fx": "N", "fy": "N", "mz": "N m", "frictional_power": "W", "n_contact": "1",
         "n_adhesion": "1", "n_slip": "1", "shift": "m",
         "L1": "m^3/N", "L2": "m^3/N", "L3": "m^3/N", "a_equivalent": "m", "b_equivalent": "m",
         "outer_iterations": "1"}


def write_contact_result(path: str | Path, case, result, subsurface=None, temperature=None,
                         patch=None, stages=None) -> None:
    """Write ``result`` (:class:`railti.model.contact.single.ContactResult`) of ``case``
    (:class:`railti.io.contact_case.ContactCase`, whose TOML text is kept), the fields of a
    grid method's ``patch`` (:class:`~railti.model.contact.patch_fields.PatchFields`) and the
    ``subsurface`` field and the surface ``temperature`` where there are to a new file;
    ``stages``: the per-stage summaries of a case of load stages
    (:func:`railti.model.contact.stages.solve_stages`), ``/stages`` on the dimension ``stage``."""
    with open_results(path, case.text, "contact") as f:
        if stages:
            write_stages(f.create_group("stages"), stages)
        if temperature is not None:
            write_grid(f.create_group("temperature"), temperature.grid.x, temperature.grid.y, {
                "wheel": (temperature.wheel, "degC"), "rail": (temperature.rail, "degC"),
                "flash": (temperature.flash, "K")})
        if subsurface is not None:
            write_subsurface(f.create_group("subsurface"), subsurface)
        f.attrs["method"] = result.method
        g = f.create_group("result")
        for name, value in result.scalars().items():
            if name in UNITS and value is not None:
                write_scalar(g, name, value, UNITS[name])
        component = coordinate(g, "component", ["xi", "eta", "phi"])
        ds = g.create_dataset("creepage", data=np.asarray(result.creepage))
        ds.attrs["units"] = "1, 1, 1/m"
        attach(ds, [component])
        if patch is not None:
            write_patch(f.create_group("patch"), patch, skip=("temperature", "wear"))


#: the variables of /stages: {summary key: units}
STAGE_UNITS = {"force": "N", "approach": "m", "pmax": "Pa", "fx": "N", "fy": "N", "n_contact": "1",
               "n_adhesion": "1", "n_slip": "1", "outer_iterations": "1"}


def write_stages(group, stages: list[dict]) -> None:
    """The load stages' summaries: ``stage`` (1, 2, …) the coordinate, each summary value
    along it, ``shift`` (stage, component: x, y) [m]."""
    stage = coordinate(group, "stage", [s["stage"] for s in stages])
    for name, units in STAGE_UNITS.items():
        if name in stages[0]:
            ds = group.create_dataset(name, data=np.array([s[name] for s in stages]))
            ds.attrs["units"] = units
            attach(ds, [stage])
    component = coordinate(group, "component", ["x", "y"])
    ds = group.create_dataset("shift", data=np.array([s["shift"] for s in stages], dtype=float))
    ds.attrs["units"] = "m"
    attach(ds, [stage, component])


def write_subsurface(group, field) -> None:
    """A :class:`railti.model.contact.subsurface.SubsurfaceField` into ``group``: axes x, y, z
    [m] as dimension scales, the six stresses and the derived fields (nx, ny, nz) [Pa]."""
    from railti.model.contact.subsurface import DERIVED, COMPONENTS

    for name in ("x", "y", "z"):
        ds = group.create_dataset(name, data=np.asarray(getattr(field, name), dtype=float))
        ds.attrs["units"] = "m"
        ds.make_scale(name)
    group["z"].attrs["long_name"] = "depth below the surface of the wheel"
    arrays = {f"sigma_{c}": field.stress[k] for k, c in enumerate(COMPONENTS)}
    arrays.update({name: field.derived[k] for k, name in enumerate(DERIVED)})
    for name, values in arrays.items():
        ds = group.create_dataset(name, data=values, compression="gzip")
        ds.attrs["units"] = "Pa"
        for axis, scale in enumerate(("x", "y", "z")):
            ds.dims[axis].attach_scale(group[scale])
