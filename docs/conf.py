"""Sphinx configuration of pinbiped's documentation.

Build: ``python -m pip install ".[docs]"`` then
``python -m sphinx -W --keep-going -b html docs build/docs``.

The pages are the README, the benchmark contract, docs/*.md, the tutorial notebook
(rendered from its stored outputs, not executed here) and the API reference from the
docstrings (autodoc with napoleon for their Google style). With ``-W`` a broken
cross-reference (``nitpicky``) or a public function, class, method or property without a
docstring (:func:`_require_docstring`) fails the build.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.util import logging

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

project = "pinbiped"
author = "the pinbiped developers"
copyright = "2026, the pinbiped developers"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "myst_nb",
]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["data", "build", "Thumbs.db", ".DS_Store"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
nb_execution_mode = "off"  # the notebook's stored outputs: CI executes it in tests/
html_theme = "furo"
html_title = "pinbiped"

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": True, "show-inheritance": True}
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented"
autodoc_typehints_format = "short"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = True  # dataclass fields as :ivar: fields, not a second description

# Every cross-reference to pinbiped must resolve. The libraries' own inventories
# (intersphinx) would need the network at build time, so their names are not linked.
nitpicky = True
_EXTERNAL = (
    r"(np|numpy|npt|NDArray|scipy|sp|pin|pinocchio|proxsuite|meshcat|yourdfpy|matplotlib"
    r"|plt|Figure|Axes|dask|distributed|concurrent|argparse|pathlib|collections|typing"
    r"|types|subprocess|multiprocessing|io|os|threading|signal|dataclasses|abc|enum)"
)
nitpick_ignore_regex = [
    (r"py:.*", _EXTERNAL + r"(\..*)?"),
    (r"py:.*", r"(Path|Callable|Iterable|Iterator|Sequence|Mapping|Any|Literal|TextIO)"),
    (r"py:.*", r"(ArrayLike|Array|Vector|Matrix|FloatArray)"),
]


def _copy_tutorial() -> None:
    """The notebook lives in examples/; Sphinx reads only docs/ (the README links here)."""
    target = HERE / "examples" / "tutorial.ipynb"
    target.parent.mkdir(exist_ok=True)
    shutil.copyfile(ROOT / "examples" / "tutorial.ipynb", target)


_copy_tutorial()

_log = logging.getLogger("pinbiped.docs")
# Module data without a ``#:`` comment is left out by autodoc, unseen here:
# tests/test_docstrings.py checks those comments.
_DOCUMENTED = ("module", "class", "exception", "function", "method", "property")


def _require_docstring(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    """A warning (an error under -W) for a public name autodoc finds without a docstring.

    The docstrings are written for ``help()``: a bar is a literal bar (``|p|``, an absolute
    value), not reStructuredText's substitution, so it is escaped here.
    """
    if what in _DOCUMENTED and not any(line.strip() for line in lines):
        _log.warning("%s %s has no docstring", what, name, type="pinbiped", subtype="docstring")
    lines[:] = [_bars_escaped(line) for line in lines]


def _bars_escaped(line: str) -> str:
    """``|`` as a literal bar outside the line's ````literal```` spans (inside, it is one)."""
    parts = line.split("``")
    return "``".join(p if k % 2 else p.replace("|", "\\|") for k, p in enumerate(parts))


def setup(app: Sphinx) -> dict[str, bool]:
    """Sphinx's extension hook: the docstring check."""
    app.connect("autodoc-process-docstring", _require_docstring)
    return {"parallel_read_safe": True}
