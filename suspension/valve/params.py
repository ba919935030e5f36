"""Parameters of the proportional pressure control valve, in SI units.

The values of Table 1 of the seed paper are used as printed. Every value the
paper does not give carries a comment with its source or reasoning; values
marked *calibrated* were fitted once so that the model reproduces the paper's
results (see ``benchmarks/valve_validation.py``) and are otherwise physically
plausible for a valve of this size.

Derived quantities (areas from diameters, sines of angles, transition
pressures) are properties, never stored defaults, so that they cannot drift
from the values they derive from.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from suspension import _validate as v
from suspension.fluid import transition_pressure


def _circle_area(diameter_m: float) -> float:
    return 0.25 * math.pi * diameter_m**2


@dataclass(frozen=True)
class OilParams:
    """Hydraulic oil."""

    density_kg_m3: float = 880.0  # Table 1
    bulk_modulus_Pa: float = 1.8e9  # Table 1, air-free oil
    # ISO VG 32 mineral oil at 40 degC, the usual test-rig oil; only used for the
    # laminar-turbulent transition of the orifices.
    kinematic_viscosity_m2_s: float = 32e-6
    # Free air at atmospheric pressure. 0.1-1 % is the range quoted for
    # industrial circuits (Merritt, Hydraulic Control Systems, sec. 2.6); 0.2 %
    # is a well-deaerated rig. Sets the rule for pressures below tank.
    entrained_air_fraction: float = 0.002
    # The pilot chambers are compressed in milliseconds: adiabatic air.
    air_polytropic_index: float = 1.4
    # Critical Reynolds number of a sharp-edged orifice (Simscape's default, 12).
    critical_reynolds: float = 12.0

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "density_kg_m3": (v.positive,),
                "bulk_modulus_Pa": (v.positive,),
                "kinematic_viscosity_m2_s": (v.positive,),
                "entrained_air_fraction": (v.in_range, 0.0, 0.2),
                "air_polytropic_index": (v.in_range, 1.0, 1.67),
                "critical_reynolds": (v.positive,),
            },
        )

    def dp_cr(self, cd: float, hydraulic_diameter_m: float) -> float:
        """Laminar-turbulent transition pressure of an orifice, Pa."""
        return transition_pressure(
            cd,
            hydraulic_diameter_m,
            self.density_kg_m3,
            self.kinematic_viscosity_m2_s,
            self.critical_reynolds,
        )


@dataclass(frozen=True)
class SolenoidParams:
    """Proportional solenoid: current to the force on the poppet.

    The force that reaches the poppet is ``gain * (i - i_dead)`` for
    ``i > i_dead`` and zero below: the armature's return spring holds a
    preload that the magnetic force must overcome first, and the push pin
    can only push. The coil current lags the commanded current with the
    coil's time constant L/R.
    """

    # *calibrated* to 9.8 MPa at 0.7 A (Fig. 10): 48 N on the 2.5 mm seat plus
    # friction; 70-80 N/A is the class of a pilot-stage proportional solenoid.
    force_gain_N_A: float = 73.0
    # *calibrated*: current that balances the armature return-spring preload.
    # The paper measures a dead zone below 0.05 A (Fig. 10).
    dead_zone_current_A: float = 0.035
    # *calibrated* to the 310 ms settling time of Fig. 5: coil L/R. A proportional
    # solenoid of this size (about 20 ohm, 1.5 H) has 30-100 ms; it is the lag of the
    # current and of the eddy-current build-up of the magnetic force. The benchmark
    # shows that without it the rig settles in about 190 ms, ringing.
    time_constant_s: float = 0.078
    # Rated current range of the coil; the paper tests 0-0.7 A.
    rated_current_A: float = 0.8
    # Coil resistance, not given: the 20 ohm of the class above (with the 78 ms L/R, 1.56 H);
    # its I^2 R is the coil's electrical power.
    coil_resistance_ohm: float = 20.0
    # Width of the smoothing of the dead-zone corner.
    dead_zone_smoothing_A: float = 1e-3

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "force_gain_N_A": (v.positive,),
                "dead_zone_current_A": (v.non_negative,),
                "time_constant_s": (v.positive,),
                "rated_current_A": (v.positive,),
                "coil_resistance_ohm": (v.in_range, 0.1, 1000.0),
                "dead_zone_smoothing_A": (v.positive,),
            },
        )
        if self.dead_zone_current_A >= self.rated_current_A:
            raise ValueError(
                "SolenoidParams.dead_zone_current_A must be below rated_current_A "
                f"({self.rated_current_A}), got {self.dead_zone_current_A}"
            )

    def check_current(self, name: str, current_A: float) -> float:
        """Validate a commanded current against the rated range [0, rated]."""
        return v.in_range(name, current_A, 0.0, self.rated_current_A)


@dataclass(frozen=True)
class FrictionParams:
    """Coulomb friction with pre-sliding (the LuGre model without Stribeck).

    A bristle deflection ``z`` obeys ``dz/dt = v - |v| z / z_ss`` and the force
    is ``sigma0 z + sigma1 dz/dt`` with ``sigma0 = F_c / z_ss``. Unlike a
    ``tanh(v)`` law, its force does not vanish when the motion stops, so a slow
    ramp up and down shows a rate-independent hysteresis of ``2 F_c`` in force:
    the measured hysteresis of Fig. 10.
    """

    coulomb_force_N: float
    # Pre-sliding displacement at full friction: 0.1-1 um for lubricated metal
    # contacts (Canudas de Wit et al., IEEE TAC 40(3), 1995).
    presliding_displacement_m: float = 0.2e-6
    # Bristle damping as a fraction of critical damping on the moving mass.
    bristle_damping_ratio: float = 1.0

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "coulomb_force_N": (v.non_negative,),
                "presliding_displacement_m": (v.positive,),
                "bristle_damping_ratio": (v.non_negative,),
            },
        )

    @property
    def stiffness_N_m(self) -> float:
        """Bristle stiffness sigma0, N/m."""
        return self.coulomb_force_N / self.presliding_displacement_m

    def damping_N_s_m(self, mass_kg: float) -> float:
        """Bristle damping sigma1 for a body of ``mass_kg``, N s/m."""
        return 2.0 * self.bristle_damping_ratio * math.sqrt(self.stiffness_N_m * mass_kg)


@dataclass(frozen=True)
class PoppetParams:
    """Conical pilot poppet on its seat, eqs. (3), (13), (25)-(27)."""

    mass_kg: float = 8.1e-5  # Table 1
    seat_area_m2: float = 4.91e-6  # Table 1, "area of poppet port" (2.5 mm)
    half_angle_deg: float = 20.0  # Table 1, "angle of poppet"
    # Viscous damping of poppet and armature in oil: of the order of 1 N s/m for a
    # wet-armature solenoid (squeeze film around the armature).
    damping_N_s_m: float = 1.0
    # Flow coefficient of a conical seat, 0.6-0.8 (Merritt, sec. 3.4).
    discharge_coefficient: float = 0.7
    velocity_coefficient: float = 0.98  # C_v of eq. (27); 0.97-0.99 for sharp edges
    # Jet angle of eq. (26): the jet leaves a conical seat along the cone.
    jet_angle_deg: float = 20.0
    # Lift at the armature's back stop; well above the 10-100 um working lifts.
    max_lift_m: float = 0.3e-3
    # *calibrated*: armature and pin friction, the source of the hysteresis; gives
    # about 2.3 % of full scale (the paper: "under 4.5 %").
    friction: FrictionParams = field(default_factory=lambda: FrictionParams(0.45))

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "mass_kg": (v.positive,),
                "seat_area_m2": (v.positive,),
                "half_angle_deg": (v.in_range, 0.0, 90.0, True, True),
                "damping_N_s_m": (v.non_negative,),
                "discharge_coefficient": (v.in_range, 0.0, 1.0, True),
                "velocity_coefficient": (v.in_range, 0.0, 1.0, True),
                "jet_angle_deg": (v.in_range, 0.0, 90.0),
                "max_lift_m": (v.positive,),
                "friction": (_is(FrictionParams),),
            },
        )

    @property
    def seat_diameter_m(self) -> float:
        """Seat diameter D_p of eq. (13), m."""
        return math.sqrt(4.0 * self.seat_area_m2 / math.pi)

    @property
    def flow_force_coefficient(self) -> float:
        """``2 cos(delta) C_po C_v`` of eqs. (26)-(27), dimensionless."""
        return (
            2.0
            * math.cos(math.radians(self.jet_angle_deg))
            * self.discharge_coefficient
            * self.velocity_coefficient
        )


@dataclass(frozen=True)
class SpoolParams:
    """Main-stage spool with two metering lands, eqs. (1), (2), (10)-(12), (21)-(24)."""

    mass_kg: float = 1.2e-3  # Table 1
    diameter_m: float = 10e-3  # Table 1
    overlap_m: float = 0.2e-3  # Table 1 ("overlap of spool"); land 1's (land2_overlap_m below)
    land1_angle_deg: float = 50.0  # Table 1, theta (supply land)
    land2_angle_deg: float = 40.0  # Table 1, gamma (tank land)
    spring_N_m: float = 6.47e3  # Table 1, feedback spring
    # Chamfer length x of eq. (11), not given: 0.1 mm, a usual fine-metering
    # chamfer for a 10 mm spool.
    chamfer_m: float = 0.1e-3
    # Viscous damping of the spool in its bore: c = mu pi D L / h with mu =
    # 0.028 Pa s, L = 20 mm, h = 5 um gives about 3.5 N s/m.
    damping_N_s_m: float = 3.5
    discharge_coefficient: float = 0.7  # C_d1 = C_d2, sharp-edged metering land
    velocity_coefficient: float = 0.98  # C_v of eqs. (23)-(24)
    # Jet angle of eq. (22): 69 deg for a sharp-edged land (von Mises).
    jet_angle_deg: float = 69.0
    # Stroke each side of centre to the end stops.
    stroke_m: float = 1.0e-3
    friction: FrictionParams = field(default_factory=lambda: FrictionParams(0.5))
    # Overlap of land 2 (control to tank); Table 1 gives one overlap for the spool, so
    # by default the same as land 1's ``overlap_m``.
    land2_overlap_m: float = 0.2e-3
    # Preload of the feedback spring at the centred spool, N (+ pushes the spool towards
    # land 2, as the spring's K x_s does for x_s > 0); Table 1 gives none: 0.
    spring_preload_N: float = 0.0

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "mass_kg": (v.positive,),
                "diameter_m": (v.positive,),
                "overlap_m": (v.non_negative,),
                "land1_angle_deg": (v.in_range, 0.0, 90.0, True, True),
                "land2_angle_deg": (v.in_range, 0.0, 90.0, True, True),
                "spring_N_m": (v.positive,),
                "chamfer_m": (v.non_negative,),
                "damping_N_s_m": (v.non_negative,),
                "discharge_coefficient": (v.in_range, 0.0, 1.0, True),
                "velocity_coefficient": (v.in_range, 0.0, 1.0, True),
                "jet_angle_deg": (v.in_range, 0.0, 90.0),
                "stroke_m": (v.positive,),
                "friction": (_is(FrictionParams),),
                "land2_overlap_m": (v.non_negative,),
                "spring_preload_N": (v.finite,),
            },
        )
        widest = max(self.overlap_m, self.land2_overlap_m)
        if self.stroke_m <= widest + self.chamfer_m:
            raise ValueError(
                "SpoolParams.stroke_m must exceed the larger overlap + chamfer_m "
                f"({widest + self.chamfer_m}), got {self.stroke_m}"
            )

    @property
    def area_m2(self) -> float:
        """End area A_spool on which P5 and P4 act, m^2."""
        return _circle_area(self.diameter_m)

    @property
    def flow_force_coefficient(self) -> float:
        """``2 cos(phi) C_d C_v`` of eqs. (22)-(24), dimensionless."""
        return (
            2.0
            * math.cos(math.radians(self.jet_angle_deg))
            * self.discharge_coefficient
            * self.velocity_coefficient
        )


@dataclass(frozen=True)
class OrificeParams:
    """The fixed orifices of eqs. (4)-(8): diameters (Table 1) and coefficients."""

    supply_diameter_m: float = 0.3e-3  # Table 1, P1 -> P2
    pilot_diameter_m: float = 0.3e-3  # Table 1, P2 -> P5
    feedback_diameter_m: float = 0.3e-3  # Table 1, P3 -> P4
    return_diameter_m: float = 0.7e-3  # Table 1, P6 -> tank
    control_diameter_m: float = 2.5e-3  # Table 1, P3 -> load
    # Short sharp-edged drillings: 0.6-0.8; 0.7 for all.
    discharge_coefficient: float = 0.7

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "supply_diameter_m": (v.positive,),
                "pilot_diameter_m": (v.positive,),
                "feedback_diameter_m": (v.positive,),
                "return_diameter_m": (v.positive,),
                "control_diameter_m": (v.positive,),
                "discharge_coefficient": (v.in_range, 0.0, 1.0, True),
            },
        )


@dataclass(frozen=True)
class ChamberParams:
    """Dead volumes of the valve's chambers at the spool and poppet's zero, m^3.

    Not given by the paper; sized from a 10 mm spool valve body (Fig. 7).
    The pilot chambers are a fraction of a cubic centimetre each.
    """

    supply_m3: float = 3.0e-6  # V1: supply gallery around land 1
    pilot_m3: float = 0.3e-6  # V2: between supply orifice and poppet seat
    control_m3: float = 2.0e-6  # V3: control gallery between the lands
    feedback_end_m3: float = 0.5e-6  # V4: spool end, outlet-pressure side
    pilot_end_m3: float = 0.5e-6  # V5: spool end, pilot side
    poppet_downstream_m3: float = 0.5e-6  # V6: behind the seat, armature side

    def __post_init__(self) -> None:
        v.check_dataclass(self, {f: (v.positive,) for f in self.__dataclass_fields__})


@dataclass(frozen=True)
class ContactParams:
    """Penalty contact at the end stops of spool and poppet.

    A steel-on-steel stop with a stiffness of 1e8 N/m lets the poppet sink 0.5 um
    into its seat under the solenoid's full 50 N; the damping is near critical for
    each body so that a stop neither rings nor sticks.
    """

    stiffness_N_m: float = 1.0e8
    poppet_damping_N_s_m: float = 180.0
    spool_damping_N_s_m: float = 700.0
    # Penetration over which the contact damping is faded in, so that the force
    # is continuous when contact begins.
    damping_fade_m: float = 0.1e-6

    def __post_init__(self) -> None:
        v.check_dataclass(self, {f: (v.positive,) for f in self.__dataclass_fields__})


def _is(kind: type):
    def check(name: str, value: object) -> None:
        if not isinstance(value, kind):
            raise ValueError(f"{name} must be a {kind.__name__}, got {type(value).__name__}")

    return check


@dataclass(frozen=True)
class ValveParams:
    """All parameters of the proportional pressure control valve."""

    oil: OilParams = field(default_factory=OilParams)
    solenoid: SolenoidParams = field(default_factory=SolenoidParams)
    poppet: PoppetParams = field(default_factory=PoppetParams)
    spool: SpoolParams = field(default_factory=SpoolParams)
    orifices: OrificeParams = field(default_factory=OrificeParams)
    chambers: ChamberParams = field(default_factory=ChamberParams)
    contact: ContactParams = field(default_factory=ContactParams)
    # Velocity below which |v| in the friction law is smoothed, m/s. Friction
    # creeps with the time constant z_ss / eps = 200 s at rest: far longer than
    # any experiment, far shorter than nothing.
    friction_velocity_smoothing_m_s: float = 1e-9

    def __post_init__(self) -> None:
        v.check_dataclass(
            self,
            {
                "oil": (_is(OilParams),),
                "solenoid": (_is(SolenoidParams),),
                "poppet": (_is(PoppetParams),),
                "spool": (_is(SpoolParams),),
                "orifices": (_is(OrificeParams),),
                "chambers": (_is(ChamberParams),),
                "contact": (_is(ContactParams),),
                "friction_velocity_smoothing_m_s": (v.positive,),
            },
        )
        a_sp = self.spool.area_m2
        for name in ("feedback_end_m3", "pilot_end_m3"):
            vol = getattr(self.chambers, name)
            if vol <= 2.0 * a_sp * self.spool.stroke_m:
                raise ValueError(
                    f"ChamberParams.{name} must exceed twice the volume the spool sweeps "
                    f"({2.0 * a_sp * self.spool.stroke_m:.3g} m^3), got {vol}"
                )
        for name in ("pilot_m3", "poppet_downstream_m3"):
            vol = getattr(self.chambers, name)
            swept = self.poppet.seat_area_m2 * self.poppet.max_lift_m
            if vol <= 2.0 * swept:
                raise ValueError(
                    f"ChamberParams.{name} must exceed twice the volume the poppet sweeps "
                    f"({2.0 * swept:.3g} m^3), got {vol}"
                )

    @classmethod
    def seed_paper(cls) -> ValveParams:
        """The valve of the seed paper: Table 1 plus the documented choices above."""
        return cls()
