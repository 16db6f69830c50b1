# the suite with HDBSCAN's ties sorted in reverse order (see tests/tie_order/_patch.py)
import importlib.util
import pathlib

_spec = importlib.util.spec_from_file_location(
    "_agbot_tie_order", pathlib.Path(__file__).resolve().parent.parent / "_patch.py")
_module = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_module)
_module.install("reverse")
