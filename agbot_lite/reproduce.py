"""Recompute every thesis number the toolkit covers; printed value versus computed, per row.

Each row calls the chapter module that owns the method (nothing is re-implemented here)
and gets a status:

``matched``            computed equals the printed value within the tolerance;
``matched verified``   the print is wrong (a documented slip) and the computed value equals
                       the independently verified one within the tolerance;
``documented slip``    the same without ``thesis_values.json`` at hand: the computed value
                       differs from a print known to be wrong, for the reason given;
``reported``           no printed value to match on this data (a different image set,
                       hardware-dependent timings, a value the thesis shows only in a figure):
                       the reason says which;
``skipped``            needs the reference data (``../shared``) that is not here;
``not available``      the module that computes it is not in this installation;
``MISMATCH``           neither the printed nor the verified value is reproduced.

Printed values.  The inputs and printed results of the thesis's worked examples are short
lists of numbers; they are quoted in :mod:`agbot_lite.thesis` (``PRINTED``, cited by
example / table / equation) so that the evidence, quality and fuzzy rows run on a fresh clone.  When
``thesis_values.json`` is available (``../shared`` or ``--shared``), its printed and
verified values and its tolerances are used instead, and a row checks that the quoted
copy agrees with it.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from agbot_lite.thesis import PRINTED, TABLE_6_8_PRECISION, TABLE_6_8_RECALL
from agbot_lite.vision.checks import Check, validate_params

DEFAULT_TOL = 1e-3
#: The chapters :func:`reproduce` covers (its ``only=``).
CHAPTERS = ("ch3", "ch4", "ch5", "ch6", "ch7")


@dataclass(frozen=True)
class Row:
    """One line of the report.

    Parameters
    ----------
    section : str
        Chapter heading the row belongs to.
    item : str
        What is compared.
    printed : str
        The printed value, formatted.
    computed : str
        The computed value, formatted.
    status : str
        One of the statuses of the module docstring.
    reason : str, default=""
        Tolerance, slip or why the row is only reported.
    """

    section: str
    item: str
    printed: str
    computed: str
    status: str
    reason: str = ""


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, Mapping):  # PRINTED's tables are read-only mappings
        return "{" + ", ".join(f"{k}: {_fmt(v)}" for k, v in x.items()) + "}"
    if isinstance(x, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, (bool, np.bool_)):
        return str(bool(x))
    if isinstance(x, (int, float, np.floating, np.integer)):
        return f"{float(x):.4g}"
    return str(x)


def _flat(x) -> np.ndarray:
    if isinstance(x, Mapping):
        return np.array([float(v) for v in x.values()])
    return np.asarray(x, float).ravel()


def _close(a, b, tol: float) -> bool:
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        keys = set(a) | set(b)
        return all(abs(float(a.get(k, 0.0)) - float(b.get(k, 0.0))) <= tol + 1e-12 for k in keys)
    a, b = _flat(a), _flat(b)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol + 1e-12))


def compare(section: str, item: str, computed, printed, tol: float = DEFAULT_TOL,
            verified=None, slip: str = "") -> Row:
    """A row: ``matched`` / ``matched verified`` (with the slip) / ``documented slip`` /
    ``MISMATCH``.

    Parameters
    ----------
    section : str
        Chapter heading.
    item : str
        What is compared.
    computed : object
        Number, sequence, array or dict of numbers.
    printed : object or None
        The printed value (same structure), None when unknown.
    tol : float, default=DEFAULT_TOL
        Absolute tolerance (:data:`DEFAULT_TOL` is 1e-3).
    verified : object or None, default=None
        The independently verified value, when the print is known to be wrong.
    slip : str, default=""
        Why the print is wrong.

    Returns
    -------
    Row
        ``matched``, ``matched verified``, ``documented slip`` (a ``slip`` without a
        ``verified`` value) or ``MISMATCH``.
    """
    if not isinstance(tol, (int, float, np.integer, np.floating)) or not np.isfinite(tol) \
            or tol < 0:
        # a NaN or negative tolerance (e.g. from thesis_values.json) reported MISMATCH
        raise ValueError(f"{section} / {item}: tolerance must be a finite number >= 0, "
                         f"got {tol!r}")
    if printed is not None and _close(computed, printed, tol):
        return Row(section, item, _fmt(printed), _fmt(computed), "matched", f"tol {tol:g}")
    if verified is not None and _close(computed, verified, tol):
        return Row(section, item, _fmt(printed), _fmt(computed), "matched verified",
                   f"tol {tol:g}; verified {_fmt(verified)}; {slip}".rstrip("; "))
    if verified is None and slip:
        return Row(section, item, _fmt(printed), _fmt(computed), "documented slip",
                   f"{slip}; the verified value is in ../shared thesis_values.json")
    return Row(section, item, _fmt(printed), _fmt(computed), "MISMATCH",
               f"tol {tol:g}" + (f"; verified {_fmt(verified)}" if verified is not None else ""))


def _masses(m) -> dict:
    """A mass function as {focal: value} with focal sets written as strings (e.g. 'AC')."""
    return {k: v for k, v in m.to_dict().items()}


class _Values:
    """Printed/verified values and tolerances: thesis_values.json when present, else PRINTED."""

    def __init__(self, json_values: dict | None):
        self.j = json_values

    @property
    def source(self) -> str:
        return "thesis_values.json" if self.j else "quoted printed values (no ../shared)"


# ----------------------------------------------------------------------------- chapter 6
def rows_evidence(v: _Values) -> list[Row]:
    """Chapter 6 rows: the worked examples of the evidence chapter, recomputed.

    Parameters
    ----------
    v : _Values
        Printed/verified values and tolerances.

    Returns
    -------
    list of Row
        One per compared number.
    """
    from agbot_lite.evidence import (
        MassFunction,
        bpa_from_classifier,
        entropy,
        fuse,
        space_fusion,
        time_fusion,
    )

    out = []
    j = v.j or {}
    sec = "ch. 6 evidence"
    # entropies, examples 6.5 and 6.6
    e5 = j.get("entropy", {}).get("example_6_5", {})
    m5 = MassFunction("abc", PRINTED["ex6_5"]["masses"], normalize=True)
    for kind in ("shannon", "deng", "proposed"):
        out.append(compare(sec, f"example 6.5 {kind} entropy", entropy(m5, kind),
                           e5.get("printed", PRINTED["ex6_5"]["printed"])[kind],
                           e5.get("tol", 1e-3)))
    e6 = j.get("entropy", {}).get("example_6_6", {})
    subsets = ["a", "b", "c", "ab", "ac", "bc", "abc"]
    m6 = MassFunction("abc", {s: 1 / 7 for s in subsets}, normalize=True)
    printed6 = e6.get("printed", PRINTED["ex6_6"]["printed"])
    for kind in ("shannon", "deng", "proposed"):
        ver = e6.get("verified", {}).get(kind)
        out.append(compare(sec, f"example 6.6 {kind} entropy", entropy(m6, kind), printed6[kind],
                           e6.get("tol", 1e-3), ver,
                           "the print rounds to two decimals" if kind == "proposed" else ""))
    # example 6.7, the eight steps
    x = j.get("space_fusion_example_6_7", {})
    P = PRINTED["ex6_7"]
    sensors = [MassFunction("ABC", s) for s in x.get("fod") and x["sensors"] or P["sensors"]]
    r = space_fusion(sensors)
    printed_entropies = x.get("entropies", {}).get("printed", P["entropies"])
    rp = space_fusion(sensors, entropies=printed_entropies)
    g = lambda key, sub="printed": x.get(key, {}).get(sub)  # noqa: E731
    tol = lambda key: x.get(key, {}).get("tol", 1e-4)  # noqa: E731
    slip = ("the appendix arithmetic of the printed entropies for sensors 3-5 departs from "
            "eq. 6.11")
    out.append(compare(sec, "example 6.7 distance sums d_i (eq. 6.14)", r.d,
                       g("distance_sums_d_i") or P["d"], tol("distance_sums_d_i")))
    out.append(compare(sec, "example 6.7 global mean distance (eq. 6.15)", r.d_mean,
                       g("global_average_distance") or P["d_mean"], 1e-3))
    out.append(compare(sec, "example 6.7 entropies (eq. 6.11)", r.entropies,
                       printed_entropies, 1e-3, g("entropies", "verified_eq_6_11"),
                       slip.replace("the appendix arithmetic of the printed entropies",
                                    "the printed entropies")))
    out.append(compare(sec, "example 6.7 weights from the printed entropies", rp.weights,
                       g("weights") or P["weights"], tol("weights")))
    out.append(compare(sec, "example 6.7 weights by eq. 6.11", r.weights,
                       g("weights") or P["weights"], tol("weights"),
                       g("weights", "verified_eq_6_11"), slip))
    out.append(compare(sec, "example 6.7 modified evidence (step 7)", _masses(r.modified),
                       g("modified_evidence") or P["modified"], tol("modified_evidence"),
                       g("modified_evidence", "verified_eq_6_11"), slip))
    out.append(compare(sec, "example 6.7 fused, printed entropies (table 6.4)",
                       _masses(rp.fused), g("fused_all_five") or P["fused"],
                       tol("fused_all_five")))
    out.append(compare(sec, "example 6.7 fused by eq. 6.11 (table 6.4)", _masses(r.fused),
                       g("fused_all_five") or P["fused"], tol("fused_all_five"),
                       g("fused_all_five", "verified_eq_6_11"), slip))
    m12 = _masses(space_fusion(sensors[:2]).fused)
    out.append(compare(sec, "table 6.4 first two sensors m12", m12,
                       g("fused_first_two_sensors_m12") or P["m12"], 1e-4))
    out.append(compare(sec, "table 6.4 Murphy, five sensors", _masses(fuse(sensors, "murphy")),
                       g("murphy_all_five") or P["murphy"], tol("murphy_all_five")))
    ds = x.get("dempster_sequential", {})
    out.append(compare(sec, "table 6.4 Dempster m12", _masses(fuse(sensors[:2], "dempster")),
                       ds.get("printed_all_columns", P["dempster"]), ds.get("tol", 1e-4)))
    out.append(compare(sec, "table 6.4 Dempster, five sensors", _masses(fuse(sensors, "dempster")),
                       ds.get("printed_all_columns", P["dempster"]), ds.get("tol", 1e-4),
                       ds.get("verified", {}).get("m12345"),
                       "the printed row repeats m12 in every column"))
    # example 6.8, time fusion
    t = j.get("time_fusion_example_6_8", {})
    steps = [MassFunction("ABC", s) for s in t.get("steps", PRINTED["ex6_8"]["steps"])]
    for label, k in (("T1..T2", 2), ("T1..T4", 4), ("T1..T5", 5)):
        fused = _masses(time_fusion(steps[:k], ts=k).fused)
        ver = t.get("verified_cumulative", {}).get(label)
        if k == 5:
            out.append(compare(sec, "example 6.8 m(A) after five steps", fused["A"],
                               PRINTED["ex6_8"]["final_A"], 1e-3,
                               ver["A"] if ver else None,
                               "the text rounds down; table 6.6 shifts the columns"))
        if ver is not None:
            out.append(compare(sec, f"example 6.8 cumulative {label} (table 6.6)", fused, None,
                               t.get("tol", 1e-3), ver,
                               "table 6.6 prints T1..T2 under T4 and T1..T4 under T5"))
        elif k != 5:
            out.append(Row(sec, f"example 6.8 cumulative {label}", "-", _fmt(fused), "skipped",
                           "the verified cumulative values are in ../shared thesis_values.json"))
    # eq. 6.29
    b = j.get("bpa_from_classifier_eq_6_29", {})
    pr = b.get("precision", TABLE_6_8_PRECISION)  # table 6.8, shared with the streams
    rc = b.get("recall", TABLE_6_8_RECALL)
    m = bpa_from_classifier({"ragweed": 1.0}, ("cocklebur", "pigweed", "ragweed"), pr, rc)
    comp = {"ragweed": m["ragweed"], "theta": m["theta"]}
    out.append(compare(sec, "eq. 6.29-6.30 BPA of a 100 % ragweed output", comp,
                       b.get("example", {}).get("bpa", PRINTED["eq6_29"]["bpa"]), 1e-4))
    # application, figs. 6.10 / 6.12 (no printed numbers)
    from agbot_lite.ablation import evaluate_streams
    from agbot_lite.synth.streams import three_camera_stream

    streams = three_camera_stream("faulty", 150, seed=0)
    ev = evaluate_streams(streams, (1, 10), ("dempster", "proposed"))
    out.append(Row(sec, "fig. 6.10 faulty camera: share of frames correct", "figure only",
                   f"raw {_fmt(list(ev.raw.values()))}, "
                   f"Dempster ts=1 {ev.fused[('dempster', 1)]:.3f},"
                   f" proposed ts=10 {ev.fused[('proposed', 10)]:.3f}", "reported",
                   "synthetic streams (synth.streams); the thesis shows curves, no numbers"))
    return out


# ----------------------------------------------------------------------------- chapter 5
def rows_quality(v: _Values) -> list[Row]:
    """Chapter 5 rows: the GREEN weights, eq. 5.10 thresholds and CLAHE settings.

    Parameters
    ----------
    v : _Values
        Printed/verified values and tolerances.

    Returns
    -------
    list of Row
        One per compared number.
    """
    from agbot_lite.vision.quality import (
        ChannelStats,
        QualityThresholds,
        apply_clahe,
        assess_quality,
    )
    from agbot_lite.vision.vegetation import GREEN_WEIGHTS

    j = v.j or {}
    sec = "ch. 5 image quality"
    out = [compare(sec, "eq. 5.6 GREEN weights", GREEN_WEIGHTS,
                   j.get("green_index_eq_5_6_weights", PRINTED["eq5_6"]), 1e-9)]
    q = j.get("image_quality_eq_5_10_good_if_below", {})
    th = QualityThresholds()
    kurt = tuple(q["kurtosis"].values()) if q else PRINTED["eq5_10"]["kurtosis"]
    skew = tuple(q["skew"].values()) if q else PRINTED["eq5_10"]["skew"]
    out.append(compare(sec, "eq. 5.10 kurtosis thresholds (R, G, B)", th.kurtosis, kurt, 1e-9))
    out.append(compare(sec, "eq. 5.10 skewness thresholds (R, G, B)", th.skewness, skew, 1e-9))
    good = PRINTED["eq5_10"]["fig5_4_good"]
    stats = ChannelStats(np.zeros(3), np.ones(3), np.array(good["skew"]),
                         np.array(good["kurtosis"]))
    decision = assess_quality(stats)
    out.append(Row(sec, "fig. 5.4 statistics classified by eq. 5.10", "good",
                   "good" if decision.good else "bad", "matched" if decision.good else "MISMATCH",
                   "thresholds inclusive (<=)"))
    import inspect

    sig = inspect.signature(apply_clahe).parameters
    clahe = q.get("clahe", {"clip_limit": 3.0, "grid": [8, 8]})
    comp = {"clip_limit": sig["clip_limit"].default, "grid": list(sig["grid"].default)}
    out.append(Row(sec, "CLAHE settings (clip, grid)", _fmt(clahe), _fmt(comp),
                   "matched" if comp == {"clip_limit": clahe["clip_limit"],
                                         "grid": list(clahe["grid"])} else "MISMATCH"))
    return out


# ----------------------------------------------------------------------------- chapter 3
def rows_crop_rows(v: _Values, shared: Path | None, work: Path) -> list[Row]:
    """Chapter 3 rows: crop-row detection on crbd-dev (when present) and on synthetic frames.

    Parameters
    ----------
    v : _Values
        Printed/verified values and tolerances.
    shared : Path or None
        The reference-data folder; None (or no crbd-dev in it): the embedded sample frames,
        or synthetic frames rendered into ``work``, replace crbd-dev.
    work : Path
        Scratch folder for synthetic frames.

    Returns
    -------
    list of Row
        One per compared number.
    """
    from agbot_lite.rows.benchmark import evaluate_folder, summarize

    sec = "ch. 3 crop rows"
    j = v.j or {}
    crbd = shared / "data" / "crbd-dev" if shared is not None else None
    if crbd is not None and crbd.is_dir():
        images, gt, tmgem = crbd / "images", crbd / "gt", crbd / "tmgem"
        what, note = "crbd-dev (57 CRBD images)", "different image set from the thesis's 30"
        methods = ("hough", "sliding", "cluster-lsq", "carolif", "tmgem")
    else:
        try:  # the embedded samples (synthetic CRBD-format frames of synth.field)
            from agbot_lite.datasets.samples import sample_path

            images, gt = sample_path("field", "images"), sample_path("field", "gt")
            what = (f"{len(list(images.iterdir()))} embedded sample frames "
                    "(no ../shared: CRBD skipped)")
        except FileNotFoundError:
            from agbot_lite.synth.field_samples import write_field_frames

            folder = work / "synthetic-crbd"
            presets = [("easy", "challenging")[i % 2] for i in range(6)]
            write_field_frames(
                folder, [(f"synthetic_{i:03d}", p, i) for i, p in enumerate(presets)]
            )
            images, gt = folder / "images", folder / "gt"
            what = "6 synthetic frames rendered now (no ../shared, no samples: CRBD skipped)"
        tmgem = None
        note = "synthetic frames of synth.field, not CRBD"
        methods = ("hough", "sliding", "cluster-lsq", "carolif")
    summary = {s.method: s for s in summarize(evaluate_folder(images, gt, methods, tmgem=tmgem))}
    printed_iou = j.get("crop_rows_table_3_2_mean_iou", PRINTED["table3_2"])
    printed_ms = j.get("crop_rows_table_3_3_ms_per_frame", PRINTED["table3_3"])
    names = {"hough": "hough", "sliding": "sliding_window", "cluster-lsq": "cluster_least_squares",
             "carolif": "carolif", "tmgem": "tmgem"}
    out = []
    for m in methods:
        s = summary.get(m)
        if s is None:
            continue
        key = names[m]
        out.append(Row(sec, f"table 3.2 mean IoU, {m}", _fmt(printed_iou[key]),
                       f"{s.mean_iou:.3f} (CRDA {s.mean_crda:.3f})", "reported",
                       f"{what}; {note}; IoU protocol of rows.evaluate"))
        if m != "tmgem":
            out.append(Row(sec, f"table 3.3 ms per frame, {m}", _fmt(printed_ms[key]),
                           f"{s.median_ms:.1f}", "reported",
                           "hardware-dependent (shared 2-core machine vs the thesis's i5); "
                           "320x240 input"))
    out += _table_3_4(sec, j)
    return out


def _table_3_4(sec: str, j: dict, n_frames: int = 12) -> list[Row]:
    """Table 3.4 on a synthetic challenging drive, CAROLIF with and without the top view."""
    try:
        from agbot_lite.rows.benchmark import settings_for_camera
        from agbot_lite.rows.carolif import Carolif
        from agbot_lite.rows.video import drive_counts, roi_without_warp
    except ImportError as error:
        return [Row(sec, "table 3.4 video detections", "-", "-", "not available", str(error))]
    from agbot_lite.synth.field import render_drive

    printed = j.get("crop_rows_video_table_3_4",
                    {"with_projective_transform": {"accuracy": 0.905, "precision": 0.966,
                                                   "recall": 0.933},
                     "without": {"accuracy": 0.771, "precision": 0.845, "recall": 0.898}})
    drive = render_drive("challenging", n_frames=n_frames, seed=7)
    with_warp = settings_for_camera(drive.frames[0].truth)
    with_warp["min_cluster_size"] = 150
    without = roi_without_warp(with_warp, drive.frames[0].truth)
    out = []
    for label, key, s in (("with the top view", "with_projective_transform", with_warp),
                          ("without", "without", without)):
        c = drive_counts(drive.frames, Carolif(**s)).counts
        p = printed[key]
        out.append(Row(sec, f"table 3.4 video, {label} (acc/prec/rec)",
                       f"{p['accuracy']:.3f}/{p['precision']:.3f}/{p['recall']:.3f}",
                       f"{c.accuracy:.3f}/{c.precision:.3f}/{c.recall:.3f}", "reported",
                       f"synthetic 'challenging' drive, {n_frames} frames (rows.video, as "
                       "notebook 03d), not the thesis's tractor video"))
    return out


# ----------------------------------------------------------------------------- chapter 4
def rows_weeds(v: _Values) -> list[Row]:
    """Chapter 4 rows: inference times of the two networks (accuracy is only reported).

    Parameters
    ----------
    v : _Values
        Printed/verified values and tolerances.

    Returns
    -------
    list of Row
        One per compared number.
    """
    sec = "ch. 4 weeds"
    try:
        from agbot_lite.weeds import models  # noqa: F401
        from agbot_lite.weeds.metrics import inference_time
        from agbot_lite.weeds.models import VGG16, EndToEndCNN
    except (ImportError, AttributeError) as error:
        return [Row(sec, "table 4.6 accuracy and inference time", "0.81 / 0.94 acc.", "-",
                    "not available", f"the weeds module is not in this installation ({error})")]
    out = []
    for name, make, key in (("end-to-end CNN", EndToEndCNN, "end_to_end"),
                            ("VGG16 (time only)", VGG16, "vgg16_transfer")):
        try:
            t = inference_time(make(), 150, repeats=3, warmup=1)
            comp = f"{t.median_s:.3f} s (median of 3, {t.threads} threads)"
        except Exception as error:  # noqa: BLE001 - report whatever went wrong, do not fake
            out.append(Row(sec, f"table 4.6 inference, {name}", f"{PRINTED['table4_6'][key]} s",
                           "-", "not available", f"{type(error).__name__}: {error}"))
            continue
        out.append(Row(sec, f"table 4.6 inference, {name}", f"{PRINTED['table4_6'][key]} s", comp,
                       "reported", "hardware-dependent, batch 1 at 150x150"))
    out.append(Row(sec, "table 4.6 test accuracy", "0.81 / 0.94", "-", "reported",
                   "needs training on the synthetic weeds (notebook of ch. 4); not rerun here"))
    return out


# ----------------------------------------------------------------------------- chapter 7
def rows_fuzzy(v: _Values, shared: Path | None) -> list[Row]:
    """Chapter 7 rows: the two-camera homography and the fuzzy confidence scores.

    Parameters
    ----------
    v : _Values
        Printed/verified values and tolerances.
    shared : Path or None
        The reference-data folder (None: the rig's table 7.1 rows are skipped).

    Returns
    -------
    list of Row
        One per compared number.
    """
    sec = "ch. 7 two cameras"
    out = []
    j = v.j or {}
    try:
        from agbot_lite.fuzzy import bb_fusion_system
    except ImportError as error:
        return [Row(sec, "fuzzy scores", "-", "-", "not available", str(error))]
    system = bb_fusion_system()
    f7 = j.get("fuzzy_chapter_7", {})
    printed = f7.get("printed_scores", PRINTED["fuzzy7"])
    # a single rule fully fired: R1 (High), R17 (OK: IoU not at its distance), R5 (Low)
    cases = {"high": {"RightCam_y": 150, "IoU_overlap": 40, "LeftCam_y": 250},
             "ok": {"RightCam_y": 150, "IoU_overlap": 2, "LeftCam_y": 250},
             "low": {"RightCam_y": 150, "IoU_overlap": 40, "LeftCam_y": 550}}
    single = {"high": 86.7, "ok": 48.8, "low": 12.1}  # centroids of one term (see the note)
    for k, inputs in cases.items():
        value = float(system.compute_many({n: np.array([x]) for n, x in inputs.items()})[0])
        ok = abs(value - single[k]) <= 0.15
        out.append(Row(sec, f"§7.5 {k} confidence (one rule fully fired)", _fmt(printed[k]),
                       f"{value:.2f}", "reported" if ok else "MISMATCH",
                       f"equals the {k} term's centroid {single[k]} (+-0.15); the printed score "
                       "depends on inputs shown only in figs. 7.13-7.15"))
    # the close-cocklebur boxes of §7.3 through the printed homography of eq. 7.8
    boxes = f7.get("bb_coordinates_close_cocklebur")
    H = j.get("homography_eq_7_8")
    if boxes and H:
        from agbot_lite.fuzzy.detection_cases import case_boxes, evaluate_cases

        results = evaluate_cases(case_boxes(boxes["left"], boxes["right"]),
                                     np.asarray(H, float), system)
        for name, res in results.items():
            key = name.lower()
            inp = res.inputs
            out.append(Row(sec, f"§7.5 {name} scenario from the close-cocklebur boxes (eq. 7.8)",
                           _fmt(printed.get(key)), f"{res.confidence:.1f} (IoU "
                           f"{inp['IoU_overlap']:.1f} %, y {inp['RightCam_y']:.0f}/"
                           f"{inp['LeftCam_y']:.0f})", "reported",
                           "fuzzy.detection_cases on the json's boxes: through eq. 7.8 the correct "
                           "pair overlaps only a few %, which the IoU terms tuned to the "
                           "thesis's captures do not read as a match; the printed inputs are "
                           "shown only in figs. 7.13-7.15"))
    else:
        out.append(Row(sec, "§7.3 close cocklebur boxes via eq. 7.8", "-", "-", "skipped",
                       "the boxes and eq. 7.8 are in ../shared thesis_values.json"))
    # homography of the two-camera rig (table 7.1, eq. 7.8)
    checker = shared / "data" / "two-camera" / "checkerboard" if shared is not None else None
    if checker is None or not checker.is_dir():
        out.append(Row(sec, "table 7.1 reprojection error per estimator", "1.621 px (LS)", "-",
                       "skipped", "needs ../shared/data/two-camera/checkerboard"))
        return out
    try:
        from agbot_lite.vision.two_camera import TwoCameraHomography
    except ImportError as error:
        out.append(Row(sec, "table 7.1 reprojection error per estimator", "1.621 px (LS)", "-",
                       "not available", f"vision.two_camera is not in this installation ({error})"))
        return out
    import cv2

    left = cv2.imread(str(checker / "l.jpg"), cv2.IMREAD_COLOR)
    right = cv2.imread(str(checker / "r.jpg"), cv2.IMREAD_COLOR)
    try:
        # the same calibration as notebook 07a and the two-camera-homography command
        calibration = TwoCameraHomography((7, 7)).fit(left, right, order="bgr")
        printed71 = j.get("homography_table_7_1_reprojection_px_per_point", PRINTED["table7_1"])
        for est in ("least_squares", "ransac", "lmeds", "prosac"):
            err = float(calibration.fits[est].mean_error)
            out.append(Row(sec, f"table 7.1 {est} px/point", _fmt(printed71[est]), f"{err:.3f}",
                           "reported", "sub-pixel corners do better than the print (json note)"
                           if err < printed71[est] else "worse than printed"))
    except Exception as error:  # noqa: BLE001
        out.append(Row(sec, "table 7.1 reprojection error per estimator", "1.621 px (LS)", "-",
                       "not available", f"two_camera API differs: {type(error).__name__}: {error}"))
    return out


# ----------------------------------------------------------------------------- driver
def reproduce(shared: Path | None = None, work: Path | None = None,
              only: tuple[str, ...] | None = None, progress=None) -> tuple[list[Row], dict]:
    """Every row (see the module docstring); returns ``(rows, info)``.

    ``shared`` the reference-data folder (None = not available); ``work`` a scratch folder
    (synthetic frames); ``only`` restricts to some of ``("ch3", "ch4", "ch5", "ch6", "ch7")``.

    Parameters
    ----------
    shared : Path or None, default=None
        The reference-data folder (None = not available).
    work : Path or None, default=None
        Scratch folder for synthetic frames; None uses a temporary one.
    only : tuple of str or None, default=None
        Chapters to run, each once, some of :data:`CHAPTERS` ``("ch3", "ch4", "ch5",
        "ch6", "ch7")``; None runs all.
    progress : callable or None, default=None
        ``progress(key)`` after each chapter.

    Returns
    -------
    rows : list of Row
        Every row.
    info : dict
        ``values`` (the source of the printed values), ``shared``, ``seconds`` per chapter.

    Raises
    ------
    ValueError
        ``only`` empty, one string, with a repeated or an unknown chapter.
    """
    import tempfile

    # ("ch8",) gave no rows, () ran every chapter, "ch5" was searched by substring
    validate_params("reproduce", {"only": only}, {"only": Check(
        lambda v: isinstance(v, (tuple, list)) and 0 < len(v) == len(set(v))
        and all(key in CHAPTERS for key in v),
        f"a non-empty tuple of distinct chapters from {list(CHAPTERS)}",
        allow_none=True)})
    json_values = None
    if shared is not None:
        path = Path(shared) / "reference" / "thesis_values.json"
        if path.is_file():
            import json

            json_values = json.loads(path.read_text())
    v = _Values(json_values)
    tmp = None
    if work is None:
        tmp = tempfile.TemporaryDirectory()
        work = Path(tmp.name)
    jobs = {
        "ch5": lambda: rows_quality(v),
        "ch6": lambda: rows_evidence(v),
        "ch3": lambda: rows_crop_rows(v, shared, work),
        "ch4": lambda: rows_weeds(v),
        "ch7": lambda: rows_fuzzy(v, shared),
    }
    rows: list[Row] = []
    timings = {}
    if json_values is not None:
        rows.append(_check_quoted(json_values))
    for key, job in jobs.items():
        if only and key not in only:
            continue
        t0 = time.perf_counter()
        try:
            rows += job()
        except ImportError as error:
            rows.append(Row(key, "all rows", "-", "-", "not available", str(error)))
        timings[key] = time.perf_counter() - t0
        if progress is not None:
            progress(key)
    if tmp is not None:
        tmp.cleanup()
    info = dict(values=v.source, shared=str(shared) if shared else None, seconds=timings)
    return rows, info


def _check_quoted(j: dict) -> Row:
    """The quoted printed values agree with thesis_values.json."""
    x = j["space_fusion_example_6_7"]
    pairs = [
        (x["distance_sums_d_i"]["printed"], PRINTED["ex6_7"]["d"]),
        (x["entropies"]["printed"], PRINTED["ex6_7"]["entropies"]),
        (x["weights"]["printed"], PRINTED["ex6_7"]["weights"]),
        (list(j["crop_rows_table_3_2_mean_iou"].values())[:5], list(PRINTED["table3_2"].values())),
        (list(j["fuzzy_chapter_7"]["printed_scores"].values()), list(PRINTED["fuzzy7"].values())),
    ]
    b = j.get("bpa_from_classifier_eq_6_29", {})
    for key, ours in (("precision", TABLE_6_8_PRECISION), ("recall", TABLE_6_8_RECALL)):
        if key in b:  # table 6.8 as synth.streams quotes it
            pairs.append(([b[key][c] for c in ours], list(ours.values())))
    ok = all(np.allclose(np.asarray(a, float), np.asarray(b, float)) for a, b in pairs)
    return Row("setup", "quoted printed values agree with thesis_values.json", "json", "quoted",
               "matched" if ok else "MISMATCH")


def format_rows(rows: list[Row]) -> str:
    """A plain-text table, one line per row.

    Parameters
    ----------
    rows : list of Row
        At least one row.

    Returns
    -------
    str
        Sections as headings, one line per row.
    """
    w_item = max(len(r.item) for r in rows)
    lines = []
    current = None
    for r in rows:
        if r.section != current:
            current = r.section
            lines.append(f"\n== {current}")
        lines.append(f"  {r.item:<{w_item}}  printed {r.printed:<28} computed {r.computed:<28} "
                     f"{r.status}{(' (' + r.reason + ')') if r.reason else ''}")
    return "\n".join(lines)


def status_counts(rows: list[Row]) -> dict[str, int]:
    """How many rows have each status.

    Parameters
    ----------
    rows : list of Row
        The rows.

    Returns
    -------
    dict of str to int
        ``{status: count}``.
    """
    out: dict[str, int] = {}
    for r in rows:
        out[r.status] = out.get(r.status, 0) + 1
    return out


def rows_to_json(rows: list[Row], info: dict) -> dict:
    """The report as JSON-ready data.

    Parameters
    ----------
    rows : list of Row
        The rows.
    info : dict
        As returned by :func:`reproduce`.

    Returns
    -------
    dict
        ``info``, ``counts`` (:func:`status_counts`) and ``rows`` (dicts).
    """
    return dict(info=info, counts=status_counts(rows), rows=[asdict(r) for r in rows])


__all__ = ["PRINTED", "Row", "compare", "format_rows", "reproduce", "rows_to_json",
           "status_counts"]
