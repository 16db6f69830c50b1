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
import os
import pkgutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from agbot_lite.config import samples_dir
from agbot_lite.datasets.samples import MANIFEST_NAME, MARKER_NAME, sha256
from agbot_lite.vision.checks import Check, validate_params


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
    """One folder of ``data/samples`` and the module that generates it.

    Parameters
    ----------
    name : str
        The folder name under ``data/samples``.
    module : module
        The generator module (its ``make_samples(folder)``).
    """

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


def _listed_files(root: Path) -> set[str]:
    """Relative paths of the visible files under ``root`` (dot files and the manifest aside)."""
    return {
        p.relative_to(root).as_posix()
        for p in root.rglob("*")
        if p.is_file() and p.name != MANIFEST_NAME
        and not any(part.startswith(".") for part in p.relative_to(root).parts)
    }


def _own_manifest(root: Path) -> dict[str, str]:
    """The manifest of a samples folder ``make_samples`` may write into (``{}`` for a new or
    empty folder); ``FileExistsError`` for any other non-empty folder.

    A folder is ours when it holds the marker file :data:`MARKER_NAME`, or (a folder from
    before the marker) when it holds exactly the files its ``MANIFEST.json`` lists.
    """
    if root.exists() and not root.is_dir():
        raise NotADirectoryError(f"samples target {root} exists and is not a folder")
    if not root.exists() or not any(root.iterdir()):
        return {}
    path = root / MANIFEST_NAME
    manifest = None
    if path.is_file():
        try:
            manifest = json.loads(path.read_text())
        except (ValueError, UnicodeDecodeError):
            manifest = None
        if not isinstance(manifest, dict):
            manifest = None
    if (root / MARKER_NAME).is_file():
        if manifest is None:
            raise ValueError(f"{path} is missing or not a valid manifest; cannot tell which "
                             f"files of {root} make-samples wrote")
        return manifest
    if manifest is not None and _listed_files(root) == set(manifest):
        return manifest
    raise FileExistsError(
        f"{root} is not empty and is not a samples folder written by make-samples (no "
        f"{MARKER_NAME} marker); nothing was changed: choose a new or empty folder"
    )


def make_samples(
    root: Path | None = None, groups: list[str] | None = None, *, clean: bool = True,
    overwrite: bool = False,
) -> dict[str, str]:
    """Regenerate sample groups under ``root`` (default ``data/samples``) and the manifest.

    ``groups`` limits the run to some group names (default: all).  ``clean`` removes the
    files a previous run generated for those groups (as its manifest lists them) so stale
    files cannot survive.  Returns ``{relative path: sha256}`` of the generated files now
    under ``root`` (the manifest's content).

    Never deletes or overwrites a file it did not write: ``root`` must be new, empty or a
    samples folder written before (marker file :data:`MARKER_NAME`), otherwise
    ``FileExistsError``; other files in it are left alone and kept out of the manifest.
    A file is replaced or removed only when the manifest lists it and its content is still
    what make-samples wrote (the manifest's SHA-256): a generated file whose name is taken by
    another file, or a listed file someone has edited since, is refused before anything
    changes, unless ``overwrite``.

    Parameters
    ----------
    root : Path or None, default=None
        The samples folder; None is ``data/samples``.
    groups : list of str or None, default=None
        Group names to regenerate (at least one); None regenerates all.
    clean : bool, default=True
        Remove the files a previous run generated for those groups.
    overwrite : bool, default=False
        Also replace (or remove) files make-samples did not write or that were edited since.

    Returns
    -------
    dict of str to str
        ``{relative path: sha256}`` (the manifest's content).

    Raises
    ------
    ValueError
        An unknown or repeated group name, ``groups`` empty, one string or holding
        something other than strings.
    FileExistsError
        ``root`` is not a samples folder; without ``overwrite``, a generated file's name is
        taken, or a file the run would replace or remove was edited since make-samples wrote it.
    """
    # "weeds" was read as the groups 'w', 'e', ... ("unknown sample group(s) ['d', 'e', ...]")
    # and [] wrote an empty manifest into a new folder
    validate_params("make_samples", {"groups": groups}, {"groups": Check(
        lambda g: isinstance(g, (list, tuple)) and len(g) > 0
        and all(isinstance(name, str) for name in g),
        "a non-empty list of group names such as ['weeds'] (not one string)", allow_none=True)})
    # ["toy", "toy"] generated the group twice (--group toy --group toy), silently
    twice = sorted({name for name in groups or () if list(groups).count(name) > 1})
    if twice:
        raise ValueError(f"make_samples: groups names {', '.join(map(repr, twice))} more than "
                         f"once, got {list(groups)!r}: give each group once")
    root = Path(root) if root is not None else samples_dir()
    available = {g.name: g for g in sample_groups()}
    chosen = list(available) if groups is None else groups
    unknown = sorted(set(chosen) - set(available))
    if unknown:
        raise ValueError(f"unknown sample group(s) {unknown}; available: {sorted(available)}")
    old = _own_manifest(root)
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root, prefix=".make-samples-") as tmp:
        staging = Path(tmp)
        for name in chosen:
            available[name].make(staging)
        new = sorted(_listed_files(staging))
        stale = [rel for rel in old if clean and rel.split("/")[0] in chosen
                 and rel not in new and (root / rel).is_file()]
        taken = [rel for rel in new if (root / rel).exists() and rel not in old]
        # listed but changed since: the manifest records what make-samples wrote, so a
        # different hash is a user's edit (only the files this run would replace or remove)
        edited = [rel for rel in sorted({*new, *stale} & set(old))
                  if (root / rel).is_file() and sha256(root / rel) != old[rel]]
        if not overwrite:
            _refuse(root, taken, "which it did not write")
            _refuse(root, edited, f"which was changed since make-samples wrote it (its "
                                  f"SHA-256 is not the one in {MANIFEST_NAME})")
        for rel in stale:
            (root / rel).unlink()
            _remove_empty_parents(root / rel, root)
        for rel in new:
            target = root / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging / rel, target)
    kept = {rel: digest for rel, digest in old.items()
            if rel.split("/")[0] not in chosen and (root / rel).is_file()}
    manifest = dict(sorted({**kept, **{rel: sha256(root / rel) for rel in new}}.items()))
    (root / MARKER_NAME).write_text(
        "This folder was written by 'python -m agbot_lite make-samples', which may replace the "
        "files listed in MANIFEST.json (and only those).\n")
    (root / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return manifest


def _refuse(root: Path, names: list[str], why: str) -> None:
    """``FileExistsError`` naming the first of ``names`` (relative to ``root``) and ``why``
    it may not be replaced; nothing when ``names`` is empty."""
    if names:
        more = f" (and {len(names) - 1} more)" if len(names) > 1 else ""
        raise FileExistsError(
            f"make-samples would overwrite {root / names[0]}{more}, {why}; nothing was "
            "changed: move it away, or pass --overwrite to replace it")


def _remove_empty_parents(path: Path, root: Path) -> None:
    """Remove the now empty folders between ``path`` and ``root`` (never ``root``)."""
    for parent in path.parents:
        if parent == root or root not in parent.parents:
            return
        if any(parent.iterdir()):
            return
        parent.rmdir()


