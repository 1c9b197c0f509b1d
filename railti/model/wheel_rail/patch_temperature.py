"""The surface temperatures of wheel and rail on the patches of one ``railti wheelset`` position
(its ``[temperature]``): per patch the flash temperature of steady rolling from the frictional
power density of its recorded fields (:mod:`railti.model.wheel_rail.recorded_patches`: the
wheelset solve's own FASTSIM or TANG solution on its elements), at the patch's rolling speed,
by the model of ``railti contact`` (:func:`railti.model.contact.temperature.surface_temperature`,
Jaeger's moving source per strip, Blok's partition).

The wheel's field becomes the patch's ``temperature`` (nx, ny) [°C] (so the recordings carry it
as ``railti contact``'s does), the rail's ``extra["temperature_rail"]`` (nx, ny) [°C].
"""

from __future__ import annotations

from railti.model.contact.patch_fields import PatchFields
from railti.model.contact.temperature import SurfaceTemperature, surface_temperature
from railti.model.wheel_rail.recorded_patches import map_solved


def patch_temperatures(wheels: dict, patches: dict[str, list[PatchFields]],
                       temperature) -> dict[str, list[SurfaceTemperature | None]]:
    """{side: [SurfaceTemperature or None]} of one position: ``wheels`` ({side: WheelResult}, for each
    patch's rolling speed [m/s]), ``patches`` their fields ({side: [PatchFields]}, same order;
    filled in place: ``temperature``, ``extra["temperature_rail"]``), ``temperature`` the
    bodies' constants (:class:`railti.io.contact_case.Temperature`). None for a patch without
    per-element frictional power (a NORM patch without contact elements)."""
    return map_solved(wheels, patches, lambda p, f: fields_temperature(f, p.speed, temperature))


def fields_temperature(f: PatchFields, speed: float, temperature) -> SurfaceTemperature:
    """The surface temperatures of the patch ``f`` (its power density and state) rolling at
    ``speed`` [m/s] (> 0), written into it (``temperature``, ``extra["temperature_rail"]``,
    each (nx, ny) [°C]); ``temperature`` the bodies' constants. Also the run's recorded
    patches' (:mod:`railti.model.run.patches`)."""
    t = surface_temperature(f.grid, f.power_density, f.state > 0, speed, temperature.wheel, temperature.rail)
    f.temperature = t.wheel
    f.extra["temperature_rail"] = t.rail
    return t
