"""Widgets and figures for the vision lessons (thesis §3.2 and ch. 5).

Every ``draw_*`` function is a pure drawing function: it takes an image (and ground truth
where there is one), calls the package, and returns a matplotlib figure.  Every
``*_widget`` wraps one of them in :func:`agbot_lite.widgets.interact` with sliders.
"""

from __future__ import annotations

import numpy as np

from agbot_lite.widgets import interact, show_gray, slider
from agbot_lite.widgets.rows import draw_truth

LABEL_COLOURS = np.array([[200, 180, 150], [40, 160, 40], [230, 60, 40]], np.uint8)


def label_image(labels: np.ndarray) -> np.ndarray:
    """RGB picture of a label mask: soil beige, crop green, weed red.

    Parameters
    ----------
    labels : numpy.ndarray
        ``(H, W)`` labels 0 soil, 1 crop, 2 weed.

    Returns
    -------
    numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.

    Raises
    ------
    ValueError
        ``labels`` not an ``(H, W)`` array of integer labels 0, 1 or 2 (1.5 was drawn as
        crop, NaN and -5 were numpy's IndexError, a string int()'s ValueError, an
        ``(H, W, 3)`` array drawn as an (H, W, 3, 3) picture).
    """
    raw = np.asarray(labels)
    if raw.ndim != 2 or raw.dtype.kind not in "iub":
        raise ValueError(f"labels must be an (H, W) array of integer labels (0 soil, 1 crop, "
                         f"2 weed), got shape {raw.shape} and dtype {raw.dtype}")
    if raw.size and (raw.min() < 0 or raw.max() >= len(LABEL_COLOURS)):
        raise ValueError(f"labels must be 0 (soil), 1 (crop) or 2 (weed), got values in "
                         f"[{raw.min()}, {raw.max()}]")
    return LABEL_COLOURS[raw.astype(np.intp)]


def draw_top_view(image: np.ndarray, src_points, out_size=(120, 80), truth=None,
                  margin: float = 0.0):
    """Camera image with the four boundary points, and its top view (fig. 3.2(c)-(e)).

    ``truth`` (optional ``CropRowTruth``) draws the ground-truth rows in both views, mapped
    into the top view with the homography (the part in front of the camera: not on or past
    the homography's horizon line), so you can see whether they became parallel.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    src_points : array-like
        ``(4, 2)`` boundary points px (TL, TR, BR, BL).
    out_size : tuple of int, default=(120, 80)
        ``(width, height)`` of the top view, px.
    truth : CropRowTruth or None, default=None
        Drawn in both views when given.
    margin : float, default=0.0
        As :class:`~agbot_lite.vision.homography.TopViewWarp`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (a note instead of the top view for degenerate points).

    Raises
    ------
    TypeError, ValueError
        ``image`` not ``(H, W, 3)`` uint8, ``truth`` not a ``CropRowTruth``, or
        ``src_points``, ``out_size`` or ``margin`` refused by ``TopViewWarp``.
    """
    import matplotlib.pyplot as plt

    from agbot_lite.datasets.crbd import CropRowTruth
    from agbot_lite.vision.checks import check_color_image
    from agbot_lite.vision.homography import DegeneratePointsError, TopViewWarp

    # a float image, a str truth or a bad out_size / margin failed after the first panel
    # was drawn, in matplotlib or as an AttributeError naming nothing
    check_color_image(image, "rgb")
    if truth is not None and not isinstance(truth, CropRowTruth):
        raise TypeError(f"truth must be a CropRowTruth or None, got {type(truth).__name__}")
    try:
        warp = TopViewWarp(src_points, out_size, margin=margin)
    except DegeneratePointsError as error:
        warp, degenerate = None, error
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.5, 2.8), gridspec_kw={"width_ratios": [4, 3]})
    a.imshow(image)
    pts = np.asarray(src_points, float)
    a.plot(*np.vstack([pts, pts[:1]]).T, "-", color="yellow", lw=1)
    a.plot(pts[:, 0], pts[:, 1], "o", color="red", ms=4)
    if truth is not None:
        draw_truth(a, truth, color="r", ls="-", lw=0.6, alpha=0.7)
    a.set_xlim(0, image.shape[1])
    a.set_ylim(image.shape[0], 0)
    a.set_title("camera image and boundary points")
    a.axis("off")
    if warp is None:
        b.text(0.5, 0.5, f"no homography:\n{degenerate}", ha="center", va="center",
               wrap=True, fontsize=8, transform=b.transAxes)
        b.axis("off")
        return fig
    b.imshow(warp.warp(image))
    if truth is not None:
        # only the truth in front of the camera: a point on the horizon line (w = 0) failed
        # warp.to_top, and one past it was folded back into the view
        side = np.sign((warp.H @ [*pts.mean(axis=0), 1.0])[2])  # the quad's side of it
        for k in (-1, 0, 1):
            p = np.c_[truth.columns(k), truth.rows, np.ones(len(truth.rows))] @ warp.H.T
            ahead = p[:, 2] * side > 1e-12
            top = np.full((len(p), 2), np.nan)
            top[ahead] = p[ahead, :2] / p[ahead, 2:]
            b.plot(top[:, 0], top[:, 1], "r-", lw=0.8)
    b.set_xlim(0, out_size[0])
    b.set_ylim(out_size[1], 0)
    b.set_title("top view (rows should be parallel)")
    b.axis("off")
    fig.tight_layout()
    return fig


def top_view_widget(image: np.ndarray, src_points, out_size=(120, 80), truth=None,
                    margin: float = 0.0):
    """Move the four boundary points with sliders and watch the top view.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    src_points : array-like
        ``(4, 2)`` initial boundary points px (TL, TR, BR, BL).
    out_size : tuple of int, default=(120, 80)
        ``(width, height)`` of the top view, px.
    truth : CropRowTruth or None, default=None
        Drawn in both views when given.
    margin : float, default=0.0
        As :class:`~agbot_lite.vision.homography.TopViewWarp`.

    Returns
    -------
    Interaction
        The controls and the figure.

    Raises
    ------
    TypeError, ValueError
        ``image`` not ``(H, W, 3)`` uint8, or ``src_points`` not four finite ``(x, y)``
        points (three were numpy's IndexError, ``(4, 3)`` a slider's range error).
    """
    from agbot_lite.vision.checks import check_color_image
    from agbot_lite.vision.homography import check_points

    check_color_image(image, "rgb", name="top_view_widget: image")  # was an AttributeError
    try:
        pts = check_points(src_points, "src_points")  # (N, 2) finite, usable for a homography
        if len(pts) != 4:
            raise ValueError(f"src_points must hold exactly 4 points, got {len(pts)}")
        pts = np.rint(pts).astype(int)
    except ValueError as error:
        raise ValueError(f"top_view_widget: {error}") from None
    w, h = image.shape[1], image.shape[0]

    def draw(top_y, bottom_y, top_left, top_right, bottom_left, bottom_right):
        src = [[top_left, top_y], [top_right, top_y], [bottom_right, bottom_y],
               [bottom_left, bottom_y]]
        return draw_top_view(image, src, out_size, truth, margin)

    return interact(
        draw,
        top_y=slider(int(pts[0, 1]), 0, h - 2, 1, "top row"),
        bottom_y=slider(int(pts[2, 1]), 1, h - 1, 1, "bottom row"),
        top_left=slider(int(pts[0, 0]), 0, w, 1, "top-left x"),
        top_right=slider(int(pts[1, 0]), 0, w, 1, "top-right x"),
        bottom_left=slider(int(pts[3, 0]), 0, w, 1, "bottom-left x"),
        bottom_right=slider(int(pts[2, 0]), 0, w, 1, "bottom-right x"),
    )


def draw_segmentation(image: np.ndarray, plant_mask: np.ndarray | None = None,
                      index: str = "green", threshold: float | None = None,
                      morphology: str | None = "open-close", kernel_size: int = 3):
    """Image, mapped index with its threshold, and the mask (IoU in the title when the
    true plant mask is given).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    plant_mask : numpy.ndarray or None, default=None
        ``(H, W)`` bool true plant mask.
    index : str, default="green"
        Vegetation index (:data:`~agbot_lite.vision.vegetation.INDEX_NAMES`).
    threshold : float or None, default=None
        On the 0-255 mapped index; None is Otsu's.
    morphology : str or None, default="open-close"
        As :func:`~agbot_lite.vision.vegetation.clean_mask`.
    kernel_size : int, default=3
        Odd structuring-element side, px.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.pyplot as plt

    from agbot_lite.vision.vegetation import mask_iou, segment_vegetation

    seg = segment_vegetation(image, "rgb", index=index, morphology=morphology,
                             kernel_size=kernel_size, threshold=threshold)
    fig, axes = plt.subplots(1, 4, figsize=(9.5, 2.2),
                             gridspec_kw={"width_ratios": [1, 1, 1, 0.9]})
    axes[0].imshow(image)
    axes[0].set_title("image")
    show_gray(axes[1], seg.index_u8)
    axes[1].set_title(f"{index.upper()} mapped to 0-255")
    show_gray(axes[2], seg.mask)
    title = f"mask (t = {seg.threshold:.0f})"
    if plant_mask is not None:
        title += f", IoU {mask_iou(seg.mask, plant_mask):.3f}"
    axes[2].set_title(title)
    for ax in axes[:3]:
        ax.axis("off")
    axes[3].hist(seg.index_u8.ravel(), 64, range=(0, 256), color="0.5")
    axes[3].axvline(seg.threshold, color="r")
    axes[3].set_yticks([])
    axes[3].set_title("histogram and threshold")
    fig.tight_layout()
    return fig


def segmentation_widget(image: np.ndarray, plant_mask: np.ndarray | None = None):
    """Index, threshold (0 = Otsu), morphology and kernel size as controls.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    plant_mask : numpy.ndarray or None, default=None
        ``(H, W)`` bool true plant mask.

    Returns
    -------
    Interaction
        The controls and the figure.
    """
    import ipywidgets as w

    def draw(index, threshold, morphology, kernel_size):
        return draw_segmentation(image, plant_mask, index,
                                 None if threshold == 0 else float(threshold),
                                 None if morphology == "none" else morphology, kernel_size)

    return interact(
        draw,
        index=w.Dropdown(options=["exg", "exgr", "cive", "green"], value="green",
                         description="index"),
        threshold=slider(0, 0, 254, 1, "threshold (0 = Otsu)"),
        morphology=w.Dropdown(options=["none", "open", "close", "open-close"],
                              value="open-close", description="morphology"),
        kernel_size=slider(3, 1, 11, 2, "kernel"),
    )


def draw_histograms(images, titles):
    """R, G, B histograms of some images side by side, with mean/skew/kurtosis in legends.

    Parameters
    ----------
    images : sequence of numpy.ndarray
        ``(H, W, 3)`` uint8 RGB images.
    titles : sequence of str
        One per image.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        No image, or not one title per image (they were matplotlib's "Number of columns
        must be a positive integer" and a ``zip(strict=True)`` error).
    """
    import matplotlib.pyplot as plt

    from agbot_lite.vision.quality import ChannelStats, channel_histograms, histogram_moments

    images, titles = list(images), list(titles)
    if not images:
        raise ValueError("draw_histograms: images is empty; give at least one (H, W, 3) image")
    if len(titles) != len(images):
        raise ValueError(f"draw_histograms: one title per image, got {len(titles)} titles for "
                         f"{len(images)} images")
    fig, axes = plt.subplots(1, len(images), figsize=(3.0 * len(images), 2.3), squeeze=False)
    for ax, image, title in zip(axes[0], images, titles, strict=True):
        hist = channel_histograms(image)
        s = ChannelStats(*histogram_moments(hist))  # = image_statistics, histograms once
        for c, colour in enumerate(("r", "g", "b")):
            ax.plot(hist[c], color=colour, lw=0.9,
                    label=f"{colour.upper()}: skew {s.skewness[c]:.2f}, kurt {s.kurtosis[c]:.2f}")
        ax.set_xlim(0, 255)
        ax.set(xlabel="grey level (0-255)", ylabel="pixels")
        ax.set_title(title)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def draw_clahe(image: np.ndarray, plant_mask: np.ndarray | None = None,
               clip_limit: float = 3.0, grid: int = 8, mode: str = "channels"):
    """Before/after CLAHE: images and GREEN masks (IoU when the plant mask is given).

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    plant_mask : numpy.ndarray or None, default=None
        ``(H, W)`` bool true plant mask.
    clip_limit : float, default=3.0
        CLAHE clip limit.
    grid : int, default=8
        Tiles per side.
    mode : {"channels", "lab"}, default="channels"
        As :func:`~agbot_lite.vision.quality.apply_clahe`.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import matplotlib.pyplot as plt

    from agbot_lite.vision.quality import apply_clahe
    from agbot_lite.vision.vegetation import mask_iou, segment_vegetation

    after = apply_clahe(image, "rgb", clip_limit, (grid, grid), mode)
    fig, axes = plt.subplots(1, 4, figsize=(9.5, 2.1))
    panels = [(image, "original"), (after, f"CLAHE clip {clip_limit:g}, {grid}x{grid}")]
    for k, (img, name) in enumerate(panels):
        seg = segment_vegetation(img, "rgb", index="green")
        axes[2 * k].imshow(img)
        axes[2 * k].set_title(name)
        show_gray(axes[2 * k + 1], seg.mask)
        t = "GREEN mask"
        if plant_mask is not None:
            t += f", IoU {mask_iou(seg.mask, plant_mask):.3f}"
        axes[2 * k + 1].set_title(t)
    for ax in axes:
        ax.axis("off")
    fig.tight_layout()
    return fig


def clahe_widget(image: np.ndarray, plant_mask: np.ndarray | None = None):
    """CLAHE clip limit, tile grid and mode as controls.

    Parameters
    ----------
    image : numpy.ndarray
        ``(H, W, 3)`` uint8 RGB.
    plant_mask : numpy.ndarray or None, default=None
        ``(H, W)`` bool true plant mask.

    Returns
    -------
    Interaction
        The controls and the figure.
    """
    import ipywidgets as w

    return interact(
        lambda clip_limit, grid, mode: draw_clahe(image, plant_mask, clip_limit, grid, mode),
        clip_limit=slider(3.0, 0.5, 10.0, 0.5, "clip limit"),
        grid=slider(8, 1, 16, 1, "tiles per side"),
        mode=w.Dropdown(options=["channels", "lab"], value="channels", description="mode"),
    )
