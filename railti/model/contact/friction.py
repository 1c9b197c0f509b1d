"""The friction law of a contact problem: Coulomb friction with a static and a kinetic
coefficient (CONTACT's friction law L = 0), and the one set of rules for a friction
coefficient μ [-] read from any input.

Rules (each reader and each model entry point applies them through this module):

* μ is a finite number >= 0 (:class:`Friction`, every theory);
* a wheel–rail case or scenario gives μ within :data:`MU_LIMITS` (0 … 2): dry steel on steel
  lies near 0.3–0.6, lubricated or contaminated rails lower; 2 is beyond any wheel–rail
  contact and catches a percentage typed for a fraction;
* a theory that bounds the traction by μ p_n in an iteration (TANG) needs μ > 0, and so does a
  vehicle run (:data:`RUN_NEEDS_FRICTION`): without friction no creep force steers the
  wheelsets, which then hunt without limit;
* μ_k <= μ_s (the traction in slip cannot exceed the adhesion bound).

Beyond Coulomb (TANG; FASTSIM as CONTACT's, :mod:`railti.model.contact.tangential.fastsim_friction`; :class:`FrictionLaw`): CONTACT's slip-velocity laws with memory
(:class:`SlipVelocityLaw`, L = 2–4) and μ varying across the profile (:class:`FrictionProfile`).
"""

from __future__ import annotations

import math

import numpy as np
from dataclasses import dataclass

from railti.errors import InputError

#: μ a wheel–rail case ([contact] of ``railti wheelset``) or scenario (``railti run``) accepts
MU_LIMITS = (0.0, 2.0)
#: the default μ of the wheel–rail inputs and models
DEFAULT_MU = 0.3
#: why a run refuses μ = 0 (the scenario reader's message)
RUN_NEEDS_FRICTION = ("friction coefficient; a frictionless wheel-rail contact carries no creep "
                      "forces: not a case railti run models")


@dataclass(frozen=True)
class Friction:
    """Coulomb friction: static μ_s (the adhesion bound |p_t| <= μ_s p_n) and kinetic μ_k
    (the traction in slip, |p_t| = μ_k p_n); μ_k defaults to μ_s. Both finite, >= 0,
    μ_k <= μ_s (InputError otherwise)."""

    static: float
    kinetic: float | None = None

    def __post_init__(self):
        kinetic = self.static if self.kinetic is None else self.kinetic
        object.__setattr__(self, "kinetic", kinetic)
        for name, value in (("static", self.static), ("kinetic", kinetic)):
            if not (isinstance(value, (int, float)) and not isinstance(value, bool)
                    and math.isfinite(value) and value >= 0):
                raise InputError(f"the {name} friction coefficient must be a number >= 0, got {value!r}")
        if kinetic > self.static:
            raise InputError(f"kinetic friction {kinetic:g} exceeds static friction {self.static:g}")

    @classmethod
    def of(cls, mu, *, positive: str | None = None) -> "Friction":
        """``mu`` as a Friction: a Friction as it is, a number as μ_s = μ_k. ``positive``: the
        name of a solver that needs μ > 0 (e.g. "TANG"), checked first so that its message
        names that need."""
        if positive is not None:
            for name, value in (("static", getattr(mu, "static", mu)), ("kinetic", getattr(mu, "kinetic", mu))):
                if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                    raise InputError(f"{positive}: the {name} friction coefficient must be > 0, got {value!r}")
        if isinstance(mu, Friction):
            return mu
        try:
            return cls(float(mu))
        except (TypeError, ValueError):
            raise InputError(f"a friction coefficient must be a number, got {mu!r}") from None

    @property
    def coulomb(self) -> float:
        """The one coefficient of a theory without a static/kinetic distinction (FASTSIM, the
        saturation laws); InputError when μ_s != μ_k."""
        if self.kinetic != self.static:
            raise InputError(f"this theory has one friction coefficient: static {self.static:g} "
                             f"and kinetic {self.kinetic:g} differ (only TANG distinguishes them)")
        return self.static



# -- friction laws beyond Coulomb (TANG only) -------------------------------------------------

#: the slip-velocity laws of CONTACT (its L digit: 2 linear, 3 rational, 4 exponential; m_friclaw.f90
#: fric_veldep_mu_steady), each μ(s) = μ_k + Σ_i f_i · h_i(s/s_h,i) with s = |slip velocity| [m/s]
SLIP_LAWS = ("linear", "rational", "exponential")


@dataclass(frozen=True)
class SlipVelocityLaw:
    """Slip-velocity dependent friction as CONTACT defines it (m_friclaw.f90):

    * linear:       μ(s) = μ_k + f1·max(0, 1 − s/(2 s_h1)) + f2·max(0, 1 − s/(2 s_h2))
    * rational:     μ(s) = μ_k + f1/(1 + s/s_h1) + f2/(1 + (s/s_h2)²)
    * exponential:  μ(s) = μ_k + f1·2^(−s/s_h1) + f2·2^(−s/s_h2)

    kinetic μ_k [-] (CONTACT's FKIN, the limit at large slip velocity), terms ((f1, s_h1),
    (f2, s_h2)) with f_i >= 0 [-] (FLIN/FRAT/FEXP) and s_h,i > 0 [m/s] (SABSH: the slip velocity
    at which the term is halved; CONTACT's input is in mm/s). The static coefficient (at s = 0)
    is μ_k + f1 + f2. Memory (CONTACT's MEMDST, MEM_S0): the coefficient of a material point
    relaxes towards μ(s) over the distance d_c [m] it slides, μ = θ μ_before + (1 − θ) μ(s),
    θ = d_c / (d_c + dt·max(s, s_0)); d_c = 0 is no memory (μ = μ(s) at once).
    """

    kind: str
    kinetic: float
    terms: tuple[tuple[float, float], ...]
    memory_distance: float = 0.0
    memory_velocity: float = 0.01

    def __post_init__(self):
        if self.kind not in SLIP_LAWS:
            raise InputError(f"friction law {self.kind!r}: one of {', '.join(SLIP_LAWS)}")
        checks = [("kinetic friction coefficient", self.kinetic, 0.0)]
        if not 1 <= len(self.terms) <= 2:
            raise InputError(f"friction law {self.kind!r}: one or two terms (f, s_h), got {len(self.terms)}")
        for i, (f, sh) in enumerate(self.terms, 1):
            checks += [(f"term {i}'s size f{i}", f, 0.0), (f"term {i}'s halving velocity", sh, None)]
        checks += [("memory distance", self.memory_distance, 0.0),
                   ("memory background velocity", self.memory_velocity, None)]
        for name, value, lo in checks:
            ok = isinstance(value, (int, float)) and math.isfinite(value)
            if not ok or (value < lo if lo is not None else value <= 0):
                raise InputError(f"friction law {self.kind!r}: the {name} must be a finite number "
                                 f"{'>= 0' if lo is not None else '> 0'}, got {value!r}")
        if self.static <= 0:
            raise InputError(f"friction law {self.kind!r}: the static coefficient μ_k + Σ f must be > 0")

    @property
    def static(self) -> float:
        """μ at zero slip velocity [-] (CONTACT's FSTAT of L = 2–4)."""
        return self.kinetic + sum(f for f, _ in self.terms)

    @property
    def cold(self) -> float:
        """μ of material entering the patch: μ_s."""
        return self.static

    def mu(self, s) -> np.ndarray:
        """μ(s) [-] for slip velocities s [m/s] (any shape, >= 0)."""
        s = np.asarray(s, dtype=np.float64)
        mu = np.full(s.shape, self.kinetic)
        for i, (f, sh) in enumerate(self.terms):
            r = s / sh
            if self.kind == "linear":
                mu += f * np.maximum(0.0, 1.0 - 0.5 * r)
            elif self.kind == "rational":
                mu += f / (1.0 + (r if i == 0 else r * r))
            else:
                mu += f * np.exp(-math.log(2.0) * r)
        return mu

    def relax(self, mu_before: np.ndarray, s: np.ndarray, dt: float) -> np.ndarray:
        """The coefficient after a step of dt [s] at slip velocity s [m/s] from ``mu_before``
        (the memory, CONTACT's m_stang.f90): θ μ_before + (1 − θ) μ(s)."""
        if self.memory_distance <= 0.0:
            return self.mu(s)
        theta = self.memory_distance / (self.memory_distance + dt * np.maximum(s, self.memory_velocity))
        return theta * mu_before + (1.0 - theta) * self.mu(s)


@dataclass(frozen=True)
class TemperatureLaw:
    """Temperature-dependent friction as CONTACT defines it (its L = 6, m_friclaw.f90
    fric_tempdep_mu_temp): μ(T) = μ_ref + clamp(T − T_ref, 0, ΔT_heat)·Δμ_heat/ΔT_heat with T the
    wheel's surface temperature [°C] (CONTACT's temp1; in contact both surfaces share it here),
    reference [-] (FREF: μ below T_ref), t_ref [°C] (TREF), d_mu (DFHEAT [-], the change up to
    high temperatures, negative for friction falling with heat; μ_ref + d_mu >= 0), dt_heat [K]
    > 0 (DTHEAT). The memory as in :class:`SlipVelocityLaw`. wheel, rail: the bodies'
    :class:`~railti.model.contact.temperature.ThermalBody` (steady rolling only: the
    temperature model is)."""

    reference: float
    t_ref: float
    d_mu: float
    dt_heat: float
    wheel: object = None
    rail: object = None
    memory_distance: float = 0.0
    memory_velocity: float = 0.01
    kind = "temperature"

    def __post_init__(self):
        for name, value in (("reference", self.reference), ("t_ref", self.t_ref), ("d_mu", self.d_mu),
                            ("dt_heat", self.dt_heat), ("memory_distance", self.memory_distance),
                            ("memory_velocity", self.memory_velocity)):
            if not (isinstance(value, (int, float)) and math.isfinite(value)):
                raise InputError(f"temperature friction law: {name} must be a finite number, got {value!r}")
        if self.reference <= 0 or self.reference + self.d_mu <= 0:
            raise InputError("temperature friction law: reference and reference + d_mu must be > 0")
        if self.dt_heat <= 0 or self.memory_velocity <= 0 or self.memory_distance < 0:
            raise InputError("temperature friction law: dt_heat and memory_velocity must be > 0, "
                             "memory_distance >= 0")

    @property
    def static(self) -> float:
        """The larger of μ_ref and μ_ref + Δμ (messages and bounds)."""
        return max(self.reference, self.reference + self.d_mu)

    @property
    def kinetic(self) -> float:
        return min(self.reference, self.reference + self.d_mu)

    @property
    def cold(self) -> float:
        """μ of material entering the patch (CONTACT's FSTAT = FREF)."""
        return self.reference

    def mu_temp(self, T) -> np.ndarray:
        """μ(T) [-] for surface temperatures T [°C] (any shape)."""
        rise = np.clip(np.asarray(T, dtype=np.float64) - self.t_ref, 0.0, self.dt_heat)
        return self.reference + rise * (self.d_mu / self.dt_heat)


@dataclass(frozen=True)
class FrictionProfile:
    """μ varying across the profile: a table μ(y) (y [m] strictly increasing, μ > 0),
    interpolated linearly to the element columns' centres and held constant beyond its ends
    (CONTACT's variable friction, its V digit, interpolates its NVF sets likewise)."""

    y: tuple[float, ...]
    mu: tuple[float, ...]

    def __post_init__(self):
        if len(self.y) != len(self.mu) or not self.y:
            raise InputError("mu_profile: give pairs [y, mu]")
        if not all(math.isfinite(v) for v in self.y + self.mu):
            raise InputError("mu_profile: y and mu must be finite numbers")
        if any(b <= a for a, b in zip(self.y, self.y[1:])):
            raise InputError("mu_profile: y must be strictly increasing")
        if min(self.mu) <= 0:
            raise InputError("mu_profile: each mu must be > 0 (TANG bounds the traction by mu p_n)")

    def columns(self, y: np.ndarray) -> np.ndarray:
        """μ at the lateral positions y [m] (any shape)."""
        return np.interp(y, self.y, self.mu)


@dataclass(frozen=True)
class FrictionLaw(Friction):
    """A Friction whose coefficient depends on the solution (``law``: slip velocity) or on
    the lateral position (``profile``); only TANG solves it. static / kinetic: the law's μ at
    zero and large slip velocity, or the profile's largest μ (for messages and bounds)."""

    law: SlipVelocityLaw | TemperatureLaw | None = None
    profile: FrictionProfile | None = None

    @classmethod
    def make(cls, law: SlipVelocityLaw | None = None, profile: FrictionProfile | None = None,
             mu: float | None = None) -> Friction:
        """A plain Friction(mu) without law and profile; else the law (profile: InputError
        when combined with a law) or the profile."""
        if law is not None and profile is not None:
            raise InputError("mu_profile with a slip-velocity friction law: not supported (give one)")
        if law is not None:
            return cls(law.static, law.kinetic, law=law)
        if profile is not None:
            top = max(profile.mu)
            return cls(top, top, profile=profile)
        return Friction(mu)

    @property
    def coulomb(self) -> float:
        raise InputError(f"friction law {self.name!r}: only methods \"exact\" (TANG) and \"fastsim\" "
                         "solve it")

    @property
    def name(self) -> str:
        """"linear" / "rational" / "exponential" or "profile"."""
        return self.law.kind if self.law is not None else "profile"

    def element_mu(self, grid) -> np.ndarray:
        """μ per element of ``grid`` (nx, ny) from the profile at the column centres (a
        velocity law: its static μ everywhere)."""
        if self.profile is None:
            return np.full(grid.shape, self.static)
        _, Y = grid.mesh()
        return self.profile.columns(Y)


@dataclass(frozen=True)
class FrictionAcrossRail(Friction):
    """Coulomb μ varying across the rail profile, one μ per wheel–rail patch at its contact
    angle γ [rad] (railti's, positive towards the track centre: the flange's gauge face;
    either wheel) — CONTACT's friction variation V = 1 of its wheel–rail module, which
    interpolates its control points by the rail surface inclination at each patch's contact
    point (``fric_interp`` with DELTCP; its inclination's sign and rail-inclination offset
    aside). angles (strictly increasing) and values (> 0): the table, linear between its
    points, constant beyond; static = kinetic = its largest μ (messages and bounds)."""

    angles: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    @classmethod
    def make(cls, angles, values) -> "FrictionAcrossRail":
        angles, values = tuple(float(a) for a in angles), tuple(float(v) for v in values)
        if len(angles) != len(values) or not angles:
            raise InputError("mu_by_angle: give pairs [contact angle [rad], mu]")
        if not all(math.isfinite(v) for v in angles + values) or min(values) <= 0:
            raise InputError("mu_by_angle: finite angles and each mu > 0")
        if any(b <= a for a, b in zip(angles, angles[1:])):
            raise InputError("mu_by_angle: the angles must be strictly increasing")
        return cls(max(values), max(values), angles=angles, values=values)

    def at(self, contact_angle: float) -> Friction:
        """The Coulomb friction of a patch at ``contact_angle`` [rad]."""
        return Friction(float(np.interp(contact_angle, self.angles, self.values)))

    @property
    def coulomb(self) -> float:
        raise InputError("mu_by_angle gives μ per wheel–rail patch (railti wheelset); this solve has no patch angle")


@dataclass(frozen=True)
class FrictionAcrossProfile(Friction):
    """Coulomb μ varying across the rail profile within each wheel–rail patch (e.g. a
    lubricated gauge corner): a table μ(y_r) over the rail profile's lateral coordinate y_r
    [m] (the patches' ``y_rail``: the left-type track frame's lateral coordinate from the
    rail's origin, towards the field side), linear between its points, constant beyond.
    Each patch gets a :class:`FrictionProfile` in its own tangent coordinate s (towards the
    field side; its grid's y, FASTSIM's strips), y_r = y_rail + s cos γ at its reference
    point's y_rail and contact angle γ — the same interpolation (the map is affine).
    static = kinetic = the table's largest μ (messages and bounds)."""

    y: tuple[float, ...] = ()
    values: tuple[float, ...] = ()

    @classmethod
    def make(cls, y, values) -> "FrictionAcrossProfile":
        profile = FrictionProfile(tuple(float(v) for v in y), tuple(float(v) for v in values))
        return cls(max(profile.mu), max(profile.mu), y=profile.y, values=profile.mu)

    def at_patch(self, y_rail: float, contact_angle: float) -> FrictionLaw:
        """The profile of a patch at ``y_rail`` [m] with contact angle γ [rad], in its tangent
        coordinate s = (y_r − y_rail) / cos γ."""
        c = math.cos(contact_angle)
        return FrictionLaw.make(profile=FrictionProfile(tuple((v - y_rail) / c for v in self.y), self.values))

    @property
    def coulomb(self) -> float:
        raise InputError("mu_profile gives μ across each wheel–rail patch (railti wheelset, run); this solve "
                         "has no patch position")


def on_patch(friction, contact_angle: float, y_rail: float | None = None):
    """The friction of one wheel–rail patch at ``contact_angle`` [rad] and rail profile
    coordinate ``y_rail`` [m]: μ there for a :class:`FrictionAcrossRail`, its profile for a
    :class:`FrictionAcrossProfile`, else ``friction`` itself."""
    if isinstance(friction, FrictionAcrossRail):
        return friction.at(contact_angle)
    if isinstance(friction, FrictionAcrossProfile):
        if y_rail is None:
            raise InputError("mu_profile: the patch's rail profile coordinate is needed")
        return friction.at_patch(y_rail, contact_angle)
    return friction


def friction_summary(friction: Friction) -> dict:
    """The friction law of a case as plain data (``--json``): law name and its parameters (SI)."""
    law = getattr(friction, "law", None)
    profile = getattr(friction, "profile", None)
    if isinstance(law, TemperatureLaw):
        return {"law": law.kind, "mu_reference": law.reference, "t_ref": law.t_ref, "d_mu": law.d_mu,
                "dt_heat": law.dt_heat, "memory_distance": law.memory_distance,
                "memory_velocity": law.memory_velocity}
    if law is not None:
        return {"law": law.kind, "mu_static": law.static, "mu_kinetic": law.kinetic,
                "terms": [list(term) for term in law.terms],
                "memory_distance": law.memory_distance, "memory_velocity": law.memory_velocity}
    out = {"law": "coulomb", "mu_static": friction.static, "mu_kinetic": friction.kinetic}
    if isinstance(friction, FrictionAcrossRail):
        out["mu_by_angle"] = [[a, mu] for a, mu in zip(friction.angles, friction.values)]
    if profile is not None:
        out["mu_profile"] = [[y, mu] for y, mu in zip(profile.y, profile.mu)]
    if isinstance(friction, FrictionAcrossProfile):
        out["mu_profile"] = [[y, mu] for y, mu in zip(friction.y, friction.values)]
    return out
