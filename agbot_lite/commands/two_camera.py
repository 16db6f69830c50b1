"""``python -m agbot_lite two-camera-homography LEFT RIGHT``: table 7.1 for a checkerboard pair.

Finds the checkerboard's inner corners in both images, fits the left-to-right homography
with each estimator of table 7.1 (least squares, RANSAC, LMedS, PROSAC) and prints, per
estimator, the matrix and the reprojection error (left corners mapped onto the right image)
three ways, as :class:`~agbot_lite.vision.homography.HomographyFit` reports it: the mean over
all corners in px/point (how table 7.1 is printed), the mean over the estimator's inliers, and
the sum of squared distances in px² that §7.2.1 says is minimised.  ``--json OUT`` writes the
same as JSON (``inlier_mean_error_px_per_point`` is null when an estimator kept no corner).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agbot_lite.commands.common import CommandError, add_overwrite, check_out_file, real


def pattern(text: str) -> str:
    """``--pattern``: inner corners as COLSxROWS, each from 3 to 100 (the text is passed on).

    Parameters
    ----------
    text : str
        The option's text.

    Returns
    -------
    str
        ``text`` unchanged.

    Raises
    ------
    argparse.ArgumentTypeError
        Not ``COLSxROWS`` with 3 (OpenCV's minimum) to 100 each.
    """
    from agbot_lite.vision.two_camera import MIN_PATTERN

    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"must be inner corners like 7x7, got {text!r}")
    if not all(MIN_PATTERN <= int(p) <= 100 for p in parts):  # 2x2 failed inside OpenCV
        raise argparse.ArgumentTypeError(
            f"needs {MIN_PATTERN} to 100 inner corners each way, got {text!r}")
    return text


def calibrate(left: Path, right: Path, pattern: str = "7x7", ransac_threshold: float = 3.0) -> dict:
    """Everything the command reports, as a JSON-ready dict.

    Parameters
    ----------
    left, right : Path
        The two camera images of the checkerboard.
    pattern : str, default="7x7"
        Inner corners, ``COLSxROWS``.
    ransac_threshold : float, default=3.0
        Inlier distance in px for RANSAC and PROSAC (> 0).

    Returns
    -------
    dict
        ``left``, ``right``, ``pattern``, ``corners``, ``direction`` and per estimator ``H``
        and its errors (px/point, px²) and inlier count.

    Raises
    ------
    CheckerboardNotFound
        The pattern is not found in an image.
    ValueError
        An image too small for checkerboard detection.
    CommandError
        An estimator's fit degenerates at this ``--ransac-threshold``.
    """
    from agbot_lite.datasets.two_camera import read_image
    from agbot_lite.vision.homography import SingularFitError
    from agbot_lite.vision.two_camera import ESTIMATOR_LABELS, TwoCameraHomography

    images = [read_image(left), read_image(right)]
    try:
        calibration = TwoCameraHomography(pattern, ransac_threshold=ransac_threshold).fit(
            images[0], images[1], order="bgr"
        )
    except SingularFitError as error:  # name the option, not the library argument
        raise CommandError(
            f"{ESTIMATOR_LABELS[error.method]} ({error.method}) returned a singular "
            f"homography with --ransac-threshold {error.ransac_threshold:g}: every corner "
            "is an inlier and the fit degenerates; use a smaller --ransac-threshold"
        ) from error
    return {
        "left": str(left),
        "right": str(right),
        "pattern": list(calibration.pattern),
        "corners": len(calibration.left_corners),
        "direction": "left image -> right image",
        "estimators": {
            name: {
                "label": ESTIMATOR_LABELS[name],
                "H": fit.H.tolist(),
                "mean_error_px_per_point": fit.mean_error,
                "inlier_mean_error_px_per_point": (
                    fit.inlier_mean_error if fit.n_inliers else None  # JSON has no NaN
                ),
                "sum_squared_error_px2": fit.sum_squared_error,
                "rms_error_px": fit.rms_error,
                "inliers": fit.n_inliers,
            }
            for name, fit in calibration.fits.items()
        },
    }


def format_report(report: dict) -> str:
    """Human-readable version of :func:`calibrate`'s dict.

    Parameters
    ----------
    report : dict
        As returned by :func:`calibrate`.

    Returns
    -------
    str
        Multi-line report.
    """
    cols, rows = report["pattern"]
    lines = [f"{report['corners']} corners ({cols}x{rows}), homography {report['direction']}", ""]
    for name, fit in report["estimators"].items():
        inlier = fit["inlier_mean_error_px_per_point"]
        lines.append(
            f"{fit['label']} ({name}): {fit['mean_error_px_per_point']:.3f} px/point "
            f"(inliers {'-' if inlier is None else f'{inlier:.3f}'} px/point, "
            f"sum of squares {fit['sum_squared_error_px2']:.3g} px²), "
            f"{fit['inliers']}/{report['corners']} inliers"
        )
        for row in fit["H"]:
            lines.append("    [" + " ".join(f"{v: .9e}" for v in row) + "]")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Run the ``two-camera-homography`` command.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (see :func:`register`).

    Returns
    -------
    int
        Exit status: 0 (errors raise, the CLI prints them as one ``error:`` line).
    """
    if args.json is not None:
        check_out_file(args.json, "--json", overwrite=args.overwrite,
                       inputs=(args.left, args.right))
    report = calibrate(args.left, args.right, args.pattern, args.ransac_threshold)
    print(format_report(report))
    if args.json is not None:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


def register(subparsers) -> None:
    """Add the ``two-camera-homography`` sub-command and its options to the CLI.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is :func:`run`.
    """
    parser = subparsers.add_parser(
        "two-camera-homography",
        help="checkerboard homography between two cameras, per estimator (table 7.1)",
    )
    parser.add_argument("left", type=Path, help="left camera image of the checkerboard")
    parser.add_argument("right", type=Path, help="right camera image of the checkerboard")
    parser.add_argument("--pattern", type=pattern, default="7x7",
                        help="inner corners COLSxROWS, 3 to 100 each (OpenCV needs at "
                             "least 3x3), default 7x7")
    parser.add_argument(
        "--ransac-threshold",
        type=real(0.0, exclusive_minimum=True),
        default=3.0,
        help="inlier distance in px for RANSAC/PROSAC, > 0 (default 3)",
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the report as JSON")
    add_overwrite(parser, "the --json file")
    parser.set_defaults(func=run)
