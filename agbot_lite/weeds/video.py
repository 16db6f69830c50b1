"""Video-like classification (§4.4): per-frame class probabilities of a synthetic sequence.

The thesis ran its classifier on videos and found the output stable when one species
fills the frame and unstable when two share it, when a plant leaves the view or when
leaves are hidden; chapter 6 fuses those unstable outputs over time.  Here the same
situations come from :func:`agbot_lite.synth.weeds.render_sequence` (the caller passes the
sequence and the training data in: the robot's side imports nothing from the simulator),
and :func:`sequence_probabilities` classifies every frame.
"""

from __future__ import annotations

from collections.abc import Sequence as Classes
from pathlib import Path
from typing import Any

import numpy as np

#: A video-like sequence: ``frames`` (T, S, S, 3) uint8 RGB, ``visible`` (T, n_classes),
#: ``scenario`` (T,) str and ``class_names`` (e.g. a ``synth.weeds.Sequence``).
Sequence = Any


def train_small_transfer(train, val, class_names: Classes[str], seed: int = 0):
    """A small deterministic transfer-learning classifier (seconds on CPU).

    ``train``, ``val`` : objects with ``images`` (N, H, W, 3) uint8 RGB and ``labels`` (N,)
    int (e.g. ``synth.weeds.make_weed_dataset``); ``class_names`` the labels' names.

    Parameters
    ----------
    train, val : object
        With ``images`` ``(N, H, W, 3)`` uint8 RGB and ``labels`` ``(N,)`` int (e.g.
        ``synth.weeds.make_weed_dataset``).
    class_names : sequence of str
        The labels' names.
    seed : int, default=0
        Seed of the classifier.

    Returns
    -------
    WeedClassifier
        Fitted, kind ``"transfer"``.
    """
    import torch

    from agbot_lite.weeds.train import WeedClassifier

    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # single-threaded: bitwise reproducible features
    try:
        clf = WeedClassifier(
            "transfer", tuple(class_names), n_augment=1, seed=seed, progress=False
        )
        clf.fit(train.images, train.labels, val.images, val.labels)
    finally:
        torch.set_num_threads(threads)
    return clf


def sequence_probabilities(sequence: Sequence, classifier) -> np.ndarray:
    """(T, n_classes) class probabilities of every frame.

    Parameters
    ----------
    sequence : Sequence
        Frames ``(T, S, S, 3)`` uint8 RGB and ``class_names`` (see :data:`Sequence`).
    classifier : WeedClassifier
        Fitted on the same class names, in the same order.

    Returns
    -------
    numpy.ndarray
        ``(T, n_classes)`` float.

    Raises
    ------
    ValueError
        The class names differ.
    """
    if tuple(classifier.class_names) != tuple(sequence.class_names):
        raise ValueError(
            f"classifier classes {classifier.class_names} differ from the sequence's "
            f"{sequence.class_names}"
        )
    return classifier.predict_proba(sequence.frames)


def write_sequence_probabilities(sequence: Sequence, path: Path, classifier) -> Path:
    """Write ``frame,scenario,p_<class>...,visible_<class>...`` rows (3 decimals) to ``path``.

    Parameters
    ----------
    sequence : Sequence
        The sequence (see :data:`Sequence`).
    path : Path
        The CSV file (overwritten).
    classifier : WeedClassifier
        Fitted on the sequence's classes.

    Returns
    -------
    Path
        ``path``.
    """
    probs = sequence_probabilities(sequence, classifier)
    names = sequence.class_names
    header = ["frame", "scenario"] + [f"p_{n}" for n in names] + [f"visible_{n}" for n in names]
    lines = [",".join(header)]
    for t in range(len(probs)):
        row = (
            [str(t), sequence.scenario[t]]
            + [f"{p:.3f}" for p in probs[t]]
            + [f"{v:.3f}" for v in sequence.visible[t]]
        )
        lines.append(",".join(row))
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path


def read_sequence_probabilities(path: Path) -> dict:
    """Read the CSV of :func:`write_sequence_probabilities`: dict of arrays.

    Parameters
    ----------
    path : Path
        A CSV of :func:`write_sequence_probabilities`.

    Returns
    -------
    dict
        ``frame`` ``(T,)`` int, ``scenario`` ``(T,)`` str, ``probs`` and ``visible``
        ``(T, n_classes)`` float, ``class_names`` tuple of str.

    Raises
    ------
    ValueError
        A file that is not such a CSV, naming the file (and the line).
    """
    path = Path(path)
    lines = path.read_text().strip().splitlines()
    header = lines[0].split(",") if lines else []
    names = [h[2:] for h in header if h.startswith("p_")]
    n = len(names)
    expected = ["frame", "scenario"] + [f"p_{c}" for c in names] + [f"visible_{c}" for c in names]
    if not n or header != expected:
        raise ValueError(f"{path}: not a sequence-probabilities CSV (header must be "
                         f"frame,scenario,p_<class>...,visible_<class>...), got {header}")
    frames, scenario, probs, visible = [], [], [], []
    for number, line in enumerate(lines[1:], start=2):
        row = line.split(",")
        try:  # a short row used to come back as a (T, 1) array for two classes
            if len(row) != len(expected):
                raise ValueError(f"{len(row)} fields, expected {len(expected)}")
            values = [float(v) for v in row[2:]]
            if not np.all(np.isfinite(values)):
                raise ValueError("values must be finite")
            frames.append(int(row[0]))
        except ValueError as error:
            raise ValueError(f"{path}:{number}: {error}") from None
        scenario.append(row[1])
        probs.append(values[:n])
        visible.append(values[n:])
    return {
        "frame": np.array(frames, dtype=np.int64),
        "scenario": np.array(scenario),
        "probs": np.array(probs, dtype=np.float64).reshape(-1, n),
        "visible": np.array(visible, dtype=np.float64).reshape(-1, n),
        "class_names": tuple(names),
    }
