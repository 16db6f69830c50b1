"""Embedded samples of the synthetic field: a few frames per preset and one short drive.

Layout (like CRBD, so :func:`agbot_lite.datasets.crbd.iter_crbd` reads it unchanged)::

    field/images/<preset>_<n>.png    RGB frames, 320x240 (lossless PNG of the rendered frame)
    field/gt/<preset>_<n>.crp        exact crop-row ground truth
    field/labels/<preset>_<n>.png    label mask: 0 soil, 1 crop, 2 weed (raw values)
    field/drive/images/frame_NNN.jpg a 30-frame forward drive (JPEG, quality 95; a lost
                                     frame is an all-black image)
    field/drive/gt/frame_NNN.crp     ground truth of every frame, lost ones included
    field/drive/labels/frame_NNN.png label masks
    field/drive/drive.json           fps, speed, seed, lost frames and each frame's pose

``python -m agbot_lite make-samples --group field`` regenerates them deterministically.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import cv2

from agbot_lite.datasets.crbd import write_crp
from agbot_lite.synth.field import PRESETS, FieldFrame, render_drive, render_field

SAMPLE_GROUP = "field"

#: Frames per preset and the drive's length.
FRAMES_PER_PRESET = 3
DRIVE_FRAMES = 30
DRIVE_PRESET = "easy"


def _write_frame(frame: FieldFrame, folder: Path, name: str, ext: str = ".png") -> list[Path]:
    paths = [folder / "images" / f"{name}{ext}", folder / "gt" / f"{name}.crp",
             folder / "labels" / f"{name}.png"]
    for p in paths:
        p.parent.mkdir(parents=True, exist_ok=True)
    params = [cv2.IMWRITE_JPEG_QUALITY, 95] if ext == ".jpg" else [cv2.IMWRITE_PNG_COMPRESSION, 9]
    if not cv2.imwrite(str(paths[0]), cv2.cvtColor(frame.image, cv2.COLOR_RGB2BGR), params):
        raise OSError(f"could not write {paths[0]}")
    write_crp(frame.truth, paths[1])
    if not cv2.imwrite(str(paths[2]), frame.labels):
        raise OSError(f"could not write {paths[2]}")
    return paths


def write_field_frames(folder: Path, frames: Iterable[tuple[str, str, int]]) -> list[Path]:
    """Render ``(name, preset, seed)`` frames into a CRBD-format ``folder``.

    Each frame gives ``images/<name>.png``, ``gt/<name>.crp`` (exact truth) and
    ``labels/<name>.png``; returns the files written.

    Parameters
    ----------
    folder : Path
        Output folder (sub-folders created).
    frames : iterable of tuple of (str, str, int)
        ``(name, preset, seed)`` of every frame.

    Returns
    -------
    list of Path
        Three files per frame.

    Raises
    ------
    OSError
        OpenCV could not write an image.
    """
    folder = Path(folder)
    written: list[Path] = []
    for name, preset, seed in frames:
        written += _write_frame(render_field(preset, seed=seed), folder, name)
    return written


def make_samples(folder: Path) -> list[Path]:
    """Write the field sample group into ``folder``; return the files written.

    Parameters
    ----------
    folder : Path
        Output folder.

    Returns
    -------
    list of Path
        Every file written.
    """
    folder = Path(folder)
    written = write_field_frames(
        folder,
        [(f"{preset}_{n}", preset, n) for preset in PRESETS for n in range(FRAMES_PER_PRESET)],
    )
    drive = render_drive(DRIVE_PRESET, n_frames=DRIVE_FRAMES, seed=0, lost_prob=0.07)
    poses = []
    for i, frame in enumerate(drive.frames):
        written += _write_frame(frame, folder / "drive", f"frame_{i:03d}", ".jpg")
        p = frame.params
        poses.append({"frame": i, "time": round(frame.time, 6), "lost": frame.lost,
                      "x0": round(p.x0, 6), "y0": round(p.y0, 6),
                      "yaw_deg": round(p.yaw_deg, 6), "pitch_deg": round(p.pitch_deg, 6),
                      "roll_deg": round(p.roll_deg, 6), "cam_height": round(p.cam_height, 6)})
    meta = {"preset": DRIVE_PRESET, "fps": drive.fps, "speed_m_per_s": drive.speed,
            "seed": drive.seed, "lost": drive.lost, "frames": poses}
    path = folder / "drive" / "drive.json"
    path.write_text(json.dumps(meta, indent=1) + "\n")
    written.append(path)
    return written
