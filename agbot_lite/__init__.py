"""agbot_lite: a Jupyter-first teaching toolkit for precision-agriculture robotics.

The package follows the robot's data flow, each layer using only the layers below it; the
layers are listed once, in :data:`agbot_lite._layers.LAYERS` (enforced by
``tests/test_layers.py``, drawn in ``docs/architecture.md``).

Nothing heavy is imported here: torch, hdbscan and scikit-fuzzy load only when the
module that needs them is imported.
"""

__version__ = "0.1.0"

from agbot_lite.config import fast_mode, seed_everything  # noqa: E402

__all__ = ["__version__", "fast_mode", "seed_everything"]
