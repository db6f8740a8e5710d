"""Exceptions of the ground floor (the env and the dataset format)."""

from __future__ import annotations


class GaitorEnvError(RuntimeError):
    """Base class of the errors raised by ``gaitor_env``."""


class DatasetError(GaitorEnvError, ValueError):
    """A dataset is missing, truncated, corrupt or does not follow the schema."""
