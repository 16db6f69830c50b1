"""Mass functions (basic probability assignments, thesis §6.1.2) over a named frame.

>>> from agbot_lite.evidence import MassFunction
>>> m = MassFunction("ABC", {"A": .58, "B": .07, "AC": .35})
>>> round(m.bel("AC"), 2), round(m.pl("A"), 2), m["AC"]
(0.93, 0.93, 0.35)

A :class:`MassFunction` is one body of evidence; a :class:`MassBatch` is a stack of them
over the same frame (one row per camera, per time step or per video frame), stored as one
``(n, 2**M)`` float array so the rules and the fusion algorithm run vectorised.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from agbot_lite.evidence import _kernels as K
from agbot_lite.evidence import _sparse as S
from agbot_lite.evidence.frame import EvidenceError, Frame, FrameMismatchError, as_frame

#: Default tolerance on ``Σ m = 1``.
SUM_TOL = 1e-6


def _is_mass_number(value) -> bool:
    """A real number (int, float, Fraction, Decimal, numpy), not a bool, string or complex."""
    return isinstance(value, numbers.Number) and not isinstance(
        value, (bool, np.bool_, complex, np.complexfloating))


def _float_array(values, what: str) -> np.ndarray:
    """``values`` as a new float64 array; bools, strings and complex numbers are refused
    (numpy read ``True`` as 1, ``"0.5"`` as 0.5 and dropped an imaginary part, silently)."""
    try:
        arr = np.asarray(values)
    except ValueError:  # ragged nesting
        raise EvidenceError(f"{what} must be a rectangular array of numbers") from None
    kind = arr.dtype.kind
    if not isinstance(values, np.ndarray) and kind in "iuf":
        # a list mixing a bool or a number-like object with numbers is upcast by numpy
        # ([0, True, 0, 0] became the float array [0, 1, 0, 0]): look at its items
        arr, kind = np.asarray(values, dtype=object), "O"
    if kind == "O":
        for v in arr.ravel():
            if not _is_mass_number(v):
                raise EvidenceError(f"{what} must be numbers; {v!r} is not a number "
                                    f"({type(v).__name__})")
    elif kind not in "iuf":
        raise EvidenceError(f"{what} must be numbers, got an array of dtype {arr.dtype} "
                            "(bools, strings and complex numbers are not masses)")
    return np.array(arr, dtype=np.float64)


def _vector_from_masses(frame: Frame, masses) -> np.ndarray:
    if isinstance(masses, MassFunction):
        if masses.frame != frame:
            raise FrameMismatchError(f"mass function is over {masses.frame!r}, not {frame!r}")
        return masses.values.copy()  # (read-only: normalize=True writes to the vector)
    if isinstance(masses, Mapping):
        vec = np.zeros(frame.n_subsets)
        seen: dict[int, object] = {}
        for focal, value in masses.items():
            mask = frame.mask(focal)
            if mask in seen:
                raise EvidenceError(
                    f"focal set {focal!r} is given twice (also as {seen[mask]!r})"
                )
            seen[mask] = focal
            try:
                if not _is_mass_number(value):  # True was 1, "0.6" was 0.6, silently
                    raise TypeError
                vec[mask] = float(value)
            except (TypeError, ValueError):
                raise EvidenceError(f"mass of {focal!r} is not a number: {value!r}") from None
        return vec
    arr = _float_array(masses, "MassFunction: masses")
    if arr.shape != (frame.n_subsets,):
        raise EvidenceError(
            f"a mass vector over {frame!r} must have shape ({frame.n_subsets},) indexed by "
            f"bitmask, got shape {arr.shape}; or pass a dict like {{'A': 0.6, 'AB': 0.4}}"
        )
    return arr  # (a new array)


def _check_tol(tol: float, what: str) -> None:
    # a NaN tolerance made the sum test "abs(total - 1) > nan" always False: any masses passed
    if not isinstance(tol, (int, float, np.floating, np.integer)) or isinstance(tol, bool) \
            or not np.isfinite(tol) or tol < 0:  # (True was a tolerance of 1)
        raise EvidenceError(f"{what}: tol must be a finite number >= 0, got {tol!r}")


def _validate(vec: np.ndarray, frame: Frame, allow_empty: bool, tol: float, what: str) -> None:
    _check_tol(tol, what)
    if not np.all(np.isfinite(vec)):
        raise EvidenceError(f"{what}: masses must be finite numbers, got {vec}")
    if np.any(vec < -1e-12):
        bad = [frame.label(int(i)) for i in np.flatnonzero(vec < -1e-12)]
        raise EvidenceError(f"{what}: masses must be non-negative; negative on {bad}")
    total = float(vec.sum())
    if abs(total - 1.0) > tol:
        raise EvidenceError(
            f"{what}: masses must sum to 1 (within {tol:g}), they sum to {total:.6g}; "
            "use MassFunction(..., normalize=True) to rescale"
        )
    if vec[0] > 0 and not allow_empty:
        raise EvidenceError(
            f"{what}: mass {vec[0]:.6g} on the empty set; a closed-world mass function needs "
            "m(∅) = 0 (eq. 6.3). Pass allow_empty=True for an open-world mass function "
            "(as produced by the unnormalised conjunctive rule)"
        )


class MassFunction:
    """A basic probability assignment ``m : 2^Θ → [0, 1]`` (eq. 6.3-6.4).

    Parameters
    ----------
    frame : Frame, sequence of str or str
        The frame of discernment: a :class:`Frame`, a sequence of names, or a string of
        single-letter names (``"ABC"``).
    masses : mapping, numpy.ndarray or MassFunction
        ``{focal set: mass}`` with focal sets written as names, concatenated letters
        (``"AC"``), tuples (``("A", "C")``), ``"Θ"``, or bitmasks; or a dense vector of
        length ``2**M`` indexed by bitmask; or a :class:`MassFunction` over the same frame.
    allow_empty : bool, default=False
        Accept mass on the empty set (open world, Smets).
    normalize : bool, default=False
        Rescale finite non-negative masses to sum to 1 instead of rejecting them (mass on ∅
        is dropped first unless ``allow_empty``); any finite masses work, even ones whose
        sum overflows (near 1e308: they are divided by the largest first).
    tol : float, default=SUM_TOL
        Tolerance on ``Σ m = 1`` (:data:`SUM_TOL` is 1e-6).

    Raises
    ------
    EvidenceError
        Unknown hypotheses, masses that are not numbers (bools, strings), negative masses,
        masses not summing to 1, mass on ∅.
    """

    # One of the two storages may be None until asked for: ``_f`` is the sparse
    # ``{bitmask: mass}`` of the focal sets (the single-mass fast path), ``_m`` the dense
    # read-only vector (the batch kernels).
    __slots__ = ("frame", "_m", "_f")

    def __init__(
        self,
        frame: Frame | Sequence[str] | str,
        masses,
        *,
        allow_empty: bool = False,
        normalize: bool = False,
        tol: float = SUM_TOL,
    ):
        self.frame = as_frame(frame)
        vec = _vector_from_masses(self.frame, masses)
        if normalize:
            if np.any(vec < 0) or not np.all(np.isfinite(vec)):
                raise EvidenceError("normalize=True needs finite non-negative masses")
            with np.errstate(over="ignore"):
                total = vec.sum() if allow_empty else vec[1:].sum()
            if not np.isfinite(total):
                # finite masses whose sum overflows (near 1e308): scale by the largest first
                # (only then, so that every other normalised vector keeps its exact values)
                vec = vec / (vec.max() if allow_empty else vec[1:].max())
                total = vec.sum() if allow_empty else vec[1:].sum()
            if total <= 0:
                raise EvidenceError("cannot normalise: all masses are zero")
            if not allow_empty:
                vec[0] = 0.0
            vec = vec / total
        _validate(vec, self.frame, allow_empty, tol, "MassFunction")
        vec = np.maximum(vec, 0.0)
        vec.setflags(write=False)
        self._m = vec
        self._f = {int(a): float(vec[a]) for a in np.flatnonzero(vec)}

    @classmethod
    def _trusted(
        cls, frame: Frame, focal: dict[int, float] | None = None, values: np.ndarray | None = None
    ) -> MassFunction:
        """A mass function the toolkit itself computed: no parsing, no re-validation."""
        obj = object.__new__(cls)
        obj.frame = frame
        obj._f = focal
        if values is not None:
            values = np.maximum(values, 0.0)
            values.setflags(write=False)
        obj._m = values
        return obj

    def _focal(self) -> dict[int, float]:
        """The sparse ``{bitmask: mass}`` of the focal sets (built once)."""
        if self._f is None:
            m = self._m
            self._f = {int(a): float(m[a]) for a in np.flatnonzero(m)}
        return self._f

    # -- constructors ------------------------------------------------------------------
    @classmethod
    def from_vector(cls, frame: Frame | Sequence[str] | str, vector, **kw) -> MassFunction:
        """From a dense bitmask-indexed vector of length ``2**M``."""
        return cls(frame, _float_array(vector, "MassFunction.from_vector: vector"), **kw)

    @classmethod
    def vacuous(cls, frame: Frame | Sequence[str] | str) -> MassFunction:
        """Total ignorance: ``m(Θ) = 1``."""
        f = as_frame(frame)
        return cls(f, {f.theta: 1.0})

    @classmethod
    def bayesian(cls, frame: Frame | Sequence[str] | str, probabilities) -> MassFunction:
        """Masses on singletons only, from a sequence in frame order or a ``{name: p}`` dict."""
        f = as_frame(frame)
        if isinstance(probabilities, Mapping):
            for focal in probabilities:  # {'AB': 1.0} gave m(Θ) = 1, not a Bayesian mass
                if f.mask(focal).bit_count() != 1:
                    raise EvidenceError(
                        f"MassFunction.bayesian takes one probability per hypothesis; "
                        f"{focal!r} is not a singleton of {list(f.names)} (use MassFunction "
                        "for masses on other focal sets)"
                    )
            return cls(f, dict(probabilities))
        p = _float_array(probabilities, "MassFunction.bayesian: probabilities")
        if p.shape != (f.size,):
            raise EvidenceError(f"need {f.size} probabilities (one per hypothesis), got {p.shape}")
        return cls(f, {1 << i: float(v) for i, v in enumerate(p)})

    # -- data --------------------------------------------------------------------------
    @property
    def values(self) -> np.ndarray:
        """Dense read-only mass vector, shape ``(2**M,)``, indexed by bitmask."""
        if self._m is None:
            vec = np.zeros(self.frame.n_subsets)
            for a, x in self._f.items():
                vec[a] = x
            vec.setflags(write=False)
            self._m = vec
        return self._m

    def __getitem__(self, focal) -> float:
        """``m(A)`` for a focal set written in any accepted form."""
        return float(self._focal().get(self.frame.mask(focal), 0.0))

    def focal_elements(self) -> list[tuple[frozenset[str], float]]:
        """``[(set of names, mass), ...]`` for every ``A`` with ``m(A) > 0``, by bitmask."""
        return [(self.frame.subset(a), x) for a, x in sorted(self._focal().items())]

    def to_dict(self) -> dict[str, float]:
        """``{label: mass}`` of the focal elements (labels as :meth:`Frame.label`)."""
        return {self.frame.label(a): x for a, x in sorted(self._focal().items())}

    @property
    def conflict(self) -> float:
        """``m(∅)``: the conflict kept by the unnormalised conjunctive rule (0 if closed)."""
        return float(self._focal().get(0, 0.0))

    @property
    def is_bayesian(self) -> bool:
        """True when every focal element is a singleton."""
        return all(a.bit_count() == 1 for a in self._focal())

    # -- belief functions --------------------------------------------------------------
    def bel(self, focal) -> float:
        """Belief ``Bel(A) = Σ_{∅≠B⊆A} m(B)`` (eq. 6.7)."""
        return S.bel(self._focal(), self.frame.mask(focal))

    def pl(self, focal) -> float:
        """Plausibility ``Pl(A) = Σ_{B∩A≠∅} m(B)`` (= ``1 - Bel(Ā)``, eq. 6.8)."""
        return S.pl(self._focal(), self.frame.mask(focal))

    def commonality(self, focal) -> float:
        """Commonality ``q(A) = Σ_{B⊇A} m(B)``."""
        return S.commonality(self._focal(), self.frame.mask(focal))

    def bel_all(self) -> np.ndarray:
        """``Bel`` of every subset, shape ``(2**M,)`` by bitmask."""
        return K.bel(self.values, self.frame.size)

    def pl_all(self) -> np.ndarray:
        """``Pl`` of every subset, shape ``(2**M,)`` by bitmask."""
        return K.pl(self.values, self.frame.size)

    def commonality_all(self) -> np.ndarray:
        """``q`` of every subset, shape ``(2**M,)`` by bitmask."""
        return K.superset_sum(self.values, self.frame.size)

    def _closed_pignistic(self, what: str) -> list[float]:
        """:func:`_sparse.pignistic`, refusing a mass function with all its mass on ∅."""
        f = self._focal()
        if sum(x for a, x in f.items() if a) <= K.TOTAL_CONFLICT_TOL:
            raise K.TotalConflictError(
                f"{what}: total conflict, all the mass is on ∅ (m(∅) = {self.conflict:.6g}, "
                "e.g. the conjunctive rule on sources that share no hypothesis), so there "
                "is no pignistic probability and no decision; combine with a rule that "
                "reassigns the conflict ('yager', 'dubois_prade') or check the sources"
            )
        return S.pignistic(f, self.frame.size)

    def pignistic(self) -> dict[str, float]:
        """Smets' pignistic probability ``BetP(θ) = Σ_{A∋θ} m(A) / (|A| (1 - m(∅)))``.

        Returns
        -------
        dict of str to float
            ``{hypothesis: probability}`` in frame order, summing to 1.

        Raises
        ------
        TotalConflictError
            All the mass is on ∅ (total conflict, ``1 - m(∅) = 0``): the probabilities
            were all 0.
        """
        probs = self._closed_pignistic("pignistic")
        return dict(zip(self.frame.names, probs, strict=True))

    def decision(self) -> str:
        """The hypothesis with the largest pignistic probability (first one on ties).

        Returns
        -------
        str
            The hypothesis' name.

        Raises
        ------
        TotalConflictError
            All the mass is on ∅ (total conflict): no hypothesis is supported, and the
            first one was returned.
        """
        probs = self._closed_pignistic("decision")
        return self.frame.names[probs.index(max(probs))]

    def __iter__(self):
        """Refused: a mass function is one body of evidence, not a sequence.

        ``m[focal]`` reads a mass, so without this Python would iterate over ``m[0]``,
        ``m[1]``, ... and fail with a bitmask error far from the mistake.

        Raises
        ------
        TypeError
            Always.
        """
        raise TypeError(
            "a MassFunction is not iterable (it is one body of evidence): use "
            ".focal_elements() or .to_dict() for its focal sets, and pass a list [m] "
            "where a sequence of mass functions is expected"
        )

    # -- comparison and display --------------------------------------------------------
    def allclose(self, other: MassFunction | Mapping, atol: float = 1e-9) -> bool:
        """True when both assign the same masses within ``atol``."""
        if not isinstance(other, MassFunction):
            other = MassFunction(self.frame, other, allow_empty=True, tol=1.0)
        check_same_frame(self, other)
        return bool(np.allclose(self.values, other.values, atol=atol, rtol=0))

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, MassFunction)
            and other.frame == self.frame
            and np.array_equal(other.values, self.values)
        )

    def __hash__(self) -> int:
        return hash((self.frame, self.values.tobytes()))

    def __repr__(self) -> str:
        items = ", ".join(f"{k!r}: {v:.4g}" for k, v in self.to_dict().items())
        return f"MassFunction({list(self.frame.names)!r}, {{{items}}})"

    def table(self) -> list[tuple[str, float, float, float]]:
        """Rows ``(label, m, Bel, Pl)`` for every non-empty subset, by size then bitmask."""
        b, p = self.bel_all(), self.pl_all()
        card = self.frame.cardinality
        order = sorted(range(1, self.frame.n_subsets), key=lambda a: (card[a], a))
        m = self.values
        return [(self.frame.label(a), float(m[a]), float(b[a]), float(p[a])) for a in order]

    def _repr_html_(self) -> str:
        rows = [r for r in self.table() if r[1] > 0 or self.frame.size <= 3]
        head = "<tr><th>A</th><th>m(A)</th><th>Bel(A)</th><th>Pl(A)</th></tr>"
        body = "".join(
            f"<tr><td>{label}</td><td>{m:.4f}</td><td>{b:.4f}</td><td>{p:.4f}</td></tr>"
            for label, m, b, p in rows
        )
        extra = f"<caption>m(∅) = {self.conflict:.4f}</caption>" if self.conflict else ""
        return f"<table>{extra}{head}{body}</table>"


def check_same_frame(*masses: MassFunction) -> Frame:
    """The common frame of ``masses``; :class:`FrameMismatchError` if they differ.

    Parameters
    ----------
    *masses : MassFunction
        At least one mass function.

    Returns
    -------
    Frame
        The frame of the first one.

    Raises
    ------
    EvidenceError
        No mass function, or an argument that is not a :class:`MassFunction`.
    FrameMismatchError
        The frames differ.
    """
    if not masses:
        raise EvidenceError("need at least one mass function")
    for m in masses:
        if not isinstance(m, MassFunction):
            raise EvidenceError(f"expected a MassFunction, got {type(m).__name__}")
    frame = masses[0].frame
    for i, m in enumerate(masses[1:], start=1):
        if m.frame is not frame and m.frame != frame:
            raise FrameMismatchError(
                f"mass functions are over different frames: #0 over {list(frame.names)}, "
                f"#{i} over {list(m.frame.names)}"
            )
    return frame


def pignistic_array(m: np.ndarray, frame: Frame) -> np.ndarray:
    """Pignistic probabilities of a batch ``(..., 2**M)`` → ``(..., M)``.

    Parameters
    ----------
    m : numpy.ndarray
        Mass vectors ``(..., 2**M)`` indexed by bitmask.
    frame : Frame
        Their frame.

    Returns
    -------
    numpy.ndarray
        ``(..., M)`` float64 in frame order (divided by ``1 - m(∅)`` where that is positive).
    """
    card = frame.cardinality.astype(np.float64)
    card[0] = 1.0
    share = m / card
    share[..., 0] = 0.0
    members = (np.arange(frame.n_subsets)[:, None] >> np.arange(frame.size)[None, :]) & 1
    out = share @ members.astype(np.float64)
    closed = 1.0 - m[..., :1]
    return out / np.where(closed > 0, closed, 1.0)


class MassBatch:
    """A stack of mass functions over one frame: ``values`` of shape ``(n, 2**M)``.

    Rows are validated like :class:`MassFunction` (non-negative, sum to 1, closed world
    unless ``allow_empty``).  Index it to get a row as a :class:`MassFunction`.

    Parameters
    ----------
    frame : Frame, sequence of str or str
        The common frame of ``M`` hypotheses.
    values : array-like
        ``(n, 2**M)`` masses indexed by bitmask (copied).
    allow_empty : bool, default=False
        Accept mass on the empty set (open world).
    tol : float, default=SUM_TOL
        Tolerance on every row's ``Σ m = 1``.

    Raises
    ------
    EvidenceError
        Wrong shape, masses that are not numbers (bools, strings), non-finite or negative
        masses, rows not summing to 1, mass on ∅.
    """

    __slots__ = ("frame", "values")

    def __init__(
        self,
        frame: Frame | Sequence[str] | str,
        values,
        *,
        allow_empty: bool = False,
        tol: float = SUM_TOL,
    ):
        self.frame = as_frame(frame)
        _check_tol(tol, "MassBatch")
        arr = _float_array(values, "MassBatch: values")
        if arr.ndim != 2 or arr.shape[1] != self.frame.n_subsets:
            raise EvidenceError(
                f"MassBatch values must have shape (n, {self.frame.n_subsets}), got {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise EvidenceError("MassBatch: masses must be finite")
        if np.any(arr < -1e-12):
            rows = np.unique(np.argwhere(arr < -1e-12)[:, 0])[:5].tolist()
            raise EvidenceError(f"MassBatch: negative masses in rows {rows}")
        bad = np.flatnonzero(np.abs(arr.sum(axis=1) - 1.0) > tol)
        if bad.size:
            raise EvidenceError(
                f"MassBatch: rows {bad[:5].tolist()} do not sum to 1 (within {tol:g}); "
                f"e.g. row {bad[0]} sums to {arr[bad[0]].sum():.6g}"
            )
        if not allow_empty and np.any(arr[:, 0] > 0):
            rows = np.flatnonzero(arr[:, 0] > 0)[:5].tolist()
            raise EvidenceError(
                f"MassBatch: mass on the empty set in rows {rows} (closed world needs m(∅) = 0)"
            )
        arr = np.maximum(arr, 0.0)
        arr.setflags(write=False)
        self.values = arr

    @classmethod
    def _trusted(cls, frame: Frame, values: np.ndarray) -> MassBatch:
        """A batch of mass vectors the toolkit itself computed (no re-validation)."""
        obj = object.__new__(cls)
        obj.frame = frame
        values = np.maximum(values, 0.0)
        values.setflags(write=False)
        obj.values = values
        return obj

    @classmethod
    def stack(cls, masses: Iterable[MassFunction]) -> MassBatch:
        """Stack mass functions (same frame) into a batch."""
        masses = list(masses)
        frame = check_same_frame(*masses)
        return cls._trusted(frame, np.stack([m.values for m in masses]))

    @classmethod
    def from_columns(
        cls, frame: Frame | Sequence[str] | str, columns: Mapping[object, Sequence[float]]
    ) -> MassBatch:
        """From ``{focal set: sequence of masses}`` (one entry per row)."""
        f = as_frame(frame)
        lengths = {len(v) for v in columns.values()}
        if len(lengths) != 1:
            raise EvidenceError(f"columns must have equal lengths, got {sorted(lengths)}")
        n = lengths.pop()
        arr = np.zeros((n, f.n_subsets))
        seen: dict[int, object] = {}
        for focal, col in columns.items():
            mask = f.mask(focal)
            if mask in seen:  # ('AC' and 'CA' were summed silently)
                raise EvidenceError(
                    f"focal set {focal!r} is given twice (also as {seen[mask]!r})"
                )
            seen[mask] = focal
            arr[:, mask] = _float_array(col, f"MassBatch.from_columns: column {focal!r}")
        return cls(f, arr)

    def __len__(self) -> int:
        return self.values.shape[0]

    def __getitem__(self, i: int) -> MassFunction:
        row = self.values[i]
        if row.ndim != 1:
            raise EvidenceError(f"index a MassBatch with one integer, got {i!r}")
        return MassFunction._trusted(self.frame, values=row.copy())

    def __iter__(self):
        for i in range(len(self)):
            yield self[i]

    def column(self, focal) -> np.ndarray:
        """``m(A)`` of every row, shape ``(n,)``."""
        return self.values[:, self.frame.mask(focal)].copy()

    def pignistic(self) -> np.ndarray:
        """Pignistic probabilities of every row, shape ``(n, M)`` in frame order.

        Returns
        -------
        numpy.ndarray
            ``(n, M)`` float64, every row summing to 1.

        Raises
        ------
        TotalConflictError
            A row has all its mass on ∅ (total conflict): it has no pignistic
            probability (its row was all 0).
        """
        lost = np.flatnonzero(self.values[:, 1:].sum(axis=1) <= K.TOTAL_CONFLICT_TOL)
        if lost.size:
            raise K.TotalConflictError(
                f"MassBatch: total conflict in rows {lost[:5].tolist()}, all their mass is on "
                "∅, so they have no pignistic probability and no decision"
            )
        return pignistic_array(self.values, self.frame)

    def decisions(self) -> np.ndarray:
        """Index (in frame order) of the most probable hypothesis of every row, ``(n,)``.

        Returns
        -------
        numpy.ndarray
            ``(n,)`` int (first hypothesis on ties).

        Raises
        ------
        TotalConflictError
            As :meth:`pignistic` (a row with all its mass on ∅ decided the first
            hypothesis).
        """
        return np.argmax(self.pignistic(), axis=1)

    def __repr__(self) -> str:
        return f"MassBatch({list(self.frame.names)!r}, n={len(self)})"
