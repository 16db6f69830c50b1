"""Widget helpers for chapter 6 (evidence fusion): pure drawing functions, no fusion logic.

Each ``draw_*`` function takes plain numbers (slider values), calls
:mod:`agbot_lite.evidence` and draws a figure; the notebooks pass them to
:func:`agbot_lite.widgets.interact`.  :func:`html_table` renders small result tables
without pandas.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agbot_lite.evidence import (
    RULES,
    EvidenceError,
    Frame,
    MassFunction,
    TotalConflictError,
    combine,
    conflict,
    entropy,
    fuse,
)
from agbot_lite.evidence.fusion import space_time_arrays, time_fusion

ABC = Frame("ABC")
RULE_LABELS = {
    "dempster": "Dempster",
    "conjunctive": "Smets (conjunctive)",
    "disjunctive": "disjunctive",
    "yager": "Yager",
    "dubois_prade": "Dubois-Prade",
}
METHOD_COLORS = {"dempster": "tab:red", "murphy": "tab:blue", "deng": "tab:orange",
                 "proposed": "tab:green"}


def html_table(rows: Sequence[Sequence[object]], headers: Sequence[str], digits: int = 4):
    """An IPython ``HTML`` table; floats rounded to ``digits``."""
    from IPython.display import HTML

    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return f"{v:.{digits}f}"
        return str(v)

    head = "".join(f"<th>{h}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{fmt(v)}</td>" for v in r) + "</tr>" for r in rows)
    return HTML(f"<table><tr>{head}</tr>{body}</table>")


def masses_from_sliders(a: float, b: float, c: float, frame: Frame = ABC) -> MassFunction:
    """A Bayesian mass function from three slider values, rescaled to sum to 1."""
    v = np.array([a, b, c], dtype=float)
    if v.sum() <= 0:
        raise EvidenceError("at least one slider must be above zero")
    return MassFunction.bayesian(frame, v / v.sum())


def rules_rows(masses: Sequence[MassFunction]) -> list[list[object]]:
    """One row per rule: name, m(A), m(B), m(C), m(Θ), m(∅) of combining ``masses`` in order."""
    rows = []
    for rule in RULES:
        try:
            run = masses[0]
            for m in masses[1:]:
                run = combine(run, m, rule)
            rest = max(0.0, 1 - run["A"] - run["B"] - run["C"] - run.conflict)
            rows.append([RULE_LABELS[rule], run["A"], run["B"], run["C"], rest, run.conflict])
        except TotalConflictError:
            rows.append([RULE_LABELS[rule], "K = 1", "-", "-", "-", "-"])
    for method in ("murphy", "deng", "proposed"):
        out = fuse(list(masses), method)
        rest = max(0.0, 1 - out["A"] - out["B"] - out["C"])
        rows.append([method + " (fuse)", out["A"], out["B"], out["C"], rest, 0.0])
    return rows


def draw_paradox(
    a1: float = 0.7, b1: float = 0.2, c1: float = 0.1,
    a2: float = 0.0, b2: float = 0.9, c2: float = 0.1,
    a3: float = 0.75, b3: float = 0.15, c3: float = 0.1,
    n_sensors: int = 3,
):
    """Two or three sensors' masses on A, B, C; bar chart of m(A) under every rule and a table.

    Returns the figure; displays the table of every rule's full result.
    """
    import matplotlib.pyplot as plt
    from IPython.display import display

    sensors = [masses_from_sliders(a1, b1, c1), masses_from_sliders(a2, b2, c2)]
    if n_sensors >= 3:
        sensors.append(masses_from_sliders(a3, b3, c3))
    k12 = conflict(sensors[0], sensors[1])
    rows = rules_rows(sensors)
    display(html_table(rows, ["rule", "m(A)", "m(B)", "m(C)", "m(other sets)", "m(∅)"], 3))
    fig, ax = plt.subplots(figsize=(7, 2.8))
    names = [r[0] for r in rows]
    width = 0.27
    for j, (label, color) in enumerate((("A", "tab:green"), ("B", "tab:red"), ("C", "tab:gray"))):
        vals = [r[1 + j] if isinstance(r[1 + j], float) else 0.0 for r in rows]
        ax.bar(np.arange(len(rows)) + (j - 1) * width, vals, width, label=f"m({label})",
               color=color)
    ax.set_xticks(np.arange(len(rows)), names, rotation=30, ha="right")
    ax.set_ylim(0, 1)
    ax.set_title(f"{len(sensors)} sensors; conflict of sensors 1-2: K = {k12:.3f}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def draw_entropies(
    a: float = 1.0, b: float = 1.0, c: float = 1.0,
    ab: float = 1.0, ac: float = 1.0, bc: float = 1.0, abc: float = 1.0,
):
    """Edit a mass function on {a, b, c} (weights rescaled to sum 1); bar chart of 3 entropies."""
    import matplotlib.pyplot as plt
    from IPython.display import display

    f = Frame("abc")
    m = MassFunction(
        f, {"a": a, "b": b, "c": c, "ab": ab, "ac": ac, "bc": bc, "abc": abc}, normalize=True
    )
    values = {kind: entropy(m, kind) for kind in ("shannon", "deng", "proposed")}
    display(html_table([[lbl, mm, bb, pp] for lbl, mm, bb, pp in m.table()],
                       ["A", "m(A)", "Bel(A)", "Pl(A)"], 3))
    fig, ax = plt.subplots(figsize=(4.5, 2.6))
    ax.bar(list(values), list(values.values()), color=["tab:gray", "tab:orange", "tab:green"])
    for i, v in enumerate(values.values()):
        ax.text(i, v, f"{v:.3f}", ha="center", va="bottom")
    ax.set_ylabel("bits")
    ax.set_ylim(0, max(7.5, max(values.values()) * 1.15))
    ax.set_title("Shannon (6.9), Deng (6.10), proposed (6.11)")
    fig.tight_layout()
    return fig


def convergence_curves(
    sensors: Sequence[MassFunction], methods: Sequence[str] = ("dempster", "murphy", "deng",
                                                               "proposed"),
    focal: str = "A",
) -> dict[str, list[float]]:
    """``m(focal)`` after fusing the first k sensors, k = 2..n, per method (fig. 6.1).

    A total conflict (Dempster, K = 1) gives NaN for that point.
    """

    def one(method: str, k: int) -> float:
        try:
            return fuse(list(sensors[:k]), method)[focal]
        except TotalConflictError:
            return float("nan")

    return {method: [one(method, k) for k in range(2, len(sensors) + 1)] for method in methods}


def draw_convergence(
    sensors: Sequence[MassFunction], focal: str = "A", extra: dict[str, list[float]] | None = None
):
    """Fig. 6.1 re-drawn: fused m(A) against the number of sensors, one line per method.

    ``extra`` adds ``{label: list of values}`` lines (e.g. the thesis's printed row).
    """
    import matplotlib.pyplot as plt

    curves = convergence_curves(sensors, focal=focal)
    ks = np.arange(2, len(sensors) + 1)
    fig, ax = plt.subplots(figsize=(5.5, 3.0))
    for method, vals in curves.items():
        ax.plot(ks, vals, "o-", label=method, color=METHOD_COLORS.get(method))
    for label, vals in (extra or {}).items():
        ax.plot(ks, vals, "x--", label=label, color="k", alpha=0.6)
    ax.set_xticks(ks)
    ax.set_xlabel("number of sensors fused")
    ax.set_ylabel(f"fused m({focal})")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="center right")
    fig.tight_layout()
    return fig


def draw_time_window(probabilities: np.ndarray, classes: Sequence[str], ts: int = 5):
    """One camera's per-frame class probabilities and its time-fused masses for window ``ts``.

    ``probabilities`` ``(frames, classes)`` are used as Bayesian mass functions.
    """
    import matplotlib.pyplot as plt

    f = Frame(classes)
    seq = [MassFunction.bayesian(f, p) for p in probabilities]
    res = time_fusion(seq, ts)
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 3.8), sharex=True)
    t = np.arange(len(seq))
    for i, name in enumerate(classes):
        axes[0].plot(t, probabilities[:, i], lw=1, label=name)
        axes[1].plot(t, res.per_frame.column(name), lw=1.5, label=name)
    axes[0].set_title("classifier output per frame")
    axes[1].set_title(f"time fusion, window ts = {ts}")
    for ax in axes:
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel("mass")
    axes[1].set_xlabel("frame")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def draw_three_camera(streams, masses: np.ndarray, ts: int = 5, method: str = "proposed",
                      weed: str = "ragweed"):
    """Figs. 6.10/6.12: raw cameras, time-fused cameras and space-fused result for one weed.

    ``streams`` is a :class:`~agbot_lite.synth.streams.ClassifierStreams`, ``masses`` its
    BPAs ``(cameras, frames, 2**M)``.
    """
    import matplotlib.pyplot as plt

    frame = Frame(streams.classes)
    timed, fused = space_time_arrays(masses, frame, ts, method)
    col = frame.mask(weed)
    k = frame.names.index(weed)
    t = np.arange(streams.n_frames)
    fig, axes = plt.subplots(4, 1, figsize=(7.5, 6.2), sharex=True)
    axes[0].step(t, (streams.truth == k).astype(float), where="mid", color="k")
    axes[0].set_title(f"ground truth: is it a {weed}?")
    for i, cam in enumerate(streams.cameras):
        axes[1].plot(t, masses[i, :, col], lw=0.9, label=cam)
        axes[2].plot(t, timed[i, :, col], lw=1.2, label=cam)
    axes[3].plot(t, fused[:, col], color="tab:green", lw=1.6)
    axes[1].set_title(f"(a) BPA of each camera, m({weed}) (eq. 6.29)")
    axes[2].set_title(f"(b) after time fusion, ts = {ts}")
    axes[3].set_title(f"(c) after space fusion ({method})")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    for ax in axes:
        ax.set_ylim(-0.05, 1.05)
    axes[3].set_xlabel("frame")
    fig.tight_layout()
    return fig
