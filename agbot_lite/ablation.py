"""Measures of a pipeline run against the simulator's ground truth, and the ablation table.

Units of comparison are *(frame, nozzle section)* pairs: in each frame every section
either has a weed in the decision zone (its species is the truth) or not.

* **rows**: mean absolute error (px) of the centre-row column at the reference image row,
  raw CAROLIF and Kalman-tracked, against the ``.crp`` truth of the un-shaken camera at
  the vehicle's true offset (:attr:`~agbot_lite.synth.scenario.ScenarioFrame.steer_truth`);
  steering offset error (m) of the raw and the tracked estimate against the vehicle's true
  lateral drift;
* **detection**: per camera, precision and recall of "a weed box in this section's zone";
* per fusion configuration: **species accuracy** (share of weed pairs whose decided
  species is right; no decision counts as wrong), the same among decided pairs, **spray
  accuracy** (all pairs: closed over bare soil, open with the right herbicide over a
  weed), and **herbicide use** (share of pairs sprayed; blanket spraying = 1, §1.1).

The synthetic classifier streams of :mod:`agbot_lite.synth.streams` (§6.7) are scored here
too: :func:`stream_masses` (eq. 6.29-6.30 with table 6.8) and :func:`evaluate_streams`
(accuracy of each camera and of each space-time fusion method against the truth).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from agbot_lite.evidence.bpa import bpa_arrays
from agbot_lite.evidence.frame import EvidenceError, Frame
from agbot_lite.evidence.fusion import METHODS, decisions_of, space_time_arrays
from agbot_lite.evidence.mass import MassBatch
from agbot_lite.pipeline import CONFIGS, Pipeline, PipelineRun
from agbot_lite.synth.scenario import FAULTS, ScenarioConfig, simulate
from agbot_lite.synth.streams import ClassifierStreams
from agbot_lite.thesis import CAMERAS, TABLE_6_8_PRECISION, TABLE_6_8_RECALL
from agbot_lite.vision.checks import Check, validate_params


@dataclass(frozen=True)
class RowMeasures:
    """Row-stage errors: px at the reference row, steering offset in metres.

    Parameters
    ----------
    raw_px, tracked_px : float
        Mean absolute column error at the reference row, px (raw CAROLIF, tracked).
    steering_raw_m, steering_m : float
        Mean absolute steering offset error, m (raw, tracked).
    drift_std_m : float
        Standard deviation of the vehicle's true drift, m.
    detected_share : float
        Share of frames with a detected centre row.
    """

    raw_px: float
    tracked_px: float
    steering_raw_m: float
    steering_m: float
    drift_std_m: float
    detected_share: float


@dataclass(frozen=True)
class ConfigMeasures:
    """One fusion configuration's scores (fractions in [0, 1]).

    Parameters
    ----------
    config : str
        One of :data:`~agbot_lite.pipeline.CONFIGS`.
    species_accuracy : float
        Share of weed pairs decided right (no decision = wrong).
    decided_accuracy : float
        The same among decided weed pairs (NaN: none decided).
    spray_accuracy : float
        Share of all pairs with the right action.
    herbicide_use : float
        Share of pairs sprayed.
    """

    config: str
    species_accuracy: float
    decided_accuracy: float
    spray_accuracy: float
    herbicide_use: float


@dataclass(frozen=True)
class Measures:
    """All measures of one run.

    Parameters
    ----------
    fault : str
        The scenario's fault.
    n_frames : int
        Frames of the run.
    weed_pairs : int
        (frame, section) pairs with a weed.
    pairs : int
        All (frame, section) pairs.
    rows : RowMeasures
        Row-stage errors.
    detection : dict of str to dict of str to float
        Per camera, ``precision`` and ``recall``.
    configs : dict of str to ConfigMeasures
        Per fusion configuration.
    ideal_herbicide_use : float
        Share of pairs with a weed.
    fault_frames : dict of str to int, default={}
        Frames in the fault's state, per disturbed camera.
    """

    fault: str
    n_frames: int
    weed_pairs: int
    pairs: int
    rows: RowMeasures
    detection: dict[str, dict[str, float]]
    configs: dict[str, ConfigMeasures]
    ideal_herbicide_use: float
    fault_frames: dict[str, int] = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["configs"] = {k: asdict(v) for k, v in self.configs.items()}
        return d


def _nanmean_abs(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.mean(np.abs(x))) if x.size else float("nan")


def measure(run: PipelineRun) -> Measures:
    """Score ``run`` against its scenario's truth (see the module docstring).

    Parameters
    ----------
    run : PipelineRun
        A pipeline run.

    Returns
    -------
    Measures
        Every measure of the run.

    Raises
    ------
    TypeError
        ``run`` not a :class:`~agbot_lite.pipeline.PipelineRun` (a ``Scenario`` was an
        AttributeError on ``truth``).
    """
    if not isinstance(run, PipelineRun):
        raise TypeError(f"measure: run must be a PipelineRun (Pipeline().run(scenario)), got "
                        f"{type(run).__name__}")
    truth = run.truth()
    has = truth >= 0
    rows = [f.rows for f in run.frames]
    row_m = RowMeasures(
        raw_px=_nanmean_abs([r.measured_px - r.truth_px for r in rows]),
        tracked_px=_nanmean_abs([r.tracked_px - r.truth_px for r in rows]),
        steering_raw_m=_nanmean_abs([r.raw_offset_m - r.truth_m for r in rows]),
        steering_m=_nanmean_abs([r.offset_m - r.truth_m for r in rows]),
        drift_std_m=float(np.std([r.truth_m for r in rows])),
        detected_share=float(np.mean([np.isfinite(r.measured_px) for r in rows])),
    )
    detection = {}
    n_sec = truth.shape[1]
    for c, cam in enumerate(("left", "centre", "right")):
        det = np.array([[any(d.section == s for d in f.detections[c]) for s in range(n_sec)]
                        for f in run.frames])
        tp = int((det & has).sum())
        detection[cam] = dict(
            precision=float(tp / det.sum()) if det.sum() else float("nan"),
            recall=float(tp / has.sum()) if has.sum() else float("nan"),
        )
    configs = {}
    for k in CONFIGS:
        d = run.decisions(k)
        decided = has & (d >= 0)
        correct_spray = np.where(has, d == truth, d < 0)
        configs[k] = ConfigMeasures(
            k,
            species_accuracy=float(np.mean(d[has] == truth[has])) if has.any() else float("nan"),
            decided_accuracy=(float(np.mean(d[decided] == truth[decided])) if decided.any()
                              else float("nan")),
            spray_accuracy=float(np.mean(correct_spray)),
            herbicide_use=float(np.mean(d >= 0)),
        )
    fault = run.scenario.config.fault
    states = run.scenario.states
    # which camera the pass disturbs: frames in the fault's state, per camera that has any
    fault_frames = {cam: int(np.sum(states[c] == fault)) for c, cam in enumerate(CAMERAS)
                    if fault != "none" and np.any(states[c] == fault)}
    return Measures(fault, len(run.frames), int(has.sum()), int(truth.size),
                    row_m, detection, configs, float(np.mean(has)), fault_frames)


#: Rows of the ablation table (the ladder from single cameras to fused decisions, plus the
#: baselines).  The raw cameras are named by position only: which one a pass disturbs
#: depends on the pass (the right camera in the faulty one, the left in the occluded one),
#: and the table's notes say it.
ABLATION_ROWS = (
    ("single camera raw (left)", "raw left"),
    ("single camera raw (centre)", "raw centre"),
    ("single camera raw (right)", "raw right"),
    ("+ time fusion (centre)", "time centre"),
    ("plain Dempster (space)", "dempster"),
    ("Murphy (space)", "murphy"),
    ("+ space fusion (proposed, no time)", "space"),
    ("Dempster space + time", "space+time dempster"),
    ("+ space + time fusion (proposed)", "space+time"),
    ("+ fuzzy weighting", "space+time+fuzzy"),
)


@dataclass(frozen=True)
class Ablation:
    """Measures for each scenario (fault) and the table built from them.

    Parameters
    ----------
    measures : dict of str to Measures
        Per fault.
    ts : int
        Time-fusion window, frames.
    classifier : str
        The classifier's name.
    sprite_source : str
        Where the weed sprites came from.
    """

    measures: dict[str, Measures]
    ts: int
    classifier: str
    sprite_source: str

    def rows(self) -> list[dict]:
        out = []
        for label, key in ABLATION_ROWS:
            row = {"stage": label, "config": key}
            for fault, m in self.measures.items():
                c = m.configs[key]
                row[f"{fault}: species"] = c.species_accuracy
                row[f"{fault}: decided"] = c.decided_accuracy
                row[f"{fault}: spray"] = c.spray_accuracy
                row[f"{fault}: herbicide"] = c.herbicide_use
            out.append(row)
        return out

    def markdown(self) -> str:
        faults = list(self.measures)
        head = ["stage"] + [f"{f}: {k}" for f in faults
                            for k in ("species", "decided", "spray", "herbicide")]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for r in self.rows():
            cells = [r["stage"]] + [f"{r[h]:.3f}" for h in head[1:]]
            lines.append("| " + " | ".join(cells) + " |")
        notes = [
            "",
            f"species = share of (frame, section) pairs with a weed whose species is decided "
            f"correctly (no decision = wrong); decided = the same among pairs where the "
            f"configuration decided; spray = share of all pairs with the right action; "
            f"herbicide = share "
            f"of pairs sprayed (blanket spraying = 1.000). Time window ts = {self.ts}. "
            f"Classifier: {self.classifier}. Weed sprites: {self.sprite_source}.",
        ]
        for f, m in self.measures.items():
            disturbed = ("; disturbed: " + ", ".join(
                f"{cam} camera {f} in {n} of {m.n_frames} frames"
                for cam, n in m.fault_frames.items())) if m.fault_frames else ""
            notes.append(
                f"- {f}{disturbed}: {m.n_frames} frames, {m.weed_pairs}/{m.pairs} weed pairs "
                f"(ideal herbicide "
                f"use {m.ideal_herbicide_use:.3f}); rows: raw {m.rows.raw_px:.2f} px, tracked "
                f"{m.rows.tracked_px:.2f} px from the steady truth; steering error raw "
                f"{100 * m.rows.steering_raw_m:.1f} cm, tracked {100 * m.rows.steering_m:.1f} cm; "
                "detection P/R " + ", ".join(
                    f"{cam} {v['precision']:.2f}/{v['recall']:.2f}"
                    for cam, v in m.detection.items()))
        return "\n".join(lines + notes) + "\n"

    def to_json(self) -> dict:
        return dict(ts=self.ts, classifier=self.classifier, sprite_source=self.sprite_source,
                    table=self.rows(), measures={k: v.to_dict() for k, v in self.measures.items()})

    def write(self, folder: str | Path) -> list[Path]:
        folder = Path(folder)
        md, js = folder / "ablation.md", folder / "ablation.json"
        md.write_text(self.markdown())
        js.write_text(json.dumps(self.to_json(), indent=2, default=float))
        return [md, js]


def run_scenario(fault: str, n_frames: int, seed: int = 0, ts: int = 4, progress=None,
                 classifier=None, **config) -> tuple[PipelineRun, Measures]:
    """Simulate one pass and run the pipeline on it; returns (run, measures).

    ``classifier`` as :class:`~agbot_lite.pipeline.Pipeline` (default the stand-in).

    Parameters
    ----------
    fault : str
        One of :data:`~agbot_lite.synth.scenario.FAULTS`.
    n_frames : int
        Frames of the pass.
    seed : int, default=0
        Seed of the scenario and of the pipeline.
    ts : int, default=4
        Time-fusion window, frames.
    progress : callable or None, default=None
        ``progress(i, n)`` after each simulated frame.
    classifier : object or None, default=None
        As :class:`~agbot_lite.pipeline.Pipeline`.
    **config
        Other :class:`~agbot_lite.synth.scenario.ScenarioConfig` fields.

    Returns
    -------
    run : PipelineRun
        The pipeline's results.
    measures : Measures
        Their scores.
    """
    config = ScenarioConfig(n_frames=n_frames, fault=fault, seed=seed, **config)
    # built first: classifier="cnn" or ts=0 failed only after the whole simulation
    pipeline = Pipeline(ts=ts, seed=seed, classifier=classifier)
    run = pipeline.run(simulate(config, progress=progress))
    return run, measure(run)


def _distinct_faults(faults) -> bool:
    """True for a non-empty sequence (not a string) of distinct names from FAULTS."""
    if isinstance(faults, str) or not isinstance(faults, Sequence):
        return False
    return 0 < len(faults) == len(set(faults)) and all(f in FAULTS for f in faults)


def ablation(faults=("faulty", "none"), n_frames: int = 60, seed: int = 0, ts: int = 4,
             progress=None, classifier=None) -> tuple[Ablation, dict[str, PipelineRun]]:
    """Run the scenario for each fault and tabulate every configuration.

    Parameters
    ----------
    faults : sequence of str, default=("faulty", "none")
        One scenario per fault: at least one, each once, from
        :data:`~agbot_lite.synth.scenario.FAULTS`.
    n_frames : int, default=60
        Frames per scenario.
    seed : int, default=0
        Seed of every scenario.
    ts : int, default=4
        Time-fusion window, frames.
    progress : callable or None, default=None
        ``progress(i, n)`` after each simulated frame.
    classifier : object or None, default=None
        As :class:`~agbot_lite.pipeline.Pipeline`.

    Returns
    -------
    table : Ablation
        The measures and the table.
    runs : dict of str to PipelineRun
        Per fault.

    Raises
    ------
    ValueError
        ``faults`` empty, one string (``"none"`` ran the faults ``"n"``, ``"o"``, ...), with a
        repeated or an unknown name.
    """
    # () was a StopIteration, "none" an unknown fault 'n', a typo in the second name failed
    # only after the first scenario had run, and a repeated name silently ran twice
    validate_params("ablation", {"faults": faults}, {"faults": Check(
        _distinct_faults, f"a non-empty sequence of distinct names from {list(FAULTS)} "
                          f"(a tuple, not one string)")})
    measures, runs = {}, {}
    for fault in faults:
        run, m = run_scenario(fault, n_frames, seed, ts, progress=progress,
                              classifier=classifier)
        measures[fault], runs[fault] = m, run
    any_run = next(iter(runs.values()))
    return Ablation(measures, ts, any_run.classifier, any_run.scenario.sprite_source), runs


__all__ = ["ABLATION_ROWS", "Ablation", "ConfigMeasures", "Measures", "RowMeasures",
           "StreamEvaluation", "ablation", "evaluate_streams", "measure", "run_scenario",
           "stream_masses"]


# ------------------------------------------------- classifier streams (§6.7), scored
def stream_masses(
    streams: ClassifierStreams,
    precision: dict[str, float] | Sequence[float] | None = None,
    recall: dict[str, float] | Sequence[float] | None = None,
) -> np.ndarray:
    """Mass vectors ``(cameras, frames, 2**M)`` by eq. 6.29-6.30 (default: table 6.8).

    Parameters
    ----------
    streams : ClassifierStreams
        The streams.
    precision, recall : dict of str to float, sequence of float or None, default=None
        Per class (None = table 6.8).

    Returns
    -------
    numpy.ndarray
        ``(cameras, frames, 2**M)`` float64.

    Raises
    ------
    TypeError
        ``streams`` not a :class:`~agbot_lite.synth.streams.ClassifierStreams`, or
        ``precision`` / ``recall`` one string or holding a value that is not a number (see
        :func:`~agbot_lite.evidence.bpa.bpa_arrays`).
    ValueError
        ``precision`` / ``recall`` outside [0, 1] or not one value per class.
    """
    # a string was an AttributeError ('str' object has no attribute 'probabilities')
    if not isinstance(streams, ClassifierStreams):
        raise TypeError(f"stream_masses: streams must be ClassifierStreams (from "
                        f"synth.streams.three_camera_stream), got {type(streams).__name__}")
    precision = TABLE_6_8_PRECISION if precision is None else precision
    recall = TABLE_6_8_RECALL if recall is None else recall
    return bpa_arrays(streams.probabilities, Frame(streams.classes), precision, recall)


@dataclass(frozen=True)
class StreamEvaluation:
    """Fraction of frames whose decision is correct, per method and window length.

    ``case`` the stream case (:data:`agbot_lite.synth.streams.STREAM_CASES`).

    Parameters
    ----------
    case : str
        The stream case.
    raw : dict of str to float
        Accuracy of each camera alone.
    fused : dict of tuple of (str, int) to float
        Accuracy per ``(method, ts)``.
    decisions : dict of tuple of (str, int) to numpy.ndarray
        ``(frames,)`` class index per ``(method, ts)``.
    """

    case: str
    raw: dict[str, float]
    fused: dict[tuple[str, int], float]
    decisions: dict[tuple[str, int], np.ndarray]

    def table(self) -> list[dict[str, object]]:
        """Rows ``{method, ts, accuracy}`` (raw cameras first)."""
        rows: list[dict[str, object]] = [
            dict(method=f"raw {cam}", ts=1, accuracy=acc) for cam, acc in self.raw.items()
        ]
        rows += [dict(method=m, ts=ts, accuracy=a) for (m, ts), a in self.fused.items()]
        return rows


def _not_one_value(values) -> bool:
    """True for a sequence or array of values (not one string or number)."""
    return isinstance(values, (Sequence, np.ndarray)) and not isinstance(values, str)


def evaluate_streams(
    streams: ClassifierStreams,
    ts_values: Sequence[int] = (1, 3, 5, 10),
    methods: Sequence[str] = ("dempster", "murphy", "proposed"),
    masses: np.ndarray | None = None,
) -> StreamEvaluation:
    """Accuracy of each camera alone and of each fusion method at each ``ts``.

    Fusion is space-time (fig. 6.9): time fusion per camera over ``ts`` frames with the
    method, then space fusion of the three cameras with the same method.  The decision is
    the class of largest pignistic probability.

    Parameters
    ----------
    streams : ClassifierStreams
        The streams.
    ts_values : sequence of int, default=(1, 3, 5, 10)
        Time windows, frames.
    methods : sequence of str, default=("dempster", "murphy", "proposed")
        Fusion methods (:data:`~agbot_lite.evidence.fusion.METHODS`).
    masses : numpy.ndarray or None, default=None
        ``(cameras, frames, 2**M)`` mass vectors; None is :func:`stream_masses` (table 6.8).

    Returns
    -------
    StreamEvaluation
        Accuracies and decisions.

    Raises
    ------
    ValueError
        ``ts_values`` or ``methods`` not a sequence (one string or number), none of them (an
        empty table came back), or ``masses`` of another shape than the streams' or not
        mass vectors (non-finite, negative, not summing to 1, mass on the empty set).
    """
    # methods="murphy" ran the methods 'm', 'u', ... ("unknown fusion method 'm'") and
    # ts_values=5 was a TypeError from len()
    validate_params("evaluate_streams", {"ts_values": ts_values, "methods": methods}, {
        "ts_values": Check(_not_one_value, "a sequence of time windows such as (1, 3, 5), "
                                           "not one number"),
        "methods": Check(_not_one_value, f"a sequence of names from {list(METHODS)} such as "
                                         f"('murphy',), not one string")})
    if not len(ts_values) or not len(methods):
        raise ValueError(f"need at least one ts value and one method, got ts_values="
                         f"{tuple(ts_values)}, methods={tuple(methods)}")
    frame = Frame(streams.classes)
    x = stream_masses(streams) if masses is None else np.asarray(masses, dtype=np.float64)
    expected = streams.probabilities.shape[:2] + (frame.n_subsets,)
    if x.shape != expected:
        raise ValueError(f"masses must have shape (cameras, frames, 2**M) = {expected}, got "
                         f"{x.shape}")
    if masses is not None:  # NaN masses scored 0.0 everywhere, masses summing to 2 fused
        try:
            MassBatch(frame, x.reshape(-1, frame.n_subsets))
        except EvidenceError as error:
            raise ValueError(f"evaluate_streams: masses are not mass vectors (rows counted "
                             f"camera by camera, frame by frame): {error}") from None
    raw = {
        cam: float(np.mean(np.argmax(streams.probabilities[i], axis=-1) == streams.truth))
        for i, cam in enumerate(streams.cameras)
    }
    fused, decisions = {}, {}
    for method in methods:
        for ts in ts_values:
            _, out = space_time_arrays(x, frame, ts, method)
            dec = decisions_of(out, frame)
            decisions[(method, ts)] = dec
            fused[(method, ts)] = float(np.mean(dec == streams.truth))
    return StreamEvaluation(streams.case, raw, fused, decisions)
