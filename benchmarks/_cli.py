"""What every benchmark's command line shares: its options and its JSON output."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def parser(doc: str, plots_help: str) -> argparse.ArgumentParser:
    """``--json OUT`` and ``--plots DIR``, with the module's docstring as help."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument("--plots", type=Path, help=plots_help)
    return ap


def write_json(path: Path | None, result: dict) -> None:
    """Write ``result`` to ``path`` (folders made as needed), if a path was given."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2))
    print(f"wrote {path}")
