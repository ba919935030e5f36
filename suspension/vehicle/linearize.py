"""Linearisation of the coupled plant around its equilibrium, for controller design."""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from suspension.vehicle.layout import N_OUTPUTS, OUTPUT_UNITS, Y
from suspension.vehicle.plant import N_INPUTS, N_PLANT_STATES, U, state_names
from suspension.vehicle.plant_model import Equilibrium, Plant

#: Input names of the linear model, with units.
INPUT_NAMES = ["current_A", "road_m", "road_rate_m_s"]
#: Typical input magnitudes, for the difference steps.
INPUT_SCALE = np.array([1e-2, 1e-4, 1e-3])


@dataclass(frozen=True)
class LinearPlant:
    """The four matrices of the linearised plant and the point they hold at."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    equilibrium: Equilibrium

    def state_space(self) -> control.StateSpace:
        """As a python-control ``StateSpace`` with named states, inputs and outputs."""
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            states=state_names(),
            inputs=INPUT_NAMES,
            outputs=[f"{m.name.lower()}_{_unit_tag(OUTPUT_UNITS[m.name])}" for m in Y],
            name="quarter_car_plant",
        )

    def road_transmissibility(self, frequency_Hz: np.ndarray, output: Y) -> np.ndarray:
        """Complex gain from road elevation to ``output`` at ``frequency_Hz``.

        The road enters as elevation and rate together (the tyre's damper
        sees the rate), so the gain is ``C (jw - A)^-1 (B_z + jw B_dz) + D_z + jw D_dz``.
        """
        f = np.atleast_1d(np.asarray(frequency_Hz, dtype=float))
        out = np.empty(f.size, dtype=complex)
        eye = np.eye(self.A.shape[0])
        for k, fk in enumerate(f):
            jw = 2j * np.pi * fk
            b = self.B[:, U.ROAD] + jw * self.B[:, U.ROAD_RATE]
            d = self.D[:, U.ROAD] + jw * self.D[:, U.ROAD_RATE]
            x = np.linalg.solve(jw * eye - self.A, b)
            out[k] = (self.C @ x + d)[output]
        return out


def _unit_tag(unit: str) -> str:
    return unit.replace("/", "_").replace("^", "").replace(" ", "")


def linearize(plant: Plant, equilibrium: Equilibrium | None = None) -> LinearPlant:
    """Jacobians of the plant's right-hand side and outputs at an equilibrium.

    Central differences of the compiled functions, each state and input
    perturbed by ``1e-4`` of its typical size (:attr:`Plant.scale`), small
    enough for the valve's micrometre-scale poppet and large enough above
    round-off for the megapascal pressures.
    """
    eq = plant.equilibrium() if equilibrium is None else equilibrium
    y0, u0 = eq.state, eq.inputs
    A = np.empty((N_PLANT_STATES, N_PLANT_STATES))
    C = np.empty((N_OUTPUTS, N_PLANT_STATES))
    B = np.empty((N_PLANT_STATES, N_INPUTS))
    D = np.empty((N_OUTPUTS, N_INPUTS))
    for j in range(N_PLANT_STATES):
        h = 1e-4 * plant.scale[j]
        yp, ym = y0.copy(), y0.copy()
        yp[j] += h
        ym[j] -= h
        A[:, j] = (plant.rhs(yp, u0) - plant.rhs(ym, u0)) / (2 * h)
        C[:, j] = (plant.outputs(yp, u0) - plant.outputs(ym, u0)) / (2 * h)
    for j in range(N_INPUTS):
        h = 1e-4 * INPUT_SCALE[j]
        up, um = u0.copy(), u0.copy()
        up[j] += h
        um[j] -= h
        B[:, j] = (plant.rhs(y0, up) - plant.rhs(y0, um)) / (2 * h)
        D[:, j] = (plant.outputs(y0, up) - plant.outputs(y0, um)) / (2 * h)
    return LinearPlant(A, B, C, D, eq)
