"""One contact patch's fields in an HDF5 group (``railti contact``'s ``/patch``, the groups
``/patch_fields/<position>/<side>_<patch>`` of ``railti wheelset``), netCDF-4 style: the
element centres ``x`` (along the rolling direction) and ``y`` (across, the contact frame's y)
[m] from the patch's reference point as coordinate variables, each field (nx, ny) on them with
its ``units``, and the patch's description as attributes (``theory``, ``dx``, ``dy`` [m] the
element size, ``normal_force``, ``fx``, ``fy`` [N] and, for a Hertz patch, ``a``, ``b`` [m]).

Also the names and units of a patch's maxima of [temperature] and [subsurface] (``railti
wheelset``'s /patch variables, ``railti run``'s per recorded patch: :func:`patch_maxima`).
"""

from __future__ import annotations

import math

import h5py

from railti.io.hdf5_results import write_grid
from railti.model.contact.patch_fields import PatchFields

#: HDF5 name and units of each PatchFields field
NAMES = {"pressure": ("pressure", "Pa"), "px": ("traction_x", "Pa"), "py": ("traction_y", "Pa"),
         "sx": ("slip_x", "m/s"), "sy": ("slip_y", "m/s"),
         "state": ("state", "1 (0 exterior, 1 adhesion, 2 slip)"), "gap": ("gap", "m"),
         "power_density": ("power_density", "W/m2"), "wear": ("wear", None),
         "temperature": ("temperature", "degC")}


def write_patch(group: h5py.Group, patch: PatchFields, skip: tuple[str, ...] = (),
                more: dict[str, tuple] | None = None) -> None:
    """The fields of ``patch`` that it has (but those named in ``skip``) into ``group``, and
    ``more`` ({name: ((nx, ny) values, units)}) on the same axes."""
    fields = {}
    for name in patch.present():
        if name in skip:
            continue
        key, units = NAMES[name]
        fields[key] = (getattr(patch, name), patch.wear_units if name == "wear" else units)
    fields.update(more or {})
    write_grid(group, patch.grid.x, patch.grid.y, fields)
    group.attrs.update(theory=patch.theory, dx=patch.grid.dx, dy=patch.grid.dy,
                       normal_force=patch.normal_force, fx=patch.fx, fy=patch.fy)
    if patch.a is not None and patch.b is not None:
        group.attrs.update(a=patch.a, b=patch.b)


#: [temperature]: {key of the patch's temperature summary: (variable, units)}
TEMPERATURE = {"max_wheel": ("max_temperature_wheel", "degC"), "max_rail": ("max_temperature_rail", "degC"),
               "max_flash": ("max_flash_temperature", "K")}
#: [subsurface]: {key of the patch's "subsurface" object: (variable, units)} (and its "fatigue")
SUBSURFACE = {key: (key, "m" if key.endswith("_depth") else "Pa")
              for key in ("max_von_mises", "max_von_mises_depth", "max_tresca", "max_tresca_depth",
                          "max_shear", "max_shear_depth", "max_sigma1", "min_sigma3")}
FATIGUE = {"traction_coefficient": ("traction_coefficient", "1"), "load_factor": ("load_factor", "1"),
           "fi_surf": ("fi_surf", "1"), "fi_sub": ("fi_sub", "1")}


def maxima_variables(temperature: bool, subsurface: bool, fatigue: bool) -> list[tuple[str, str]]:
    """(variable, units) of the maxima recorded per patch with [temperature], [subsurface]
    and its k (``fatigue``)."""
    groups = [names for on, names in ((temperature, TEMPERATURE), (subsurface, SUBSURFACE),
                                      (subsurface and fatigue, FATIGUE)) if on]
    return [v for names in groups for v in names.values()]


def patch_maxima(patch: PatchFields) -> dict[str, float]:
    """{variable: value} of the maxima ``patch`` carries (``extra["temperature_summary"]``,
    ``extra["subsurface"]`` and its "fatigue": :func:`railti.model.run.patches.add_temperature_subsurface`);
    a value the patch lacks (FI_surf of a patch without an ellipse) is NaN, absent tables
    give no variables."""
    sub = patch.extra.get("subsurface")
    out = {}
    for names, values in ((TEMPERATURE, patch.extra.get("temperature_summary")), (SUBSURFACE, sub),
                          (FATIGUE, None if sub is None else sub.get("fatigue"))):
        for key, (name, _units) in names.items():
            value = None if values is None else values.get(key)
            out[name] = math.nan if value is None else float(value)
    return out
