"""``python -m agbot_lite two-camera-homography LEFT RIGHT``: table 7.1 for a checkerboard pair.

Finds the checkerboard's inner corners in both images, fits the left-to-right homography
with each estimator of table 7.1 (least squares, RANSAC, LMedS, PROSAC) and prints, per
estimator, the matrix and the mean reprojection error in px/point (left corners mapped
onto the right image).  ``--json OUT`` writes the same as JSON.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from agbot_lite.commands.common import add_overwrite, check_out_file, real


def pattern(text: str) -> str:
    """``--pattern``: inner corners as COLSxROWS, each from 2 to 100 (the text is passed on)."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"must be inner corners like 7x7, got {text!r}")
    if not all(2 <= int(p) <= 100 for p in parts):
        raise argparse.ArgumentTypeError(f"needs 2 to 100 inner corners each way, got {text!r}")
    return text


def calibrate(left: Path, right: Path, pattern: str = "7x7", ransac_threshold: float = 3.0) -> dict:
    """Everything the command reports, as a JSON-ready dict."""
    from agbot_lite.datasets.two_camera import read_image
    from agbot_lite.vision.two_camera import ESTIMATOR_LABELS, TwoCameraHomography

    images = [read_image(left), read_image(right)]
    calibration = TwoCameraHomography(pattern, ransac_threshold=ransac_threshold).fit(
        images[0], images[1], order="bgr"
    )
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
                "rms_error_px": fit.rms_error,
                "inliers": fit.n_inliers,
            }
            for name, fit in calibration.fits.items()
        },
    }


def format_report(report: dict) -> str:
    """Human-readable version of :func:`calibrate`'s dict."""
    cols, rows = report["pattern"]
    lines = [f"{report['corners']} corners ({cols}x{rows}), homography {report['direction']}", ""]
    for name, fit in report["estimators"].items():
        lines.append(
            f"{fit['label']} ({name}): {fit['mean_error_px_per_point']:.3f} px/point, "
            f"{fit['inliers']}/{report['corners']} inliers"
        )
        for row in fit["H"]:
            lines.append("    [" + " ".join(f"{v: .9e}" for v in row) + "]")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.json is not None:
        check_out_file(args.json, "--json", overwrite=args.overwrite)
    report = calibrate(args.left, args.right, args.pattern, args.ransac_threshold)
    print(format_report(report))
    if args.json is not None:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "two-camera-homography",
        help="checkerboard homography between two cameras, per estimator (table 7.1)",
    )
    parser.add_argument("left", type=Path, help="left camera image of the checkerboard")
    parser.add_argument("right", type=Path, help="right camera image of the checkerboard")
    parser.add_argument("--pattern", type=pattern, default="7x7",
                        help="inner corners, e.g. 7x7 (default)")
    parser.add_argument(
        "--ransac-threshold",
        type=real(0.0, exclusive_minimum=True),
        default=3.0,
        help="inlier distance in px for RANSAC/PROSAC, > 0 (default 3)",
    )
    parser.add_argument("--json", type=Path, default=None, help="also write the report as JSON")
    add_overwrite(parser, "the --json file")
    parser.set_defaults(func=run)
