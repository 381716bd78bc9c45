"""The project's errors: one base class, :class:`CooparmError`, so that a caller can catch every
error the project raises on purpose, and specific subclasses for what went wrong.

Each message is one line that names the field, the value and what was expected.
"""

from __future__ import annotations

__all__ = ["ConfigError", "ControllerError", "CooparmError", "DesignError", "WorkspaceError"]


class CooparmError(Exception):
    """Base class of every error the project raises on purpose."""


class ConfigError(CooparmError, ValueError):
    """A parameter, option or configuration file is invalid (caught before any work starts)."""


class DesignError(ConfigError):
    """No controller gain satisfies the design's condition at some pose (the message names the pose,
    the quantity and what to change)."""


class WorkspaceError(CooparmError, ValueError):
    """A pose is out of an arm's reach or too close to its elbow singularity."""


class ControllerError(CooparmError, RuntimeError):
    """A controller raised, or returned something that is not a torque, while it ran (the message
    names the controller, or the field it returned, and what was expected)."""
