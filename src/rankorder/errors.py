"""Errors that describe a user's mistake (bad argument, bad file).

They subclass :class:`ValueError`; the CLI prints them as one line and exits 2.
"""


class RankorderError(ValueError):
    """A user-facing error: the message names the thing and the offending value."""


class BackendUnavailable(RankorderError):
    """A backend whose optional package is missing; the message says what to install."""
