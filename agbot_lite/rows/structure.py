"""Does an image's plant signal have any spatial structure at all? (the "no plants" gate)

A crop-row detector asked for rows on random noise finds some: HDBSCAN clusters the blobs
that the mask's 3x3 opening and closing make out of isolated pixels, the joint model bends
rows through them, and the plants' periodicity about those rows
(:func:`agbot_lite.rows.plant_score.row_confidence`) is then 0.05-0.09 on uniform RGB,
green or grey Gaussian noise, which is also what correct rows score on the weakest real
frames (crop_row_006 zoomed out: CRDA 0.675 at 0.064).  So the confidence cannot say "no
rows" there; a property of the image before any row is fitted can.

Plants are objects many pixels wide: a pixel next to a leaf pixel is itself probably leaf,
so the plant weights of neighbouring pixels are strongly correlated.  Independent pixel
noise has no such correlation, whatever its colour distribution.  :func:`plant_coherence`
measures it as the lag-1 spatial autocorrelation (Moran's I with the neighbour pairs of one
direction) of the soft plant weights ``max(0, ExG - 0.02)``
(:func:`agbot_lite.rows.plant_score.plant_weights`), the smaller of the horizontal and the
vertical one, so stripes (correlated along one axis only) do not pass either.  Under
spatial independence its expectation is ``-1 / (N - 1)`` and its standard deviation about
``1 / sqrt(N)`` (0.004 for a 320x240 frame); on every real frame we have (crbd-dev, its nine
camera variants, CWFID, the synthetic fields) it is 0.65 or more.  It is computed on the
weights the detector computes anyway, in about 0.1 ms.

What it does not do: noise with spatial correlation of its own (blurred or blocky noise,
JPEG-compressed colour noise, whose chroma is subsampled in 2x2 blocks) has plant-sized
blobs, and this statistic passes it like a weedy field without rows (docs/rows.md,
section "norows7").
"""

from __future__ import annotations

import numpy as np

#: Default :class:`~agbot_lite.rows.carolif.Carolif` ``min_structure``: below this
#: :func:`plant_coherence` the detector returns no rows.  Chosen between the largest value
#: on uniform RGB, green and grey Gaussian noise (0.006 over 300 images) and the smallest on
#: real and synthetic field frames (0.65, 708 frames: crbd-dev, its 513 camera variants,
#: CWFID, 99 synthetic); held-out independent-pixel noise
#: (salt and pepper, stripes, other sizes, hue and green-channel noise, JPEG-compressed
#: green noise) stays below 0.18 (docs/rows.md, section "norows7").
MIN_STRUCTURE = 0.3


def plant_coherence(weights: np.ndarray) -> float:
    """Spatial coherence of plant weights: the smaller of their horizontal and vertical
    lag-1 autocorrelations (Moran's I over the neighbour pairs of that direction).

    ``I = (N / n_pairs) * sum_pairs (w_i - m)(w_j - m) / sum_i (w_i - m)^2`` with ``m`` the
    mean of all ``N`` weights: about 0 (``-1 / (N - 1)`` expected, standard deviation about
    ``1 / sqrt(N)``) for independent pixels, near 1 for objects many pixels wide; at most
    about 1 in magnitude.

    Parameters
    ----------
    weights : numpy.ndarray
        (H, W) finite plant weights (e.g. :func:`agbot_lite.rows.plant_score.plant_weights`),
        H, W >= 2; float32 or float64.

    Returns
    -------
    float
        The coherence; 0.0 for constant weights (no structure at all, e.g. bare soil with
        every weight 0 or an image of one colour).

    Raises
    ------
    ValueError
        If ``weights`` is not a 2-D array of at least 2 x 2 finite numbers.
    """
    w = np.asarray(weights)
    if w.ndim != 2 or min(w.shape) < 2 or not np.issubdtype(w.dtype, np.number):
        raise ValueError(f"weights must be a 2-D numeric array of at least 2 x 2 pixels, got "
                         f"{w.dtype} {w.shape}")
    mean = w.mean(dtype=np.float64)  # NaN or inf anywhere makes it non-finite
    if not np.isfinite(mean):
        raise ValueError("weights must be finite (got NaN or inf)")
    centred = w - mean.astype(w.dtype)  # (one new array; float32 stays float32)
    flat = centred.ravel()
    total = float(np.dot(flat, flat))
    if total <= 0.0:
        return 0.0
    h, width = centred.shape
    n = centred.size
    # vertical pairs are one image row apart: two contiguous views of the flat array
    vertical = float(np.dot(flat[:-width], flat[width:])) / (n - width)
    # horizontal pairs within each image row (einsum walks the strided views without a copy)
    horizontal = float(np.einsum("ij,ij->", centred[:, :-1], centred[:, 1:])) / (n - h)
    return min(horizontal, vertical) * n / total
