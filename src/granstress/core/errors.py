"""Named exception classes of granstress.

Every error raised on bad input carries the name of the offending field so that
the command line can print a one-line message such as
``contacts[2].normal: must not be the zero vector``.
"""

from __future__ import annotations


class GranstressError(Exception):
    """Base class of every error raised by granstress."""


class InputError(GranstressError, ValueError):
    """Malformed or inconsistent input.

    Parameters
    ----------
    field : str
        Dotted path of the offending field (``"contacts[3].offset"``), or ``""``.
    message : str
        What is wrong with it.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class AnalysisError(GranstressError):
    """The requested analysis is not defined for this array (e.g. no square system)."""


class SingularSystemError(GranstressError):
    """A finite system is singular or too ill-conditioned to solve; the message says why."""
