"""The friction coefficient of FASTSIM (and FASTRIP, which starts from it) for the friction
laws, as CONTACT's FASTSIM takes it (``fastsim_params`` in its m_solvpt.f90):

* Coulomb (L = 0): μ; FASTSIM has one coefficient (μ_s = μ_k, :attr:`Friction.coulomb`);
* a slip-velocity law (L = 2–4, :class:`~railti.model.contact.friction.SlipVelocityLaw`): one
  μ per patch, the law's steady μ(s_R) at the patch's total rigid slip velocity
  s_R = V √(ξ² + η²) (CONTACT follows Spiryagin et al. 2013 there: the spin does not enter).
  No per-element μ, no outer iteration, no memory — CONTACT's FASTSIM ignores MEMDST; railti
  refuses a memory distance (an InputError naming it) rather than drop it unsaid;
* μ across the profile (:class:`~railti.model.contact.friction.FrictionProfile`): μ per strip
  (a row of constant y), as CONTACT's FASTSIM copies its per-row coefficients along x
  (``gf3_copy_xdir``; V = 2 with NVF = MY);
* the temperature law (L = 6): not in FASTSIM (CONTACT: "Temperature dep. friction not
  supported for FASTSIM"), an InputError.

The flexibilities are blended (CONTACT's ``simpflex``) with the static coefficient μ_s
(CONTACT passes ``fric%fstat()``, the first row's), not with the μ of the march.
"""

from __future__ import annotations

import numpy as np

from railti.errors import InputError
from railti.model.contact.friction import Friction, FrictionLaw, TemperatureLaw


def check(friction: Friction, title: str = "FASTSIM", *, profile: bool = True) -> Friction:
    """``friction`` if FASTSIM (``title`` in the messages) solves it, else InputError: a
    temperature law, a slip-velocity law with memory, a profile when ``profile`` is False
    (a theory that takes one μ per patch), μ_s ≠ μ_k."""
    friction = Friction.of(friction)
    if not isinstance(friction, FrictionLaw):
        friction.coulomb   # noqa: B018 -- one coefficient (InputError when μ_s != μ_k)
        return friction
    law = friction.law
    if isinstance(law, TemperatureLaw):
        raise InputError(f"{title}: friction_law = \"temperature\" is not supported (as in CONTACT: "
                         "its FASTSIM has no temperature-dependent friction); use method \"exact\"")
    if law is not None and law.memory_distance > 0.0:
        raise InputError(f"{title}: memory_distance = {law.memory_distance:g} m: FASTSIM takes the "
                         "steady μ of the patch's rigid slip velocity (as CONTACT's FASTSIM, which has "
                         "no friction memory); give memory_distance = 0 or use method \"exact\"")
    if law is None and not profile:
        raise InputError(f"{title}: mu_profile (μ per strip) is solved one patch at a time with "
                         "its grid (method \"fastsim\" in railti contact); not here")
    return friction


def rigid_slip_velocity(creepage, speed) -> np.ndarray:
    """s_R = V √(ξ² + η²) [m/s] (n,) for creepages (n, 3) and speeds V [m/s] (n,) or a
    scalar (CONTACT's ``wabs_tot``)."""
    c = np.asarray(creepage, dtype=np.float64).reshape(-1, 3)
    return np.asarray(speed, dtype=np.float64) * np.hypot(c[:, 0], c[:, 1])


def patch_mu(friction: Friction, creepage, speed) -> tuple[np.ndarray | float, float]:
    """(μ of the march, μ of the blending) for patches with creepages (n, 3) at speeds V
    [m/s] (n,) or a scalar: Coulomb μ (a float) for both; a slip-velocity law μ(s_R) (n,)
    and μ_s. ``friction`` already :func:`check`-ed; a profile: use :func:`strip_mu`."""
    if not isinstance(friction, FrictionLaw):
        return friction.coulomb, friction.coulomb
    if friction.law is None:
        raise InputError("FASTSIM: mu_profile gives μ per strip (strip_mu), not per patch")
    return friction.law.mu(rigid_slip_velocity(creepage, speed)), friction.law.static


def strip_mu(friction: Friction, y: np.ndarray, creepage, speed: float) -> np.ndarray:
    """μ (ny,) of each strip at the lateral positions y (ny,) [m] of one patch: the profile
    at y, a slip-velocity law's μ(s_R) on every strip, Coulomb μ."""
    y = np.asarray(y, dtype=np.float64)
    if isinstance(friction, FrictionLaw) and friction.law is None:
        return friction.profile.columns(y)
    mu, _ = patch_mu(friction, creepage, speed)
    return np.full(y.shape, float(np.asarray(mu).reshape(-1)[0]))


def without_memory(friction: Friction) -> Friction:
    """``friction`` with a slip-velocity law's memory distance set to 0 (FASTSIM's estimate
    for a TANG solve with memory); a temperature law (not FASTSIM's): Coulomb at its μ of
    cold material, μ_ref (CONTACT's FSTAT = FREF)."""
    from dataclasses import replace

    law = getattr(friction, "law", None)
    if isinstance(law, TemperatureLaw):
        return Friction(law.cold)
    if law is None or law.memory_distance == 0.0:
        return friction
    return replace(friction, law=replace(law, memory_distance=0.0))
