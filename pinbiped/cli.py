"""Shared command-line pieces: one-line argument errors, output folders checked up front."""

from __future__ import annotations

import argparse
import functools
import os
import signal
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import Any

from ._startup import module_run
from .adjustments import AXIS_TOLERANCE, MIRROR_TOLERANCE, Tolerances
from .errors import InputError

__all__ = [
    "Parser",
    "check_output_dir",
    "check_output_file",
    "command",
    "html_path",
    "interruptible",
    "report",
    "take_signals",
    "tolerances",
]


class Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (exit status 2, no usage block), and the
    command's exit statuses as the help's epilog.

    ``done`` and ``failed`` say what exit statuses 0 and 1 mean for the command
    (``failed`` None: the command has no status 1).
    """

    def __init__(self, prog: str, description: str, done: str, failed: str | None) -> None:
        codes = [f"0 {done}", *([f"1 {failed}"] if failed else [])]
        codes += ["2 bad input (one line on stderr, nothing written)", "130 interrupted"]
        super().__init__(
            prog=prog, description=description, epilog="exit status: " + "; ".join(codes)
        )

    def error(self, message: str) -> None:  # type: ignore[override]
        """A bad argument: one line and exit status 2 (no usage block)."""
        self.exit(2, f"{self.prog}: error: {message}\n")

    def add_gait(self) -> None:
        """The positional ``GAIT_JSON`` of simulate and view."""
        self.add_argument(
            "gait", metavar="GAIT_JSON", help="a gait.json written by python -m pinbiped.optimize"
        )

    def add_tolerances(self) -> None:
        """``--axis-tolerance`` and ``--mirror-tolerance``: how far a --urdf may be from the
        model class and still be made exact (:class:`~pinbiped.adjustments.Tolerances`)."""
        self.add_argument(
            "--axis-tolerance",
            type=float,
            default=AXIS_TOLERANCE,
            metavar="RAD",
            help="largest angle between a joint axis and the common one, and of the common "
            f"one from horizontal, that the URDF's axes are turned by [rad] ({AXIS_TOLERANCE:g})",
        )
        self.add_argument(
            "--mirror-tolerance",
            type=float,
            default=MIRROR_TOLERANCE,
            metavar="REL",
            help="largest relative difference between the legs that is averaged away "
            f"(lengths, masses, COM; inertias ten times it) ({MIRROR_TOLERANCE:g})",
        )

    def add_html(self, default: str) -> None:
        """``--html [FILE]``: also write a standalone meshcat HTML animation, to FILE or,
        given without one, to ``default`` (the same option in optimize, simulate and view)."""
        self.add_argument(
            "--html",
            nargs="?",
            const=_DEFAULT_HTML,
            type=Path,
            metavar="FILE",
            help=f"also write a standalone meshcat animation to FILE ({default} if none)",
        )


_DEFAULT_HTML = Path("\0default")  # --html given without a FILE


def tolerances(args: argparse.Namespace) -> Tolerances:
    """The :class:`~pinbiped.adjustments.Tolerances` of :meth:`Parser.add_tolerances`."""
    return Tolerances(args.axis_tolerance, args.mirror_tolerance)


def html_path(value: Path | None, default: Path, outputs: tuple[Path, ...] = ()) -> Path | None:
    """The file ``--html`` asks for: None (not given), ``default`` or the FILE given,
    checked to be writable; InputError if it cannot be, or if it is one of the run's other
    ``outputs`` (or the input it reads)."""
    path = default if value == _DEFAULT_HTML else value
    if path is None:
        return None
    if any(path.resolve() == other.resolve() for other in outputs):
        raise InputError(f"--html {path}: that is the run's own {path.name}; give another file")
    check_output_file(path, "--html")
    return path


def check_output_dir(path: Path, option: str = "--out") -> None:
    """Raise InputError unless ``path`` is, or can be made, a writable folder.

    Checked before any work, so that a long solve is not lost at the end.
    """
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is not a folder")
    parent = path
    while not parent.exists():
        if parent.is_symlink():
            raise InputError(f"{option} {path}: {parent} is a symlink to nowhere (or a loop)")
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"{option} {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{option} {path}: {parent} is not writable")
    try:  # access() says yes for root everywhere: /proc and read-only mounts say no here
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as exc:
        raise InputError(f"{option} {path}: cannot write in {parent} ({exc.strerror})") from None


def check_output_file(path: Path, option: str) -> None:
    """Raise InputError unless a file can be written at ``path`` (its folder checked)."""
    if path.exists() and path.is_dir():
        raise InputError(f"{option} {path}: is a folder, expected a file name")
    if path.is_symlink() and not path.exists():
        raise InputError(f"{option} {path}: a symlink to nowhere (or a loop)")
    check_output_dir(path.parent, option)


def command(prog: str, interrupted: int = 130) -> Callable[[_Main], _Main]:
    """Decorator of a command's ``main``: it takes the signals back from the start-up
    handlers (:func:`take_signals`), SIGTERM raises KeyboardInterrupt as Ctrl-C does
    (:func:`interruptible`) and an interruption the command does not handle itself
    ends it with status ``interrupted`` and one line (none for status 0), not a
    traceback. So does any exception after a signal arrived: a library may turn the
    KeyboardInterrupt into another error (NumPy's comparison of structured arrays, as in
    ``np.unique(axis=0)``, raises a TypeError in its place). Every file is renamed into
    place whole, so what was written is complete. Run as ``python -m PROG``, the command
    then ignores SIGINT and SIGTERM while Python exits (``_finished``).
    """

    def wrap(main: _Main) -> _Main:
        @functools.wraps(main)
        def run(argv: Sequence[str] | None = None) -> int:
            _received.clear()
            take_signals()
            try:
                with interruptible():
                    status = main(argv)
            except KeyboardInterrupt:
                status = _interrupted(prog, interrupted) if interrupted else 0
            except Exception:
                if not _received:
                    raise
                # a signal's KeyboardInterrupt another error took the place of: 130 even
                # where an interruption is the normal end (view), as it came in the middle
                status = _interrupted(prog, interrupted or 130)
            return _finished(prog, status)

        return run

    return wrap


_Main = Callable[..., int]  # a command's main(argv: Sequence[str] | None = None) -> int


def take_signals() -> None:
    """Ctrl-C raises KeyboardInterrupt again, as usual (and is recorded, see :func:`command`),
    replacing the start-up handler of ``pinbiped._startup`` (SIGTERM's is replaced by
    :func:`interruptible`). Main thread only."""
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, _interrupt)


def report(prog: str, exc: Exception) -> int:
    """Print ``exc`` as one line, ``PROG: error: ...``, on stderr; return exit status 2.
    After a signal (see :func:`command`) the error is the interruption's: status 130."""
    if _received:
        return _interrupted(prog, 130)
    print(f"{prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


_received: list[int] = []  # the signals that arrived since the command began


def _interrupted(prog: str, status: int) -> int:
    """Print that ``prog`` was interrupted, on stderr; return ``status``."""
    print(f"{prog}: interrupted (any file written is complete)", file=sys.stderr)
    return status


def _finished(prog: str, status: int) -> int:
    """``status``; in ``python -m PROG``, SIGINT and SIGTERM are ignored from here on: the
    command is done and its files are written, and a signal while Python exits would
    otherwise end it with the start-up handler's "nothing written" (see
    ``pinbiped._startup``) or, once Python has restored the default handlers, be killed
    by it (status -15 instead of ``status``)."""
    main_thread = threading.current_thread() is threading.main_thread()
    if main_thread and module_run() == prog:
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    return status


def _interrupt(signum: int, frame: FrameType | None) -> None:
    _received.append(signum)
    raise KeyboardInterrupt(signal.Signals(signum).name)


class Commit:
    """Files renamed into place together: from :meth:`begin` to the end of the ``with``
    block, SIGINT and SIGTERM are recorded in ``held``, not raised, so that no signal
    parts the files renamed from those not yet. Main thread only (elsewhere there are
    no signal handlers to replace, and :meth:`begin` holds none)."""

    def __init__(self) -> None:
        self.held: list[int] = []
        self.done = False  # the block ended without an error after begin(): all renamed
        self._begun = False
        self._previous: list[tuple[int, Any]] = []

    def __enter__(self) -> Commit:
        return self

    def begin(self) -> None:
        """Hold the signals from here to the end of the block."""
        self._begun = True
        if threading.current_thread() is threading.main_thread() and not self._previous:
            for sig in (signal.SIGINT, signal.SIGTERM):
                if signal.getsignal(sig) is not signal.SIG_IGN:  # an ignored one stays so
                    self._previous.append((sig, signal.signal(sig, self._hold)))

    def _hold(self, signum: int, frame: FrameType | None) -> None:
        _received.append(signum)
        self.held.append(signum)

    def __exit__(self, kind: type[BaseException] | None, *exc: object) -> None:
        self.done = kind is None and self._begun
        for sig, handler in self._previous:
            signal.signal(sig, handler)
        self._previous = []


@contextmanager
def interruptible() -> Iterator[None]:
    """Within the block, SIGTERM raises KeyboardInterrupt like Ctrl-C does.

    So a terminated run unwinds (temporary files removed, nothing renamed
    into place) instead of dying where it stands. Main thread only (Python's signal
    handlers are the main thread's): elsewhere the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
