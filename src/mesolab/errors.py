"""Exceptions shared by every mesolab subpackage.

The command line maps :class:`InputError` to exit status 2 with a one-line message
(no traceback); anything else is an internal failure (exit status 1).
"""

from __future__ import annotations


class MesolabError(Exception):
    """Base class of all mesolab errors."""


class InputError(MesolabError, ValueError):
    """Bad user input: a parameter out of range, an unreadable file, an unknown key.

    The message is one line that names the parameter, what was expected and what was
    got, e.g. ``specimen.cell must be > 0 m (got -0.001)``.
    """


def require(condition: bool, message: str) -> None:
    """Raise :class:`InputError` with ``message`` unless ``condition`` holds."""
    if not condition:
        raise InputError(message)
