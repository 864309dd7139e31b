"""The package's one error family.

Every message says what was wrong and what is allowed, in one line, so that
the command line can print it as is and exit with status 2.
"""


class FlyswatterError(Exception):
    """Base class of every error this package raises on purpose."""


class InvalidScenarioError(FlyswatterError, ValueError):
    """The scenario breaks a contract of SPEC.md (fly below ground, NaN, ...)."""


class UnreachableError(FlyswatterError):
    """No feasible hit exists for this scenario; the message gives the reason."""


class RecordError(FlyswatterError):
    """An episode record cannot be written or read."""
