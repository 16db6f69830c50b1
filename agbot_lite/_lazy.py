"""Lazy package attributes (PEP 562), so heavy libraries load only when a name is used."""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(
    package: str, exports: dict[str, str]
) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """Module-level ``__getattr__`` and ``__dir__`` for ``package``.

    ``exports`` maps a public name to the module defining it, either absolute
    (``"agbot_lite.fuzzy.fis"``) or relative to the package (``"models"``).

    Parameters
    ----------
    package : str
        The package's dotted name.
    exports : dict of str to str
        Public name -> defining module.

    Returns
    -------
    getattr : callable
        ``name -> object``, raising ``AttributeError`` for other names.
    dir : callable
        ``() -> list of str``, the exported names sorted.
    """

    def __getattr__(name: str) -> object:
        if name in exports:
            target = exports[name]
            module = importlib.import_module(target if "." in target else f"{package}.{target}")
            return getattr(module, name)
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
