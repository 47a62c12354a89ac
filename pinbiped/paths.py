"""Where the shipped biped URDFs are (``urdf/`` in the source tree, packaged as data)."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from .errors import InputError

__all__ = ["SHIPPED_MODELS", "shipped_urdf"]

#: The URDFs shipped with the package (``urdf/``).
SHIPPED_MODELS = ("biped4", "biped4_rod")


def shipped_urdf(name: str = "biped4") -> Path:
    """Path of a shipped model: ``biped4`` (Table 1 verbatim) or ``biped4_rod``.

    Example:
        >>> from pinbiped import shipped_urdf
        >>> shipped_urdf("biped4_rod").name
        'biped4_rod.urdf'
    """
    if name not in SHIPPED_MODELS:
        raise InputError(f"no shipped model {name!r}; choose one of {', '.join(SHIPPED_MODELS)}")
    source_tree = Path(__file__).resolve().parent.parent / "urdf" / f"{name}.urdf"
    if source_tree.is_file():
        return source_tree
    return Path(str(resources.files("pinbiped._urdf").joinpath(f"{name}.urdf")))
