"""The conventional passenger vehicle: a car body on two bogies with two wheelsets each.

:class:`TwoBogieLayout` holds the parameters in the form vehicle data sheets and benchmark
papers give them (per axlebox, per bogie side, heights above the rail top, semi-spacings) and
:meth:`TwoBogieLayout.build` turns them into the seven bodies and the connection elements of a
:class:`~railti.model.vehicle.multibody.Vehicle`:

* primary suspension: one :class:`~railti.model.vehicle.suspension.Bushing` per axlebox (A = bogie
  frame, B = wheelset) at (x_ws, ±primary semi-spacing, primary height);
* secondary suspension: one bushing per bogie side (A = car body, B = bogie) at
  (x_bogie, ±secondary semi-spacing, secondary height), with the air-spring bending stiffness
  about x and y;
* an anti-roll bar per bogie (roll moment between car body and bogie frame);
* a lateral bump stop per bogie (free play, then a stiffness), at the secondary height;
* optional yaw dampers: longitudinal :class:`~railti.model.vehicle.suspension.LineDamper` per bogie
  side between bogie frame and car body, with series stiffness.

With ``preload`` the vertical springs carry the static weight at the design position (the
spring lengths of a real vehicle are made so): per axlebox (m_c/8 + m_b/4)·g, per secondary
spring m_c/4·g. Without it the design heights are those of unloaded springs.

Vehicle coordinates: x forward from the car-body centre, y left, z up from the rail top. The
leading bogie is at +x; wheelsets are numbered from the front.
"""

from __future__ import annotations

from dataclasses import dataclass

from railti.errors import InputError
from railti.model.vehicle.rigid_body import GRAVITY
from railti.model.vehicle.suspension import Bushing, LineDamper, anti_roll_bar, bump_stop
from railti.model.vehicle.multibody import BodySpec, Resistance, Vehicle


@dataclass(frozen=True)
class BodyData:
    mass: float                 # kg
    inertia: tuple              # (Ixx, Iyy, Izz) or 3×3 [kg m²]
    cog_height: float           # m above rail top


@dataclass(frozen=True)
class YawDamperData:
    damping: float              # N s/m
    series_stiffness: float | None
    lateral_semi_spacing: float  # m
    height: float               # m
    length: float               # m, along x, from the bogie end towards the car-body centre


MAX_SPEED = 150.0  # m/s, the fastest running speed of a railti vehicle (540 km/h)
# the bogies (label, sign of x) and, per bogie, its wheelsets (sign of x from its centre)
_BOGIES = (("front", 1.0), ("rear", -1.0))
_AXLES = (1.0, -1.0)


@dataclass(frozen=True)
class TwoBogieLayout:
    name: str
    car_body: BodyData
    bogie: BodyData
    wheelset: BodyData
    rolling_radius: float                   # m
    bogie_semi_spacing: float               # m, car-body centre to bogie centre
    wheelset_semi_spacing: float            # m, bogie centre to axle (semi-wheelbase)
    primary_stiffness: tuple                # N/m per axlebox (kx, ky, kz)
    primary_damping: tuple                  # N s/m per axlebox
    primary_semi_spacing: float             # m, lateral
    primary_height: float                   # m
    secondary_stiffness: tuple              # N/m per bogie side
    secondary_damping: tuple                # N s/m per bogie side
    secondary_semi_spacing: float           # m
    secondary_height: float                 # m
    secondary_bending_stiffness: float = 0.0  # N m/rad per spring, about x and y
    anti_roll_stiffness: float = 0.0        # N m/rad per bogie
    bump_stop_clearance: float = 0.0        # m
    bump_stop_stiffness: float = 0.0        # N/m (0: no bump stop)
    yaw_dampers: tuple = ()                 # YawDamperData, per bogie side
    preload: bool = True
    resistance: Resistance | None = None
    reference: str = ""

    n_wheelsets = len(_BOGIES) * len(_AXLES)    # numbered 1 … n from the front

    def __post_init__(self):
        if not self.rolling_radius > 0.0:
            raise InputError(f"{self.name}: rolling radius must be > 0 m")
        if not self.bogie_semi_spacing > self.wheelset_semi_spacing > 0.0:
            raise InputError(f"{self.name}: need bogie semi-spacing > wheelset semi-spacing > 0 m")

    def build(self, *, speed: float, path=None, traction="balance", gravity: float = GRAVITY,
              start: float = 0.0, vehicle_type: type = Vehicle) -> Vehicle:
        """The :class:`Vehicle` of this layout running at ``speed`` [m/s] on ``path``, its
        car-body centre at arc length ``start`` [m] at t = 0 (``vehicle_type``: Vehicle or a
        subclass with its constructor)."""
        g = gravity
        c, b, w = self.car_body, self.bogie, self.wheelset
        bodies = [BodySpec("car_body", "car_body", c.mass, c.inertia, (0.0, 0.0, c.cog_height))]
        elements = []
        pre_sec = c.mass * g / 4.0 if self.preload else 0.0
        pre_pri = (c.mass / 8.0 + b.mass / 4.0) * g if self.preload else 0.0
        for k, (label, sign) in enumerate(_BOGIES):
            xb = sign * self.bogie_semi_spacing
            ib = len(bodies)
            bodies.append(BodySpec(f"bogie_{label}", "bogie", b.mass, b.inertia, (xb, 0.0, b.cog_height)))
            for side, ys in (("left", 1.0), ("right", -1.0)):
                elements.append(Bushing(
                    f"secondary_{label}_{side}", 0, ib,
                    (xb, ys * self.secondary_semi_spacing, self.secondary_height),
                    stiffness=tuple(self.secondary_stiffness), damping=tuple(self.secondary_damping),
                    rotational_stiffness=(self.secondary_bending_stiffness, self.secondary_bending_stiffness, 0.0),
                    preload=(0.0, 0.0, -pre_sec)))
            if self.anti_roll_stiffness > 0.0:
                elements.append(anti_roll_bar(f"anti_roll_bar_{label}", 0, ib,
                                              (xb, 0.0, self.secondary_height), self.anti_roll_stiffness))
            if self.bump_stop_stiffness > 0.0:
                elements.append(bump_stop(f"lateral_bump_stop_{label}", 0, ib,
                                          (xb, 0.0, self.secondary_height), axis=1,
                                          clearance=self.bump_stop_clearance,
                                          stiffness=self.bump_stop_stiffness))
            for j, yd in enumerate(self.yaw_dampers):
                for side, ys in (("left", 1.0), ("right", -1.0)):
                    p_bogie = (xb, ys * yd.lateral_semi_spacing, yd.height)
                    p_body = (xb - sign * yd.length, ys * yd.lateral_semi_spacing, yd.height)
                    elements.append(LineDamper(f"yaw_damper_{label}_{side}_{j}", 0, ib, p_body, p_bogie,
                                               yd.damping, yd.series_stiffness))
            for a, xs in enumerate(_AXLES):
                xw = xb + xs * self.wheelset_semi_spacing
                iw = len(bodies)
                number = len(_AXLES) * k + a + 1
                bodies.append(BodySpec(f"wheelset_{number}", "wheelset", w.mass, w.inertia,
                                       (xw, 0.0, self.rolling_radius), rolling_radius=self.rolling_radius,
                                       parent=f"bogie_{label}"))
                for side, ys in (("left", 1.0), ("right", -1.0)):
                    elements.append(Bushing(
                        f"primary_{number}_{side}", ib, iw,
                        (xw, ys * self.primary_semi_spacing, self.primary_height),
                        stiffness=tuple(self.primary_stiffness), damping=tuple(self.primary_damping),
                        preload=(0.0, 0.0, -pre_pri)))
        return vehicle_type(bodies, elements, speed=speed, path=path, resistance=self.resistance,
                            traction=traction, gravity=gravity, name=self.name, start=start)

    def total_mass(self) -> float:
        return self.car_body.mass + len(_BOGIES) * self.bogie.mass + self.n_wheelsets * self.wheelset.mass
