"""Make the embedded samples in ``data/samples``: run every generator, write the manifest.

A module of :mod:`agbot_lite.synth` that defines ``SAMPLE_GROUP`` (a folder name) and
``make_samples(folder) -> list[Path]`` contributes that group.  A group may have extra
steps that need more than the simulator (:data:`EXTRA_STEPS`): the ``weeds`` group adds the
per-frame probabilities of a small trained classifier (:mod:`agbot_lite.weeds.video`).
That is why this module sits above both the simulator and the detectors (see
:mod:`agbot_lite._layers`), while reading the samples (:mod:`agbot_lite.datasets.samples`)
stays at the bottom.

:func:`make_samples` regenerates the groups deterministically and writes ``MANIFEST.json``
with each file's SHA-256.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from agbot_lite.config import samples_dir
from agbot_lite.datasets.samples import MANIFEST_NAME, sha256


def _weeds_sequence_probabilities(folder: Path) -> list[Path]:
    """``sequence_probs.csv``: the weeds group's sequence classified frame by frame.

    Needs torch and the EfficientNet-Lite0 weights; skipped, with a printed note, without.
    """
    from agbot_lite.synth.weeds import SPECIES, make_weed_dataset, render_sequence

    try:
        from agbot_lite.weeds.video import train_small_transfer, write_sequence_probabilities
    except ImportError as error:  # torch missing
        print(f"weeds samples: sequence_probs.csv skipped ({error})")
        return []
    seed, n_per_class, size = 0, 20, 160
    train = make_weed_dataset(n_per_class, size, seed=seed + 11)
    val = make_weed_dataset(max(4, n_per_class // 4), size, seed=seed + 12)
    classifier = train_small_transfer(train, val, SPECIES, seed=seed)
    sequence = render_sequence(frames_per_scenario=10, size=112, seed=0)  # as in sequence.npz
    return [write_sequence_probabilities(sequence, folder / "sequence_probs.csv", classifier)]


#: Steps run after a group's own ``make_samples``, for outputs that need a detector.
EXTRA_STEPS: dict[str, tuple[Callable[[Path], list[Path]], ...]] = {
    "weeds": (_weeds_sequence_probabilities,),
}


@dataclass(frozen=True)
class SampleGroup:
    """One folder of ``data/samples`` and the module that generates it."""

    name: str
    module: ModuleType

    def make(self, root: Path) -> list[Path]:
        """Regenerate this group inside ``root/<name>``; return the files written."""
        folder = root / self.name
        written = list(self.module.make_samples(folder))
        for step in EXTRA_STEPS.get(self.name, ()):
            written += step(folder)
        return written


def sample_groups() -> list[SampleGroup]:
    """Every generator module in :mod:`agbot_lite.synth`, sorted by group name."""
    import agbot_lite.synth as synth

    groups = []
    for info in pkgutil.iter_modules(synth.__path__):
        module = importlib.import_module(f"agbot_lite.synth.{info.name}")
        name = getattr(module, "SAMPLE_GROUP", None)
        if name is not None and hasattr(module, "make_samples"):
            groups.append(SampleGroup(name, module))
    names = [g.name for g in groups]
    if len(set(names)) != len(names):
        raise RuntimeError(f"two generator modules claim the same sample group: {names}")
    return sorted(groups, key=lambda g: g.name)


def make_samples(
    root: Path | None = None, groups: list[str] | None = None, *, clean: bool = True
) -> dict[str, str]:
    """Regenerate sample groups under ``root`` (default ``data/samples``) and the manifest.

    ``groups`` limits the run to some group names (default: all).  ``clean`` removes each
    group's folder first so stale files cannot survive.  Returns ``{relative path: sha256}``
    for all files now under ``root`` (the manifest's content).
    """
    root = Path(root) if root is not None else samples_dir()
    available = {g.name: g for g in sample_groups()}
    chosen = list(available) if groups is None else groups
    unknown = sorted(set(chosen) - set(available))
    if unknown:
        raise ValueError(f"unknown sample group(s) {unknown}; available: {sorted(available)}")
    root.mkdir(parents=True, exist_ok=True)
    for name in chosen:
        if clean and (root / name).exists():
            shutil.rmtree(root / name)
        available[name].make(root)
    manifest = {
        path.relative_to(root).as_posix(): sha256(path)
        for path in sorted(root.rglob("*"))
        if path.is_file() and path.name != MANIFEST_NAME and not path.name.startswith(".")
    }
    (root / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return manifest


