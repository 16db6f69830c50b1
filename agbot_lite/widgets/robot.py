"""Figures for the full-pipeline lesson (notebook 08) and the ``demo`` command.

Pure drawing functions over a :class:`~agbot_lite.pipeline.PipelineRun`; no logic.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from agbot_lite.synth.scenario import CAMERAS, SPECIES
from agbot_lite.vision.checks import Interval, Options, validate_params

COLOURS = {"cocklebur": "tab:orange", "pigweed": "tab:purple", "ragweed": "tab:red"}
#: One colour per camera in the evidence bars (none of the species' box colours).
CAMERA_COLOURS = {"left": "tab:blue", "centre": "tab:brown", "right": "tab:green"}
#: The measures :func:`plot_ablation` can plot (the columns of ``Ablation.rows``).
ABLATION_METRICS = ("species", "decided", "spray", "herbicide")


def _species_colour(idx: int) -> str:
    return COLOURS[SPECIES[idx]] if idx >= 0 else "0.6"


def pick_frame(run) -> int:
    """A frame worth showing: weeds in most sections, some camera disturbed, past frame 4.

    Parameters
    ----------
    run : PipelineRun
        A pipeline run.

    Returns
    -------
    int
        Frame index.
    """
    def score(i: int) -> float:
        fr = run.frames[i]
        states = run.scenario.states[:, i]
        return (10 * sum(t >= 0 for t in fr.truth) + sum(s not in ("ok", "lost") for s in states)
                - 5 * sum(s == "lost" for s in states) + (i >= 4))
    return max(range(len(run.frames)), key=score)


def fault_note(run) -> str:
    """Which camera the pass disturbs and in how many frames, read from the camera states
    (e.g. ``"occluded pass: left camera occluded in 4 of 12 frames"``).

    Parameters
    ----------
    run : PipelineRun
        A pipeline run.

    Returns
    -------
    str
        One line.
    """
    fault = run.scenario.config.fault
    states = run.scenario.states
    if fault == "none":
        return "pass without a camera fault"
    hit = [f"{cam} camera {fault} in {int(np.sum(states[c] == fault))} of {states.shape[1]} "
           "frames" for c, cam in enumerate(CAMERAS) if np.any(states[c] == fault)]
    return f"{fault} pass: " + (", ".join(hit) if hit else f"no {fault} frame in this stretch")


def _frame_legend(fig) -> None:
    """What the boxes, colours and lines of :func:`draw_frame` mean, once for the figure."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(fill=False, ec=COLOURS[s], lw=1.5, label=f"box: camera's top class {s}")
               for s in SPECIES]
    handles += [
        Patch(fill=False, ec="w", lw=1.2, ls=":", label="box outside the decision zone"),
        Line2D([], [], color="c", lw=1.2, label="crop rows found by CAROLIF (centre)"),
        Line2D([], [], color="y", lw=0.8, ls="--", label="reference image row (steering)"),
        Line2D([], [], ls="none", marker="$87$", color="k", ms=9,
               label="number above a box: fuzzy box confidence 0-100"),
    ]
    leg = fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8,
                     frameon=True, bbox_to_anchor=(0.5, 0.0))
    leg.get_frame().set_facecolor("0.85")  # the white outside-zone box needs a grey ground


def draw_frame(run, index: int = 0, config: str = "space+time"):
    """Per-stage panels of one frame: the three views with boxes and rows, each camera's
    pignistic probabilities per section, the fused result of ``config`` and the spray.

    Everything drawn is explained in the figure: a legend for box colours and styles and the
    row lines, camera titles with each camera's state this frame, the fault of the pass in
    the title, the herbicide per section, and "nothing detected" on a section no camera saw a
    weed in.

    Parameters
    ----------
    run : PipelineRun
        A pipeline run.
    index : int, default=0
        The frame (clipped to the run).
    config : str, default="space+time"
        Fusion configuration shown (:data:`~agbot_lite.pipeline.CONFIGS`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``index`` not a finite number (NaN failed in ``int()`` with a message naming nothing).
    """
    validate_params("draw_frame", locals(), {"index": Interval(float)})
    index = int(np.clip(index, 0, len(run.frames) - 1))
    fr = run.frames[index]
    sc_frame = run.scenario.frames[index]
    n_sec = len(run.scenario.config.sections)
    fig, axes = plt.subplots(2, 3, figsize=(10, 6.6))
    for c, view in enumerate(sc_frame.views):
        ax = axes[0, c]
        ax.imshow(view.image)
        n_zone = sum(d.section >= 0 for d in fr.detections[c])
        state = "ok" if view.state == "ok" else view.state.upper()
        ax.set_title(f"{view.name} camera: {state}\n"
                     + (f"{n_zone} weed box(es) in the zone" if n_zone else
                        "no weed box in the zone"), fontsize=9)
        ax.axis("off")
        for d in fr.detections[c]:
            x0, y0, x1, y1 = d.box
            colour = _species_colour(int(np.argmax(d.probabilities))) if d.section >= 0 else "w"
            ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.2,
                                       ec=colour, ls="-" if d.section >= 0 else ":"))
            if d.section >= 0 and np.isfinite(d.confidence):
                ax.text(x0, y0 - 2, f"{d.confidence:.0f}", color="w", fontsize=8)
        if c == CAMERAS.index("centre"):
            h = view.image.shape[0]
            y = np.linspace(0, h - 1, 20)
            for row in fr.rows.rows:
                ax.plot(row.x_at(y), y, "c-", lw=1)
            ax.axhline(fr.rows.y_ref, color="y", lw=0.6, ls="--")
            ax.set_xlim(0, view.image.shape[1])
            ax.set_ylim(h, 0)
    width = 0.8 / 3
    for s in range(min(n_sec, 2)):
        ax = axes[1, s]
        for c in range(3):
            m = fr.evidence[c][s]
            if m is None:
                continue
            p = m.pignistic()
            name = sc_frame.views[c].name
            ax.bar(np.arange(3) + (c - 1) * width, [p[k] for k in SPECIES], width,
                   label=f"{name} camera", alpha=0.8, color=CAMERA_COLOURS.get(name))
        fused = fr.fused[config][s]
        if fused is not None:
            p = fused.pignistic()
            ax.plot(np.arange(3), [p[k] for k in SPECIES], "k_", ms=25, mew=2,
                    label=f"fused ({config})")
        if all(fr.evidence[c][s] is None for c in range(3)):
            ax.text(1, 0.5, "nothing detected:\nno camera saw a weed\nin this section's zone",
                    ha="center", va="center", fontsize=9, color="0.3")
        truth = fr.truth[s]
        ax.set_xticks(range(3), SPECIES)
        ax.set_ylim(0, 1.42)  # headroom above 1 for the legend, clear of the bars
        ax.set_yticks(np.linspace(0, 1, 6))
        spray = f"spray {fr.spray[s]}" if fr.spray[s] else "nozzles closed"
        ax.set_title(f"section {s}: truth {SPECIES[truth] if truth >= 0 else 'no weed'}\n"
                     f"{spray}", fontsize=9)
        ax.set_xlabel("species")
        if s == 0:
            ax.set_ylabel("pignistic probability")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="upper center", ncol=2)
    ax = axes[1, 2]
    rows = [f.rows for f in run.frames[: index + 1]]
    t = np.arange(len(rows))
    ax.plot(t, [100 * r.truth_m for r in rows], "k-", label="true drift")
    ax.plot(t, [100 * r.raw_offset_m for r in rows], ".", color="0.6", ms=3,
            label="raw CAROLIF (shaken)")
    ax.plot(t, [100 * r.offset_m for r in rows], "c.-", label="estimated (tracked)")
    ax.set_xlim(0, len(run.frames))
    ax.set_xlabel("frame")
    ax.set_ylabel("lateral offset (cm)")
    ax.set_title("steering offset", fontsize=9)
    ax.legend(fontsize=8)
    fig.suptitle(f"frame {index} · {fault_note(run)}", fontsize=10)
    _frame_legend(fig)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


def plot_timeline(run, section: int = 0,
                  configs=("raw centre", "raw right", "dempster", "space+time")):
    """Decided species over time for one section, per configuration, against the truth.

    Parameters
    ----------
    run : PipelineRun
        A pipeline run.
    section : int, default=0
        Nozzle section.
    configs : sequence of str, default=("raw centre", "raw right", "dempster", "space+time")
        Configurations drawn below the truth.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``section`` not an integer in [0, sections) (NaN and a section past the last were
        IndexErrors, -1 the last section), or ``configs`` one string or naming a
        configuration the run does not have.
    """
    validate_params("plot_timeline", locals(), {"section": Interval(int, 0)})
    truth_all = run.truth()
    if section >= truth_all.shape[1]:  # was numpy's IndexError
        raise ValueError(f"plot_timeline: section must be in [0, {truth_all.shape[1] - 1}] "
                         f"(the run has {truth_all.shape[1]} nozzle sections), got {section}")
    # one string was iterated by letter (KeyError: 'd'), an unknown name a bare KeyError
    if isinstance(configs, str):
        raise ValueError(f"plot_timeline: configs must be a sequence of configuration names, "
                         f"got the string {configs!r}")
    known = list(run.frames[0].decisions) if run.frames else []
    unknown = [c for c in configs if c not in known]
    if unknown:
        raise ValueError(f"plot_timeline: unknown configuration(s) {unknown}; the run has "
                         f"{known}")
    truth = truth_all[:, section]
    fig, ax = plt.subplots(figsize=(8, 0.5 + 0.45 * (len(configs) + 1)))
    rows = [("truth", truth)] + [(k, run.decisions(k)[:, section]) for k in configs]
    for i, (name, d) in enumerate(rows):
        for t, v in enumerate(d):
            if v >= 0:
                ok = name == "truth" or v == truth[t]
                ax.add_patch(plt.Rectangle((t - 0.5, -i - 0.4), 1, 0.8, color=_species_colour(v),
                                           alpha=1.0 if ok else 0.45, hatch=None if ok else "xx"))
    ax.set_yticks([-i for i in range(len(rows))], [r[0] for r in rows])
    ax.set_xlim(-0.5, len(truth) - 0.5)
    ax.set_ylim(-len(rows) + 0.4, 0.6)
    ax.set_xlabel("frame")
    handles = [plt.Rectangle((0, 0), 1, 1, color=COLOURS[s]) for s in SPECIES]
    ax.legend(handles, SPECIES, ncol=3, fontsize=8, loc="upper right", bbox_to_anchor=(1, 1.35))
    ax.set_title(f"section {section}: decisions (hatched = wrong)", fontsize=9, loc="left")
    fig.tight_layout()
    return fig


def plot_ablation(ablation, metric: str = "species"):
    """Bar chart of one ablation metric for every row and scenario.

    Parameters
    ----------
    ablation : Ablation
        The ablation.
    metric : {"species", "decided", "spray", "herbicide"}, default="species"
        The measure plotted.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``metric`` not one of the four measures (was a bare KeyError such as
        ``'none: accuracy'``), or an ablation without a scenario (a ZeroDivisionError).
    """
    validate_params("plot_ablation", {"metric": metric}, {"metric": Options(ABLATION_METRICS)})
    rows = ablation.rows()
    faults = list(ablation.measures)
    if not faults:
        raise ValueError("plot_ablation: the ablation has no scenario (no measures) to plot")
    fig, ax = plt.subplots(figsize=(8, 3.2))
    width = 0.8 / len(faults)
    for j, f in enumerate(faults):
        ax.bar(np.arange(len(rows)) + (j - (len(faults) - 1) / 2) * width,
               [r[f"{f}: {metric}"] for r in rows], width, label=f)
    ax.set_xticks(range(len(rows)), [r["stage"] for r in rows], rotation=35, ha="right",
                  fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(f"{metric} accuracy" if metric != "herbicide" else "herbicide use")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["draw_frame", "fault_note", "pick_frame", "plot_ablation", "plot_timeline"]
