"""Index enumerations for the flat arrays that compiled kernels read.

numba compiles a function once for arrays of float64; parameters and states
therefore travel as flat arrays, and these IntEnums name their slots so that
no kernel indexes by a bare number. Members count from zero in the order they
are written.
"""

from __future__ import annotations

from enum import IntEnum


class ZeroBasedEnum(IntEnum):
    """IntEnum whose ``auto()`` values count 0, 1, 2, ..."""

    @staticmethod
    def _generate_next_value_(name: str, start: int, count: int, last_values: list) -> int:
        return count
