"""The subsurface stresses below the patches of one ``railti wheelset`` position (its
``[subsurface]``): per patch the Boussinesq–Cerruti field in the wheel under the recorded
per-element pressure and tractions (:mod:`railti.model.wheel_rail.recorded_patches`: the
wheelset solve's own FASTSIM or TANG solution) at the element centres and the given depths, by
``railti contact``'s model (:func:`railti.model.contact.subsurface.subsurface_stresses`), reduced
to its maxima and depths and, with k, the fatigue indicators
(:mod:`railti.model.contact.fatigue`). The fields themselves are not kept (6 × nx × ny × nz per
patch).
"""

from __future__ import annotations

from railti.model.contact.fatigue import fatigue_indicators, traction_coefficient
from railti.model.contact.patch_fields import PatchFields
from railti.model.contact.subsurface import subsurface_stresses
from railti.model.wheel_rail.recorded_patches import map_solved


def patch_subsurface(wheels: dict, patches: dict[str, list[PatchFields]], material,
                     subsurface) -> dict[str, list[dict | None]]:
    """{side: [maxima or None]} of one position: ``wheels`` ({side: WheelResult}, for each
    patch's Hertz peak pressure), ``patches`` their fields ({side: [PatchFields]}, same order),
    ``material`` the :class:`~railti.model.materials.ContactMaterial` (the wheel's G, ν),
    ``subsurface`` the :class:`railti.io.contact_case.Subsurface` (depths [m], k [Pa]). Each
    dict is ``railti contact``'s "subsurface" object without ``depths`` (SI; the maxima's
    (x, y) in the patch's own contact frame); None for a patch without per-element tractions
    (a NORM patch without contact elements)."""
    return map_solved(wheels, patches, lambda p, f: fields_subsurface(f, p.pmax, material, subsurface))


def fields_subsurface(f: PatchFields, pmax: float, material, subsurface) -> dict:
    """The subsurface maxima (and with k the fatigue indicators) below the patch ``f`` (its
    pressure and tractions), ``pmax`` [Pa] its peak pressure (Hertz's p0 for a Hertz patch:
    the shakedown map's load factor), ``material`` and ``subsurface`` as in
    :func:`patch_subsurface`. Also the run's recorded patches' (:mod:`railti.model.run.patches`)."""
    wheel = material.wheel
    field = subsurface_stresses(f.grid, f.pressure, f.px, f.py, wheel.G, wheel.nu, subsurface.depths)
    summary = dict(field.maxima)
    if subsurface.k is not None:
        summary["fatigue"] = _fatigue(pmax, f, subsurface.k, summary["max_shear"])
    return summary


def _fatigue(pmax: float, f: PatchFields, k: float, max_shear: float) -> dict:
    """The fatigue indicators of patch ``f`` (peak pressure ``pmax`` [Pa]): Ekberg's FI_surf
    needs the Hertz ellipse (None for a NORM patch of arbitrary shape; its load factor is
    p_max/k)."""
    if f.a is not None and f.b is not None:
        return fatigue_indicators(f.fx, f.fy, f.normal_force, f.a, f.b, pmax, k, max_shear)
    return {"k": k, "traction_coefficient": traction_coefficient(f.fx, f.fy, f.normal_force),
            "load_factor": pmax / k, "fi_surf": None, "fi_sub": max_shear / k}
