"""The tested lock: the exact package versions of the last green CI, written and compared.

Run: ``python -m benchmarks.tested_requirements --write`` in the virtual environment of a
green run (``.ci/run`` builds one; so does the README's install in a new one) writes
``requirements/tested.txt`` (``pip freeze`` without the project itself, behind a header
that says where it came from); ``--diff`` prints what the environment it runs in has
otherwise (exit 1 if anything). To reproduce the README's figures exactly::

    pip install -e ".[dev]" -c requirements/tested.txt
"""

from __future__ import annotations

import argparse
import platform
import subprocess
import sys
from datetime import date
from pathlib import Path

LOCK = Path(__file__).resolve().parent.parent / "requirements" / "tested.txt"


def frozen() -> list[str]:
    """``pip freeze`` of this interpreter's environment, the editable project left out."""
    out = subprocess.run([sys.executable, "-m", "pip", "freeze", "--exclude-editable"],
                         check=True, capture_output=True, text=True).stdout  # fmt: skip
    return sorted((ln.strip() for ln in out.splitlines() if ln.strip() and "==" in ln),
                  key=str.lower)  # fmt: skip


def _pins(lines: list[str]) -> dict[str, str]:
    pins = {}
    for ln in lines:
        ln = ln.split("#")[0].strip()
        if "==" in ln:
            name, ver = ln.split("==", 1)
            pins[name.strip().lower().replace("_", "-")] = ver.strip()
    return pins


def diff(lock: Path = LOCK) -> list[str]:
    """What this environment has that the lock does not, or at another version."""
    want = _pins(lock.read_text().splitlines()) if lock.exists() else {}
    have = _pins(frozen())
    out = [f"{n}: tested {want[n]}, here {have.get(n, 'not installed')}"
           for n in sorted(want) if have.get(n) != want[n]]  # fmt: skip
    out += [f"{n}: here {have[n]}, not in the tested lock" for n in sorted(set(have) - set(want))]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks.tested_requirements",
                                 description=__doc__.split("\n\n")[0])  # fmt: skip
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help=f"write {LOCK.name}")
    mode.add_argument("--diff", action="store_true", help="print what differs from it")
    args = ap.parse_args(argv)
    if args.write:
        LOCK.parent.mkdir(exist_ok=True)
        head = [
            f"# The environment of a green run of the README's test command ({date.today()},",
            f"# Python {platform.python_version()}, {platform.machine()}), written by",
            "# python -m benchmarks.tested_requirements --write. Reproduce the README's",
            '# figures exactly: pip install -e ".[dev]" -c requirements/tested.txt',
        ]
        LOCK.write_text("\n".join(head + frozen()) + "\n")
        print(f"wrote {LOCK}")
        return 0
    found = diff()
    for ln in found:
        print(ln)
    print(f"tested_requirements: {len(found)} package(s) differ from {LOCK.name}"
          if found else f"tested_requirements: this environment is {LOCK.name}")  # fmt: skip
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
