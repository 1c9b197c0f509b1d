"""Wear of a wheelset position (``railti wheelset`` with ``[wear]``): per wheel, the wear of its
patches and the depth worn per passage across the rail profile and the wheel profile.

Per patch, the per-element fields of the wheelset solve's own tangential solution: TANG's
ContactResult on the patch's gap grid (exact contact), or FASTSIM solved again with its grids
on the patch's ellipse and strips of the case's element size (the wheelset solve's FASTSIM
keeps only totals: the same theory, the same strips, the same forces).

Across the profiles, in the steady rolling of that position:

* the **rail**: the depth [m] a point of the rail at profile coordinate y loses as the wheel
  passes once — the patch's worn volume per metre rolled, Σ ḣ·dA / V [m³/m], deposited on a
  rail wear map with one cell of 1 m along (:class:`~railti.model.wear.maps.RailWearMap`);
* the **wheel**: the depth [m] the wheel loses at its profile coordinate y in one revolution —
  the volume per revolution, Σ ḣ·dA · 2πr / V, on a wheel wear map with one cell around
  (:class:`~railti.model.wear.maps.WheelWearMap`; r the rolling radius of the patch).

Both maps are conservative (module :mod:`railti.model.wear.maps`): Σ depth·cell area is the
volume given, whatever the contact angle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railti.errors import InputError
from railti.model.contact.friction import on_patch
from railti.model.wear.base import WearLaw
from railti.model.wear.fields import from_result
from railti.model.wear.maps import RailWearMap, WheelWearMap


@dataclass(frozen=True)
class ProfileWear:
    """Depth worn [m] on cells of dy across a profile: centres ``y`` (m,) [m] and ``depth``
    (m,) [m]; ``volume`` Σ depth·cell area [m³] (per metre of rail, per wheel revolution)."""

    y: np.ndarray
    depth: np.ndarray
    volume: float

    def span(self) -> dict:
        """{"y", "depth"} of the cells from the first to the last worn one, JSON-ready."""
        worn = np.flatnonzero(self.depth)
        if worn.size == 0:
            return {"y": [], "depth": []}
        s = slice(worn[0], worn[-1] + 1)
        return {"y": self.y[s].tolist(), "depth": self.depth[s].tolist()}


@dataclass(frozen=True)
class WheelWear:
    """Wear of one wheel at one position: ``law``; ``patches`` the PatchWear of each patch;
    ``volume_rate`` Σ over its patches [m³/s]; ``rail`` the depth per wheel passage across the
    rail profile, ``wheel`` the depth per revolution across the wheel profile."""

    law: str
    patches: list
    volume_rate: float
    rail: ProfileWear
    wheel: ProfileWear

    def as_dict(self) -> dict:
        """JSON-ready (SI): law, volume_rate [m³/s], max_depth_rate [m/s], per patch their
        scalars, the rail's depth per passage and the wheel's per revolution over y [m]."""
        return {"law": self.law, "volume_rate": self.volume_rate,
                "max_depth_rate": max((float(w.max_depth_rate) for w in self.patches), default=0.0),
                "patches": [w.scalars() for w in self.patches],
                "rail_depth_per_passage": self.rail.span(),
                "wheel_depth_per_revolution": self.wheel.span()}


def patch_result(p, material, mu: float, element_size: float):
    """The ContactResult with per-element fields of a wheelset patch ``p``
    (:class:`~railti.model.wheel_rail.search.Patch`): its TANG solution where the solve kept
    one, else FASTSIM on its ellipse (strips of ``element_size``) solved again with grids."""
    if p.contact is not None:
        return p.contact
    from railti.model.contact.problem import ContactProblem, Ellipse, Kinematics
    from railti.model.contact.tangential import theory

    if not (p.a > 0 and p.b > 0):
        raise InputError("wear: a patch without an ellipse or per-element solution (internal)")
    method = theory("fastsim", element_size=element_size)
    return method.solve(ContactProblem(Ellipse(p.a, p.b, p.normal_force), material, mu,
                                       Kinematics(creepage=tuple(p.creepage), speed=p.speed)))


class WheelsetWear:
    """The wear of wheelset positions for one track and law: maps across the rail and the
    wheel profile in cells of ``dy`` [m] (built once, reused per wheel)."""

    def __init__(self, track, law: WearLaw, material, mu: float, element_size: float, dy: float):
        self.law, self.material, self.mu, self.element_size = law, material, mu, element_size
        self.rail_map = RailWearMap(track.rail, -0.5, 0.5, 1.0, *track.rail.y_range, dy)
        self.wheel_map = WheelWearMap(track.wheel, track.nominal_radius, 1, *track.wheel.y_range, dy)

    def wheel(self, result) -> WheelWear:
        """The :class:`WheelWear` of one wheel's
        :class:`~railti.model.wheel_rail.forces.WheelResult`."""
        rail, wheel = self.rail_map, self.wheel_map
        rail.depth[:] = 0.0
        wheel.depth[:] = 0.0
        patches, total = [], 0.0
        for p in result.patches:
            if p.normal_force <= 0:
                continue
            res = patch_result(p, self.material, on_patch(self.mu, p.contact_angle, p.y_rail), self.element_size)
            wear = self.law.evaluate(from_result(res, p.speed))
            patches.append(wear)
            total += float(wear.volume_rate)
            per_metre = wear.depth_rate * res.grid.element_area / p.speed       # m³ per m rolled
            rail.add(per_metre, res.grid, 0.0, p.y_rail, p.contact_angle)
            wheel.add(per_metre * (2.0 * math.pi * p.rolling_radius), res.grid, math.pi, p.y_wheel,
                      p.contact_angle, radius=p.rolling_radius)
        return WheelWear(self.law.name, patches, total,
                         ProfileWear(rail.y, rail.depth[0].copy(), rail.volume()),
                         ProfileWear(wheel.y, wheel.depth[0].copy(), wheel.volume()))
