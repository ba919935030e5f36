"""A CLI's ``main(argv)`` as a bad-input case: its exit status and its stderr kept."""

from __future__ import annotations

import contextlib
import importlib
import io


class CliError(Exception):
    """A CLI that exited: ``code`` its status, the message its stderr."""

    def __init__(self, code, message: str) -> None:
        super().__init__(message)
        self.code = code


def cli(module: str, *argv: str):
    """A call of ``module``'s main with ``argv``: raises :class:`CliError` when it exits."""

    def call():
        main = importlib.import_module(module).main
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                main(list(argv))
            except SystemExit as e:
                raise CliError(e.code, err.getvalue()) from None

    return call
