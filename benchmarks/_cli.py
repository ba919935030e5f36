"""What every benchmark's command line shares: its options and its JSON output."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from suspension.outputs import check_output_args, write_text_atomic


def parser(doc: str, plots_help: str) -> argparse.ArgumentParser:
    """``--json OUT`` and ``--plots DIR``, with the module's docstring as help."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--json", type=Path, help="write the figures to this JSON file")
    ap.add_argument("--plots", type=Path, help=plots_help)
    return ap


def parse_args(ap: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """``ap.parse_args(argv)`` with every output option checked before the run
    (:func:`suspension.outputs.check_output_args`)."""
    return check_output_args(ap, ap.parse_args(argv))


def write_json(path: Path | None, result: dict) -> None:
    """Write ``result`` to ``path`` atomically (folders made as needed), if one was given."""
    if path is None:
        return
    write_text_atomic(path, json.dumps(result, indent=2))
    print(f"wrote {path}")
