"""Loaders: the embedded samples, the optional shared reference data, user datasets."""

from agbot_lite.datasets.shared import SharedDataMissing, require_shared

__all__ = ["SharedDataMissing", "require_shared"]
