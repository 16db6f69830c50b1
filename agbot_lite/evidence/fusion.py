"""Multi-source fusion: the thesis's eight-step fusion in space (§6.5) and time (§6.6), batched
and streaming, and the methods it is compared with.

Multi-source methods, :func:`fuse` (``n`` bodies of evidence):

``"dempster"``  sequential Dempster's rule ``((m1 ⊕ m2) ⊕ m3) ⊕ ...``;
``"murphy"``    Murphy (2000): average the ``n`` masses, then combine the average with
                itself ``n - 1`` times by Dempster's rule;
``"deng"``      Deng et al. (2004): like Murphy, but a weighted average whose weights are
                each source's support ``Σ_j (1 - d_J(m_i, m_j))`` from the Jousselme
                distance, normalised (credibility);
``"proposed"``  the thesis's eight-step algorithm (§6.5), :func:`space_fusion`.

The eight steps, for ``n`` bodies of evidence ``m_1..m_n`` (sensors, or time steps):

1. stack them into an information matrix (eq. 6.12 / 6.20);
2. Jousselme distance between every pair, ``DM(m_i, m_j)`` (eq. 6.13);
3. each body's total distance to the others, ``d_i = Σ_{j≠i} DM(m_i, m_j)`` (eq. 6.14);
4. the global mean ``d̄ = Σ d_i / n`` (eq. 6.15);
5. each body's belief entropy (eq. 6.11), normalised to sum to 1 (eq. 6.16);
6. split: ``d_i ≤ d̄`` is *credible*, ``d_i > d̄`` *incredible* (eq. 6.17); a credible body
   gets the reward ``-ln(Ē_i)``, an incredible one the penalty ``-ln(1 - Ē_i)`` (eq. 6.18);
   normalising these gives the weights ``w_i`` (eq. 6.27);
7. the modified evidence is the weighted average ``m = Σ w_i m_i`` (eq. 6.19);
8. Dempster's rule combines the modified evidence ``n - 1`` times: ``r_1 = m ⊕ m``,
   ``r_k = r_{k-1} ⊕ m`` — always the running result with the modified evidence, never the
   running result with itself.

A low entropy makes ``-ln(Ē)`` large (a confident, agreeing sensor is trusted most) and
``-ln(1 - Ē)`` small (a confident, disagreeing sensor is silenced most).

Entropies are floored at ``eps`` (default ``1e-4``, the offset the thesis's own time-domain
code adds) so that a certain mass function (entropy 0) never makes a weight infinite.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from agbot_lite.evidence import _kernels as Kn
from agbot_lite.evidence import _sparse as Sp
from agbot_lite.evidence.frame import EvidenceError, Frame
from agbot_lite.evidence.mass import (
    SUM_TOL,
    MassBatch,
    MassFunction,
    _float_array,
    check_same_frame,
)
from agbot_lite.evidence.measures import ENTROPY_KINDS
from agbot_lite.evidence.rules import deng_weights, deng_weights_from_distances

#: Default floor on the belief entropies of step 5.
ENTROPY_FLOOR = 1e-4

METHODS = ("dempster", "murphy", "deng", "proposed")


def eight_step_arrays(
    x: np.ndarray,
    frame: Frame,
    *,
    entropies: np.ndarray | None = None,
    entropy_kind: str = "proposed",
    eps: float = ENTROPY_FLOOR,
    history: bool = False,
    valid: np.ndarray | None = None,
    distance_sums: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The eight-step algorithm on a batch: ``x`` of shape ``(..., n, 2**M)``.

    Returns a dict of arrays: ``distances`` ``(..., n, n)`` (None when ``distance_sums`` is
    given), ``d`` ``(..., n)``, ``d_mean`` ``(...)``, ``entropies`` /
    ``entropies_normalized`` ``(..., n)``, ``credible`` bool ``(..., n)``, ``scores``
    (reward or penalty) and ``weights`` ``(..., n)``, ``modified`` ``(..., 2**M)``,
    ``conflicts`` ``(..., n-1)`` (``K`` of each step-8 combination, 0 once an item has no
    more steps), ``fused`` ``(..., 2**M)`` and, with ``history=True``, ``history``
    ``(..., n-1, 2**M)``.  ``entropies`` overrides step 5's computed entropies (e.g. with
    printed values).  ``valid`` ``(..., n)`` marks the members of windows padded to a common
    length (the last ones of each item; padding gets weight 0 and the item ``count - 1``
    combinations), and ``distance_sums`` gives step 3's ``d`` if already known.

    Parameters
    ----------
    x : numpy.ndarray
        Closed-world mass vectors ``(..., n, 2**M)``, ``n >= 1`` bodies per item.
    frame : Frame
        Their frame.
    entropies : numpy.ndarray or None, default=None
        ``(..., n)`` (broadcast) finite non-negative entropies replacing step 5's.
    entropy_kind : str, default="proposed"
        Entropy of step 5 (``"proposed"``, ``"deng"`` or ``"shannon"``).
    eps : float, default=ENTROPY_FLOOR
        Floor on the entropies (:data:`ENTROPY_FLOOR` is 1e-4).
    history : bool, default=False
        Also return the running result after each step-8 combination.
    valid : numpy.ndarray or None, default=None
        ``(..., n)`` bool, True on the members of padded windows (the last ones of each
        item); None means every body is a member.
    distance_sums : numpy.ndarray or None, default=None
        ``(..., n)`` step-3 distance sums, if already known.

    Returns
    -------
    dict of str to numpy.ndarray
        The intermediates listed above.

    Raises
    ------
    EvidenceError
        Wrong shape, no body of evidence, a frame too large for the distance, or negative
        or non-finite ``entropies``.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim < 2 or x.shape[-1] != frame.n_subsets:
        raise EvidenceError(
            f"evidence array must have shape (..., n, {frame.n_subsets}), got {x.shape}"
        )
    n = x.shape[-2]
    if n == 0:
        raise EvidenceError("the eight-step algorithm needs at least one body of evidence")
    Kn.check_distance_frame(frame, "the eight-step fusion (its Jousselme distance, eq. 6.13)")
    # one item with a few focal sets per body (a notebook's or a pipeline's call): entropies
    # and step 8 on the sparse path, and the distances too on large frames (where the
    # dense ones cost n 4**M); batches stay on the dense kernels
    focal = None
    if x.ndim == 2 and valid is None:
        focal = [{int(a): float(v[a]) for a in np.flatnonzero(v)} for v in x]
        if max(len(f) for f in focal) ** 2 > Sp.SPARSE_MAX_PAIRS:
            focal = None
    if distance_sums is not None:
        dist, d = None, np.asarray(distance_sums, dtype=np.float64)
    else:
        if focal is not None and frame.size > Kn.TABLE_MAX_HYPOTHESES:
            dist = np.zeros((n, n))
            for i in range(n):
                for j in range(i + 1, n):
                    dist[i, j] = dist[j, i] = Sp.jousselme(focal[i], focal[j])
        else:
            dist = Kn.jousselme_pairwise(x, frame)
        d = dist.sum(axis=-1)
    if entropies is None:
        if focal is not None and entropy_kind in ENTROPY_KINDS:
            ent = np.array([Sp.entropy(f, frame.size, entropy_kind) for f in focal])
        else:
            ent = Kn.entropy(x, frame, entropy_kind)
    else:
        ent = np.broadcast_to(np.asarray(entropies, dtype=np.float64), x.shape[:-1]).copy()
        if np.any(ent < 0) or not np.all(np.isfinite(ent)):
            raise EvidenceError("given entropies must be finite and non-negative")
    _check_eps(eps)
    ent = np.maximum(ent, eps)
    if valid is None:
        count = None
        d_mean = d.mean(axis=-1)
        members = True
    else:
        count = valid.sum(axis=-1)
        d = np.where(valid, d, 0.0)
        d_mean = d.sum(axis=-1) / count
        ent = np.where(valid, ent, 0.0)
        members = valid
    ent_norm = ent / ent.sum(axis=-1, keepdims=True)
    tol = 1e-12 * (1.0 + np.abs(d_mean))[..., None]
    credible = (d <= d_mean[..., None] + tol) & members
    with np.errstate(divide="ignore"):
        scores = np.where(credible, -np.log(ent_norm), -np.log1p(-ent_norm))
    if count is None:
        if n == 1:
            scores = np.ones_like(ent)
    else:
        scores = np.where(valid, np.where((count == 1)[..., None], 1.0, scores), 0.0)
    weights = scores / scores.sum(axis=-1, keepdims=True)
    modified = np.einsum("...n,...nk->...k", weights, x)
    run = modified
    steps, conflicts = [], []
    mod_f = None
    if focal is not None:
        mod_f = {int(a): float(modified[a]) for a in np.flatnonzero(modified)}
        if len(mod_f) ** 2 > Sp.SPARSE_MAX_PAIRS:
            mod_f = None
    run_f = mod_f
    for i in range(n - 1):
        if mod_f is not None:
            run_f, k = Sp.dempster(run_f, mod_f)
            run = np.zeros(frame.n_subsets)
            run[list(run_f)] = list(run_f.values())
        elif count is None:
            run, k = Kn.dempster(run, modified, frame)
        else:
            active = count - 1 > i
            run, k = run.copy(), np.zeros(run.shape[:-1])
            run[active], k[active] = Kn.dempster(run[active], modified[active], frame)
        conflicts.append(k)
        if history:
            steps.append(run)
    out = dict(
        distances=dist,
        d=d,
        d_mean=d_mean,
        entropies=ent,
        entropies_normalized=ent_norm,
        credible=credible,
        scores=scores,
        weights=weights,
        modified=modified,
        conflicts=np.stack(conflicts, axis=-1) if conflicts else np.zeros(x.shape[:-2] + (0,)),
        fused=run,
    )
    if history:
        out["history"] = (
            np.stack(steps, axis=-2) if steps else np.zeros(x.shape[:-2] + (0, frame.n_subsets))
        )
    return out


@dataclass(frozen=True)
class SpaceFusionResult:
    """Every intermediate of the eight-step algorithm (§6.5) for ``n`` bodies of evidence.

    Parameters
    ----------
    frame : Frame
        The common frame.
    inputs : MassBatch
        The ``n`` original mass functions (step 1).
    distances : numpy.ndarray
        ``(n, n)`` Jousselme distances (step 2, eq. 6.13).
    d : numpy.ndarray
        ``(n,)`` distance sums (step 3, eq. 6.14).
    d_mean : float
        Their mean (step 4, eq. 6.15).
    entropies, entropies_normalized : numpy.ndarray
        ``(n,)`` belief entropies (floored at ``eps``) and their shares (step 5).
    credible : numpy.ndarray
        ``(n,)`` bool, ``d_i ≤ d̄`` (step 6, eq. 6.17).
    scores : numpy.ndarray
        ``(n,)`` reward (credible) or penalty (incredible) values (eq. 6.18).
    weights : numpy.ndarray
        ``(n,)`` normalised scores.
    modified : MassFunction
        The weighted-average evidence (step 7, eq. 6.19).
    history : tuple of MassFunction
        The running result after each of the ``n - 1`` Dempster combinations (step 8).
    conflicts : numpy.ndarray
        ``(n - 1,)`` ``K`` of each of those combinations.
    fused : MassFunction
        The final fused mass function (``history[-1]``, or the input when ``n = 1``).
    """

    frame: Frame
    inputs: MassBatch
    distances: np.ndarray
    d: np.ndarray
    d_mean: float
    entropies: np.ndarray
    entropies_normalized: np.ndarray
    credible: np.ndarray
    scores: np.ndarray
    weights: np.ndarray
    modified: MassFunction
    history: tuple[MassFunction, ...]
    conflicts: np.ndarray
    fused: MassFunction

    @property
    def rewards(self) -> dict[int, float]:
        """``{sensor index: reward}`` of the credible bodies of evidence."""
        return {int(i): float(self.scores[i]) for i in np.flatnonzero(self.credible)}

    @property
    def penalties(self) -> dict[int, float]:
        """``{sensor index: penalty}`` of the incredible bodies of evidence."""
        return {int(i): float(self.scores[i]) for i in np.flatnonzero(~self.credible)}

    @property
    def incredible(self) -> np.ndarray:
        """Indices of the incredible bodies of evidence."""
        return np.flatnonzero(~self.credible)

    def summary(self) -> list[dict[str, object]]:
        """One row per body of evidence: d_i, entropy, credibility, score, weight."""
        return [
            dict(
                sensor=i + 1,
                d=float(self.d[i]),
                entropy=float(self.entropies[i]),
                entropy_norm=float(self.entropies_normalized[i]),
                credible=bool(self.credible[i]),
                score=float(self.scores[i]),
                weight=float(self.weights[i]),
            )
            for i in range(len(self.d))
        ]


def _as_batch(masses) -> MassBatch:
    if isinstance(masses, MassBatch):
        return masses
    masses = list(masses)
    if not masses:
        raise EvidenceError("need at least one mass function")
    check_same_frame(*masses)
    return MassBatch.stack(masses)


def space_fusion(
    masses: Sequence[MassFunction] | MassBatch,
    *,
    entropies: Sequence[float] | None = None,
    entropy_kind: str = "proposed",
    eps: float = ENTROPY_FLOOR,
) -> SpaceFusionResult:
    """The eight-step space-domain algorithm (§6.5) on ``n`` bodies of evidence.

    Parameters
    ----------
    masses : sequence of MassFunction or MassBatch
        The sensors' mass functions (same frame, closed world).
    entropies : sequence of float or None, default=None
        ``n`` entropies to use in step 5 instead of computing them, e.g. the values the
        thesis prints for example 6.7 (which differ from eq. 6.11 for sensors 3-5).
    entropy_kind : str, default="proposed"
        Entropy of step 5: ``"proposed"`` (eq. 6.11), ``"deng"`` or ``"shannon"``.
    eps : float, default=ENTROPY_FLOOR
        Floor on the entropies (keeps a certain sensor's weight finite).

    Returns
    -------
    SpaceFusionResult
        Every intermediate and the fused evidence.

    Raises
    ------
    EvidenceError
        No mass function, mass on ∅, or ``entropies`` not numbers of shape ``(n,)``.
    """
    batch = _as_batch(masses)
    Kn.check_distance_frame(batch.frame, "space_fusion (its Jousselme distance, eq. 6.13)")
    if batch.values[:, 0].any():
        raise EvidenceError("space_fusion needs closed-world mass functions (m(∅) = 0)")
    n = len(batch)
    if entropies is not None:
        entropies = _given_entropies(entropies, "space_fusion")
        if entropies.shape != (n,):
            raise EvidenceError(f"need {n} entropies (one per sensor), got shape {entropies.shape}")
    r = eight_step_arrays(
        batch.values, batch.frame, entropies=entropies, entropy_kind=entropy_kind, eps=eps,
        history=True,
    )
    f = batch.frame
    history = tuple(MassFunction._trusted(f, values=h) for h in r["history"])
    return SpaceFusionResult(
        frame=f,
        inputs=batch,
        distances=r["distances"],
        d=r["d"],
        d_mean=float(r["d_mean"]),
        entropies=r["entropies"],
        entropies_normalized=r["entropies_normalized"],
        credible=r["credible"],
        scores=r["scores"],
        weights=r["weights"],
        modified=MassFunction._trusted(f, values=r["modified"]),
        history=history,
        conflicts=r["conflicts"],
        fused=batch[0] if n == 1 else MassFunction._trusted(f, values=r["fused"]),
    )


def _given_entropies(entropies, what: str) -> np.ndarray:
    """Step 5's entropies given by the caller, as float64: numbers only (numeric strings were
    parsed and True/False read as 1 and 0, silently)."""
    arr = np.asarray(entropies)
    if arr.dtype.kind not in "iuf":
        raise EvidenceError(f"{what}: entropies must be numbers, got {entropies!r} "
                            f"(dtype {arr.dtype})")
    return arr.astype(np.float64)


# -- time domain ------------------------------------------------------------------------
def _check_eps(eps: float) -> None:
    """``eps`` (the entropy floor of step 5): a finite number > 0."""
    if not (isinstance(eps, (int, float, np.integer, np.floating))
            and not isinstance(eps, bool) and np.isfinite(eps) and eps > 0):
        # NaN floored every entropy to NaN and surfaced as a "total conflict"; 0 or a
        # negative floor let a certain sensor's weight 1/entropy become infinite
        raise EvidenceError(f"eps (entropy floor) must be a finite number > 0, got {eps!r}")


def _check_time_keywords(kw: dict, what: str, allowed: tuple[str, ...]) -> None:
    """The proposed method's keywords given to ``what``, checked when given: an unknown
    name (ignored by the other methods, or failing only at the first update) raises
    ``TypeError``, a bad ``eps`` or ``entropy_kind`` :class:`EvidenceError`."""
    unknown = sorted(set(kw) - set(allowed))
    if unknown:
        raise TypeError(f"{what} got unexpected keyword argument(s) {unknown}; it accepts "
                        f"{list(allowed)} (for the proposed method)")
    if "eps" in kw:
        _check_eps(kw["eps"])
    if "entropy_kind" in kw and kw["entropy_kind"] not in ENTROPY_KINDS:
        raise EvidenceError(f"unknown entropy kind {kw['entropy_kind']!r}; use one of "
                            f"{list(ENTROPY_KINDS)}")


def _check_ts(ts: int) -> int:
    if isinstance(ts, bool) or not isinstance(ts, (int, np.integer)) or ts < 1:
        raise EvidenceError(
            f"ts (number of time steps in the window) must be an integer >= 1, got {ts!r}"
        )
    return int(ts)


def _check_method(method: str) -> str:
    if method not in METHODS:
        raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
    return method


def sliding_fusion_arrays(
    x: np.ndarray, frame: Frame, ts: int, method: str = "proposed", **kw
) -> np.ndarray:
    """Fuse a sliding window along axis ``-2`` of ``x`` ``(..., T, 2**M)`` → ``(..., T, 2**M)``.

    Output ``t`` fuses frames ``max(0, t - ts + 1) .. t`` (a growing window at the start,
    so output 0 is frame 0 itself).  ``method`` as :func:`~agbot_lite.evidence.fuse`.

    All ``T`` windows go through one batched call: the sequence is padded in front with
    ``ts - 1`` empty rows and every window is a view of length ``ts`` whose first
    ``ts - count`` rows are masked out.  The Jousselme distance between two frames does not
    depend on the window, so it is computed once per pair of frames less than ``ts`` apart
    and each window's distance sums are read from running sums (``O(T ts)``, not
    ``O(T ts²)``), which keeps ``ts`` up to the sequence length cheap.

    Parameters
    ----------
    x : numpy.ndarray
        Mass vectors ``(..., T, 2**M)`` in time order.
    frame : Frame
        Their frame.
    ts : int
        Window length in frames (>= 1; longer than ``T`` means the whole sequence so far).
    method : str, default="proposed"
        ``"proposed"``, ``"dempster"``, ``"murphy"`` or ``"deng"``.
    **kw : dict
        For ``"proposed"`` only: ``entropies`` ``(..., T)``, ``entropy_kind`` and the other
        keywords of :func:`eight_step_arrays` (e.g. ``eps``); ignored by the other methods.

    Returns
    -------
    numpy.ndarray
        ``(..., T, 2**M)`` float64.

    Raises
    ------
    EvidenceError
        Bad ``ts``, ``method`` or shape.
    """
    ts = _check_ts(ts)
    _check_method(method)
    x = np.asarray(x, dtype=np.float64)
    if x.ndim < 2 or x.shape[-1] != frame.n_subsets:
        raise EvidenceError(
            f"evidence array must have shape (..., T, {frame.n_subsets}), got {x.shape}"
        )
    t_len = x.shape[-2]
    if t_len == 0:
        return x.copy()
    ts = min(ts, t_len)  # a window longer than the sequence is the whole sequence so far
    lead = x.shape[:-2]
    pad = np.zeros(lead + (ts - 1, frame.n_subsets))
    windows = np.swapaxes(
        np.lib.stride_tricks.sliding_window_view(np.concatenate([pad, x], axis=-2), ts, axis=-2),
        -1, -2,
    )  # (..., T, ts, K): window t holds frames t - ts + 1 .. t (negative ones are padding)
    t_idx = np.arange(t_len)[:, None]
    k_idx = np.arange(ts)[None, :]
    valid = np.broadcast_to(k_idx >= ts - 1 - t_idx, lead + (t_len, ts))
    d = None
    if method in ("proposed", "deng"):
        Kn.check_distance_frame(frame, f"time fusion by {method!r} (the Jousselme distance)")
        d = _window_distance_sums(x, frame, ts)
    if method == "proposed":
        ent = kw.pop("entropies", None)
        if ent is None:
            ent = Kn.entropy(x, frame, kw.pop("entropy_kind", "proposed"))
        ent = np.concatenate([np.ones(lead + (ts - 1,)), np.broadcast_to(ent, x.shape[:-1])],
                             axis=-1)
        ent = np.lib.stride_tricks.sliding_window_view(ent, ts, axis=-1)
        return eight_step_arrays(
            windows, frame, entropies=ent, valid=valid, distance_sums=d, **kw
        )["fused"]
    return fuse_arrays(windows, frame, method, valid=valid, distance_sums=d)


def _window_distance_sums(x: np.ndarray, frame: Frame, ts: int) -> np.ndarray:
    """``d[..., t, k]``: distance sum of member ``k`` of window ``t`` to the window's members.

    Member ``k`` of window ``t`` is frame ``i = t - ts + 1 + k``; its sum is the distances to
    the later members ``i+1 .. t`` plus those to the earlier ones ``max(0, t-ts+1) .. i-1``,
    both read from running sums that start next to ``i`` (no subtraction, so no cancellation).
    """
    t_len = x.shape[-2]
    y = x @ frame.jaccard_factor
    lead = x.shape[:-2]
    right = np.zeros(lead + (t_len, ts))  # right[i, o] = Σ_{1..o} DM(i, i + o')
    left = np.zeros(lead + (t_len, ts))  # left[i, o] = Σ_{1..o} DM(i, i - o')
    for o in range(1, ts):
        diff = y[..., o:, :] - y[..., :-o, :]
        dm = np.sqrt(np.maximum(0.5 * np.einsum("...k,...k->...", diff, diff), 0.0))
        right[..., :-o, o] = dm
        left[..., o:, o] = dm
    right = np.cumsum(right, axis=-1)
    left = np.cumsum(left, axis=-1)
    t_idx = np.arange(t_len)[:, None]
    k_idx = np.arange(ts)[None, :]
    i = t_idx - ts + 1 + k_idx  # frame index of each member
    ok = i >= 0
    i_safe = np.where(ok, i, 0)
    n_right = ts - 1 - k_idx + 0 * t_idx
    n_left = np.where(ok, i - np.maximum(0, t_idx - ts + 1), 0)
    d = right[..., i_safe, n_right] + left[..., i_safe, n_left]
    return np.where(ok, d, 0.0)


@dataclass(frozen=True)
class TimeFusionResult:
    """Sliding-window time fusion (§6.6) of one sensor's sequence.

    ``per_frame[t]`` fuses the frames ``max(0, t - ts + 1) .. t``; ``fused`` is the window
    ending at the last frame (``per_frame[-1]``) and ``last_window`` its eight-step details.

    Parameters
    ----------
    frame : Frame
        The frame.
    ts : int
        Window length in frames.
    method : str
        The fusion method.
    inputs : MassBatch
        The sequence, ``T`` frames.
    per_frame : MassBatch
        ``T`` fused windows.
    fused : MassFunction
        ``per_frame[-1]``.
    last_window : SpaceFusionResult or None, default=None
        The eight-step details of the last window (method ``"proposed"`` only).
    """

    frame: Frame
    ts: int
    method: str
    inputs: MassBatch
    per_frame: MassBatch
    fused: MassFunction
    last_window: SpaceFusionResult | None = field(default=None)


def time_fusion(
    sequence: Sequence[MassFunction] | MassBatch,
    ts: int,
    *,
    method: str = "proposed",
    **kw,
) -> TimeFusionResult:
    """Time-domain fusion (§6.6) over a sliding window of ``ts`` frames.

    Parameters
    ----------
    sequence : sequence of MassFunction or MassBatch
        One sensor's closed-world mass functions in time order.
    ts : int
        Window length in frames (the thesis's fusion time ``t_s``, >= 1).
    method : str, default="proposed"
        ``"proposed"`` (the eight steps on each window), ``"dempster"``, ``"murphy"`` or
        ``"deng"``.
    **kw : dict
        For the proposed method: ``entropy_kind``, ``eps`` and ``entropies`` (``(T,)``,
        one per frame of the sequence, replacing step 5's computed ones); checked for every
        method (the others ignore them).  Any other name is refused.

    Returns
    -------
    TimeFusionResult
        The fused window ending at every frame.

    Raises
    ------
    EvidenceError
        Empty sequence, bad ``ts``, ``method``, ``eps``, ``entropy_kind`` or
        ``entropies`` (not ``(T,)`` numbers), or mass on ∅.
    TypeError
        A keyword other than those above.
    """
    _check_time_keywords(kw, "time_fusion", ("entropies", "entropy_kind", "eps"))
    batch = _as_batch(sequence)
    ts = _check_ts(ts)
    _check_method(method)
    if batch.values[:, 0].any():
        raise EvidenceError("time_fusion needs closed-world mass functions (m(∅) = 0)")
    entropies = kw.get("entropies")
    if entropies is not None:
        # (T,) was passed whole to the last window's space_fusion: "need 2 entropies"
        entropies = _given_entropies(entropies, "time_fusion")
        if entropies.shape != (len(batch),):
            raise EvidenceError(f"time_fusion: entropies must have shape ({len(batch)},), one "
                                f"per frame of the sequence, got shape {entropies.shape}")
    per = sliding_fusion_arrays(batch.values, batch.frame, ts, method, **kw)
    per_frame = MassBatch._trusted(batch.frame, per)
    last = None
    if method == "proposed":
        start = max(0, len(batch) - ts)
        window = batch.values[start:]
        if entropies is not None:
            kw = {**kw, "entropies": entropies[start:]}
        last = space_fusion(MassBatch._trusted(batch.frame, window), **kw)
    return TimeFusionResult(
        frame=batch.frame, ts=ts, method=method, inputs=batch, per_frame=per_frame,
        fused=per_frame[len(per_frame) - 1], last_window=last,
    )


def _fuse_window(x: np.ndarray, frame: Frame, method: str, kw: dict) -> np.ndarray:
    if method == "proposed":
        return eight_step_arrays(x, frame, **kw)["fused"]
    return fuse_arrays(x, frame, method)


def _check_vectors(values, frame, ndim: int, current: Frame | None, owner: str) -> np.ndarray:
    """``values`` as a new float64 array of ``ndim`` dimensions of closed-world mass vectors
    over ``frame`` (the frame of the window, if it has one); an EvidenceError naming
    ``owner`` otherwise (NaN was fused into an all-zero vector, masses summing to 0.5 or on
    ∅ were fused as they were, strings parsed, silently)."""
    if not isinstance(frame, Frame):
        raise EvidenceError(f"{owner}: frame must be a Frame, got {type(frame).__name__}")
    if current is not None and frame != current:
        raise EvidenceError(f"{owner}: frame changed: the window is over {current!r}, this "
                            f"array is over {frame!r}")
    x = _float_array(values, f"{owner}: masses")
    if x.ndim != ndim or x.shape[-1] != frame.n_subsets:
        shape = "(2**M,)" if ndim == 1 else "(sensors, 2**M)"
        raise EvidenceError(f"{owner}: expected mass vectors of shape {shape} with 2**M = "
                            f"{frame.n_subsets} over {frame!r}, got shape {x.shape}")
    checks = (
        (~np.isfinite(x).all(axis=-1), "masses must be finite"),
        ((x < -1e-12).any(axis=-1), "masses must be non-negative"),
        (np.abs(x.sum(axis=-1) - 1.0) > SUM_TOL, f"masses must sum to 1 (within {SUM_TOL:g})"),
        (x[..., 0] > 0, "masses must be closed-world (m(∅) = 0)"),
    )
    for bad, what in checks:
        if np.any(bad):
            raise EvidenceError(f"{owner}: {what}, got {x if ndim == 1 else x[np.argmax(bad)]}")
    return x


class TimeFusion:
    """Streaming time fusion: feed one mass function per frame with :meth:`update`.

    >>> tf = TimeFusion(ts=3)          # doctest: +SKIP
    >>> fused = tf.update(m_t)         # fused window ending at this frame

    :meth:`update_array` is the same on a bare mass vector ``(2**M,)`` (checked as a
    closed-world mass vector over the window's frame), for pipelines that already hold
    arrays.

    Parameters
    ----------
    ts : int
        Window length in frames (>= 1).
    method : str, default="proposed"
        ``"proposed"``, ``"dempster"``, ``"murphy"`` or ``"deng"``.
    **kw : dict
        For ``"proposed"``: ``eps`` and ``entropy_kind`` of :func:`eight_step_arrays`,
        checked here for every method (the others ignore them); any other name is refused.

    Raises
    ------
    EvidenceError
        Bad ``ts``, ``method``, ``eps`` or ``entropy_kind``.
    TypeError
        A keyword other than ``eps`` and ``entropy_kind`` (it failed only at the first
        update).
    """

    def __init__(self, ts: int, *, method: str = "proposed", **kw):
        _check_time_keywords(kw, "TimeFusion", ("entropy_kind", "eps"))
        self.ts = _check_ts(ts)
        self.method = _check_method(method)
        self.kw = kw
        self.frame: Frame | None = None
        self._window: deque[np.ndarray] = deque(maxlen=self.ts)

    def reset(self) -> None:
        """Forget the window and its frame (the next update may be over another frame)."""
        self._window.clear()
        self.frame = None

    @property
    def window(self) -> tuple[MassFunction, ...]:
        """The frames currently in the window, oldest first."""
        if self.frame is None:
            return ()
        return tuple(MassFunction._trusted(self.frame, values=v.copy()) for v in self._window)

    def update(self, m: MassFunction) -> MassFunction:
        """Add one frame's evidence; return the fused evidence of the current window."""
        if not isinstance(m, MassFunction):
            raise EvidenceError(f"TimeFusion.update needs a MassFunction, got {type(m).__name__}")
        if self.frame is not None and m.frame != self.frame:
            raise EvidenceError(
                f"frame changed: the window is over {self.frame!r}, this mass is over {m.frame!r}"
            )
        if m.conflict:
            raise EvidenceError("TimeFusion needs closed-world mass functions (m(∅) = 0)")
        return MassFunction._trusted(m.frame, values=self._push(m.values.copy(), m.frame))

    def update_array(self, values: np.ndarray, frame: Frame) -> np.ndarray:
        """Array version of :meth:`update`: a mass vector in, the fused vector out."""
        # a new array: a caller refilling one buffer every frame rewrote the window's
        # earlier frames
        return self._push(_check_vectors(values, frame, 1, self.frame,
                                         "TimeFusion.update_array"), frame)

    def _push(self, values: np.ndarray, frame: Frame) -> np.ndarray:
        """Append a checked vector the window owns; the fused vector of the window."""
        self.frame = frame
        self._window.append(values)
        return _fuse_window(np.stack(self._window), frame, self.method, self.kw)


# -- space-time -------------------------------------------------------------------------
def _streams_array(streams) -> tuple[np.ndarray, Frame]:
    if isinstance(streams, tuple) and len(streams) == 2 and isinstance(streams[1], Frame):
        arr, frame = streams
        arr = np.asarray(arr, dtype=np.float64)
        if arr.ndim == 3 and arr.shape[-1] == frame.n_subsets:  # (else space_time_arrays names it)
            _check_stream_array(arr)
        return arr, frame
    streams = list(streams)
    if not streams:
        raise EvidenceError("need at least one sensor stream")
    batches = [_as_batch(s) for s in streams]
    frame = batches[0].frame
    for i, b in enumerate(batches[1:], start=1):
        if b.frame != frame:
            raise EvidenceError(f"sensor #{i} is over {b.frame!r}, sensor #0 over {frame!r}")
    lengths = {len(b) for b in batches}
    if len(lengths) != 1:
        raise EvidenceError(f"sensor streams must have equal lengths, got {sorted(lengths)}")
    return np.stack([b.values for b in batches]), frame


def _check_stream_array(x: np.ndarray) -> None:
    """An ``(S, T, 2**M)`` array of streams holds mass vectors (as a :class:`MassBatch`'s
    rows): NaN surfaced as 'given entropies must be finite', negative masses or masses not
    summing to 1 were fused silently."""
    checks = (
        (~np.isfinite(x).all(axis=-1), "masses must be finite"),
        ((x < -1e-12).any(axis=-1), "masses must be non-negative"),
        (np.abs(x.sum(axis=-1) - 1.0) > SUM_TOL, f"masses must sum to 1 (within {SUM_TOL:g})"),
    )
    for bad, what in checks:
        if bad.any():
            s, t = (int(i) for i in np.argwhere(bad)[0])
            raise EvidenceError(f"space_time_fusion: {what}; the array of streams breaks it at "
                                f"sensor {s}, frame {t}: {x[s, t]}")


@dataclass(frozen=True)
class SpaceTimeResult:
    """Space-time fusion (fig. 6.9): time fusion per sensor, then space fusion per frame.

    ``time_fused`` ``(S, T, 2**M)``, ``per_frame`` ``(T, 2**M)`` as a :class:`MassBatch`,
    ``fused`` the last frame's result.

    Parameters
    ----------
    frame : Frame
        The frame.
    ts : int
        Window length in frames.
    method : str
        The time-fusion method.
    time_fused : numpy.ndarray
        ``(S, T, 2**M)`` each sensor's time-fused evidence.
    per_frame : MassBatch
        ``T`` space-fused frames.
    fused : MassFunction
        ``per_frame[-1]``.
    """

    frame: Frame
    ts: int
    method: str
    time_fused: np.ndarray
    per_frame: MassBatch
    fused: MassFunction

    def decisions(self) -> np.ndarray:
        """Most probable hypothesis (frame index) of every frame, shape ``(T,)``."""
        return self.per_frame.decisions()


def space_time_arrays(
    x: np.ndarray, frame: Frame, ts: int, method: str = "proposed", space_method: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Batched space-time fusion: ``x`` ``(S, T, 2**M)`` → ``(time_fused (S,T,K), fused (T,K))``.

    Time first (per sensor, window ``ts``), then space (the ``S`` time-fused sensors of each
    frame).  ``space_method`` defaults to ``method``.

    Parameters
    ----------
    x : numpy.ndarray
        ``(S, T, 2**M)``: ``S`` sensors, ``T`` frames.
    frame : Frame
        Their frame.
    ts : int
        Time window in frames (>= 1).
    method : str, default="proposed"
        Time-fusion method (as :func:`sliding_fusion_arrays`).
    space_method : str or None, default=None
        Space-fusion method; None means ``method``.

    Returns
    -------
    time_fused : numpy.ndarray
        ``(S, T, 2**M)``.
    fused : numpy.ndarray
        ``(T, 2**M)``.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 3 or x.shape[-1] != frame.n_subsets:
        raise EvidenceError(
            f"streams must have shape (sensors, frames, {frame.n_subsets}), got {x.shape}"
        )
    timed = sliding_fusion_arrays(x, frame, ts, method)
    per_frame = np.swapaxes(timed, 0, 1)  # (T, S, K)
    space_method = space_method or method
    if space_method == "proposed":
        fused = eight_step_arrays(per_frame, frame)["fused"]
    else:
        fused = fuse_arrays(per_frame, frame, space_method)
    return timed, fused


def space_time_fusion(
    streams: Sequence[Sequence[MassFunction] | MassBatch],
    ts: int,
    *,
    method: str = "proposed",
    space_method: str | None = None,
) -> SpaceTimeResult:
    """Fuse several sensors' sequences: time first per sensor, then space (fig. 6.9).

    ``streams[s]`` is sensor ``s``'s sequence (all the same length and frame).

    Parameters
    ----------
    streams : sequence of (sequence of MassFunction or MassBatch) or (numpy.ndarray, Frame)
        One closed-world stream per sensor, or an ``(S, T, 2**M)`` array with its frame.
    ts : int
        Time window in frames (>= 1).
    method : str, default="proposed"
        Time-fusion method: ``"proposed"``, ``"dempster"``, ``"murphy"`` or ``"deng"``.
    space_method : str or None, default=None
        Space-fusion method; None means ``method``.

    Returns
    -------
    SpaceTimeResult
        The time-fused streams and the fused evidence of every frame.

    Raises
    ------
    EvidenceError
        No stream, streams of different frames or lengths, bad ``ts``/``method``, mass on ∅,
        or an array whose rows are not mass vectors (non-finite, negative, not summing to 1).
    """
    ts = _check_ts(ts)
    _check_method(method)
    x, frame = _streams_array(streams)
    if x[..., 0].any():
        raise EvidenceError("space_time_fusion needs closed-world mass functions (m(∅) = 0)")
    timed, fused = space_time_arrays(x, frame, ts, method, space_method)
    per_frame = MassBatch._trusted(frame, fused)
    return SpaceTimeResult(
        frame=frame, ts=ts, method=method, time_fused=timed, per_frame=per_frame,
        fused=per_frame[len(per_frame) - 1],
    )


@dataclass(frozen=True)
class SpaceTimeStep:
    """One frame of :class:`SpaceTimeFusion`: each sensor's time-fused evidence, then space.

    Parameters
    ----------
    time_fused : tuple of MassFunction
        Each sensor's time-fused evidence.
    space : SpaceFusionResult or None
        The space fusion's intermediates (method ``"proposed"`` only).
    fused : MassFunction
        This frame's fused evidence.
    """

    time_fused: tuple[MassFunction, ...]
    space: SpaceFusionResult | None
    fused: MassFunction


class SpaceTimeFusion:
    """Streaming space-time fusion: time fusion per sensor, then space fusion (fig. 6.9).

    ``update([m_sensor0, m_sensor1, ...])`` takes the current frame of every sensor and
    returns a :class:`SpaceTimeStep` with each sensor's time-fused evidence, the space
    fusion's intermediates (for the proposed method) and the fused result.
    :meth:`update_array` does the same on a ``(sensors, 2**M)`` array and returns the fused
    vector only (all sensors' windows are fused in one batched call).

    Parameters
    ----------
    ts : int
        Window length in frames (>= 1).
    method : str, default="proposed"
        Time- and space-fusion method: ``"proposed"``, ``"dempster"``, ``"murphy"`` or
        ``"deng"``.

    Raises
    ------
    EvidenceError
        Bad ``ts`` or ``method``.
    """

    def __init__(self, ts: int, *, method: str = "proposed"):
        self.ts = _check_ts(ts)
        self.method = _check_method(method)
        self._buffer: deque[np.ndarray] = deque(maxlen=self.ts)
        self.frame: Frame | None = None
        self.n_sensors: int | None = None

    def reset(self) -> None:
        """Forget every sensor's window, the number of sensors and the frame."""
        self._buffer.clear()
        self.n_sensors = None
        self.frame = None

    def _time_step(self, x: np.ndarray, frame: Frame) -> np.ndarray:
        if self.n_sensors is None:
            self.n_sensors = x.shape[0]
        if x.shape[0] != self.n_sensors:
            raise EvidenceError(
                f"expected {self.n_sensors} sensors (as in the first frame), got {x.shape[0]}"
            )
        self.frame = frame
        self._buffer.append(x)
        window = np.stack(self._buffer, axis=1)  # (sensors, w, K)
        return _fuse_window(window, frame, self.method, {})

    def update(self, masses: Sequence[MassFunction]) -> SpaceTimeStep:
        """Add one frame from every sensor; return the fused result for this frame."""
        masses = list(masses)
        frame = check_same_frame(*masses)
        if self.frame is not None and frame != self.frame:
            raise EvidenceError(f"frame changed from {self.frame!r} to {frame!r}")
        x = np.stack([m.values for m in masses])
        if x[:, 0].any():
            raise EvidenceError("SpaceTimeFusion needs closed-world mass functions (m(∅) = 0)")
        timed_arr = self._time_step(x, frame)
        timed = tuple(MassFunction._trusted(frame, values=v.copy()) for v in timed_arr)
        if self.method == "proposed":
            space = space_fusion(MassBatch._trusted(frame, timed_arr))
            return SpaceTimeStep(timed, space, space.fused)
        fused = fuse_arrays(timed_arr, frame, self.method)
        return SpaceTimeStep(timed, None, MassFunction._trusted(frame, values=fused))

    def update_array(self, x: np.ndarray, frame: Frame) -> np.ndarray:
        """Array version of :meth:`update`: ``(sensors, 2**M)`` in, fused ``(2**M,)`` out."""
        x = _check_vectors(x, frame, 2, self.frame, "SpaceTimeFusion.update_array")  # a copy
        timed = self._time_step(x, frame)
        return _fuse_window(timed, frame, self.method, {})


def decisions_of(values: np.ndarray, frame: Frame) -> np.ndarray:
    """Decision (argmax of the pignistic probability) of mass vectors ``(..., 2**M)``.

    Parameters
    ----------
    values : numpy.ndarray
        Mass vectors ``(..., 2**M)``.
    frame : Frame
        Their frame.

    Returns
    -------
    numpy.ndarray
        ``(...)`` int, hypothesis index in frame order (first one on ties).
    """
    from agbot_lite.evidence.mass import pignistic_array

    return np.argmax(pignistic_array(values, frame), axis=-1)


__all__ = [
    "SpaceFusionResult",
    "SpaceTimeFusion",
    "SpaceTimeResult",
    "SpaceTimeStep",
    "TimeFusion",
    "TimeFusionResult",
    "decisions_of",
    "eight_step_arrays",
    "sliding_fusion_arrays",
    "space_fusion",
    "space_time_arrays",
    "space_time_fusion",
    "time_fusion",
]


def _check_masses(masses: Iterable[MassFunction], what: str = "fuse") -> tuple[list, Frame]:
    """``masses`` as a list (an iterator is read once) and their common closed-world frame."""
    masses = list(masses)
    if len(masses) == 0:
        raise EvidenceError(f"{what} needs at least one mass function")
    frame = check_same_frame(*masses)
    if any(0 in m._focal() for m in masses):
        raise EvidenceError(f"{what} needs closed-world mass functions (m(∅) = 0)")
    return masses, frame


def self_combine(
    avg: np.ndarray, frame: Frame, n: int, count: np.ndarray | None = None
) -> np.ndarray:
    """``avg ⊕ avg ⊕ ... ⊕ avg`` (``n`` copies) by Dempster's rule, batched ``(..., 2**M)``.

    Always the running result with ``avg``: ``r_1 = avg ⊕ avg``, ``r_k = r_{k-1} ⊕ avg``.
    ``count`` ``(...)`` gives each batch item its own number of copies (at most ``n``; sliding
    windows still filling up).  Self-combination never meets total conflict.

    Parameters
    ----------
    avg : numpy.ndarray
        Mass vectors ``(..., 2**M)``.
    frame : Frame
        Their frame.
    n : int
        Number of copies (``n - 1`` combinations; 1 returns ``avg``).
    count : numpy.ndarray or None, default=None
        ``(...)`` int, each item's own number of copies (<= ``n``).

    Returns
    -------
    numpy.ndarray
        ``(..., 2**M)`` float64.
    """
    run = avg
    for i in range(n - 1):
        if count is None:
            run = Kn.dempster(run, avg, frame)[0]
        else:
            active = count - 1 > i
            run = run.copy()
            run[active] = Kn.dempster(run[active], avg[active], frame)[0]
    return run


def _self_combine_sparse(avg: dict, n: int) -> dict:
    """Sparse twin of :func:`self_combine` (self-combination never meets total conflict)."""
    run = avg
    for _ in range(n - 1):
        run = Sp.dempster(run, avg)[0]
    return run


def fuse(masses: Iterable[MassFunction], method: str = "dempster") -> MassFunction:
    """Fuse ``n`` bodies of evidence by a multi-source method (see the module docstring).

    Parameters
    ----------
    masses : iterable of MassFunction
        Closed-world mass functions over one frame (a list, tuple or iterator; read once).
    method : str, default="dempster"
        ``"dempster"``, ``"murphy"``, ``"deng"`` or ``"proposed"``.  One mass function is
        returned unchanged by every method.

    Returns
    -------
    MassFunction
        The fused evidence, normalised to rounding however many sources are fused.

    Raises
    ------
    EvidenceError
        No mass function, different frames, mass on ∅ or an unknown ``method``.
    TotalConflictError
        ``"dempster"`` meeting total conflict (the message names the source).
    TypeError
        ``masses`` is one :class:`MassFunction`, not a sequence of them.
    """
    if isinstance(masses, MassFunction):
        raise TypeError("fuse needs a sequence of MassFunction (e.g. fuse([m1, m2])), got a "
                        "single MassFunction; fuse([m]) returns it unchanged")
    masses = list(masses)
    if not masses:
        raise EvidenceError("fuse needs at least one mass function")
    if method not in METHODS:
        raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
    # one pass: frame, closed world and size of every source (the checks of _check_masses,
    # whose messages are used when something is wrong)
    first = masses[0]
    frame = first.frame if isinstance(first, MassFunction) else None
    focals, sparse = [], True
    for m in masses:
        if not isinstance(m, MassFunction) or (m.frame is not frame and m.frame != frame):
            masses, frame = _check_masses(masses)
        f = m._f if m._f is not None else m._focal()
        if 0 in f:
            raise EvidenceError("fuse needs closed-world mass functions (m(∅) = 0)")
        sparse = sparse and len(f) <= 16
        focals.append(f)
    n = len(masses)
    if n == 1:
        return first
    if method == "proposed":
        return space_fusion(masses).fused
    if not sparse:
        return MassFunction._trusted(
            frame, values=fuse_arrays(np.stack([m.values for m in masses]), frame, method)
        )
    if method == "dempster":
        run = focals[0]
        dempster = Sp.dempster
        i = 1
        try:
            for i in range(1, n):
                run = dempster(run, focals[i])[0]
        except Kn.TotalConflictError as err:
            raise Kn.TotalConflictError(
                f"while combining source #{i} with sources 0..{i - 1}: {err}"
            ) from None
        return MassFunction._trusted(frame, run)
    if method == "murphy":
        return MassFunction._trusted(frame, _self_combine_sparse(Sp.average(focals), n))
    w = deng_weights(np.stack([m.values for m in masses]), frame)
    return MassFunction._trusted(
        frame, _self_combine_sparse(Sp.average(focals, w.tolist()), n)
    )


def fuse_arrays(
    x: np.ndarray,
    frame: Frame,
    method: str = "dempster",
    *,
    valid: np.ndarray | None = None,
    distance_sums: np.ndarray | None = None,
) -> np.ndarray:
    """Vectorised :func:`fuse` over a batch: ``x`` ``(..., n, 2**M)`` → ``(..., 2**M)``.

    Parameters
    ----------
    x : numpy.ndarray
        Closed-world mass vectors ``(..., n, 2**M)``; the ``n`` sources of each batch item are
        fused.
    frame : Frame
        Their frame.
    method : str, default="dempster"
        As :func:`fuse`.
    valid : numpy.ndarray or None, default=None
        ``(..., n)`` bool.  Windows of different lengths padded to ``n``: ``valid`` is True on
        the members, which must be the last ones of each item (sliding windows still filling
        up); None means every source is a member.
    distance_sums : numpy.ndarray or None, default=None
        ``(..., n)`` ``Σ_j d_J(m_i, m_j)`` over each item's members, if already known
        (``"deng"`` and ``"proposed"``).

    Returns
    -------
    numpy.ndarray
        ``(..., 2**M)`` float64.

    Raises
    ------
    EvidenceError
        Wrong shape or unknown ``method``.
    TotalConflictError
        ``"dempster"`` meeting total conflict.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim < 2 or x.shape[-1] != frame.n_subsets or x.shape[-2] == 0:
        raise EvidenceError(
            f"evidence array must have shape (..., n >= 1, {frame.n_subsets}), got {x.shape}"
        )
    if method not in METHODS:
        raise EvidenceError(f"unknown fusion method {method!r}; choose one of {list(METHODS)}")
    n = x.shape[-2]
    count = None if valid is None else valid.sum(axis=-1)
    if method == "dempster":
        run = x[..., 0, :]
        for i in range(1, n):
            try:
                if count is None:
                    run = Kn.dempster(run, x[..., i, :], frame)[0]
                else:
                    # members are the last `count`: start at the first, combine the rest
                    run = np.where((n - count == i)[..., None], x[..., i, :], run)
                    later = n - count < i
                    run[later] = Kn.dempster(run[later], x[..., i, :][later], frame)[0]
            except Kn.TotalConflictError as err:
                raise Kn.TotalConflictError(
                    f"while combining source #{i} with the sources before it: {err}"
                ) from None
        return run
    if method == "proposed":
        return eight_step_arrays(x, frame, valid=valid, distance_sums=distance_sums)["fused"]
    if method == "murphy":
        avg = x.mean(axis=-2) if count is None else x.sum(axis=-2) / count[..., None]
    else:
        if distance_sums is None:
            distance_sums = Kn.jousselme_pairwise(x, frame).sum(axis=-1)
        w = deng_weights_from_distances(distance_sums, valid)
        avg = np.einsum("...n,...nk->...k", w, x)
    return self_combine(avg, frame, n, count)
