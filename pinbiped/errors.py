"""The package's exceptions: one hierarchy under :class:`PinbipedError`."""

from __future__ import annotations

__all__ = [
    "ExecutorError",
    "InputError",
    "ModelError",
    "OutputError",
    "PinbipedError",
    "SolverError",
]


class PinbipedError(Exception):
    """Base class of every error raised on purpose by pinbiped.

    Its message is one line naming the problem; a command-line tool prints it and
    exits with status 2 (bad input) or 1 (a solve that did not converge).

    Example:
        >>> import pinbiped
        >>> try:
        ...     pinbiped.GaitOptions(lock_knee="left")
        ... except pinbiped.PinbipedError as err:
        ...     print(type(err).__name__)
        InputError
    """


class ModelError(PinbipedError):
    """A URDF or biped model that is not in the paper's model class."""


class InputError(PinbipedError):
    """A problem option, file or argument that is out of range or malformed."""


class SolverError(PinbipedError):
    """A numerical solver (proxsuite, trust-constr) failed where it must not."""


class ExecutorError(PinbipedError):
    """The process pool or Dask scheduler running a sweep's solves went away mid-sweep."""


class OutputError(PinbipedError):
    """An output file that cannot be written (no such folder, no space, not permitted)."""

    def __init__(self, path: object, reason: str) -> None:
        super().__init__(f"cannot write {path}: {reason}")
        self.path, self.reason = path, reason
