"""Where a command writes its results: checked before it runs, written whole or not at all.

:func:`prepare_output` makes the place ready before a long run starts, or says why a file
or folder could not be written there (under a file, a file where a folder is wanted, a
read-only place), so that a command refuses at once instead of failing after the run.
:func:`write_text_atomic` and :func:`write_bytes_atomic` write through a temporary file in
the same folder and a rename: a run killed mid-write leaves the old file or none, never a
half-written one (a 0-byte report.html beside a valid results.json).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

#: The output options of the command lines and what each names.
OUTPUT_KINDS = {"json": "file", "plots": "folder", "out": "folder"}


def prepare_output(path: Path | str, kind: str) -> str | None:
    """Make ready to write ``path`` as a ``kind`` ("file" or "folder"); why not, or None.

    Makes the folder (``path`` itself, or a file's parent) and writes and removes a
    probe file in it, so that what is refused is what would fail: a path under a
    file, a file where a folder is wanted (or the reverse), a read-only or full place.
    """
    if kind not in ("file", "folder"):
        raise ValueError(f"kind must be 'file' or 'folder', got {kind!r}")
    p = Path(path)
    if kind == "folder" and p.exists() and not p.is_dir():
        return f"{p} is a file, not a folder"
    if kind == "file" and p.is_dir():
        return f"{p} is a folder, not a file"
    folder = p if kind == "folder" else p.parent
    ancestor = folder
    while not ancestor.exists() and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        return f"{ancestor} is a file, so {p} cannot be made under it"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as e:
        return f"{folder} cannot be written ({e.strerror or e})"
    return None


def check_output_args(ap: argparse.ArgumentParser, args: argparse.Namespace,
                      kinds: dict[str, str] = OUTPUT_KINDS) -> argparse.Namespace:  # fmt: skip
    """``args`` with every output option given (``--json``, ``--plots``, ``--out``) made
    ready by :func:`prepare_output`; one that cannot be written is ``ap.error`` naming it
    (exit 2) before anything runs, not a failure after the run."""
    for name, kind in kinds.items():
        path = getattr(args, name, None)
        if isinstance(path, Path):
            problem = prepare_output(path, kind)
            if problem:
                ap.error(f"--{name} {path}: {problem}")
    return args


def write_bytes_atomic(path: Path | str, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file beside it and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text_atomic(path: Path | str, text: str) -> None:
    """:func:`write_bytes_atomic` of ``text`` in UTF-8."""
    write_bytes_atomic(path, text.encode("utf-8"))
