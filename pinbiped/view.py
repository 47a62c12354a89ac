"""Watch a gait walk in meshcat; ``python -m pinbiped.view GAIT_JSON``.

Live: starts a meshcat server, prints its URL as the first line of stdout and serves
the biped walking in a loop until Ctrl-C or SIGTERM (both end the server and exit 0).
With ``--html FILE``: writes a self-contained HTML animation instead and exits.
Exit status 2 on bad input, with a one-line message on stderr and nothing written
(1 if meshcat is not installed).
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import threading
import time
import webbrowser
from collections.abc import Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from .cli import Parser, command, html_path, report
from .errors import InputError, PinbipedError
from .gait import Gait
from .viewer import DEFAULT_STEPS, SPEED_RANGE, GaitScene, RobotScene, meshcat_server

if TYPE_CHECKING:
    import meshcat

__all__ = ["main"]

PROG = "python -m pinbiped.view"
_STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        PROG,
        "Watch a gait walk in meshcat: live in the browser, or as a standalone "
        "HTML file. Live, the URL is the first line printed; Ctrl-C or SIGTERM ends it.",
        done="the HTML file written, or the live view ended by Ctrl-C or SIGTERM",
        failed="meshcat is not installed",
    )
    p.add_gait()
    p.add_argument(
        "--steps",
        metavar="N",
        default=str(DEFAULT_STEPS),
        help=f"steps walked before the loop restarts ({DEFAULT_STEPS})",
    )
    p.add_argument("--speed", metavar="X", default="1", help="playback rate, 1 = real time (1)")
    p.add_html("gait.html next to GAIT_JSON; instead of the live view")
    p.add_argument(
        "--open", action="store_true", help="open the system browser on the view (or FILE)"
    )
    p.add_argument(
        "--urdf", metavar="PATH", help="the biped's URDF (default: the gait's model.urdf)"
    )
    p.add_argument(
        "--body",
        choices=BODIES,
        default="auto",
        help="robot: the whole robot a reduced model (--robot, --leg) came from, with its "
        "meshes; model: the 4-link model; auto: robot if the gait's model says where it "
        "came from (auto)",
    )
    return p


BODIES = ("auto", "robot", "model")


def _scene_class(gait: Gait, body: str) -> type[GaitScene]:
    if body == "model":
        return GaitScene
    if body == "robot":
        return RobotScene
    origin = gait.model.get("reduced_from")
    return RobotScene if isinstance(origin, dict) and origin.get("other_leg") else GaitScene


MAX_VIEW_STEPS = 1000  # steps in one animation (its size grows with them)


def _positive_int(name: str, text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise InputError(f"{name} must be a positive integer, got {text!r}") from None
    if value < 1:
        raise InputError(f"{name} must be a positive integer, got {value}")
    return value


def _positive_float(name: str, text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{name} must be a positive number, got {text!r}") from None
    if not (np.isfinite(value) and value > 0):
        raise InputError(f"{name} must be a positive number, got {text}")
    return value


@contextlib.contextmanager
def _stop_on_signals() -> Iterator[_Stop]:
    """SIGINT, SIGTERM (and SIGHUP) become KeyboardInterrupt once armed (recorded before).

    Handlers can only be set in the main thread; elsewhere the signals are left alone.
    """
    stop = _Stop()
    previous = {}
    if threading.current_thread() is threading.main_thread():
        previous = {sig: signal.signal(sig, stop) for sig in _STOP_SIGNALS}
    try:
        yield stop
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class _Stop:
    """Signal handler: defers a stop request until :meth:`arm` (no orphaned server)."""

    def __init__(self) -> None:
        self.armed = False
        self.pending = False

    def __call__(self, signum: int, frame: FrameType | None) -> None:
        self.pending = True  # kept even if the KeyboardInterrupt below is swallowed
        if self.armed:
            self.armed = False
            raise KeyboardInterrupt

    def arm(self) -> None:
        self.armed = True
        if self.pending:
            raise KeyboardInterrupt


def _serve(
    scene: GaitScene, vis: meshcat.Visualizer, speed: float, open_browser: bool, stop: _Stop
) -> NoReturn:
    """Show the scene on the server of ``vis`` and wait until a stop signal (a
    KeyboardInterrupt, or ``stop.pending`` if a library swallowed that)."""
    scene.show(vis, speed)
    url = vis.url()
    print(url, flush=True)
    period = scene.walk.duration / scene.steps
    print(
        f"{scene.biped.name}: {scene.steps} steps of {period:g} s at speed {speed:g},"
        " in a loop; Ctrl-C to stop",
        flush=True,
    )
    if open_browser:
        webbrowser.open(url, new=2)
    while not stop.pending:
        time.sleep(0.2)
    raise KeyboardInterrupt


@command("pinbiped.view", interrupted=0)
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: 0 done (or the live view stopped by Ctrl-C / SIGTERM), 1 meshcat
    missing, 2 bad input, 130 an interrupted export."""
    args = _parser().parse_args(argv)
    try:
        steps = _positive_int("--steps", args.steps)
        if steps > MAX_VIEW_STEPS:
            raise InputError(f"--steps {steps}: at most {MAX_VIEW_STEPS} steps are shown")
        speed = _positive_float("--speed", args.speed)
        if not SPEED_RANGE[0] <= speed <= SPEED_RANGE[1]:
            raise InputError(
                f"--speed {speed:g}: expected {SPEED_RANGE[0]:g} to {SPEED_RANGE[1]:g}"
            )
        gait = Gait.read(args.gait)
        inputs = gait.inputs(args.gait)
        if args.urdf is not None:
            inputs += (Path(args.urdf),)
        args.html = html_path(args.html, Path(args.gait).with_name("gait.html"), inputs)
        scene = _scene_class(gait, args.body).from_file(args.gait, steps, urdf=args.urdf)
    except PinbipedError as exc:
        return report("pinbiped.view", exc)
    try:
        # Signals are deferred until the server is held, then end it through the finally
        # clauses: the server runs in its own session and would be orphaned otherwise.
        with _stop_on_signals() as stop, meshcat_server() as vis:
            try:
                stop.arm()
                if args.html is None:
                    _serve(scene, vis, speed, args.open, stop)
                path = scene.write_html(args.html, speed, vis=vis)
            except KeyboardInterrupt:
                if args.html is None:
                    return 0
                print("pinbiped.view: interrupted; nothing written", file=sys.stderr)
                return 130
            finally:
                stop.armed = False  # a second signal must not cut the cleanup short
    except ImportError as exc:
        print(f"pinbiped.view: error: {exc}", file=sys.stderr)
        return 1
    except PinbipedError as exc:  # the page cannot be written
        return report("pinbiped.view", exc)
    print(f"wrote {path}")
    if args.open:
        webbrowser.open(path.resolve().as_uri(), new=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
