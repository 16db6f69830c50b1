"""Widget helpers for chapter 6 (evidence fusion): pure drawing functions, no fusion logic.

Each ``draw_*`` function takes plain numbers (slider values), calls
:mod:`agbot_lite.evidence` and draws a figure; the notebooks pass them to
:func:`agbot_lite.widgets.interact`.  :func:`html_table` renders small result tables
without pandas.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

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
from agbot_lite.evidence.fusion import (
    fuse_arrays,
    sliding_fusion_arrays,
    space_time_arrays,
    time_fusion,
)
from agbot_lite.vision.checks import Interval, Options, validate_params
from agbot_lite.widgets import interact, slider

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
    """An IPython ``HTML`` table; floats rounded to ``digits``.

    Parameters
    ----------
    rows : sequence of sequence of object
        Table rows (any iterable of rows, each an iterable of cells but not a string).
    headers : sequence of str
        Column titles (an iterable, not a string).
    digits : int, default=4
        Decimals of float cells.

    Returns
    -------
    IPython.display.HTML
        The table.

    Raises
    ------
    ValueError
        ``digits`` not an integer in [0, 15] (-1 was Python's "Format specifier missing
        precision", '2' was taken), or a row whose length is not the number of headers (it
        was drawn ragged).
    TypeError
        ``rows``, ``headers`` or a row a string (it was split into its letters, one row,
        title or cell each) or not iterable at all (Python's "object is not iterable").
    """
    from IPython.display import HTML

    validate_params("html_table", {"digits": digits}, {"digits": Interval(int, 0, 15)})

    def listed(value, what: str) -> list:
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise TypeError(f"html_table: {what}, got {type(value).__name__}")
        return list(value)

    headers = listed(headers, "headers must be a sequence of column titles")
    rows = [listed(r, f"rows[{i}] must be a sequence of cells")
            for i, r in enumerate(listed(rows, "rows must be a sequence of rows"))]
    for i, r in enumerate(rows):
        if len(r) != len(headers):
            raise ValueError(f"html_table: rows[{i}] has {len(r)} cells for {len(headers)} "
                             "headers")

    def fmt(v):
        if isinstance(v, (float, np.floating)):
            return f"{v:.{digits}f}"
        return str(v)

    head = "".join(f"<th>{h}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{fmt(v)}</td>" for v in r) + "</tr>" for r in rows)
    return HTML(f"<table><tr>{head}</tr>{body}</table>")


def masses_from_sliders(a: float, b: float, c: float, frame: Frame = ABC) -> MassFunction:
    """A Bayesian mass function from three slider values, rescaled to sum to 1.

    Parameters
    ----------
    a, b, c : float
        Non-negative weights of the three singletons (not all zero).
    frame : Frame, default=ABC
        A frame of three hypotheses.

    Returns
    -------
    MassFunction
        Bayesian.

    Raises
    ------
    EvidenceError
        All weights zero, a negative one, or one that is not a number (a string was parsed,
        a bool read as 0 or 1).
    """
    if not all(Interval(float)(w) for w in (a, b, c)):
        raise EvidenceError(f"slider weights must be numbers, finite and >= 0, got {[a, b, c]!r}")
    v = np.array([a, b, c], dtype=float)
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        # (-0.5, 0.1, 0.1) used to be told "at least one slider must be above zero"
        raise EvidenceError(f"slider weights must be finite and >= 0, got {v.tolist()}")
    if v.sum() <= 0:
        raise EvidenceError("at least one slider must be above zero")
    return MassFunction.bayesian(frame, v / v.sum())


def rules_rows(masses: Sequence[MassFunction]) -> list[list[object]]:
    """One row per rule: name, m(A), m(B), m(C), m(Θ), m(∅) of combining ``masses`` in order.

    Parameters
    ----------
    masses : sequence of MassFunction
        At least two closed-world mass functions over ``{A, B, C}``.

    Returns
    -------
    list of list of object
        ``[label, m(A), m(B), m(C), m(other sets), m(∅)]`` per rule of :data:`RULES`, then
        Murphy, Deng and the proposed method (``"K = 1"`` when Dempster's rule fails).
    """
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

    Parameters
    ----------
    a1, b1, c1 : float, default=0.7, 0.2, 0.1
        Sensor 1's weights on A, B, C (rescaled to sum 1).
    a2, b2, c2 : float, default=0.0, 0.9, 0.1
        Sensor 2's weights.
    a3, b3, c3 : float, default=0.75, 0.15, 0.1
        Sensor 3's weights (used when ``n_sensors >= 3``).
    n_sensors : int, default=3
        2 or 3.

    Returns
    -------
    matplotlib.figure.Figure
        The bar chart.

    Raises
    ------
    ValueError
        A weight not a finite number >= 0 (named), a sensor's three weights all 0 (the
        sensor named), or ``n_sensors`` not 2 or 3 (NaN drew two sensors, 5 three,
        silently).
    """
    import matplotlib.pyplot as plt
    from IPython.display import display

    weight = Interval(float, 0)
    validate_params("draw_paradox", locals(), {
        **dict.fromkeys(("a1", "b1", "c1", "a2", "b2", "c2", "a3", "b3", "c3"), weight),
        "n_sensors": Options((2, 3))})
    weights = [(a1, b1, c1), (a2, b2, c2), (a3, b3, c3)][:int(n_sensors)]
    for i, ws in enumerate(weights, 1):  # was "at least one slider ...", for any sensor
        if not any(ws):
            raise EvidenceError(f"draw_paradox: sensor {i}'s sliders a{i}, b{i}, c{i} are all "
                                "0; move one above zero")
    sensors = [masses_from_sliders(*ws) for ws in weights]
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
    ax.set_ylabel("fused mass (0-1)")
    ax.set_title(f"{len(sensors)} sensors; conflict of sensors 1-2: K = {k12:.3f}")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def draw_entropies(
    a: float = 1.0, b: float = 1.0, c: float = 1.0,
    ab: float = 1.0, ac: float = 1.0, bc: float = 1.0, abc: float = 1.0,
):
    """Edit a mass function on {A, B, C} (weights rescaled to sum 1); bar chart of 3 entropies.

    Parameters
    ----------
    a, b, c, ab, ac, bc, abc : float, default=1.0
        Non-negative weights of the seven focal sets (rescaled to sum 1).

    Returns
    -------
    matplotlib.figure.Figure
        The bar chart (the table is displayed).

    Raises
    ------
    ValueError
        A weight not a finite number >= 0 (named; the mass function's own error could not
        say which slider), or all seven weights 0.
    """
    import matplotlib.pyplot as plt
    from IPython.display import display

    validate_params("draw_entropies", locals(),
                    dict.fromkeys(("a", "b", "c", "ab", "ac", "bc", "abc"), Interval(float, 0)))

    if not any((a, b, c, ab, ac, bc, abc)):  # was "cannot normalise: all masses are zero"
        raise EvidenceError("draw_entropies: the sliders a, b, c, ab, ac, bc, abc are all 0; "
                            "move one above zero")
    # the frame's classes in upper case, as the sliders' labels and the notebook's text
    f = Frame("ABC")
    m = MassFunction(
        f, {"A": a, "B": b, "C": c, "AB": ab, "AC": ac, "BC": bc, "ABC": abc}, normalize=True
    )
    values = {kind: entropy(m, kind) for kind in ("shannon", "deng", "proposed")}
    display(html_table([[lbl, mm, bb, pp] for lbl, mm, bb, pp in m.table()],
                       ["set A", "m(A)", "Bel(A)", "Pl(A)"], 3))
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

    Parameters
    ----------
    sensors : sequence of MassFunction
        At least two sensors, one frame.
    methods : sequence of str, default=("dempster", "murphy", "deng", "proposed")
        Fusion methods.
    focal : str, default="A"
        The focal set read.

    Returns
    -------
    dict of str to list of float
        ``n - 1`` values per method.

    Raises
    ------
    ValueError
        Fewer than two sensors (an unknown method or focal set is ``fuse``'s error).
    """

    if isinstance(sensors, str) or len(sensors) < 2:
        # one sensor gave empty curves (an empty figure) without checking methods or focal
        raise ValueError(f"convergence_curves: need at least two sensors to fuse, got "
                         f"{len(sensors)}")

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

    Parameters
    ----------
    sensors : sequence of MassFunction
        At least two sensors, one frame.
    focal : str, default="A"
        The focal set plotted.
    extra : dict of str to list of float or None, default=None
        Extra dashed lines, ``n - 1`` values each.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        Fewer than two sensors, or an ``extra`` line without ``n - 1`` values.
    """
    import matplotlib.pyplot as plt

    curves = convergence_curves(sensors, focal=focal)
    ks = np.arange(2, len(sensors) + 1)
    fig, ax = plt.subplots(figsize=(5.5, 3.0))
    for method, vals in curves.items():
        ax.plot(ks, vals, "o-", label=method, color=METHOD_COLORS.get(method))
    for label, vals in (extra or {}).items():
        if isinstance(vals, str) or len(vals) != len(ks):  # was matplotlib's shape error
            raise ValueError(f"draw_convergence: extra[{label!r}] must hold {len(ks)} values "
                             f"(one per number of sensors fused), got {vals!r}")
        ax.plot(ks, vals, "x--", label=label, color="k", alpha=0.6)
    ax.set_xticks(ks)
    ax.set_xlabel("number of sensors fused")
    ax.set_ylabel(f"fused m({focal})")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(loc="center right")
    fig.tight_layout()
    return fig


def replace_sensor(sensors: Sequence, frame: Frame, index: int, m_a: float,
                   m_b: float) -> list[MassFunction]:
    """``sensors`` as mass functions, sensor ``index`` replaced by m(A), m(B), m(C) = rest.

    Parameters
    ----------
    sensors : sequence of dict or MassFunction
        The sensors' BPAs on ``frame``.
    frame : Frame
        The frame of discernment {A, B, C}.
    index : int
        Which sensor (0-based) the sliders set.
    m_a, m_b : float
        Its masses on {A} and {B}; m(C) gets ``1 - m_a - m_b``, so ``m_a + m_b <= 1``.

    Raises
    ------
    ValueError
        When ``m_a + m_b > 1`` (m(C) would be negative), a mass is negative, not finite or
        not a number (a string was numpy's "ufunc 'isfinite' not supported", a bool read as
        0 or 1), or ``index`` is not one of the sensors.
    """
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)) or not (
            0 <= index < len(sensors)):
        # -1 replaced the last sensor while the errors spoke of "sensor 0"; 5 an IndexError
        raise ValueError(f"index must be a sensor number in 0..{len(sensors) - 1}, got {index!r}")
    for label, mass in (("m_a", m_a), ("m_b", m_b)):  # '0.1' was numpy's isfinite TypeError
        if not Interval(float)(mass):
            raise ValueError(f"sensor {index + 1}: {label} must be a finite number (a mass), "
                             f"got {mass!r}")
    if m_a < 0 or m_b < 0 or m_a + m_b > 1 + 1e-9:
        raise ValueError(f"sensor {index + 1}: need m(A), m(B) >= 0 and m(A) + m(B) <= 1, "
                         f"got m(A) = {m_a:g}, m(B) = {m_b:g}")
    out = [s if isinstance(s, MassFunction) else MassFunction(frame, s) for s in sensors]
    out[index] = MassFunction(frame, {"A": m_a, "B": m_b, "C": max(0.0, 1.0 - m_a - m_b)})
    return out


def draw_faulty_sensor(sensors: Sequence, frame: Frame, index: int = 1, m_a: float = 0.0,
                       m_b: float = 0.9):
    """Fig. 6.1 with sensor ``index`` set by hand; the title gives its three masses.

    Parameters
    ----------
    sensors : sequence of dict or MassFunction
        The sensors' BPAs on ``frame``.
    frame : Frame
        The frame {A, B, C}.
    index : int, default=1
        The sensor set by hand (0-based).
    m_a, m_b : float, default=0.0, 0.9
        Its masses on {A} and {B} (see :func:`replace_sensor`).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig = draw_convergence(replace_sensor(sensors, frame, index, m_a, m_b))
    fig.axes[0].set_title(f"sensor {index + 1}: m(A) = {m_a:.2f}, m(B) = {m_b:.2f}, "
                          f"m(C) = 1 - m(A) - m(B) = {max(0.0, 1 - m_a - m_b):.2f}", fontsize=9)
    return fig


def faulty_sensor_widget(sensors: Sequence, frame: Frame, index: int = 1, m_a: float = 0.0,
                         m_b: float = 0.9, a_max: float = 0.5, step: float = 0.05):
    """Sliders for one sensor's m(A) and m(B) over :func:`draw_faulty_sensor`.

    A mass function sums to one, so m(B) can be at most 1 - m(A): the m(B) slider's
    maximum follows m(A) (and m(B) comes down with it), instead of a silent cap.
    Returns the :class:`~agbot_lite.widgets.Interaction`.

    Parameters
    ----------
    sensors : sequence of dict or MassFunction
        The sensors' BPAs on ``frame``.
    frame : Frame
        The frame {A, B, C}.
    index : int, default=1
        The sensor set by the sliders (0-based).
    m_a, m_b : float, default=0.0, 0.9
        Initial slider values.
    a_max : float, default=0.5
        Maximum of the m(A) slider, in (0, 1].
    step : float, default=0.05
        Slider step.

    Returns
    -------
    Interaction
        The controls and the figure.

    Raises
    ------
    ValueError
        ``a_max`` not a number in (0, 1] (above 1, moving m(A) past 1 failed in the m(B)
        slider with traitlets' "setting max < min"), or a value or step that
        :func:`~agbot_lite.widgets.slider` refuses.
    """
    validate_params("faulty_sensor_widget", locals(),
                    {"a_max": Interval(float, 0, 1, closed="right")})
    # masses are fractions: m_a=0 (an int) must not make an integer slider
    a = slider(m_a, 0.0, a_max, step, f"sensor {index + 1}: m(A)", integer=False)
    b = slider(m_b, 0.0, round(1.0 - m_a, 10), step,
               f"sensor {index + 1}: m(B) (<= 1 - m(A))", integer=False)

    def cap(change):  # observed before interact's redraw, so it redraws valid masses
        b.max = round(1.0 - change["new"], 10)

    a.observe(cap, names="value")
    return interact(draw_faulty_sensor, sensors=list(sensors), frame=frame, index=index,
                    m_a=a, m_b=b)


def draw_time_window(probabilities: np.ndarray | Sequence[Sequence[float]],
                     classes: Sequence[str], ts: int = 5):
    """One camera's per-frame class probabilities and its time-fused masses for window ``ts``.

    ``probabilities`` ``(frames, classes)`` are used as Bayesian mass functions.

    Parameters
    ----------
    probabilities : numpy.ndarray or sequence of sequence of float
        ``(frames, classes)`` rows summing to 1 (an array or a list of rows).
    classes : sequence of str
        Class names.
    ts : int, default=5
        Time window, frames.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        ``probabilities`` not a non-empty ``(frames, len(classes))`` array of finite numbers
        (the errors came from ``MassFunction`` or ``time_fusion`` without naming it; a list
        was a TypeError), rows that are not probabilities, or a bad ``ts``.
    """
    import matplotlib.pyplot as plt

    f = Frame(classes)
    raw = np.asarray(probabilities)
    if raw.dtype.kind not in "iuf" or raw.ndim != 2 or raw.shape[0] == 0 \
            or raw.shape[1] != f.size or not np.isfinite(raw).all():
        raise ValueError(f"draw_time_window: probabilities must be a non-empty (frames, "
                         f"{f.size}) array of finite probabilities, one column per class, got "
                         f"shape {raw.shape} and dtype {raw.dtype}")
    probabilities = raw.astype(float)
    seq = [MassFunction.bayesian(f, p) for p in probabilities]
    res = time_fusion(seq, ts)
    fig, axes = plt.subplots(2, 1, figsize=(7.5, 3.8), sharex=True)
    t = np.arange(len(seq))
    for i, name in enumerate(f.names):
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

    Parameters
    ----------
    streams : ClassifierStreams
        The streams.
    masses : numpy.ndarray
        ``(cameras, frames, 2**M)`` BPAs.
    ts : int, default=5
        Time window, frames.
    method : str, default="proposed"
        Fusion method.
    weed : str, default="ragweed"
        The class plotted.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.  Frames where Dempster's rule meets total conflict (K = 1) between the
        time-fused cameras are NaN (a gap) in the space-fused panel, counted in its title.
    """
    import matplotlib.pyplot as plt

    frame = Frame(streams.classes)
    undefined: list[int] = []
    try:
        timed, fused = space_time_arrays(masses, frame, ts, method)
    except TotalConflictError:
        # Dempster's rule where the time-fused cameras totally conflict (K = 1; 06e's faulty
        # stream at ts = 15): NaN at those frames, as in convergence_curves
        timed = sliding_fusion_arrays(np.asarray(masses, float), frame, ts, method)
        fused = np.full(timed.shape[1:], np.nan)
        for i in range(timed.shape[1]):
            try:
                fused[i] = fuse_arrays(timed[:, i], frame, method)
            except TotalConflictError:
                undefined.append(i)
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
    note = f"; undefined (K = 1) at {len(undefined)} frame(s)" if undefined else ""
    axes[3].set_title(f"(c) after space fusion ({method}){note}")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[0].set_ylabel("truth (0/1)")
    for ax in axes:
        ax.set_ylim(-0.05, 1.05)
    for ax in axes[1:]:
        ax.set_ylabel(f"m({weed})")
    axes[3].set_xlabel("frame")
    fig.tight_layout()
    return fig
