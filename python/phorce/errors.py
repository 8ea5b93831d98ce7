"""The exceptions phorce raises.

Every message is the one the ``phorce`` command prints for the same input.
"""


class PhorceError(Exception):
    """Base class of phorce's exceptions."""


class BadInputError(PhorceError, ValueError):
    """Bad input: a missing or malformed file, a wrong array shape, a NaN where a number is
    needed, an unknown frame or scenario, gains the controller refuses (the CLI's exit code
    2)."""


class RunFailedError(PhorceError, RuntimeError):
    """A run or an audit could not be carried out (the CLI's exit code 1)."""


class InternalError(PhorceError, RuntimeError):
    """A Rust panic caught at the boundary: a bug in phorce, reported instead of crashing the
    interpreter."""


__all__ = ["PhorceError", "BadInputError", "RunFailedError", "InternalError"]
