"""Meshcat views of a gait: the biped walking several steps, in a live viewer or a static HTML file.

The swing-phase chain is rooted at the stance foot, so one Pinocchio model draws every
step: for step s its root is placed at the current stance foot (s times the step, the
point where the swing toe lands) and the joints follow θ of that step. After each foot
exchange the old swing leg is the new stance leg, so the figure walks rather than rocks.
The links keep their URDF colours (stance and swing roles, not physical legs).

Every pose is Pinocchio's forward kinematics of the URDF's visual geometry
(``pin.updateGeometryPlacements``); the objects are loaded by Pinocchio's
``MeshcatVisualizer`` and played by a ``meshcat.animation.Animation`` in the browser.

Example::

    import meshcat
    from pinbiped import Gait
    from pinbiped.viewer import show_gait, write_html

    gait = Gait.read("results/gait.json")
    vis = meshcat.Visualizer()  # or any Visualizer you already have
    show_gait(vis, gait, steps=4)
    write_html(gait, "results/gait.html")
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import threading
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ._startup import held_signals
from .errors import InputError
from .files import write_text
from .gait import Gait
from .model import N_LINKS, Biped
from .processes import die_with_parent

if TYPE_CHECKING:
    import meshcat

    from .walker import Step

__all__ = [
    "CHROMIUM_FLAGS",
    "DEFAULT_STEPS",
    "REPETITIONS",
    "GaitScene",
    "RobotScene",
    "Walk",
    "meshcat_server",
    "show_gait",
    "write_html",
]

#: headless Chromium rendering meshcat's WebGL in software, as root
CHROMIUM_FLAGS = (
    "--headless=new",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-dev-shm-usage",
)
#: steps walked before the loop restarts
DEFAULT_STEPS = 4
#: loops of the animation (three.js plays it once by default)
REPETITIONS = 1_000_000
ROOT = "pinbiped"  # meshcat path of the scene, under /meshcat
GROUND_COLOR = 0x555555
TOE_PATH_COLOR = 0x2E8B57
BACKGROUND = ([1.0, 1.0, 1.0], [0.87, 0.89, 0.91])  # top and bottom, RGB 0-1
_GROUND_THICKNESS = 0.01  # [m]
_VFOV = np.radians(75.0)  # meshcat's default perspective camera
_MIN_ASPECT = 4.0 / 3.0  # widths framed for windows at least this wide


def _meshcat() -> Any:
    """Import meshcat lazily, with an actionable message when it is missing."""
    try:
        with warnings.catch_warnings(), held_signals():  # trimesh: see pinbiped._startup
            warnings.simplefilter("ignore", DeprecationWarning)  # zmq.eventloop.ioloop
            import meshcat
            import meshcat.animation
            import meshcat.geometry
            import meshcat.transformations
    except ImportError as exc:
        raise ImportError(
            "the pinbiped viewer needs meshcat (>= 0.3.2): `pip install meshcat` "
            f"or reinstall pinbiped with its dependencies ({exc})"
        ) from exc
    return meshcat


def _meshcat_visualizer() -> Any:
    """Pinocchio's MeshcatVisualizer class (imports meshcat lazily)."""
    _meshcat()
    with held_signals():  # trimesh: see pinbiped._startup
        from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


@contextlib.contextmanager
def meshcat_server() -> Iterator[meshcat.Visualizer]:
    """A new meshcat server (a subprocess) and a Visualizer on it, ended on exit.

    The server scans upward for free ports from 7000 (web) and 6000 (zmq); its URL is
    ``vis.url()``. It is started here, as meshcat starts it but set to die with this
    process (even SIGKILLed); on exit, normal or not, it is killed by its PID and
    reaped (``Visualizer.close()`` is broken in meshcat 0.3.2). meshcat's greeting on
    stdout is swallowed.
    """
    mc = _meshcat()
    # Everything a scene needs imported now, before a caller arms its signal handling:
    # trimesh (under Pinocchio's visualizer) swallows a KeyboardInterrupt in its imports.
    _meshcat_visualizer()
    proc, zmq_url = _start_server()
    drains: list[threading.Thread] = []
    vis = None
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            vis = mc.Visualizer(zmq_url=zmq_url)
        vis.window.server_proc = proc  # as when meshcat starts the server itself
        # Drain the server's pipes so that a long session cannot block on a full pipe.
        drains += [
            threading.Thread(target=_drain, args=(pipe,), daemon=True)
            for pipe in (proc.stdout, proc.stderr)
            if pipe is not None
        ]
        for thread in drains:
            thread.start()
        yield vis
    finally:
        if vis is not None:
            vis.window.zmq_socket.close(linger=0)
        proc.kill()
        proc.wait()
        for thread in drains:
            thread.join(timeout=1.0)
        for pipe in (proc.stdout, proc.stderr):
            if pipe is not None:
                pipe.close()


def _start_server() -> tuple[subprocess.Popen[bytes], str]:
    """meshcat's zmq server as a child that dies with this process, and its zmq URL."""
    from meshcat.servers.zmqserver import match_zmq_url

    parent = os.getpid()
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "meshcat.servers.zmqserver"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # a Ctrl-C in the terminal is the caller's to handle
        preexec_fn=lambda: die_with_parent(parent),
    )
    assert proc.stdout is not None
    line = ""
    while "zmq_url" not in line:
        line = proc.stdout.readline().decode("utf-8", "replace").strip()
        if not line and proc.poll() is not None:
            err = proc.stderr.read().decode("utf-8", "replace") if proc.stderr else ""
            raise RuntimeError(f"the meshcat server exited ({proc.returncode}): {err[-300:]}")
    return proc, match_zmq_url(line)


def _drain(pipe: io.BufferedReader) -> None:
    with contextlib.suppress(OSError, ValueError):
        for _ in iter(pipe.readline, b""):
            pass


@dataclass(frozen=True)
class Walk:
    """The gait laid out over several steps: the key frames of the animation.

    Attributes:
        time: Key times at playback speed 1, from 0 to steps T [s]. At each foot
            exchange two keys share a time (end of one step, start of the next).
        step: Step index of each key, 0-based.
        theta: Absolute link angles of the current step at each key (K x 4) [rad].
        foot: Current stance foot (x, z) at each key (K x 2) [m].
        advance: Stance-foot displacement per step: the swing toe's touchdown point
            relative to the stance foot (x, z) [m].
    """

    time: np.ndarray
    step: np.ndarray
    theta: np.ndarray
    foot: np.ndarray
    advance: np.ndarray

    @property
    def duration(self) -> float:
        """Length of one loop at speed 1 [s]."""
        return float(self.time[-1])


class GaitScene:
    """A gait ready for meshcat: the biped's visual geometry and its poses over several steps.

    Args:
        gait: The gait (the contents of ``gait.json``).
        steps: Steps walked before the loop restarts (>= 1).
        urdf: The biped's URDF (default: the gait's ``model.urdf``).
        root: Meshcat path of the scene (under ``/meshcat``).

    Raises:
        InputError: Bad ``steps``, malformed samples, a missing URDF, or a URDF whose
            links are not those the gait was solved for.
    """

    def __init__(
        self,
        gait: Gait,
        steps: int = DEFAULT_STEPS,
        urdf: str | Path | None = None,
        root: str = ROOT,
    ) -> None:
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise InputError(f"steps must be a positive integer, got {steps!r}")
        self.gait = gait
        self.root = root
        self.urdf = Path(urdf if urdf is not None else _model_urdf(gait))
        if not self.urdf.is_file():
            raise InputError(
                f"the gait's URDF {str(self.urdf)!r} is not found; give its path (--urdf PATH)"
            )
        self.biped = Biped.from_urdf(self.urdf, gait.tolerances())
        gait.check_model(self.biped, self.urdf)
        t, theta = _samples(gait)
        self.model = pin.Model(self.biped.model)  # its root joint is moved step by step
        self.data = self.model.createData()
        self.visual_model = pin.buildGeomFromUrdf(
            self.model, str(self.urdf), pin.GeometryType.VISUAL
        )
        self.visual_data = pin.GeometryData(self.visual_model)
        self._root_placement = pin.SE3(self.model.jointPlacements[1])
        advance = self.biped.toe(theta[-1])
        period = float(t[-1])
        self.walk = Walk(
            time=np.maximum.accumulate(np.concatenate([s * period + t for s in range(steps)])),
            step=np.repeat(np.arange(steps), len(t)),
            theta=np.tile(theta, (steps, 1)),
            foot=np.repeat(np.arange(steps)[:, None] * advance[None, :], len(t), axis=0),
            advance=advance,
        )

    @classmethod
    def from_file(
        cls, path: str | Path, steps: int = DEFAULT_STEPS, urdf: str | Path | None = None
    ) -> GaitScene:
        """Read ``gait.json``; its model URDF is looked up as recorded, then relative to the
        gait file's folder, then by its name in that folder."""
        path = Path(path)
        gait = Gait.read(path)
        if urdf is None:
            given = Path(_model_urdf(gait, path))
            if not given.is_file():
                found = [p for p in (path.parent / given, path.parent / given.name) if p.is_file()]
                urdf = found[0] if found else given
        return cls(gait, steps=steps, urdf=urdf)

    @classmethod
    def from_steps(
        cls, gait: Gait, walked: Sequence[Step], urdf: str | Path | None = None
    ) -> GaitScene:
        """A simulated walk (:class:`pinbiped.walker.Step` records with samples) instead of
        the planned cycle repeated: each step's own duration, angles and landing point."""
        if not walked or any(len(st.t) < 2 for st in walked):
            raise InputError("a walk to show needs at least one step simulated with samples")
        scene = cls(gait, steps=1, urdf=urdf)
        times, index, thetas, feet = [], [], [], []
        t0, foot = 0.0, np.zeros(2)
        for k, st in enumerate(walked):
            times.append(t0 + st.t)
            index.append(np.full(len(st.t), k))
            thetas.append(st.theta)
            feet.append(np.tile(foot, (len(st.t), 1)))
            t0, foot = t0 + st.duration, foot + st.landing
        scene.walk = Walk(
            time=np.maximum.accumulate(np.concatenate(times)),
            step=np.concatenate(index),
            theta=np.concatenate(thetas),
            foot=np.concatenate(feet),
            advance=walked[-1].landing,
        )
        return scene

    @property
    def steps(self) -> int:
        """Steps walked in one loop."""
        return int(self.walk.step[-1]) + 1

    def node(self, geometry_name: str) -> str:
        """Meshcat path (under ``/meshcat``) of a visual geometry object, as Pinocchio names it."""
        return f"{self.root}/visuals/{geometry_name}"

    def placements(self, key: int) -> dict[str, np.ndarray]:
        """Poses (4 x 4) of every visual at key frame ``key``, by meshcat node path.

        Pinocchio forward kinematics with the model's root at the current stance foot,
        in the walk's frame (x forward, z up, first stance foot at the origin), which is
        the frame of the scene's root node in meshcat (shifted to centre the walk).
        """
        foot = self.walk.foot[key]
        root = pin.SE3(self._root_placement)
        root.translation = root.translation + np.array([foot[0], 0.0, foot[1]])
        self.model.jointPlacements[1] = root
        q = self.biped.to_joint(self.walk.theta[key])
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        return {
            self.node(g.name): self.visual_data.oMg[i].homogeneous.copy()
            for i, g in enumerate(self.visual_model.geometryObjects)
        }

    def joint_points(self, key: int) -> np.ndarray:
        """Ankle, knee, hip, knee, toe (x, z) in the world at key frame ``key`` [m]."""
        return np.asarray(self.biped.points(self.walk.theta[key]) + self.walk.foot[key])

    def toe_path(self, step: int) -> np.ndarray:
        """The swing toe's path in step ``step`` (N x 2, x and z) [m]."""
        keys = np.flatnonzero(self.walk.step == step)
        return np.array([self.joint_points(int(k))[N_LINKS] for k in keys])

    def key_time(self, key: int, speed: float = 1.0) -> float:
        """Time of key frame ``key`` in the animation played at ``speed`` [s]."""
        return float(self.walk.time[key]) / speed

    def animation(self, vis: meshcat.Visualizer, speed: float = 1.0) -> Any:
        """The walk as a ``meshcat.animation.Animation`` for visualizer ``vis``.

        Args:
            vis: The visualizer the animation is for (its root path is used).
            speed: Playback rate (1 is real time, > 0).
        """
        speed = _check_speed(speed)
        mc = _meshcat()
        # Frames are key times in seconds; the clip's frame rate is the playback rate.
        anim = mc.animation.Animation(default_framerate=speed)
        for key, t in enumerate(self.walk.time):
            with anim.at_frame(vis, float(t)) as frame:
                for node, pose in self.placements(key).items():
                    frame[node].set_transform(pose)
        return anim

    def load(self, vis: meshcat.Visualizer) -> Any:
        """Draw the biped (first key frame), the ground, the toe paths; aim the camera.

        Returns:
            Pinocchio's ``MeshcatVisualizer`` bound to ``vis``.
        """
        mc = _meshcat()
        mg, tf = mc.geometry, mc.transformations
        viz = _meshcat_visualizer()(self.model, visual_model=self.visual_model)
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName=self.root)
        for node, pose in self.placements(0).items():
            vis[node].set_transform(pose)
        lo, hi = self._extent()
        # The ground: a thin strip along the slope through the first stance foot.
        slope = float(self.gait.problem.get("slope", 0.0))
        along = np.array([np.cos(slope), -np.sin(slope)])
        normal = np.array([np.sin(slope), np.cos(slope)])
        s0, s1 = (lo[0] - 0.3) / along[0], (hi[0] + 0.3) / along[0]
        centre = 0.5 * (s0 + s1) * along - 0.5 * _GROUND_THICKNESS * normal
        ground = vis[f"{self.root}/ground"]
        ground.set_object(
            mg.Box([s1 - s0, self._ground_width(), _GROUND_THICKNESS]),
            mg.MeshLambertMaterial(color=GROUND_COLOR),
        )
        pose = tf.rotation_matrix(slope, [0.0, 1.0, 0.0])
        pose[[0, 2], 3] = centre
        ground.set_transform(pose)
        for step in range(self.steps):
            path = self.toe_path(step)
            xyz = np.stack([path[:, 0], np.zeros(len(path)), path[:, 1]]).astype(np.float32)
            vis[f"{self.root}/toe_path/{step}"].set_object(
                mg.Line(mg.PointsGeometry(xyz), mg.LineBasicMaterial(color=TOE_PATH_COLOR))
            )
        for hidden in ("/Grid", "/Axes"):
            vis[hidden].set_property("visible", False)
        vis["/Background"].set_property("top_color", BACKGROUND[0])
        vis["/Background"].set_property("bottom_color", BACKGROUND[1])
        self._aim_camera(vis, lo, hi)
        return viz

    def show(self, vis: meshcat.Visualizer, speed: float = 1.0, play: bool = True) -> Any:
        """Draw the scene in ``vis`` and set the walk playing in a loop.

        Returns immediately: the browser plays the animation (its controls are in
        meshcat's "Animations" menu). Returns Pinocchio's ``MeshcatVisualizer``.
        """
        anim = self.animation(vis, speed)
        viz = self.load(vis)
        vis.set_animation(anim, play=play, repetitions=REPETITIONS)
        return viz

    def html(self, speed: float = 1.0, vis: meshcat.Visualizer | None = None) -> str:
        """A self-contained HTML page (three.js and the scene inlined) playing the walk.

        Args:
            speed: Playback rate (1 is real time, > 0).
            vis: A visualizer whose scene may be replaced by this one (default: a
                temporary meshcat server, ended before returning).
        """
        speed = _check_speed(speed)
        if vis is None:
            with meshcat_server() as temporary:
                return self.html(speed, temporary)
        with _numbered_uuids():
            self.show(vis, speed)
        return str(vis.static_html())

    def write_html(
        self, path: str | Path, speed: float = 1.0, vis: meshcat.Visualizer | None = None
    ) -> Path:
        """Write :meth:`html` to ``path`` atomically (parent folders created)."""
        path = Path(path)
        if path.is_dir():
            raise InputError(f"{path}: is a folder, expected an HTML file name")
        return write_text(path, self.html(speed, vis))

    def _ground_width(self) -> float:
        """Width of the ground strip across the walk [m]: a line under the planar model."""
        return 0.02

    def _extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (x, z) of every joint and toe over the walk [m]."""
        pts = np.concatenate([self.joint_points(k) for k in range(len(self.walk.time))])
        return pts.min(axis=0), pts.max(axis=0)

    def _aim_camera(self, vis: meshcat.Visualizer, lo: np.ndarray, hi: np.ndarray) -> None:
        """Look along +y at the sagittal plane, framing the whole walk.

        meshcat's orbit camera always looks at the world origin, so the scene's root is
        shifted to put the centre of the walk there.
        """
        centre = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo) + 0.15
        tan_v = np.tan(0.5 * _VFOV)
        distance = max(half[0] / (tan_v * _MIN_ASPECT), half[1] / tan_v)
        shift = np.eye(4)
        shift[[0, 2], 3] = -centre
        vis[self.root].set_transform(shift)
        vis["/Cameras/default"].set_transform(np.eye(4))
        # The camera's parent "rotated" turns three.js's y-up frame to meshcat's z-up:
        # local (0, 0, d) is (0, -d, 0) in the world, looking at the origin along +y.
        vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [0.0, 0.0, float(distance)]
        )


class RobotScene(GaitScene):
    """The gait on the whole robot it was reduced from, with the robot's own meshes.

    A gait solved with ``--robot`` (or ``--leg`` and ``--other-leg``) records where its
    model came from (``model.reduced_from``); each key frame puts the robot's joints at
    the 4-link angles (:class:`pinbiped.robot_motion.RobotMotion`: the legs swapped each
    step, the trunk upright, the other joints at the posture) and its root so that the
    stance hip is where the 4-link model has it. Poses are Pinocchio's forward
    kinematics of the robot's visual geometry (its meshes, from example-robot-data or
    beside its URDF). Same arguments as :class:`GaitScene`.

    Raises:
        InputError: also if the gait's model is not a reduced robot with both legs known.
    """

    def __init__(
        self,
        gait: Gait,
        steps: int = DEFAULT_STEPS,
        urdf: str | Path | None = None,
        root: str = ROOT,
    ) -> None:
        from .robot_motion import RobotMotion
        from .robots import robots_dir

        super().__init__(gait, steps, urdf, root)
        origin = gait.model.get("reduced_from")  # checked against the URDF's (check_model)
        if not isinstance(origin, dict) or not origin.get("other_leg"):
            raise InputError(
                "the gait's model is not a robot reduced with both legs known (--robot, or "
                "--leg with --other-leg); show the 4-link model (--body model)"
            )
        self.motion = RobotMotion(origin)
        self.model = self.motion.model
        self.data = self.model.createData()
        dirs = [str(self.motion.urdf.parent), str(robots_dir()), str(robots_dir().parents[1])]
        with held_signals():  # meshes are read by Pinocchio's hpp-fcl, not trimesh
            self.visual_model = pin.buildGeomFromUrdf(
                self.model, str(self.motion.urdf), pin.GeometryType.VISUAL, package_dirs=dirs
            )
        self.visual_data = pin.GeometryData(self.visual_model)

    def _pose(self, key: int) -> pin.SE3:
        """Forward kinematics of the robot at key frame ``key`` (in ``self.data``); its root."""
        stance = int(self.walk.step[key]) % 2
        theta = self.walk.theta[key]
        pin.forwardKinematics(self.model, self.data, self.motion.configuration(theta, stance))
        hip = self.biped.points(theta)[2] + self.walk.foot[key]
        return self.motion.root_placement(hip, stance)

    def placements(self, key: int) -> dict[str, np.ndarray]:
        """Poses (4 x 4) of every robot visual at key frame ``key``, by meshcat node path."""
        root = self._pose(key)
        return {
            self.node(g.name): _scaled(root * self.data.oMi[g.parentJoint] * g.placement, g)
            for g in self.visual_model.geometryObjects
        }

    def _extent(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounding box (x, z) of the robot's joints and visuals and the 4-link points over
        the walk, with a fifth of the robot's height above it for the head [m]."""
        lo, hi = super()._extent()
        for key in range(0, len(self.walk.time), 5):
            for pose in self.placements(key).values():
                x, _, z = pose[:3, 3]
                lo, hi = np.minimum(lo, [x, z]), np.maximum(hi, [x, z])
        return lo, hi + np.array([0.0, 0.2 * (hi[1] - lo[1])])

    def _ground_width(self) -> float:
        """Under both feet: twice the robot's widest joint from the plane, and 10 cm [m]."""
        pin.forwardKinematics(self.model, self.data, self.motion.q0)
        side = max(abs(float(self.motion.normal @ m.translation)) for m in self.data.oMi)
        return 2 * side + 0.1


def _scaled(placement: pin.SE3, geometry: Any) -> np.ndarray:
    """The 4 x 4 transform meshcat draws a geometry object with: its placement times its
    mesh scale (as Pinocchio's MeshcatVisualizer sets it)."""
    pose = placement.homogeneous.copy()
    pose[:3, :3] = pose[:3, :3] @ np.diag(np.asarray(geometry.meshScale, dtype=float))
    return pose


def show_gait(
    vis: meshcat.Visualizer,
    gait: Gait,
    steps: int = DEFAULT_STEPS,
    speed: float = 1.0,
    urdf: str | Path | None = None,
) -> GaitScene:
    """Show ``gait`` walking ``steps`` steps in a loop in an existing meshcat Visualizer.

    Args:
        vis: A ``meshcat.Visualizer`` (its server must be running).
        gait: The gait to show.
        steps: Steps per loop (>= 1).
        speed: Playback rate (1 is real time, > 0).
        urdf: The biped's URDF (default: the gait's ``model.urdf``).
    """
    scene = GaitScene(gait, steps=steps, urdf=urdf)
    scene.show(vis, speed)
    return scene


@contextlib.contextmanager
def _numbered_uuids() -> Iterator[None]:
    """meshcat's geometries numbered by name-based UUIDs while a page is built.

    meshcat names each geometry and material by ``uuid.uuid1()``, which holds the
    machine's network address and the time: a page written with them would carry both,
    and differ from one run to the next. The numbered ones make the same scene the same
    page.
    """
    import uuid

    import meshcat.geometry

    count = iter(range(1 << 62))

    class _Numbered:
        @staticmethod
        def uuid1() -> uuid.UUID:
            return uuid.uuid5(uuid.NAMESPACE_URL, f"pinbiped-scene/{next(count)}")

    meshcat.geometry.uuid = _Numbered
    try:
        yield
    finally:
        meshcat.geometry.uuid = uuid


def write_html(
    gait: Gait,
    path: str | Path,
    steps: int = DEFAULT_STEPS,
    speed: float = 1.0,
    urdf: str | Path | None = None,
) -> Path:
    """Write a self-contained HTML animation of ``gait`` (it plays offline, from a file)."""
    return GaitScene(gait, steps=steps, urdf=urdf).write_html(path, speed)


SPEED_RANGE = (1e-3, 1e3)  # playback rates: slower or faster shows nothing useful


def _check_speed(speed: float) -> float:
    lo, hi = SPEED_RANGE
    if not (isinstance(speed, (int, float)) and np.isfinite(speed) and lo <= speed <= hi):
        raise InputError(f"speed must be a number in [{lo:g}, {hi:g}], got {speed!r}")
    return float(speed)


def _model_urdf(gait: Gait, source: Path | None = None) -> str:
    where = f"{source}: " if source is not None else ""
    urdf = gait.model.get("urdf") if isinstance(gait.model, dict) else None
    if not isinstance(urdf, str) or not urdf:
        raise InputError(f"{where}the gait names no model URDF (model.urdf); give --urdf PATH")
    return urdf


def _samples(gait: Gait) -> tuple[np.ndarray, np.ndarray]:
    """The sample times [s] and angles [rad], checked."""
    try:
        t = np.asarray(gait.samples["t"], dtype=float)
        theta = np.asarray(gait.samples["theta"], dtype=float)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"the gait has no usable samples.t and samples.theta ({exc!r})") from exc
    if t.ndim != 1 or len(t) < 2 or theta.shape != (len(t), N_LINKS):
        raise InputError(
            f"samples.t must hold N >= 2 times and samples.theta N x {N_LINKS} angles, "
            f"got shapes {t.shape} and {theta.shape}"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(theta))):
        raise InputError("samples.t and samples.theta must be finite")
    if t[0] != 0.0 or np.any(np.diff(t) <= 0):
        raise InputError("samples.t must increase strictly from 0 to the period")
    return t, theta
