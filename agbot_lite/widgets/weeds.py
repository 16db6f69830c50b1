"""Figures and widgets for chapter 4 (weed classification) and §7.3 (detector).

Pure drawing functions: each takes data or parameters and returns a matplotlib figure.
The notebooks pass them to :func:`agbot_lite.widgets.interact`.  No torch import here;
functions that need a classifier receive one.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from agbot_lite.synth.weeds import SPECIES, render_weed
from agbot_lite.vision.checks import (
    Check,
    Interval,
    check_class_names,
    check_color_image,
    validate_params,
)

SPECIES_COLOURS = {
    "cocklebur": "tab:orange",
    "pigweed": "tab:purple",
    "ragweed": "tab:blue",
    "background": "tab:gray",
}


def draw_species(stage: float = 0.6, seed: int = 0, size: int = 160, corn: bool = False):
    """One plant of each species at the same growth stage, with its leaf mask outline.

    Parameters
    ----------
    stage : float, default=0.6
        Growth stage, 0..1.
    seed : int, default=0
        Seed of every plant.
    size : int, default=160
        Image side, px.
    corn : bool, default=False
        Add the corn distractor.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per species.

    Raises
    ------
    ValueError
        ``stage`` not a number in [0, 1] (NaN failed deep inside with "cannot convert float
        NaN to integer").
    """
    validate_params("draw_species", locals(), {"stage": Interval(float, 0, 1)})
    fig, axes = plt.subplots(1, len(SPECIES), figsize=(2.6 * len(SPECIES), 2.8))
    for ax, name in zip(axes, SPECIES, strict=True):
        w = render_weed(name, size, seed=seed, stage=stage, corn=corn)
        ax.imshow(w.image)
        ax.contour(w.mask, levels=[0.5], colors="w", linewidths=0.6)
        ax.set_title(f"{name} ({w.meta['n_leaves']} leaves)")
        ax.axis("off")
    fig.tight_layout()
    return fig


def draw_grid(images: np.ndarray, labels, class_names, ncols: int = 8, size: float = 1.2):
    """A grid of images titled by class name.

    Parameters
    ----------
    images : numpy.ndarray
        ``(N, H, W, 3)`` uint8 RGB.
    labels : sequence of int
        ``N`` class indices.
    class_names : sequence of str
        Class names by index.
    ncols : int, default=8
        Panels per row.
    size : float, default=1.2
        Panel size, inches.

    Returns
    -------
    matplotlib.figure.Figure
        The grid.

    Raises
    ------
    ValueError
        No image, not one label per image, a label that is not an index into
        ``class_names``, bad ``class_names``, ``ncols`` not an integer >= 1 or ``size`` not
        a number > 0 (they failed in matplotlib or as an IndexError or ZeroDivisionError,
        naming nothing), or an image that is not ``(H, W, 3)`` (one ``(H, W, 3)`` image was
        drawn as H grey strips).
    TypeError
        An image that is not uint8 (float images were clipped to white, silently).
    """
    validate_params("draw_grid", locals(), {"ncols": Interval(int, 1),
                                            "size": Interval(float, 0, closed="neither")})
    check_class_names(class_names)
    if isinstance(images, str | bytes) or not hasattr(images, "__len__"):
        raise TypeError(f"draw_grid: images must be an (N, H, W, 3) uint8 array or a list of "
                        f"(H, W, 3) images, got {type(images).__name__}")
    n = len(images)
    if n == 0:
        raise ValueError("draw_grid: images is empty, nothing to draw")
    if isinstance(images, np.ndarray) and images.ndim != 4:
        raise ValueError(f"draw_grid: images must be an (N, H, W, 3) array, got shape "
                         f"{images.shape} (one image? pass images[None])")
    for k in range(n):
        check_color_image(images[k], "rgb", name=f"draw_grid: images[{k}]")
    labels = list(labels)
    if len(labels) != n:
        raise ValueError(f"draw_grid: labels must hold one class index per image ({n}), got "
                         f"{len(labels)}")
    index = Interval(int, 0, len(class_names) - 1)
    bad = [lab for lab in labels if not index(lab)]
    if bad:
        raise ValueError(f"draw_grid: labels must be class indices in [0, "
                         f"{len(class_names) - 1}] (into class_names), got {bad[0]!r}")
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(size * ncols, size * nrows + 0.3), squeeze=False
    )
    for ax in axes.flat:
        ax.axis("off")
    for k in range(n):
        axes.flat[k].imshow(images[k])
        axes.flat[k].set_title(class_names[labels[k]], fontsize=8)
    fig.tight_layout()
    return fig


_HISTORY_FIELDS = ("train_loss", "train_acc", "val_loss", "val_acc", "best_epoch", "epochs")


def _check_histories(histories) -> None:
    """Raise a ``ValueError`` unless ``histories`` maps run names to drawable Histories."""
    if not isinstance(histories, dict):
        raise ValueError(f"draw_curves: histories must be a dict of run name to History, got "
                         f"{type(histories).__name__}")
    if not histories:
        raise ValueError("draw_curves: histories is empty; give at least one training History")
    for name, h in histories.items():
        if not all(hasattr(h, a) for a in _HISTORY_FIELDS):
            raise ValueError(f"draw_curves: histories[{name!r}] must be a training History "
                             f"(a classifier's history_), got {type(h).__name__}")
        epochs = h.epochs
        if not epochs:
            raise ValueError(f"draw_curves: histories[{name!r}] has no epoch to draw")
        for a in ("train_loss", "train_acc", "val_loss", "val_acc"):
            n = len(getattr(h, a))
            if n != epochs and (n or a.startswith("train")):
                raise ValueError(f"draw_curves: histories[{name!r}]: {a} has {n} values for "
                                 f"{epochs} epochs")
        if not Interval(int, 0, epochs - 1)(h.best_epoch):
            raise ValueError(f"draw_curves: histories[{name!r}]: best_epoch must be one of its "
                             f"epochs (0 to {epochs - 1}), got {h.best_epoch!r}")


def draw_curves(histories: dict, title: str = "learning curves"):
    """Training/validation accuracy and loss per epoch (fig. 4.5-4.7 style) for several runs.

    Parameters
    ----------
    histories : dict of str to History
        Training histories by run name.
    title : str, default="learning curves"
        Title of the accuracy panel.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``histories`` not a non-empty dict, or a value that is not a training History with
        at least one epoch, one training value per epoch (validation lists empty or one
        value per epoch) and ``best_epoch`` one of its epochs (a number was an
        AttributeError, a list too short matplotlib's shape error, ``{}`` an empty figure).
    """
    _check_histories(histories)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(8, 2.8))
    for name, h in histories.items():
        ep = np.arange(1, h.epochs + 1)
        (line,) = a1.plot(ep, h.train_acc, label=f"{name} train")
        if h.val_acc:
            a1.plot(ep, h.val_acc, "--", color=line.get_color(), label=f"{name} validation")
        a2.plot(ep, h.train_loss, color=line.get_color())
        if h.val_loss:
            a2.plot(ep, h.val_loss, "--", color=line.get_color())
        a1.axvline(h.best_epoch + 1, color=line.get_color(), lw=0.5, alpha=0.5)
    a1.set(xlabel="epoch", ylabel="accuracy", ylim=(0, 1.02), title=title)
    a2.set(
        xlabel="epoch", ylabel="cross-entropy loss", title="loss (solid train, dashed validation)"
    )
    a1.legend(fontsize=8)
    fig.tight_layout()
    return fig


def draw_confusion(cm: np.ndarray, class_names, title: str = "", ax=None):
    """A confusion matrix (rows true, columns predicted) with counts in the cells.

    Parameters
    ----------
    cm : numpy.ndarray
        ``(n, n)`` int counts, rows true.
    class_names : sequence of str
        ``n`` names.
    title : str, default=""
        Axis title.
    ax : matplotlib.axes.Axes or None, default=None
        Where to draw; None makes a figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of ``ax``.

    Raises
    ------
    ValueError
        ``cm`` not a square matrix of finite counts >= 0 with one row per class name (a
        non-square one, a wrong name count or NaN counts were drawn without a word).
    TypeError
        ``ax`` neither a matplotlib ``Axes`` nor None (it was an AttributeError).
    """
    from matplotlib.axes import Axes

    if ax is not None and not isinstance(ax, Axes):
        raise TypeError(f"draw_confusion: ax must be a matplotlib Axes or None, got "
                        f"{type(ax).__name__}")
    raw = np.asarray(cm)
    if raw.dtype.kind not in "iuf" or raw.ndim != 2 or raw.shape[0] != raw.shape[1]:
        raise ValueError(f"draw_confusion: cm must be a square (n, n) matrix of counts, got "
                         f"shape {raw.shape} and dtype {raw.dtype}")
    if not np.isfinite(raw).all() or (raw < 0).any():
        raise ValueError("draw_confusion: cm must hold finite counts >= 0")
    if isinstance(class_names, str) or len(class_names) != raw.shape[0]:
        raise ValueError(f"draw_confusion: class_names must give one name per row of the "
                         f"{raw.shape[0]}x{raw.shape[0]} cm, got {class_names!r}")
    cm = raw
    if ax is None:
        fig, ax = plt.subplots(figsize=(3.0, 2.8))
    else:
        fig = ax.figure
    ax.imshow(cm, cmap="Greens")
    for i in range(cm.shape[0]):
        for j in range(cm.shape[1]):
            ax.text(
                j,
                i,
                str(cm[i, j]),
                ha="center",
                va="center",
                color="w" if cm[i, j] > cm.max() / 2 else "k",
                fontsize=8,
            )
    ax.set_xticks(range(len(class_names)), class_names, rotation=30, fontsize=8)
    ax.set_yticks(range(len(class_names)), class_names, fontsize=8)
    ax.set(xlabel="predicted", ylabel="true", title=title)
    return fig


def draw_degradation(
    image: np.ndarray,
    sigma: float = 20.0,
    amount: float = 0.05,
    blur: float = 0.25,
    sharpen: float = 1.5,
):
    """The image with Gaussian noise, salt-and-pepper, motion blur, and blur + unsharp mask.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    sigma : float, default=20.0
        Gaussian noise, grey levels.
    amount : float, default=0.05
        Salt-and-pepper fraction, 0-1.
    blur : float, default=0.25
        Motion blur length, fraction of the width.
    sharpen : float, default=1.5
        Unsharp-mask amount.

    Returns
    -------
    matplotlib.figure.Figure
        Five panels.
    """
    from agbot_lite.weeds.robustness import (  # no torch: robustness is numpy/OpenCV
        gaussian_noise,
        motion_blur,
        salt_and_pepper,
        unsharp_mask,
    )

    blurred = motion_blur(image, blur)
    panels = [
        image,
        gaussian_noise(image, sigma, 0),
        salt_and_pepper(image, amount, 0),
        blurred,
        unsharp_mask(blurred, 2.0, sharpen),
    ]
    titles = [
        "original",
        f"Gaussian sigma={sigma:g}",
        f"salt & pepper {amount:.0%}",
        f"motion blur {blur:.0%}",
        f"blur + unsharp x{sharpen:g}",
    ]
    fig, axes = plt.subplots(1, 5, figsize=(10, 2.3))
    for ax, im, t in zip(axes, panels, titles, strict=True):
        ax.imshow(im)
        ax.set_title(t, fontsize=8)
        ax.axis("off")
    fig.tight_layout()
    return fig


def draw_accuracy_curves(curves: dict, xlabel: str, title: str, thesis: float | None = None):
    """Accuracy against degradation level; ``curves`` maps a name to (levels, accuracies).

    Parameters
    ----------
    curves : dict of str to tuple of (sequence of float, sequence of float)
        ``{name: (levels, accuracies)}``.
    xlabel : str
        Axis label of the levels.
    title : str
        Axis title.
    thesis : float or None, default=None
        A reference accuracy drawn dotted.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``curves`` not a non-empty dict of ``(levels, accuracies)`` pairs of the same
        length, finite levels and accuracies in [0, 1] (a length that differs was
        matplotlib's shape error, a non-pair an unpacking error, an accuracy of 95 (%) or
        NaN was drawn off the axis), or ``thesis`` neither None nor a number in [0, 1] (NaN
        and strings drew no line, silently).
    """
    validate_params("draw_accuracy_curves", locals(), {
        "thesis": Check(Interval(float, 0, 1), "a number in [0, 1]", allow_none=True)})
    if not isinstance(curves, dict) or not curves:
        raise ValueError(f"draw_accuracy_curves: curves must be a non-empty dict of name to "
                         f"(levels, accuracies), got {curves!r}")
    for name, pair in curves.items():
        if isinstance(pair, str) or len(pair) != 2:
            raise ValueError(f"draw_accuracy_curves: curves[{name!r}] must be a pair (levels, "
                             f"accuracies), got {pair!r}")
        levels, acc = (np.asarray(v) for v in pair)
        if levels.ndim != 1 or levels.shape != acc.shape or not len(levels):
            raise ValueError(f"draw_accuracy_curves: curves[{name!r}] must hold as many levels "
                             f"as accuracies (at least one), got shapes {levels.shape} and "
                             f"{acc.shape}")
        if levels.dtype.kind not in "iuf" or not np.isfinite(levels).all():
            raise ValueError(f"draw_accuracy_curves: curves[{name!r}] levels must be finite "
                             f"numbers, got {pair[0]!r}")
        if acc.dtype.kind not in "iuf" or not (np.isfinite(acc) & (acc >= 0) & (acc <= 1)).all():
            raise ValueError(f"draw_accuracy_curves: curves[{name!r}] accuracies must be "
                             f"fractions in [0, 1], got {pair[1]!r}")
    fig, ax = plt.subplots(figsize=(4.2, 2.8))
    for name, (levels, acc) in curves.items():
        ax.plot(levels, acc, "o-", label=name)
    if thesis is not None:
        ax.axhline(thesis, color="k", lw=0.6, ls=":", label="thesis clean test accuracy")
    ax.set(xlabel=xlabel, ylabel="test accuracy", ylim=(0, 1.02), title=title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def draw_detections(
    image: np.ndarray,
    detections,
    truth_boxes=None,
    truth_labels=None,
    title: str = "",
    show_candidates: bool = False,
    ax=None,
):
    """Boxes (class and score) over the image; ground-truth boxes dashed white.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    detections : Detections
        A detector's output (px).
    truth_boxes : array-like or None, default=None
        ``(K, 4)`` true boxes px, dashed white.
    truth_labels : sequence of str or None, default=None
        Their labels.
    title : str, default=""
        Axis title.
    show_candidates : bool, default=False
        Also draw every candidate before NMS.
    ax : matplotlib.axes.Axes or None, default=None
        Where to draw; None makes a figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure of ``ax``.

    Raises
    ------
    TypeError
        ``image`` not a uint8 array (a float image was clipped to white, silently).
    ValueError
        ``image`` not ``(H, W, 3)`` (a grey one was drawn in false colour), ``detections``
        not a detector's output (an AttributeError), ``truth_boxes`` not ``(K, 4)`` finite
        numbers, or ``truth_labels`` not one label per true box (both IndexErrors).
    """
    check_color_image(image, "rgb", name="draw_detections: image")
    needed = ("boxes", "scores", "labels") + (("candidates",) if show_candidates else ())
    if not all(hasattr(detections, a) for a in needed):
        raise ValueError(f"draw_detections: detections must be a detector's Detections, got "
                         f"{type(detections).__name__}")
    if truth_boxes is not None:
        raw = np.asarray(truth_boxes)
        if raw.dtype.kind not in "iuf" or raw.ndim != 2 or raw.shape[1] != 4 \
                or not np.isfinite(raw).all():
            raise ValueError(f"draw_detections: truth_boxes must be a (K, 4) array of finite "
                             f"(x0, y0, x1, y1) px, got shape {raw.shape} and dtype "
                             f"{raw.dtype}")
        if truth_labels is not None and (isinstance(truth_labels, str)
                                         or len(truth_labels) != len(raw)):
            raise ValueError(f"draw_detections: truth_labels must give one label per true box "
                             f"({len(raw)}), got {truth_labels!r}")
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6 * image.shape[0] / image.shape[1] + 0.4))
    else:
        fig = ax.figure
    ax.imshow(image)
    if show_candidates:
        for b in detections.candidates:
            ax.add_patch(
                plt.Rectangle(
                    b[:2], b[2] - b[0], b[3] - b[1], fill=False, lw=0.3, ec="yellow", alpha=0.5
                )
            )
    if truth_boxes is not None:
        for k, b in enumerate(truth_boxes):
            ax.add_patch(
                plt.Rectangle(b[:2], b[2] - b[0], b[3] - b[1], fill=False, ls="--", ec="w")
            )
            if truth_labels is not None:
                ax.text(b[0], b[3], truth_labels[k], color="w", fontsize=8, va="top")
    for b, s, name in zip(detections.boxes, detections.scores, detections.labels, strict=True):
        c = SPECIES_COLOURS.get(name, "red")
        ax.add_patch(plt.Rectangle(b[:2], b[2] - b[0], b[3] - b[1], fill=False, lw=1.6, ec=c))
        ax.text(
            b[0], b[1], f"{name} {s:.2f}", color="w", fontsize=8, bbox=dict(fc=c, ec="none", pad=1)
        )
    ax.set_title(title)
    ax.axis("off")
    return fig


def draw_sequence(probs: np.ndarray, visible: np.ndarray, scenario, class_names):
    """Per-frame class probabilities (solid) and visible leaf area (shaded), by scenario.

    Parameters
    ----------
    probs : numpy.ndarray
        ``(T, n_classes)`` class probabilities.
    visible : numpy.ndarray
        ``(T, n_classes)`` visible leaf area (scaled to its maximum for display).
    scenario : sequence of str
        ``T`` situation names.
    class_names : sequence of str
        Class names by column.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``probs`` not a non-empty ``(T, n_classes)`` array of finite numbers, ``visible``
        not finite numbers >= 0 of the same shape, ``scenario`` not ``T`` names, or
        ``class_names`` not one name per column (fewer names drew fewer classes silently;
        the rest were numpy's IndexErrors, matplotlib's size errors or, for lists, an
        AttributeError).
    """
    probs, visible = np.asarray(probs), np.asarray(visible)
    if probs.dtype.kind not in "iuf" or probs.ndim != 2 or 0 in probs.shape \
            or not np.isfinite(probs).all():
        raise ValueError(f"draw_sequence: probs must be a non-empty (T, n_classes) array of "
                         f"finite probabilities, got shape {probs.shape} and dtype {probs.dtype}")
    if visible.dtype.kind not in "iuf" or visible.shape != probs.shape \
            or not np.isfinite(visible).all() or (visible < 0).any():
        raise ValueError(f"draw_sequence: visible must be finite leaf areas >= 0 of the shape "
                         f"of probs {probs.shape}, got shape {visible.shape} and dtype "
                         f"{visible.dtype}")
    if isinstance(scenario, str) or len(scenario) != len(probs):
        raise ValueError(f"draw_sequence: scenario must give one situation name per frame "
                         f"({len(probs)}), got {scenario!r}")
    check_class_names(class_names)
    if len(class_names) != probs.shape[1]:
        raise ValueError(f"draw_sequence: class_names must give one name per column of probs "
                         f"({probs.shape[1]}), got {list(class_names)}")
    scenario = np.asarray(scenario)
    fig, ax = plt.subplots(figsize=(8, 2.8))
    t = np.arange(len(probs))
    vis = visible / max(visible.max(), 1e-9)
    for k, name in enumerate(class_names):
        c = SPECIES_COLOURS.get(name)
        ax.plot(t, probs[:, k], color=c, label=f"P({name})")
        ax.fill_between(t, 0, vis[:, k], color=c, alpha=0.15, step="mid")
    starts = [0] + [i for i in range(1, len(t)) if scenario[i] != scenario[i - 1]]
    for s in starts:
        ax.axvline(s - 0.5, color="k", lw=0.5)
        ax.text(s, 1.04, scenario[s], fontsize=8)
    ax.set(xlabel="frame", ylabel="probability", ylim=(0, 1.12))
    ax.legend(fontsize=8, loc="center right", bbox_to_anchor=(1.25, 0.5))
    fig.tight_layout()
    return fig


def draw_prediction(image: np.ndarray, classifiers: dict, title: str = ""):
    """An image and each classifier's class probabilities as horizontal bars.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    classifiers : dict
        ``{name: classifier}`` with ``predict_proba`` and ``class_names``.
    title : str, default=""
        Title of the image panel.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``classifiers`` not a non-empty mapping of objects with ``predict_proba`` and
        ``class_names`` (an empty one was "'Axes' object is not subscriptable").
    """
    validate_params("draw_prediction", {"classifiers": classifiers}, {"classifiers": Check(
        lambda c: isinstance(c, dict) and len(c) > 0 and all(
            callable(getattr(v, "predict_proba", None)) and hasattr(v, "class_names")
            for v in c.values()),
        "a non-empty dict of classifiers with predict_proba and class_names")})
    fig, axes = plt.subplots(1, 1 + len(classifiers), figsize=(2.6 * (1 + len(classifiers)), 2.4))
    axes[0].imshow(image)
    axes[0].set_title(title)
    axes[0].axis("off")
    for ax, (name, clf) in zip(axes[1:], classifiers.items(), strict=True):
        p = clf.predict_proba(image[None])[0]
        colours = [SPECIES_COLOURS.get(c, "gray") for c in clf.class_names]
        ax.barh(range(len(p)), p, color=colours)
        ax.set_yticks(range(len(p)), clf.class_names, fontsize=8)
        ax.set(xlim=(0, 1), title=name, xlabel="probability")
    fig.tight_layout()
    return fig


def threshold_view(detections, min_score: float, iou_threshold: float):
    """``detections`` re-thresholded: candidates scoring ``>= min_score``, then NMS.

    Parameters
    ----------
    detections : weeds.detect.Detections
        A detector's output; its stored candidates are all the view can show, so run the
        detector with a ``min_score`` no higher than the lowest threshold a slider offers.
    min_score : float
        Class probability a candidate window needs (0-1).
    iou_threshold : float
        NMS overlap above which the lower-scoring box is dropped (0-1).

    Returns
    -------
    Detections
        Kept boxes, and as candidates only those above ``min_score``.

    Raises
    ------
    ValueError
        ``min_score`` or ``iou_threshold`` not a number in [0, 1] (a NaN ``min_score`` kept
        no candidate, silently; a NaN ``iou_threshold`` passed when none was kept).
    """
    from agbot_lite.weeds import detect

    validate_params("threshold_view", locals(), {
        "min_score": Interval(float, 0, 1), "iou_threshold": Interval(float, 0, 1)})

    keep = np.asarray(detections.candidate_scores) >= min_score
    boxes, scores = detections.candidates[keep], detections.candidate_scores[keep]
    labels = tuple(np.array(detections.candidate_labels, dtype=object)[keep])
    k = detect.nms(boxes, scores, iou_threshold) if len(scores) else np.zeros(0, int)
    return detect.Detections(boxes[k], scores[k], tuple(labels[i] for i in k), boxes, scores,
                             labels, detections.n_windows, detections.n_classified)


def draw_thresholds(image: np.ndarray, detections, min_score: float = 0.7,
                    iou_threshold: float = 0.2, truth_boxes=None, truth_labels=None):
    """The detector's two thresholds on stored candidates (no re-classification).

    Thin yellow: candidates with a score ``>= min_score``; boxes: what NMS keeps of them.
    The title counts both, so every candidate crossing the threshold shows.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    detections : Detections
        A detector's output with its candidates.
    min_score : float, default=0.7
        Candidate score threshold, 0-1.
    iou_threshold : float, default=0.2
        NMS overlap threshold, 0-1.
    truth_boxes : array-like or None, default=None
        ``(K, 4)`` true boxes px.
    truth_labels : sequence of str or None, default=None
        Their labels.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        As :func:`threshold_view`.
    """
    view = threshold_view(detections, min_score, iou_threshold)
    return draw_detections(
        image, view, truth_boxes, truth_labels, show_candidates=True,
        title=f"{len(view.candidates)} candidates with score >= {min_score:.2f}, "
              f"{len(view)} boxes after NMS (IoU {iou_threshold:.2f})",
    )  # fmt: skip
