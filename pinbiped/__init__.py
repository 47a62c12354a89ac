"""pinbiped: minimum-input walking gaits of a planar 4-link biped (Peng & Ono).

URDF -> :class:`Biped` (Pinocchio models) -> :class:`GaitProblem` ->
:func:`solve` -> :class:`Gait` (``gait.json``).
"""

from ._startup import guard_startup, pinned_blas, pinned_proxsuite

guard_startup()  # before the heavy imports below: see pinbiped._startup
pinned_blas()
pinned_proxsuite()

from .errors import InputError, ModelError, PinbipedError, SolverError
from .gait import Gait
from .model import Biped
from .paths import shipped_urdf
from .problem import GaitOptions, GaitProblem
from .urdf import LegTable, Segment, biped_urdf

__all__ = [
    "Biped",
    "Gait",
    "GaitOptions",
    "GaitProblem",
    "InputError",
    "LegTable",
    "ModelError",
    "PinbipedError",
    "Segment",
    "Solution",
    "SolverError",
    "biped_urdf",
    "shipped_urdf",
    "solve",
    "solve_problem",
]

_LAZY = {"Solution", "solve", "solve_problem"}


def __getattr__(name: str) -> object:
    # Imported on first use so that ``python -m pinbiped.optimize`` finds the
    # module unimported (runpy warns otherwise).
    if name in _LAZY:
        from . import solver

        return getattr(solver, name)
    raise AttributeError(f"module 'pinbiped' has no attribute {name!r}")
