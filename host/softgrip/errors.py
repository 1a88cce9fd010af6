"""Errors a user can cause; the CLI prints them as one line and exits non-zero."""


class SoftgripError(Exception):
    """A user-facing error: bad input, missing device, refused command. Message is one line."""

    exit_code = 2
