"""Signals while heavy modules import: at a command's start-up, and around trimesh.

:func:`held_signals` holds SIGINT and SIGTERM back around an import of trimesh
(under yourdfpy and Pinocchio's meshcat visualizer): trimesh catches any
exception raised in its own imports, a KeyboardInterrupt included, and leaves
itself half-imported, so the interruption is lost and a later call fails with
a TypeError. Held, the signal is delivered when the import is done.

Signals during a command's start-up, before its ``main`` runs:

``python -m pinbiped.optimize`` (or simulate, view, passive, make_urdf) spends
about half a second importing NumPy, SciPy and Pinocchio before ``main`` sets
up its signal handling; a Ctrl-C or SIGTERM then would end it with a traceback
or the bare default status. While Python is still locating such a command
(``sys.argv[0]`` is ``"-m"`` until then), the package's first import installs
handlers that end the process at once with the command's documented status
(130, interrupted, nothing written; 0 for the live view) and one line; each
command's ``main`` replaces them (:func:`pinbiped.cli.take_signals`).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import platform
import signal
import sys
import threading
import types
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import FrameType

_QUIET_EXIT = {"view": 0}  # the live view ends on a signal with 0; the others with 130


def module_run() -> str | None:
    """The module that ``python -m`` runs (its name as typed), None without ``-m``."""
    argv = getattr(sys, "orig_argv", [])
    if "-m" not in argv:
        return None
    after = argv[argv.index("-m") + 1 :]
    return after[0] if after else ""


def _command() -> str | None:
    """The pinbiped command being started with ``python -m``, if that is what runs."""
    name = module_run()
    if sys.argv[:1] != ["-m"] or name is None:
        return None
    return name.split(".", 1)[1] if name.startswith("pinbiped.") else None


def guard_startup() -> None:
    """Install the start-up handlers if a pinbiped command is being started."""
    command = _command()
    if command is None:
        return
    status = _QUIET_EXIT.get(command, 130)

    def end(signum: int, frame: FrameType | None) -> None:
        if status:
            os.write(
                2, f"pinbiped.{command}: interrupted while starting; nothing written\n".encode()
            )
        os._exit(status)

    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, end)


@contextmanager
def held_signals() -> Iterator[None]:
    """SIGINT and SIGTERM recorded in the block and handled after it, as the handlers in
    place before it would have (main thread; elsewhere the block runs as it is).

    A Python-level deferral, not a signal mask: a masked process signal would go to
    another thread (BLAS's), and CPython would still run the handler in the main
    thread, inside the import.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    watched = (signal.SIGINT, signal.SIGTERM)
    previous = {
        sig: signal.signal(sig, lambda signum, frame: pending.append(signum)) for sig in watched
    }
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        if pending:
            handler = previous[signal.Signals(pending[0])]
            if callable(handler):
                handler(pending[0], None)  # e.g. raises KeyboardInterrupt
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), pending[0])


BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
BLAS_KERNEL = "Haswell"  # OPENBLAS_CORETYPE: AVX2 + FMA, x86-64 since 2013, AMD Zen


@functools.cache  # both pins ask, at import
def _has_avx2_fma() -> bool:
    """Whether this is an x86-64 CPU with AVX2 and FMA (read on Linux; elsewhere False)."""
    if platform.machine() not in ("x86_64", "AMD64"):
        return False
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as info:
            flags = next((line.split() for line in info if line.startswith("flags")), [])
    except OSError:
        return False
    return "avx2" in flags and "fma" in flags


def blas_environment() -> dict[str, str]:
    """The BLAS settings pinbiped runs with, as environment variables.

    One thread: pinbiped's matrices are small (at most about a thousand rows), and
    OpenBLAS' threads spin-wait against any other busy process: a sweep's workers, or a
    shared machine. Bolt at T = 1 s with ``--knee-range pi`` (124 inequalities) took
    38.7 s with its threads and 1.0 s without, the other core busy; the benchmark 0.11 s
    both ways.

    One kernel on every x86-64 CPU with AVX2: OpenBLAS picks its kernels by CPU, they
    round differently, and trust-constr's path amplifies that into other iteration
    counts (the rods at 0.65 s from the initial guess: 209 iterations with the Haswell
    kernels, which an AMD EPYC picks itself, 161 with Sandybridge's, 184 with
    Prescott's; at most 150 with those an Intel Xeon picked). With one kernel the counts
    that the README and the tests quote hold on other x86-64 machines too, as far as
    NumPy's own CPU dispatch allows (proxsuite's is pinned by :func:`pinned_proxsuite`).
    """
    env = dict.fromkeys(BLAS_THREADS, "1")
    if _has_avx2_fma():
        env["OPENBLAS_CORETYPE"] = BLAS_KERNEL
    return env


def pinned_proxsuite() -> None:
    """Make proxsuite load its AVX2 build on any CPU with AVX2 and FMA, AVX-512 ones too,
    unless proxsuite is already imported (then its own pick stands).

    proxsuite picks among its builds (AVX-512, AVX2, generic) by asking its compiled
    ``instructionset`` module, and its builds round differently: the rods at 0.65 s from
    the initial guess take 209 iterations with the AVX2 build, 256 with the generic one.
    So the real ``instructionset`` is loaded here, and the module proxsuite then finds is
    a copy that answers "no AVX-512". Does nothing where that module is not found.
    """
    if "proxsuite" in sys.modules or not _has_avx2_fma():
        return
    try:
        spec = importlib.util.find_spec("proxsuite")  # finds the package, imports nothing
        folder = Path(next(iter(spec.submodule_search_locations or ())))  # type: ignore[union-attr]
        path = next(folder.glob("instructionset.*"))
        found = importlib.util.spec_from_file_location("proxsuite.instructionset", path)
        real = importlib.util.module_from_spec(found)  # type: ignore[arg-type]
        found.loader.exec_module(real)  # type: ignore[union-attr]
    except (ImportError, OSError, StopIteration, AttributeError):
        return
    shim = types.ModuleType(real.__name__, real.__doc__)
    shim.__dict__.update({k: v for k, v in vars(real).items() if not k.startswith("__")})
    shim.has_AVX512F = lambda: False  # type: ignore[attr-defined]
    sys.modules[real.__name__] = shim


def pinned_blas() -> None:
    """:func:`blas_environment`, unless the environment says otherwise or NumPy is already
    loaded. Set ``OPENBLAS_NUM_THREADS`` or ``OPENBLAS_CORETYPE`` before importing
    pinbiped to choose otherwise."""
    if "numpy" in sys.modules:
        return
    for name, value in blas_environment().items():
        os.environ.setdefault(name, value)
