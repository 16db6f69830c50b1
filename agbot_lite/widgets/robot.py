"""Figures for the full-pipeline lesson (notebook 08) and the ``demo`` command.

Pure drawing functions over a :class:`~agbot_lite.pipeline.PipelineRun`; no logic.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from agbot_lite.synth.scenario import SPECIES

COLOURS = {"cocklebur": "tab:orange", "pigweed": "tab:purple", "ragweed": "tab:red"}


def _species_colour(idx: int) -> str:
    return COLOURS[SPECIES[idx]] if idx >= 0 else "0.6"


def pick_frame(run) -> int:
    """A frame worth showing: weeds in most sections, some camera disturbed, past frame 4."""
    def score(i: int) -> float:
        fr = run.frames[i]
        states = run.scenario.states[:, i]
        return (10 * sum(t >= 0 for t in fr.truth) + sum(s not in ("ok", "lost") for s in states)
                - 5 * sum(s == "lost" for s in states) + (i >= 4))
    return max(range(len(run.frames)), key=score)


def draw_frame(run, index: int = 0, config: str = "space+time"):
    """Per-stage panels of one frame: the three views with boxes and rows, each camera's
    pignistic probabilities per section, the fused result of ``config`` and the spray."""
    index = int(np.clip(index, 0, len(run.frames) - 1))
    fr = run.frames[index]
    sc_frame = run.scenario.frames[index]
    n_sec = len(run.scenario.config.sections)
    fig, axes = plt.subplots(2, 3, figsize=(9.5, 5.2))
    for c, view in enumerate(sc_frame.views):
        ax = axes[0, c]
        ax.imshow(view.image)
        ax.set_title(f"{view.name} ({view.state})")
        ax.axis("off")
        for d in fr.detections[c]:
            x0, y0, x1, y1 = d.box
            colour = _species_colour(int(np.argmax(d.probabilities))) if d.section >= 0 else "w"
            ax.add_patch(plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=1.2,
                                       ec=colour, ls="-" if d.section >= 0 else ":"))
            if d.section >= 0 and np.isfinite(d.confidence):
                ax.text(x0, y0 - 2, f"{d.confidence:.0f}", color="w", fontsize=7)
        if c == 1:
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
            ax.bar(np.arange(3) + (c - 1) * width, [p[k] for k in SPECIES], width,
                   label=sc_frame.views[c].name, alpha=0.8)
        fused = fr.fused[config][s]
        if fused is not None:
            p = fused.pignistic()
            ax.plot(np.arange(3), [p[k] for k in SPECIES], "k_", ms=25, mew=2, label=config)
        truth = fr.truth[s]
        ax.set_xticks(range(3), SPECIES)
        ax.set_ylim(0, 1)
        ax.set_title(f"section {s}: truth {SPECIES[truth] if truth >= 0 else 'none'}, "
                     f"spray {fr.spray[s] or 'off'}", fontsize=8)
        if s == 0:
            ax.set_ylabel("pignistic probability")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="upper left")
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
    ax.set_title("steering offset")
    ax.legend(fontsize=8)
    fig.suptitle(f"frame {index}", fontsize=10)
    fig.tight_layout()
    return fig


def plot_timeline(run, section: int = 0,
                  configs=("raw centre", "raw right", "dempster", "space+time")):
    """Decided species over time for one section, per configuration, against the truth."""
    truth = run.truth()[:, section]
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
    """Bar chart of one ablation metric for every row and scenario."""
    rows = ablation.rows()
    faults = list(ablation.measures)
    fig, ax = plt.subplots(figsize=(8, 3.2))
    width = 0.8 / len(faults)
    for j, f in enumerate(faults):
        ax.bar(np.arange(len(rows)) + (j - (len(faults) - 1) / 2) * width,
               [r[f"{f}: {metric}"] for r in rows], width, label=f)
    ax.set_xticks(range(len(rows)), [r["stage"] for r in rows], rotation=35, ha="right",
                  fontsize=7)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel(f"{metric} accuracy" if metric != "herbicide" else "herbicide use")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = ["draw_frame", "pick_frame", "plot_ablation", "plot_timeline"]
