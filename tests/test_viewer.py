"""The meshcat viewer: the walk, bad input, and the live and HTML views in headless Chromium.

The browser tests drive Debian's Chromium (software WebGL) with Playwright; they skip
when either is missing. Every process a test starts carries a unique environment tag,
so the test can check that none of them (CLI, meshcat server, browser) outlives it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import json
import os
import queue
import signal
import subprocess
import sys
import threading
import time
import uuid
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from pinbiped import Biped, Gait, InputError, shipped_urdf
from pinbiped.model import exchange_angles
from pinbiped.view import main
from pinbiped.viewer import CHROMIUM_FLAGS, GaitScene, meshcat_server, show_gait, write_html

from .conftest import scene_uuid_versions

CHROMIUM = Path(os.environ.get("PINBIPED_CHROMIUM", "/usr/lib/chromium/chromium"))
FLAGS = CHROMIUM_FLAGS  # Playwright makes its own profile (it refuses --user-data-dir)
TAG = "PINBIPED_TEST_TAG"
STEPS = 3
ROOT = ["meshcat", "pinbiped"]

# JavaScript: a scene node by path without creating it (SceneNode.find creates nodes).
_NODE = "(path) => { let n = viewer.scene_tree; for (const p of path) {"
_NODE += " n = n.children[p]; if (n === undefined) return null; } return n; }"
_READY = f"""(count) => {{
    if (typeof viewer === "undefined") return false;
    const node = {_NODE};
    const visuals = node({json.dumps([*ROOT, "visuals"])});
    if (visuals === null) return false;
    const meshes = Object.values(visuals.children).filter(
        (c) => c.children["<object>"] !== undefined && c.children["<object>"].object.isMesh);
    return meshes.length === count && viewer.animator.actions.length === count
        && viewer.animator.playing;
}}"""
_SEEK = """async (t) => {
    viewer.animator.pause();
    viewer.animator.seek(t);
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
    return viewer.animator.time;
}"""
_POSES = f"""(names) => {{
    const node = {_NODE};
    viewer.scene.updateMatrixWorld(true);
    const inv = node({json.dumps(ROOT)}).object.matrixWorld.clone().invert();
    const out = {{}};
    for (const name of names) {{
        const obj = node({json.dumps([*ROOT, "visuals"])}.concat([name])).object;
        out[name] = inv.clone().multiply(obj.matrixWorld).elements;
    }}
    return out;
}}"""


# -- fixtures and helpers ---------------------------------------------------------------


@pytest.fixture(scope="module")
def gait_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The benchmark gait (Table 1, T = 0.6 s), solved and written once."""
    import pinbiped

    sol = pinbiped.solve()
    assert sol.info.success
    return sol.gait(urdf=str(shipped_urdf())).write(tmp_path_factory.mktemp("gait") / "gait.json")


@pytest.fixture()
def tag(monkeypatch: pytest.MonkeyPatch) -> Iterator[str]:
    """A unique tag in the environment of every process started by the test.

    On teardown, waits briefly for tagged processes to end, kills any that remain, and
    fails the test if there were any.
    """
    value = uuid.uuid4().hex
    monkeypatch.setenv(TAG, value)
    yield value
    left = _await_no_tagged(value)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes left behind: {left}"


def _tagged(value: str) -> dict[int, str]:
    """Live processes started with the tag: PID -> command line."""
    found = {}
    needle = f"{TAG}={value}".encode()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if needle in (proc / "environ").read_bytes().split(b"\0"):
                cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
                found[int(proc.name)] = cmd
        except OSError:  # gone, or a zombie
            continue
    return found


def _await_no_tagged(value: str, timeout: float = 10.0) -> dict[int, str]:
    deadline = time.monotonic() + timeout
    while (left := _tagged(value)) and time.monotonic() < deadline:
        time.sleep(0.1)
    return left


def _servers(value: str) -> list[int]:
    return [pid for pid, cmd in _tagged(value).items() if "meshcat.servers.zmqserver" in cmd]


def _playwright() -> Any:
    """Playwright's sync API, or a skip when it or Chromium is missing."""
    if not CHROMIUM.is_file():
        pytest.skip(f"no Chromium at {CHROMIUM} (apt-get install chromium chromium-driver)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install playwright)")
    return sync_playwright


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "pinbiped.view", *args]


def _end(proc: subprocess.Popen[str]) -> None:
    """End the viewer as a user would (SIGTERM, so that it ends its server), then kill."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _first_line(proc: subprocess.Popen[str], timeout: float = 60.0) -> str:
    """The first line the process prints, waiting at most ``timeout`` seconds."""
    lines: queue.Queue[str] = queue.Queue()
    stdout = proc.stdout
    assert stdout is not None
    threading.Thread(target=lambda: lines.put(stdout.readline()), daemon=True).start()
    try:
        return lines.get(timeout=timeout).strip()
    except queue.Empty:
        pytest.fail("the viewer printed no URL")


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _biped_mask(img: np.ndarray) -> np.ndarray:
    """Pixels of the blue stance links and the orange swing links (not the background,
    the grey ground or the green toe paths)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    blue = (b > r + 50) & (b > g + 20)
    orange = (r > g + 50) & (r > b + 60)
    return np.asarray(blue | orange)


def _check_drawn_and_moving(first: bytes, second: bytes) -> None:
    """Both frames show the biped; it changed and moved forward (+x is to the right)."""
    a, b = _pixels(first), _pixels(second)
    ma, mb = _biped_mask(a), _biped_mask(b)
    background = a[5:40, 5:200].reshape(-1, 3)
    assert np.ptp(background, axis=0).max() < 20, "the background is not plain"
    for img, mask in ((a, ma), (b, mb)):
        assert mask.sum() > 3000, f"biped pixels: {mask.sum()}"
        off = np.abs(img[mask] - background.mean(axis=0)).max(axis=1)
        assert np.median(off) > 60
    changed = (np.abs(a - b).max(axis=2) > 40).sum()
    assert changed > 3000, f"changed pixels: {changed}"
    shift = np.nonzero(mb)[1].mean() - np.nonzero(ma)[1].mean()
    assert shift > 150, f"the biped moved {shift:.0f} px to the right"


@contextlib.contextmanager
def _browser(sync_playwright: Any) -> Iterator[Any]:
    """A page in headless Chromium (1280 x 720); fails on uncaught page errors."""
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=list(FLAGS))
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 720})
            errors: list[str] = []
            page.on("pageerror", lambda exc: errors.append(str(exc)))
            yield page
            assert not errors, errors
        finally:
            browser.close()


def _expected_poses(gait: Gait, step: int, sample: int) -> dict[str, np.ndarray]:
    """Pinocchio forward kinematics of the visuals, stance foot placed for ``step``."""
    urdf = str(gait.model["urdf"])
    biped = Biped.from_urdf(urdf)
    geom = pin.buildGeomFromUrdf(biped.model, urdf, pin.GeometryType.VISUAL)
    geom_data = pin.GeometryData(geom)
    theta = gait.samples["theta"]
    foot = step * biped.toe(theta[-1])
    data = biped.model.createData()
    pin.forwardKinematics(biped.model, data, biped.to_joint(theta[sample]))
    pin.updateGeometryPlacements(biped.model, data, geom, geom_data)
    out = {}
    for i, obj in enumerate(geom.geometryObjects):
        pose = geom_data.oMg[i].homogeneous.copy()
        pose[[0, 2], 3] += foot
        out[obj.name] = pose
    return out


def _shot_times(gait: Gait) -> tuple[float, float]:
    """The same phase of step 0 and of the last step [s]."""
    t = 0.25 * float(gait.samples["t"][-1])
    return t, (STEPS - 1) * float(gait.samples["t"][-1]) + t


# -- the walk, without a browser -----------------------------------------------------------


def test_walk_advances_by_a_step_after_each_foot_exchange(gait_file: Path) -> None:
    gait = Gait.read(gait_file)
    scene = GaitScene.from_file(gait_file, steps=STEPS)
    walk, n = scene.walk, len(gait.samples["t"])
    assert len(walk.time) == STEPS * n and np.all(np.diff(walk.time) >= 0)
    np.testing.assert_allclose(walk.advance, [0.35, 0.0], atol=1e-9)
    np.testing.assert_allclose(walk.duration, STEPS * 0.6)
    for s in range(STEPS - 1):
        end, start = (s + 1) * n - 1, (s + 1) * n
        assert walk.time[end] == walk.time[start]
        # The figure is where it was, its legs' roles swapped: it walks, not rocks.
        np.testing.assert_allclose(
            scene.joint_points(start), scene.joint_points(end)[::-1], atol=1e-9
        )
        np.testing.assert_allclose(walk.theta[start], exchange_angles(walk.theta[end]), atol=1e-9)
        np.testing.assert_allclose(scene.joint_points(start)[0], [(s + 1) * 0.35, 0.0], atol=1e-9)
    hip = np.array([scene.joint_points(k)[2, 0] for k in range(len(walk.time))])
    assert hip[-1] - hip[0] > STEPS * 0.35 - 0.1
    # The poses are Pinocchio's forward kinematics with the root at the stance foot.
    key = n + 30
    expected = _expected_poses(gait, 1, 30)
    for name, pose in scene.placements(key).items():
        np.testing.assert_allclose(pose, expected[name.rsplit("/", 1)[1]], atol=1e-12)


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["missing.json"], "cannot read"),
        (["{bad}"], "not JSON"),
        (["{other}"], "not a gait file"),
        (["{gait}", "--speed", "0"], "--speed must be a positive number"),
        (["{gait}", "--speed", "-2"], "--speed must be a positive number"),
        (["{gait}", "--speed", "fast"], "--speed must be a positive number"),
        (["{gait}", "--steps", "0"], "--steps must be a positive integer"),
        (["{gait}", "--steps", "2.5"], "--steps must be a positive integer"),
        (["{nourdf}"], "is not found"),
    ],
)
def test_bad_input_exits_2_with_one_line(
    tmp_path: Path, gait_file: Path, capsys: pytest.CaptureFixture[str], args: list[str], words: str
) -> None:
    (tmp_path / "bad.json").write_text("{")
    (tmp_path / "other.json").write_text(json.dumps({"format": "other"}))
    doc = json.loads(gait_file.read_text())
    doc["model"]["urdf"] = "nowhere/biped.urdf"
    (tmp_path / "nourdf.json").write_text(json.dumps(doc))
    files = {
        "{bad}": tmp_path / "bad.json",
        "{other}": tmp_path / "other.json",
        "{gait}": gait_file,
        "{nourdf}": tmp_path / "nourdf.json",
    }
    argv = [str(files.get(a, a)) for a in args]
    out = tmp_path / "out" / "walk.html"
    assert main([*argv, "--html", str(out)]) == 2
    captured = capsys.readouterr()
    assert words in captured.err, captured.err
    assert len(captured.err.strip().splitlines()) == 1 and "Traceback" not in captured.err
    assert captured.out == "" and not out.parent.exists()


def test_bad_input_from_the_api(gait_file: Path, tmp_path: Path) -> None:
    gait = Gait.read(gait_file)
    with pytest.raises(InputError, match="steps"):
        GaitScene(gait, steps=0)
    with pytest.raises(InputError, match="speed"):
        write_html(gait, tmp_path / "x.html", speed=-1.0)
    other = dict(gait.model, links=[dict(link, length=0.5) for link in gait.model["links"]])
    with pytest.raises(InputError, match="differs from the gait"):
        GaitScene(dataclasses.replace(gait, model=other))
    short = dataclasses.replace(gait, samples={"t": [0.0], "theta": [[0.0] * 4]})
    with pytest.raises(InputError, match="samples"):
        GaitScene(short)
    assert list(tmp_path.iterdir()) == []


def test_meshcat_is_imported_lazily_with_an_actionable_error(
    gait_file: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    done = subprocess.run(
        [sys.executable, "-c", "import sys, pinbiped.viewer; print('meshcat' in sys.modules)"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert done.stdout.strip() == "False"
    monkeypatch.setitem(sys.modules, "meshcat", None)  # as if it were not installed
    with pytest.raises(ImportError, match="pip install meshcat"):
        write_html(Gait.read(gait_file), tmp_path / "x.html")
    assert main([str(gait_file), "--html", str(tmp_path / "x.html")]) == 1
    assert list(tmp_path.iterdir()) == []


def test_api_html_in_process_leaves_no_server(gait_file: Path, tmp_path: Path, tag: str) -> None:
    path = write_html(Gait.read(gait_file), tmp_path / "walk.html", steps=2, speed=2.0)
    text = path.read_text()
    assert "MeshCat.Viewer" in text and len(text) > 100_000
    assert oct(path.stat().st_mode & 0o777) == "0o644"
    with meshcat_server() as vis:
        assert _servers(tag) == [vis.window.server_proc.pid]
        scene = show_gait(vis, Gait.read(gait_file), steps=2)
        assert scene.steps == 2 and vis.url().startswith("http://127.0.0.1:")
    assert vis.window.server_proc.poll() is not None


def test_the_page_is_the_same_page_and_names_no_machine(gait_file: Path) -> None:
    """meshcat names geometries by uuid1 (this machine's address and the time): the page
    names them by number instead, so the same scene gives the same bytes."""
    first = GaitScene(Gait.read(gait_file), steps=1).html()
    assert GaitScene(Gait.read(gait_file), steps=1).html() == first
    assert scene_uuid_versions(first) == {5}
    assert uuid.uuid1().version == 1  # and uuid1 itself is left as it was


def test_ctrl_c_ends_the_server(gait_file: Path, tag: str) -> None:
    proc = subprocess.Popen(
        _cli(str(gait_file)), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        url = _first_line(proc)
        assert url.startswith("http://127.0.0.1:") and url.endswith("/static/")
        assert len(_servers(tag)) == 1
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    finally:
        _end(proc)
    assert proc.returncode == 0 and "Traceback" not in err, err


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("html", [False, True])
def test_a_signal_while_the_server_starts(
    gait_file: Path, tmp_path: Path, tag: str, sig: signal.Signals, html: bool
) -> None:
    """Signalled as soon as meshcat's server process exists (it has not printed its URL
    yet): the viewer ends with status 0 (130 for an unfinished --html), one line at
    most, its server ends with it and no page is left."""
    page = tmp_path / "v.html"
    proc = subprocess.Popen(
        _cli(str(gait_file), *(["--html", str(page)] if html else [])),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        deadline = time.monotonic() + 60
        while not _servers(tag) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.002)
        assert _servers(tag), "no meshcat server started"
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        _end(proc)
    assert proc.returncode == (130 if html else 0), err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 1, err
    assert not page.exists() and list(tmp_path.iterdir()) == []
    assert _await_no_tagged(tag) == {}


def test_open_calls_the_browser_in_process(
    gait_file: Path, tag: str, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    opened: list[str] = []

    def fake_open(url: str, new: int = 0) -> bool:
        opened.append(url)
        assert len(_servers(tag)) == 1
        raise KeyboardInterrupt  # as if Ctrl-C came while serving

    monkeypatch.setattr("webbrowser.open", fake_open)
    assert main([str(gait_file), "--open", "--steps", "1"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert opened == [first]
    assert _await_no_tagged(tag, 5.0) == {}


# -- in a real browser -------------------------------------------------------------------------


def test_live_session_in_chromium(gait_file: Path, tag: str) -> None:
    sync_playwright = _playwright()
    gait = Gait.read(gait_file)
    proc = subprocess.Popen(
        _cli(str(gait_file), "--steps", str(STEPS)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = _first_line(proc)
        assert url.startswith("http://127.0.0.1:"), url
        servers = _servers(tag)
        assert len(servers) == 1
        expected = _expected_poses(gait, 1, 30)
        with _browser(sync_playwright) as page:
            page.goto(url)
            page.wait_for_function(_READY, arg=len(expected), timeout=30_000)
            # It plays by itself...
            page.wait_for_function("() => viewer.animator.time > 0.05", timeout=10_000)
            # ...and the poses it shows are Pinocchio's (key 30 of step 1).
            key_time = float(gait.samples["t"][-1]) + float(gait.samples["t"][30])
            page.evaluate(_SEEK, key_time)
            got = page.evaluate(_POSES, sorted(expected))
            for name, pose in expected.items():
                page_pose = np.array(got[name]).reshape(4, 4).T  # three.js is column-major
                np.testing.assert_allclose(page_pose, pose, atol=2e-6, err_msg=name)
            t1, t2 = _shot_times(gait)
            page.evaluate(_SEEK, t1)
            first = page.screenshot()
            page.evaluate(_SEEK, t2)
            second = page.screenshot()
            _check_drawn_and_moving(first, second)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=20)
    finally:
        _end(proc)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert all(not Path(f"/proc/{pid}").exists() for pid in servers)


def test_html_export_in_chromium_offline(gait_file: Path, tmp_path: Path, tag: str) -> None:
    sync_playwright = _playwright()
    gait = Gait.read(gait_file)
    out = tmp_path / "walk.html"
    done = subprocess.run(
        _cli(str(gait_file), "--html", str(out), "--steps", str(STEPS)),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"wrote {out}"
    assert _tagged(tag) == {}  # the export's meshcat server has ended
    with _browser(sync_playwright) as page:
        requests: list[str] = []
        page.on("request", lambda r: requests.append(r.url))
        page.goto(out.as_uri())
        page.wait_for_function(_READY, arg=len(_expected_poses(gait, 0, 0)), timeout=30_000)
        page.wait_for_function("() => viewer.animator.time > 0.05", timeout=10_000)
        assert page.evaluate("() => viewer.animator.actions[0].repetitions") >= 1000
        t1, t2 = _shot_times(gait)
        page.evaluate(_SEEK, t1)
        first = page.screenshot()
        page.evaluate(_SEEK, t2)
        second = page.screenshot()
        _check_drawn_and_moving(first, second)
        offline = [u for u in requests if not u.startswith(("file:", "data:"))]
        assert not offline, offline


def test_screenshot_example_shows_the_biped_from_the_side(
    gait_file: Path, tmp_path: Path, tag: str
) -> None:
    _playwright()
    out = tmp_path / "viewer.png"
    script = Path(__file__).resolve().parents[1] / "examples" / "viewer_screenshot.py"
    done = subprocess.run(
        [
            sys.executable,
            str(script),
            str(gait_file),
            "--out",
            str(out),
            "--chromium",
            str(CHROMIUM),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    mask = _biped_mask(_pixels(out.read_bytes()))
    rows, cols = np.nonzero(mask)
    assert mask.sum() > 3000
    # Side on, the legs spread in x: edge-on they would be one thin vertical stroke.
    assert np.ptp(cols) > 100 and np.ptp(rows) > 250, (np.ptp(cols), np.ptp(rows))


# -- a reduced robot on its own body ----------------------------------------------------------


@pytest.mark.parametrize("live", [False, True])
def test_a_reduced_robot_walks_on_its_own_meshes_in_chromium(
    tmp_path: Path, tag: str, live: bool
) -> None:
    """``--robot human``'s gait: view (live, or --html) draws the whole human URDF with its meshes,
    and the page's pose of every mesh at a key frame of step 1 (the legs swapped) is
    Pinocchio's forward kinematics of the whole robot at the exported joint angles, the
    root upright with the stance hip at the 4-link hip (the human URDF is y-up, +x
    forward: its root frame turns onto the walk's x forward, z up)."""
    sync_playwright = _playwright()
    solved = subprocess.run(
        [
            sys.executable,
            "-m",
            "pinbiped.optimize",
            "--robot",
            "human",
            "--period",
            "0.55",
            "--step-length",
            "0.6",
            "--out",
            "o",
            "--quiet",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert solved.returncode in (0, 1), solved.stderr
    gait_json = tmp_path / "o" / "gait.json"
    gait = Gait.read(gait_json)
    period = float(gait.samples["t"][-1])
    page_file = tmp_path / "robot.html"
    done = subprocess.run(
        _cli(str(gait_json), "--html", str(page_file), "--steps", "2"),
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    export = tmp_path / "t.npz"
    exported = subprocess.run(
        [
            sys.executable,
            "-m",
            "pinbiped.export",
            str(gait_json),
            "--steps",
            "2",
            "--rate",
            repr(120 / period),
            "--out",
            str(export),
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert exported.returncode == 0, exported.stderr
    cols = dict(np.load(export))
    from pinbiped.robots import robot_urdf, robots_dir

    urdf = robot_urdf(gait.model["reduced_from"]["urdf"])
    model = pin.buildModelFromUrdf(str(urdf))
    geom = pin.buildGeomFromUrdf(
        model, str(urdf), pin.GeometryType.VISUAL, package_dirs=[str(robots_dir().parents[1])]
    )
    n = 120 + 30  # step 1, sample 30
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        if model.joints[j].nq == 1:
            q[model.joints[j].idx_q] = cols[f"q_{model.names[j]}"][n]
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    stance_hip = gait.model["reduced_from"]["other_leg"][0]  # step 1: the other leg stands
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # y-up -> z-up
    at = turn @ data.oMi[model.getJointId(stance_hip)].translation
    root = pin.SE3(turn, np.array([cols["hip_x"][n] - at[0], 0.0, cols["hip_z"][n] - at[2]]))
    expected = {}
    for g in geom.geometryObjects:
        pose = (root * data.oMi[g.parentJoint] * g.placement).homogeneous
        pose[:3, :3] = pose[:3, :3] @ np.diag(g.meshScale)
        expected[g.name] = pose
    server = None
    if live:
        server = subprocess.Popen(
            _cli(str(gait_json), "--steps", "2"),
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
    try:
        with _browser(sync_playwright) as page:
            page.goto(_first_line(server) if server is not None else page_file.as_uri())
            page.wait_for_function(_READY, arg=len(expected), timeout=60_000)
            page.evaluate(_SEEK, period + float(gait.samples["t"][30]))
            got = page.evaluate(_POSES, sorted(expected))
    finally:
        if server is not None:
            _end(server)
    for name, pose in expected.items():
        page_pose = np.array(got[name]).reshape(4, 4).T  # three.js is column-major
        np.testing.assert_allclose(page_pose, pose, atol=2e-6, err_msg=name)
