"""The coupled plant as an object: equilibrium, reference simulation, labelled results."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from suspension.numerics.newton import newton_solve
from suspension.numerics.reference_solver import solve_stiff
from suspension.numerics.trajectory import Trajectory
from suspension.rig.test_rig import RigParams, ValveTestRig, steady_state
from suspension.road import Flat, Road
from suspension.valve.current_profile import CurrentProfile
from suspension.valve.model import VX, bulk_modulus, chamber_volumes
from suspension.vehicle.corner import PlantParams
from suspension.vehicle.corner_physics import cylinder_bulk_modulus
from suspension.vehicle.layout import N_OUTPUTS, OUTPUT_UNITS, PP, Y, pack_plant_params
from suspension.vehicle.plant import (
    N_INPUTS,
    N_PLANT_STATES,
    U,
    X,
    plant_outputs,
    plant_rhs,
    plant_state_scale,
)
from suspension.vehicle.plant_jacobian import plant_jacobian

CurrentCommand = float | CurrentProfile | Callable[[float], float]


@dataclass(frozen=True)
class Equilibrium:
    """Static equilibrium of the plant on a level road."""

    state: np.ndarray
    current_A: float
    strut_pressure_Pa: float

    @property
    def inputs(self) -> np.ndarray:
        """The input vector that holds it: the static current, a level road."""
        u = np.zeros(N_INPUTS)
        u[U.CURRENT] = self.current_A
        return u


class Plant:
    """Valve + strut + quarter car, solved with the reference solver.

    Parameters
    ----------
    params : PlantParams, optional
        The seed valve in a mid-size car's corner by default.
    valve_connected : bool
        False blocks the valve's control port: the strut is then a sealed
        gas spring with its damper (the passive reference of the 2-6 Hz claim).
    """

    def __init__(self, params: PlantParams | None = None, *, valve_connected: bool = True) -> None:
        self.params = params if params is not None else PlantParams.default()
        self.vp, self.pp = pack_plant_params(self.params)
        self.pp[PP.VALVE_CONNECTED] = 1.0 if valve_connected else 0.0
        self.valve_connected = valve_connected
        self.scale = plant_state_scale()
        self._equilibrium: Equilibrium | None = None

    # --- pure evaluations ------------------------------------------------------------

    def rhs(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``dy/dt`` at state ``y`` and input ``u`` (slots :class:`~suspension.vehicle.plant.U`)."""
        dy = np.empty(N_PLANT_STATES)
        plant_rhs(y, u, self.vp, self.pp, dy)
        return dy

    def jacobian(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Analytic ``d rhs / d y`` (:func:`~suspension.vehicle.plant_jacobian.plant_jacobian`)."""
        J = np.empty((N_PLANT_STATES, N_PLANT_STATES))
        plant_jacobian(y, u, self.vp, self.pp, J)
        return J

    def outputs(self, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Measured outputs (slots :class:`~suspension.vehicle.layout.Y`)."""
        out = np.empty(N_OUTPUTS)
        plant_outputs(y, u, self.vp, self.pp, out)
        return out

    # --- equilibrium -----------------------------------------------------------------

    def equilibrium(self, rig_state: np.ndarray | None = None) -> Equilibrium:
        """Static equilibrium on a level road, car levelled (zero travel), spool centred.

        The strut pressure carries the sprung weight; the unknown current is
        the one whose pilot pressure holds it. Newton's method on the full
        right-hand side with the spool position fixed at its centre and the
        current as the unknown in its place. The valve's part of the first
        guess is its steady state on the test rig near the static pressure,
        solved here unless ``rig_state`` (a rig state of this valve, e.g. at
        5 MPa) is given. Cached.
        """
        if self._equilibrium is not None:
            return self._equilibrium
        if self.params.supply.kind == "accumulator":
            # No steady state of its own (it cycles): the car starts with the accumulator
            # just charged to its cut-out pressure and the pump unloaded.
            rest = Plant(replace(self.params, supply=self.params.supply.at_rest()),
                         valve_connected=self.valve_connected).equilibrium(rig_state)  # fmt: skip
            y = rest.state.copy()
            y[X.SUPPLY_LOADED] = 0.0
            self._equilibrium = Equilibrium(y, rest.current_A, rest.strut_pressure_Pa)
            return self._equilibrium
        p_static = self.params.static_pressure_Pa
        y = self._equilibrium_guess(p_static, rig_state)
        w = self._residual_weights(y)
        n = X.SUPPLY_LOADED  # the unknowns: every slot but the unloading valve's (held)

        def unpack(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            yy = y.copy()
            yy[:n] = z
            yy[VX.X_S] = 0.0
            u = np.zeros(N_INPUTS)
            u[U.CURRENT] = z[VX.X_S]
            return yy, u

        def residual(z: np.ndarray) -> np.ndarray:
            yy, u = unpack(z)
            return self.rhs(yy, u)[:n] * w[:n]

        z0 = y[:n].copy()
        z0[VX.X_S] = y[VX.I_SOL]
        scale = self.scale[:n].copy()
        scale[VX.X_S] = 1e-2
        z = newton_solve(residual, z0, scale, what="plant equilibrium")
        yy, u = unpack(z)
        self._equilibrium = Equilibrium(yy, float(u[U.CURRENT]), float(yy[X.P_CYL]))
        return self._equilibrium

    def _equilibrium_guess(self, p_static: float, y_rig: np.ndarray | None = None) -> np.ndarray:
        # The guess picks the equilibrium: at rest the poppet's friction bristle may hold any
        # deflection inside its stick band, so the static current is a continuum over it
        # (from a blocked-port settle of the valve instead of the rig's steady state, Newton
        # lands 0.4-5.7 mA away). The rig's steady state is the guess the car is defined by.
        if y_rig is None:
            sol = self.params.valve.solenoid
            rig = ValveTestRig(RigParams(valve=self.params.valve, supply=self.params.supply))
            i_guess = sol.dead_zone_current_A + p_static * self.params.valve.poppet.seat_area_m2 / (
                sol.force_gain_N_A
            )
            y_rig = steady_state(rig, min(i_guess, sol.rated_current_A))
        y = np.zeros(N_PLANT_STATES)
        y[: VX.P6 + 1] = y_rig[: VX.P6 + 1]
        y[VX.X_S] = 0.0
        y[[VX.P2, VX.P3, VX.P4, VX.P5]] = p_static
        y[X.P_CYL] = p_static
        y[X.V_GAS] = self.params.strut.gas_volume_at(p_static)
        return y

    def _residual_weights(self, y: np.ndarray) -> np.ndarray:
        """Weights that make 1 the tolerance of each equation (see newton_solve)."""
        q_tol = 1e-10 * self.params.supply.pump_flow_m3_s
        w = np.empty(N_PLANT_STATES)
        w[VX.I_SOL] = 1e9
        w[[VX.X_P, VX.X_S, VX.Z_P, VX.Z_S]] = 1e9
        w[VX.V_P] = self.params.valve.poppet.mass_kg / 1e-6
        w[VX.V_S] = self.params.valve.spool.mass_kg / 1e-6
        vol = np.empty(6)
        chamber_volumes(y, self.vp, vol)
        for k, slot in enumerate((VX.P1, VX.P2, VX.P3, VX.P4, VX.P5, VX.P6)):
            w[slot] = vol[k] / bulk_modulus(y[slot], self.vp) / q_tol
        w[X.P_CYL] = (
            self.params.strut.cylinder_volume_m3
            / cylinder_bulk_modulus(y[X.P_CYL], self.vp, self.pp)
            / q_tol
        )
        w[X.V_GAS] = 1.0 / q_tol
        w[[X.Z_BODY, X.Z_WHEEL]] = 1e9
        w[X.V_BODY] = self.params.car.sprung_mass_kg / 1e-4
        w[X.V_WHEEL] = self.params.car.unsprung_mass_kg / 1e-4
        w[X.SUPPLY_LOADED] = 1.0
        return w

    # --- simulation ------------------------------------------------------------------

    def simulate(
        self,
        road: Road | None,
        t_eval_s: np.ndarray,
        current: CurrentCommand | None = None,
        y0: np.ndarray | None = None,
        *,
        rtol: float = 1e-6,
        max_step_s: float = np.inf,
    ) -> PlantTrajectory:
        """Reference solve over a road with a current command.

        Parameters
        ----------
        road : Road or None
            The road under the tyre; level if None.
        t_eval_s : ndarray
            Output times, s.
        current : float, CurrentProfile or callable, optional
            Commanded current; the equilibrium current by default.
        y0 : ndarray, optional
            Initial state; the equilibrium by default.
        """
        if self.params.supply.kind == "accumulator":
            raise ValueError(
                "Plant.simulate: the reference solve does not switch the supply's unloading "
                "valve; run an accumulator supply on the compiled kernel (suspension.simulator)"
            )
        road = road if road is not None else Flat()
        eq = self.equilibrium()
        sol = self.params.valve.solenoid
        if current is None:
            current = eq.current_A
        if isinstance(current, CurrentProfile):
            current.check_rated(sol)
            breaks = current.breakpoints_s
            cmd = current
        elif callable(current):
            breaks = ()
            cmd = current
        else:
            c = sol.check_current("current", current)
            breaks = ()

            def cmd(_t: float) -> float:
                return c

        y0 = eq.state.copy() if y0 is None else np.asarray(y0, dtype=float)
        t_eval_s = np.asarray(t_eval_s, dtype=float)
        u = np.zeros(N_INPUTS)

        def inputs(t: float) -> np.ndarray:
            u[U.CURRENT] = cmd(t)
            u[U.ROAD] = road.elevation(t)
            u[U.ROAD_RATE] = road.rate(t)
            return u

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            return self.rhs(y, inputs(t))

        def jac(t: float, y: np.ndarray) -> np.ndarray:
            return self.jacobian(y, inputs(t))

        states = solve_stiff(
            fun,
            y0,
            t_eval_s,
            self.scale,
            breakpoints=(*breaks, *road.breakpoints_s),
            rtol=rtol,
            max_step=max_step_s,
            jac=jac,
        )
        currents = np.array([cmd(t) for t in t_eval_s])
        return PlantTrajectory.build(self, t_eval_s, states, currents, road)


@dataclass(frozen=True)
class PlantTrajectory:
    """A plant solution: raw states and named output signals with units."""

    states: np.ndarray
    trajectory: Trajectory

    @classmethod
    def build(
        cls, plant: Plant, t: np.ndarray, states: np.ndarray, currents: np.ndarray, road: Road
    ) -> PlantTrajectory:
        z_r = np.asarray(road.elevation(t), dtype=float) * np.ones_like(t)
        dz_r = np.asarray(road.rate(t), dtype=float) * np.ones_like(t)
        out = np.empty((N_OUTPUTS, t.size))
        u = np.zeros(N_INPUTS)
        for k in range(t.size):
            u[U.CURRENT], u[U.ROAD], u[U.ROAD_RATE] = currents[k], z_r[k], dz_r[k]
            out[:, k] = plant.outputs(states[:, k], u)
        sig = {m.name.lower(): out[m] for m in Y}
        units = {m.name.lower(): OUTPUT_UNITS[m.name] for m in Y}
        extra = {
            "current_cmd": (currents, "A"),
            "road": (z_r, "m"),
            "road_rate": (dz_r, "m/s"),
            "body_position": (states[X.Z_BODY], "m"),
            "wheel_position": (states[X.Z_WHEEL], "m"),
            "spool_displacement": (states[VX.X_S], "m"),
            "control_pressure": (states[VX.P3], "Pa"),
            "pilot_pressure": (states[VX.P2], "Pa"),
        }
        for name, (arr, unit) in extra.items():
            sig[name] = arr
            units[name] = unit
        return cls(states, Trajectory(t, sig, units))

    def __getitem__(self, name: str) -> np.ndarray:
        return self.trajectory[name]

    @property
    def time_s(self) -> np.ndarray:
        return self.trajectory.time_s
