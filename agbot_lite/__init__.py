"""agbot_lite: a Jupyter-first teaching toolkit for precision-agriculture robotics.

The package follows the robot's data flow, each layer using only the layers below it::

    cli                      python -m agbot_lite ...
    widgets/                 ipywidgets front ends (no logic, call pure functions)
    rows/  weeds/            detectors and models
    synth/ fuzzy/ datasets/  generators with ground truth | fuzzy confidence | loaders
    vision/ evidence/        image geometry and segmentation | Dempster-Shafer fusion
    config, plotting         seeding, fast mode, paths, figure style

Nothing heavy is imported here: torch, hdbscan and scikit-fuzzy load only when the
module that needs them is imported.
"""

__version__ = "0.1.0"

from agbot_lite.config import fast_mode, seed_everything  # noqa: E402

__all__ = ["__version__", "fast_mode", "seed_everything"]
