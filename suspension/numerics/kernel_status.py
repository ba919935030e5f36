"""Status rows of the compiled kernels: which car failed, at which signal, when.

Every kernel (:mod:`~suspension.vehicle.integrator`, :mod:`~suspension.reduced.plant`,
:mod:`~suspension.numerics.rk4`) keeps one row ``[code, signal index, time]`` per car;
a car with a nonzero code is skipped until it is reset.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Above this pressure anywhere the state has left physics: the relief is 10.5 MPa.
MAX_PRESSURE_PA = 50e6
#: Below this gauge pressure (vacuum is -0.101 MPa) the state has left physics.
MIN_PRESSURE_PA = -0.2e6

#: Status codes of a car.
STATUS_OK = 0
STATUS_NON_FINITE = 1
STATUS_PRESSURE_RANGE = 2
STATUS_MECHANICAL_RANGE = 3
STATUS_STEP_ERROR = 4


#: Columns of the status array.
STATUS_CODE, STATUS_SIGNAL, STATUS_TIME = 0, 1, 2


@njit(cache=True)
def set_status(status: np.ndarray, code: int, signal: int, time_s: float) -> None:
    """Record a car's failure in its status row ``[code, signal, time]``."""
    status[STATUS_CODE] = code
    status[STATUS_SIGNAL] = signal
    status[STATUS_TIME] = time_s


def empty_status(n_cars: int) -> np.ndarray:
    """A status array with every car OK."""
    s = np.zeros((n_cars, 3))
    s[:, STATUS_SIGNAL] = -1
    return s


def describe_status(row: np.ndarray, names: list[str]) -> str:
    """Human-readable text of one car's status row; ``names`` are its model's state slots."""
    code, sig, t = int(row[STATUS_CODE]), int(row[STATUS_SIGNAL]), float(row[STATUS_TIME])
    if code == STATUS_OK:
        return "ok"
    what = names[sig] if 0 <= sig < len(names) else "the step matrix (singular)"
    kind = {
        STATUS_NON_FINITE: "is not finite",
        STATUS_PRESSURE_RANGE: "left the physical pressure range",
        STATUS_MECHANICAL_RANGE: "left its travel or speed range",
        STATUS_STEP_ERROR: "could not be integrated to the step tolerance",
    }.get(code, f"failed (code {code})")
    return f"{what} {kind} at t = {t:.6g} s"
