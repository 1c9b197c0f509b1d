"""HDF5 file of ``railti wheelset CASE.toml --out FILE.h5``: the results of every position,
laid out as netCDF-4 (``xarray.open_dataset(path, group="wheel", engine="h5netcdf")``), SI units.

Layout: root attributes ``input_toml``, ``railti_version``, ``kind`` = "wheelset", ``normal``,
``tangential``, ``mu``; the coordinate ``position`` (1, 2, … in the order of the case's
``[[position]]`` tables) with ``lateral`` [m], ``yaw``, ``roll`` [rad] along it, hard-linked
into each group. ``/wheel`` (position, side): ``force_track`` and ``force_level`` (…, direction:
x, y, z) [N], ``vertical`` and ``clearance`` [m]; ``/patch`` (position, side, patch): the values
of each contact patch (``normal_force``, ``fx``, ``fs`` [N], ``mn`` [N m], ``pmax`` [Pa],
``a``, ``b``, ``y_rail``, ``y_wheel``, ``rolling_radius``, ``penetration`` [m],
``contact_angle`` [rad], ``n_contact``, ``n_adhesion``, ``creepage`` (…, creepage_component);
with [temperature] ``max_temperature_wheel``, ``max_temperature_rail`` [degC],
``max_flash_temperature`` [K]; with [subsurface] the maxima ``max_von_mises``,
``max_tresca``, ``max_shear``, ``max_sigma1``, ``min_sigma3`` [Pa], the depths
``max_von_mises_depth``, ``max_tresca_depth``, ``max_shear_depth`` [m] and, with k,
``traction_coefficient``, ``load_factor``, ``fi_surf``, ``fi_sub`` [1]),
NaN where a wheel has fewer patches than the most of any (or is not solved) and for ``a``, ``b``
of patches without an ellipse. ``/patch_fields/position_<k>/<side>_<patch>`` (k from 1, patch
p1, p2, …): each patch's grid and fields (:mod:`railti.io.hdf5_patch`: ``x``, ``y`` [m] in its
contact plane, pressure, tractions, slip, state, gap, power density where the theory gives
them; with [temperature] the wheel's ``temperature`` and the rail's ``temperature_rail`` [degC];
the right wheel mirrored into its own frame, y towards the track's left) and its
``offset`` (x, y) [m] in a plan view of the wheel (y: its place across the rail profile).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railti.io.hdf5_patch import FATIGUE, SUBSURFACE, TEMPERATURE, write_patch
from railti.io.hdf5_results import attach, coordinate, open_results

SIDES = ("left", "right")
WHEEL = {"force_track": "N", "force_level": "N", "vertical": "m", "clearance": "m"}
PATCH = {"normal_force": "N", "fx": "N", "fs": "N", "mn": "N m", "pmax": "Pa", "a": "m", "b": "m",
         "y_rail": "m", "y_wheel": "m", "rolling_radius": "m", "penetration": "m", "contact_angle": "rad",
         "n_contact": "1", "n_adhesion": "1", "creepage": "1, 1, 1/m"}
POSITION = {"lateral": "m", "yaw": "rad", "roll": "rad"}

def write_wheelset_results(path: str | Path, input_text: str, out: dict, patches=None) -> None:
    """Write the command's result ``out`` (its JSON object: ``positions``, each with
    ``lateral``, ``yaw``, ``roll`` and ``wheels`` {side: {patches, force_track, ...}};
    ``settings``) to a new file at ``path``; ``patches``: per position {side: [PatchFields]}
    (:mod:`railti.model.wheel_rail.recorded_patches`), written to ``/patch_fields``."""
    positions = out["positions"]
    n = len(positions)
    n_patch = max([len(w["patches"]) for p in positions for w in p["wheels"].values()] + [1])
    with open_results(path, input_text, "wheelset") as f:
        for key in ("normal", "tangential", "mu"):
            f.attrs[key] = out["settings"][key]
        pos = coordinate(f, "position", np.arange(1, n + 1), long_name="[[position]] table, in file order")
        f.attrs["coordinates"] = " ".join(POSITION)     # xarray: coordinates of the root too
        along = {}                          # coordinates along position (not dimensions)
        for k, units in POSITION.items():
            along[k] = f.create_dataset(k, data=np.array([p[k] for p in positions], dtype=float))
            along[k].attrs["units"] = units
            attach(along[k], [pos])

        def group(name: str, extra: list[tuple[str, list]]):
            g = f.create_group(name)
            g["position"] = pos
            for k, ds in along.items():
                g[k] = ds
            return g, [pos] + [coordinate(g, axis, values) for axis, values in extra]

        def dataset(g, name, values, units, scales, coords=" ".join(POSITION)):
            ds = g.create_dataset(name, data=values)
            ds.attrs["units"], ds.attrs["coordinates"] = units, coords
            attach(ds, scales)

        g, (p_dim, side) = group("wheel", [("side", list(SIDES))])
        direction = coordinate(g, "direction", ["x", "y", "z"])
        for name, units in WHEEL.items():
            vector = name.startswith("force")
            values = np.full((n, 2, 3) if vector else (n, 2), np.nan)
            for i, p in enumerate(positions):
                for j, s in enumerate(SIDES):
                    if s in p["wheels"]:
                        values[i, j] = p["wheels"][s][name]
            dataset(g, name, values, units, [p_dim, side] + ([direction] if vector else []))

        g, (p_dim, side, patch) = group("patch", [("side", list(SIDES)), ("patch", np.arange(1, n_patch + 1))])
        component = coordinate(g, "creepage_component", ["xi", "eta", "phi"])
        for name, units in PATCH.items():
            vector = name == "creepage"
            values = np.full((n, 2, n_patch, 3) if vector else (n, 2, n_patch), np.nan)
            for i, p in enumerate(positions):
                for j, s in enumerate(SIDES):
                    for k, rec in enumerate(p["wheels"].get(s, {"patches": []})["patches"]):
                        values[i, j, k] = np.nan if rec[name] is None else rec[name]
            dataset(g, name, values, units, [p_dim, side, patch] + ([component] if vector else []))
        records = [(i, j, k, rec) for i, p in enumerate(positions) for j, s in enumerate(SIDES)
                   for k, rec in enumerate(p["wheels"].get(s, {"patches": []})["patches"])]
        for names, values_of in ((TEMPERATURE, lambda rec: rec.get("temperature")),
                                 (SUBSURFACE, lambda rec: rec.get("subsurface")),
                                 (FATIGUE, lambda rec: (rec.get("subsurface") or {}).get("fatigue"))):
            if not any(values_of(rec) for *_ijk, rec in records):
                continue
            for key, (name, units) in names.items():
                values = np.full((n, 2, n_patch), np.nan)
                for i, j, k, rec in records:
                    got = values_of(rec)
                    if got and got[key] is not None:
                        values[i, j, k] = got[key]
                dataset(g, name, values, units, [p_dim, side, patch])
        if patches is not None:
            fields = f.create_group("patch_fields")
            for k, frame in enumerate(patches, start=1):
                for side, ps in frame.items():
                    for p in ps:
                        g = fields.create_group(f"position_{k}/{side}_{p.name}")
                        rail = p.extra.get("temperature_rail")
                        write_patch(g, p, more=None if rail is None else {"temperature_rail": (rail, "degC")})
                        g.attrs["offset"] = np.asarray(p.extra.get("offset", (0.0, 0.0)), dtype=float)
