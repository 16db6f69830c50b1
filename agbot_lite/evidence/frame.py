"""The frame of discernment and the bitmask layout of its power set (thesis eq. 6.1-6.2).

A frame ``Θ = {θ_1, ..., θ_M}`` has ``2**M`` subsets.  Subset ``A`` is stored as the
integer whose bit ``i`` is set when ``θ_i ∈ A`` (the *bitmask*), so a mass function is a
plain float vector of length ``2**M`` indexed by bitmask: index 0 is the empty set, index
``2**M - 1`` is Θ itself.  Set operations become integer operations (``A ∩ B`` is
``a & b``, ``A ∪ B`` is ``a | b``, ``A ⊆ B`` is ``a & b == a``), which is what lets the
combination rules and the eight-step algorithm run on whole batches of frames at once.

The tables every kernel needs (cardinalities, the Jaccard matrix ``D`` of eq. 6.13, the
intersection and union tables) are computed once per frame and cached.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from functools import cached_property

import numpy as np


class EvidenceError(ValueError):
    """Bad input to the evidence toolkit (the message names the problem)."""


class FrameMismatchError(EvidenceError):
    """Two mass functions (or a mass function and a frame) are over different frames."""


#: The largest frame the dense power-set representation accepts (2**16 subsets).
MAX_HYPOTHESES = 16

#: Names that mean "the whole frame Θ" when they are not hypothesis names themselves.
THETA_ALIASES = ("Θ", "Theta", "theta", "THETA", "Ω", "*")
#: Names that mean "the empty set" when they are not hypothesis names themselves.
EMPTY_ALIASES = ("∅", "{}", "empty")


class Frame:
    """An ordered frame of discernment ``Θ`` with named hypotheses.

    Focal sets can then be written as a single name (``"pigweed"``), the concatenation of
    single-letter names (``"AC"``), a tuple/set of names (``("A", "C")``), an integer
    bitmask, or ``"Θ"`` / ``"theta"`` for the whole frame.

    Parameters
    ----------
    names : iterable of str, str or Frame
        Distinct, non-empty hypothesis names, e.g. ``("A", "B", "C")`` or
        ``("ragweed", "pigweed", "cocklebur")``.  A plain string of single letters
        (``"ABC"``) is read as one hypothesis per letter; a :class:`Frame` is copied.

    Raises
    ------
    EvidenceError
        No names, empty or repeated names, or more than :data:`MAX_HYPOTHESES`.
    """

    def __init__(self, names: Iterable[str] | str):
        if isinstance(names, Frame):
            names = names.names
        if isinstance(names, str):
            names = tuple(names)
        try:
            names = tuple(names)
        except TypeError:  # Frame(5): "'int' object is not iterable" named nothing
            raise EvidenceError(
                f"a frame needs hypothesis names (e.g. 'ABC' or ('crop', 'weed')), got "
                f"{names!r}"
            ) from None
        if not names:
            raise EvidenceError("a frame of discernment needs at least one hypothesis")
        for name in names:
            if not isinstance(name, str) or not name:
                raise EvidenceError(f"hypothesis names must be non-empty strings, got {name!r}")
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise EvidenceError(f"hypothesis names must be distinct; repeated: {dup}")
        if len(names) > MAX_HYPOTHESES:
            raise EvidenceError(
                f"frame has {len(names)} hypotheses; the dense power-set storage supports "
                f"at most {MAX_HYPOTHESES} (2**{MAX_HYPOTHESES} subsets)"
            )
        self.names: tuple[str, ...] = names
        self._index = {name: i for i, name in enumerate(names)}

    # -- basic facts -----------------------------------------------------------------
    @property
    def size(self) -> int:
        """Number of hypotheses ``M = |Θ|``."""
        return len(self.names)

    @property
    def n_subsets(self) -> int:
        """Size of the power set, ``2**M`` (including the empty set)."""
        return 1 << self.size

    @property
    def theta(self) -> int:
        """Bitmask of the whole frame Θ."""
        return self.n_subsets - 1

    def __len__(self) -> int:
        return self.size

    def __iter__(self):
        return iter(self.names)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Frame) and other.names == self.names

    def __hash__(self) -> int:
        return hash(self.names)

    def __repr__(self) -> str:
        return f"Frame({list(self.names)!r})"

    # -- parsing focal sets ----------------------------------------------------------
    def mask(self, focal) -> int:
        """Bitmask of a focal set written in any accepted form (see the class docstring)."""
        if isinstance(focal, (bool, np.bool_)):
            raise EvidenceError(f"{focal!r} is not a focal set")
        if isinstance(focal, (int, np.integer)):
            value = int(focal)
            if not 0 <= value < self.n_subsets:
                raise EvidenceError(
                    f"bitmask {value} is outside the power set of {self!r} (0..{self.theta})"
                )
            return value
        if isinstance(focal, str):
            if focal in self._index:
                return 1 << self._index[focal]
            if focal in THETA_ALIASES:
                return self.theta
            if focal in EMPTY_ALIASES or focal == "":
                return 0
            if all(ch in self._index for ch in focal):
                out = 0
                for ch in focal:
                    out |= 1 << self._index[ch]
                return out
            unknown = [ch for ch in focal if ch not in self._index]
            hint = (
                f" (letters {unknown} are not hypotheses)"
                if all(len(n) == 1 for n in self.names)
                else ""
            )
            raise EvidenceError(
                f"unknown hypothesis or focal set {focal!r} for frame {list(self.names)}{hint}"
            )
        if isinstance(focal, (tuple, list, set, frozenset)):
            out = 0
            for name in focal:
                if not isinstance(name, str) or name not in self._index:
                    raise EvidenceError(
                        f"unknown hypothesis {name!r} in focal set {tuple(focal)!r}; "
                        f"frame is {list(self.names)}"
                    )
                out |= 1 << self._index[name]
            return out
        raise EvidenceError(
            f"cannot read {focal!r} as a focal set: use a name, a concatenation of single-letter "
            "names, a tuple of names, or an integer bitmask"
        )

    def subset(self, mask: int) -> frozenset[str]:
        """The set of names of a bitmask."""
        return frozenset(self.names[i] for i in range(self.size) if mask >> i & 1)

    def label(self, mask: int) -> str:
        """Short text label: ``"∅"``, ``"Θ"``, ``"AC"`` (single letters) or ``"{a,c}"``."""
        if mask == 0:
            return "∅"
        if mask == self.theta and self.size > 1:
            return "Θ"
        members = [self.names[i] for i in range(self.size) if mask >> i & 1]
        if len(members) == 1:
            return members[0]
        if all(len(n) == 1 for n in self.names):
            return "".join(members)
        return "{" + ",".join(members) + "}"

    def singletons(self) -> list[int]:
        """Bitmasks of the singletons ``{θ_i}`` in frame order."""
        return [1 << i for i in range(self.size)]

    # -- cached tables ---------------------------------------------------------------
    @cached_property
    def cardinality(self) -> np.ndarray:
        """``|A|`` for every bitmask, shape ``(2**M,)`` int."""
        masks = np.arange(self.n_subsets)
        return np.array([bin(int(a)).count("1") for a in masks], dtype=np.int64)

    @cached_property
    def jaccard(self) -> np.ndarray:
        """The matrix ``D(A, B) = |A ∩ B| / |A ∪ B|`` of eq. 6.13, shape ``(2**M, 2**M)``.

        ``D(∅, ∅)`` is set to 1 (a convention; closed-world masses never use it).
        """
        m = np.arange(self.n_subsets)
        inter = self.cardinality[m[:, None] & m[None, :]]
        union = self.cardinality[m[:, None] | m[None, :]]
        out = np.where(union > 0, inter / np.maximum(union, 1), 1.0)
        return out.astype(np.float64)

    @cached_property
    def jaccard_factor(self) -> np.ndarray:
        """Lower-triangular ``L`` with ``L @ L.T == jaccard`` (Cholesky; ``D`` is pos. definite)."""
        return np.linalg.cholesky(self.jaccard)

    def _pair_table(self, op: str) -> np.ndarray:
        m = np.arange(self.n_subsets)
        pair = (m[:, None] & m[None, :]) if op == "and" else (m[:, None] | m[None, :])
        table = np.zeros((self.n_subsets * self.n_subsets, self.n_subsets))
        table[np.arange(table.shape[0]), pair.ravel()] = 1.0
        return table

    @cached_property
    def and_table(self) -> np.ndarray:
        """``T[a * 2**M + b, a & b] = 1``: maps the outer product of two masses to ``A ∩ B``."""
        return self._pair_table("and")

    @cached_property
    def or_table(self) -> np.ndarray:
        """``T[a * 2**M + b, a | b] = 1``: maps the outer product of two masses to ``A ∪ B``."""
        return self._pair_table("or")

    @cached_property
    def conflict_or_table(self) -> np.ndarray:
        """Dubois-Prade table: ``A ∩ B`` when non-empty, else ``A ∪ B``."""
        m = np.arange(self.n_subsets)
        inter = m[:, None] & m[None, :]
        pair = np.where(inter != 0, inter, m[:, None] | m[None, :])
        table = np.zeros((self.n_subsets * self.n_subsets, self.n_subsets))
        table[np.arange(table.shape[0]), pair.ravel()] = 1.0
        return table


def as_frame(frame: Frame | Sequence[str] | str) -> Frame:
    """Return ``frame`` as a :class:`Frame` (accepts a Frame, a sequence of names, or "ABC").

    Parameters
    ----------
    frame : Frame, sequence of str or str
        A frame, hypothesis names, or a string of single-letter names.

    Returns
    -------
    Frame
        ``frame`` itself when it already is one.
    """
    return frame if isinstance(frame, Frame) else Frame(frame)
