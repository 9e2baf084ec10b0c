"""Errors a user can cause, reported by the CLI as one line without a traceback."""

from __future__ import annotations


class TeseoError(Exception):
    """Base class for user-facing errors (bad input, bad files, bad options).

    The message must name what is wrong and where (file, key, option) in one line.
    """


class WorldError(TeseoError, ValueError):
    """A world file is malformed: the message names the file and the key."""


class ConfigError(TeseoError, ValueError):
    """A configuration value is out of range or of the wrong type."""


class DatasetError(TeseoError):
    """A dataset is missing, incomplete, corrupt or would be overwritten."""
