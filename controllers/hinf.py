"""H-infinity control: not written yet; this module only says whether it could be.

python-control's ``hinfsyn`` needs slycot, which is not installed here (an
optional extra, ``pip install -e ".[hinf]"``). Until a controller is written
and tested against it, ``benchmarks.ride_comfort`` leaves H-infinity out and
says why (:func:`skip_message`).
"""

from __future__ import annotations


def hinf_available() -> bool:
    """True if slycot (which ``control.hinfsyn`` calls) can be imported."""
    try:
        import slycot  # noqa: F401
    except ImportError:
        return False
    return True


def skip_message() -> str:
    """Why the benchmark has no H-infinity controller."""
    if not hinf_available():
        return "H-infinity skipped: control.hinfsyn needs slycot (pip install -e '.[hinf]')"
    return "H-infinity skipped: slycot is installed, but the controller is not written yet"
