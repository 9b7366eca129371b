"""The package's exceptions. Every one is a ``ValueError``, so ``except ValueError`` catches bad input."""


class UavPsoError(Exception):
    """Base class of the package's errors."""


class InvalidScenarioError(UavPsoError, ValueError):
    """A scenario value (geometry, speed, start or goal) is unusable; the message names the field."""


class InvalidConfigError(UavPsoError, ValueError):
    """A planner setting is unusable or contradicts another; the message names the field."""


class InternalError(UavPsoError, RuntimeError):
    """A bug inside the library (a Rust panic, caught at the boundary); the message says where."""
