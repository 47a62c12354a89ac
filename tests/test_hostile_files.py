"""Hostile files and paths: each refused on one line with exit status 2, nothing written."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pinbiped.files import MAX_INPUT_BYTES

from .conftest import run_command as _run

DEEP = "[" * 100_000 + "]" * 100_000


@pytest.fixture(scope="module")
def gait_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("gait")
    assert _run("optimize", "--out", str(out), "--quiet", cwd=out).returncode == 0
    return out / "gait.json"


@pytest.fixture
def files(tmp_path: Path) -> Path:
    (tmp_path / "dangling").symlink_to(tmp_path / "nowhere" / "x")
    (tmp_path / "loop1").symlink_to(tmp_path / "loop2")
    (tmp_path / "loop2").symlink_to(tmp_path / "loop1")
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "deep.json").write_text(DEEP)
    with open(tmp_path / "huge.urdf", "wb") as fh:
        fh.truncate(MAX_INPUT_BYTES + 1)  # sparse: nothing is stored
    return tmp_path


CASES = [
    ("optimize", ["--out", "dangling"], "symlink to nowhere"),
    ("optimize", ["--out", "loop1"], "symlink to nowhere"),
    ("optimize", ["--out", "dangling/sub"], "symlink to nowhere"),
    ("optimize", ["--urdf", "fifo"], "not a regular file"),
    ("optimize", ["--urdf", "/dev/zero"], "not a regular file"),
    ("optimize", ["--urdf", "."], "not a regular file"),
    ("optimize", ["--urdf", "huge.urdf"], "bytes, over the"),
    ("simulate", ["fifo"], "not a regular file"),
    ("simulate", ["deep.json"], "nested too deeply"),
    ("view", ["deep.json", "--html", "v.html"], "nested too deeply"),
    ("view", ["{gait}", "--html", "dangling"], "symlink to nowhere"),
    ("passive", ["--guess", "fifo"], "not a regular file"),
    ("passive", ["--guess", "deep.json"], "nested too deeply"),
    ("make_urdf", ["x.urdf", "--params", "fifo"], "not a regular file"),
    ("make_urdf", ["x.urdf", "--params", "deep.json"], "nested too deeply"),
    ("make_urdf", ["loop1"], "symlink to nowhere"),
    ("optimize", ["--html", "out/gait.json"], "the run's own gait.json"),
    ("simulate", ["{gait}", "--html", "{gait}"], "the run's own gait.json"),
    ("simulate", ["{gait}", "--html", "out/walk.json"], "the run's own walk.json"),
    ("view", ["{gait}", "--html", "{gait}"], "the run's own gait.json"),
]
if Path("/proc/self").is_dir():
    CASES += [
        ("optimize", ["--out", "/proc/x"], "cannot write in /proc"),
        ("simulate", ["{gait}", "--out", "/proc/x"], "cannot write in /proc"),
        ("make_urdf", ["/proc/x.urdf"], "cannot write in /proc"),
        ("view", ["{gait}", "--html", "/proc/v.html"], "cannot write in /proc"),
    ]


@pytest.mark.parametrize(("module", "args", "words"), CASES)
def test_refused_on_one_line(
    files: Path, gait_file: Path, module: str, args: list[str], words: str
) -> None:
    before = sorted(p.name for p in files.iterdir())
    argv = [a.format(gait=gait_file) for a in args]
    if module in ("optimize", "simulate", "passive") and "--out" not in argv:
        argv += ["--out", "out"]
    proc = _run(module, *argv, "--quiet" if module != "view" else "--speed=1", cwd=files)
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert sorted(p.name for p in files.iterdir()) == before


@pytest.fixture
def full_disk(tmp_path: Path):  # type: ignore[no-untyped-def]
    """A 40 kB tmpfs: real "No space left on device" errors (root only)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=40k", "tmpfs", str(disk)])
    if mounted.returncode != 0:
        pytest.skip("tmpfs cannot be mounted here")
    yield disk
    subprocess.run(["umount", str(disk)], check=False)


@pytest.mark.parametrize(
    "argv",
    [
        ["optimize", "--out", "{disk}/o"],
        ["optimize", "--out", "{disk}/o", "--html"],
        ["optimize", "--period", "0.5,0.6", "--out", "{disk}/s"],
        ["simulate", "{gait}", "--steps", "2", "--out", "{disk}/w"],
    ],
)
def test_a_full_disk_is_one_line_and_leaves_nothing(
    full_disk: Path, gait_file: Path, argv: list[str]
) -> None:
    args = [a.format(disk=full_disk, gait=gait_file) for a in argv]
    proc = _run(args[0], *args[1:], "--quiet", cwd=full_disk.parent)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert "No space left on device" in err and len(err.splitlines()) == 1, err
    assert ".json." not in err  # the destination is named, not a temporary file
    assert list(full_disk.iterdir()) == []


def _limited() -> None:  # in the child: 3 GiB of address space, as a watchdog would allow
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))


UNBOUNDED = [
    ("optimize", ["--period", "1e9"], "outside the 0.05-20 s"),
    ("optimize", ["--period", "1e-9"], "outside the 0.05-20 s"),
    ("optimize", ["--period", "free", "--period-bounds", "1e-9", "2e-9"], "outside the"),
    ("optimize", ["--period", "0.4:1.0:1e-9"], "over the 1000 a sweep takes"),
    ("optimize", ["--period", "0.4:1.0:1e-5"], "over the 1000 a sweep takes"),
    ("optimize", ["--segments", "1000"], "from 1 to 16"),
    ("optimize", ["--period", "0.5,0.6", "--workers", "10000"], "cores"),
    ("optimize", ["--weights", "0", "1", "0", "0", "--lock-knee", "stance"], "nothing is left"),
    ("simulate", ["{gait}", "--steps", "100000000"], "from 1 to 10000"),
    ("simulate", ["{gait}", "--control", "feedback", "--kp", "inf"], "at most 1e+06"),
    ("simulate", ["{gait}", "--perturb", "1e300,0,0,0"], "±100 rad/s"),
    ("view", ["{gait}", "--steps", "1000000000", "--html", "v.html"], "at most 1000"),
    ("passive", ["--guess=-0.2,-0.2,3.4,3.4,1e9,1e9,1,1"], "±100 rad/s"),
]


@pytest.mark.parametrize(("module", "args", "words"), UNBOUNDED)
def test_unbounded_work_is_refused_before_it_starts(
    tmp_path: Path, gait_file: Path, module: str, args: list[str], words: str
) -> None:
    """Small inputs that would ask for unbounded time or memory: refused up front, even
    with the address space limited."""
    argv = [a.format(gait=gait_file) for a in args]
    if module != "view":
        argv += ["--out", "out"]
    proc = subprocess.run(
        [sys.executable, "-m", f"pinbiped.{module}", *argv],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=_limited,
    )
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert list(tmp_path.iterdir()) == []


def _set(doc: dict, path: str, value: object) -> None:  # type: ignore[type-arg]
    *keys, last = path.split(".")
    for key in keys:
        doc = doc[key]
    doc[last] = value


MALFORMED = [
    ("problem.weights", ["1", "1", "1", "1"], "problem.weights"),
    ("problem.weights", [1, 1, 1], "problem.weights"),
    ("problem.period_bounds", "0.3 1.5", "problem.period_bounds"),
    ("problem.period_bounds", [0.3], "problem.period_bounds"),
    ("problem.clearance", "maybe", "problem.clearance"),
    ("problem.objective", "speed", "problem.objective"),
    ("solver.iterations", "many", "solver.iterations"),
    ("solver.success", 1, "solver.success"),
    ("solver.iterations", True, "solver.iterations"),
    ("knots.t", ["0", "0.6"], "knots.t"),
    ("samples.theta", [["0.1", 0, 0, 0]], "samples.theta"),
    ("model.tolerances", {"axis": "1e-4", "mirror": 1e-3}, "model.tolerances.axis"),
    ("model.tolerances", {"axis": 1.0, "mirror": 1e-3}, "axis tolerance must be"),
    ("model.tolerances", [1e-4, 1e-3], "model.tolerances"),
    ("model.adjustments", [{"what": 1, "amount": 0, "unit": "rad"}], "model.adjustments"),
    ("model.adjustments", [{"what": "x", "amount": float("nan"), "unit": "rad"}], "adjustments"),
]


@pytest.mark.parametrize(("where", "value", "words"), MALFORMED)
@pytest.mark.parametrize("module", ["simulate", "view"])
def test_a_malformed_gait_file_is_refused(
    tmp_path: Path, gait_file: Path, module: str, where: str, value: object, words: str
) -> None:
    import json

    doc = json.loads(gait_file.read_text())
    _set(doc, where, value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    args = [str(bad), "--html", str(tmp_path / "v.html")] if module == "view" else [str(bad)]
    proc = _run(
        module, *args, *(["--out", str(tmp_path / "w")] if module != "view" else []), cwd=tmp_path
    )
    assert proc.returncode == 2, proc.stderr
    assert words in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


def test_simulate_refuses_a_gait_of_another_model(tmp_path: Path, gait_file: Path) -> None:
    """The rod model (the same lengths, other inertias) swapped in under the gait's URDF."""
    import json

    doc = json.loads(gait_file.read_text())
    rods = Path(__file__).resolve().parents[1] / "urdf" / "biped4_rod.urdf"
    doc["model"]["urdf"] = str(rods)
    swapped = tmp_path / "swapped.json"
    swapped.write_text(json.dumps(doc))
    proc = _run("simulate", str(swapped), "--out", str(tmp_path / "w"), cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert "inertia" in proc.stderr and "differs from the gait's" in proc.stderr


@pytest.mark.parametrize(
    "params",
    [
        {"thigh": {"length": "0.45"}},
        {"hip_mass": "2"},
        {"shank": {"mass": True}},
        {"name": 5},
    ],
)
def test_make_urdf_params_are_strict(tmp_path: Path, params: dict) -> None:  # type: ignore[type-arg]
    import json

    (tmp_path / "p.json").write_text(json.dumps(params))
    proc = _run("make_urdf", "x.urdf", "--params", "p.json", cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.urdf").exists()


def test_a_mimic_joint_is_refused(tmp_path: Path) -> None:
    urdf = (Path(__file__).resolve().parents[1] / "urdf" / "biped4.urdf").read_text()
    tag = '<joint name="swing_knee" type="revolute">'
    assert tag in urdf
    (tmp_path / "m.urdf").write_text(urdf.replace(tag, tag + '<mimic joint="stance_knee"/>'))
    proc = _run("optimize", "--urdf", "m.urdf", "--out", "o", cwd=tmp_path)
    assert proc.returncode == 2 and "<mimic>" in proc.stderr, proc.stderr


@pytest.mark.parametrize(
    ("file", "name"),
    [("my legs.urdf", "my_legs"), ("3legs.urdf", "biped_3legs"), ("a.b.urdf", "a.b")],
)
def test_make_urdf_names_the_robot_after_its_file(tmp_path: Path, file: str, name: str) -> None:
    proc = _run("make_urdf", file, "--quiet", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert f'<robot name="{name}">' in (tmp_path / file).read_text()


@pytest.fixture
def immutable_gait(tmp_path: Path, gait_file: Path):  # type: ignore[no-untyped-def]
    """A previous run's ``out/gait.json`` that cannot be replaced (chattr +i; root only)."""
    out = tmp_path / "out"
    out.mkdir()
    old = out / "gait.json"
    shutil.copy(gait_file, old)
    if os.geteuid() != 0 or shutil.which("chattr") is None:
        pytest.skip("chattr +i needs root")
    if subprocess.run(["chattr", "+i", str(old)], capture_output=True).returncode != 0:
        pytest.skip("this file system has no immutable attribute")
    yield old
    subprocess.run(["chattr", "-i", str(old)], check=False)


def test_an_immutable_previous_gait_is_kept_and_named(immutable_gait: Path) -> None:
    before = immutable_gait.read_bytes()
    proc = _run("optimize", "--out", "out", "--quiet", cwd=immutable_gait.parents[1])
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert f"cannot write {immutable_gait.relative_to(immutable_gait.parents[1])}" in err, err
    assert "Operation not permitted" in err and len(err.splitlines()) == 1, err
    assert immutable_gait.read_bytes() == before
    assert sorted(p.name for p in immutable_gait.parent.iterdir()) == ["gait.json"]


# -- the new surface of issue 17: whole-robot reductions, the export, the robot viewer -------


def _robots() -> Path:
    from pinbiped.robots import robots_dir

    return robots_dir()


_TALOS_LEGS = [",".join(f"leg_{side}_{k}_joint" for k in (3, 4, 5)) for side in ("left", "right")]


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--leg", "leg_left_3_joint,leg_left_3_joint"], "given twice"),
        (["--leg", _TALOS_LEGS[0], "--other-leg", _TALOS_LEGS[0]], "shares joints with --leg"),
        (["--leg", _TALOS_LEGS[0], "--sole-depth", "inf"], "--sole-depth must be a finite"),
        (["--leg", _TALOS_LEGS[0], "--sole-depth", "-0.1"], "--sole-depth must be a finite"),
        (["--leg", _TALOS_LEGS[0], "--posture", "leg_left_1_joint"], "expected JOINT=RADIANS"),
    ],
)
def test_bad_reductions_are_one_line(tmp_path: Path, args: list[str], words: str) -> None:
    urdf = str(_robots() / "talos_data" / "robots" / "talos_reduced.urdf")
    proc = _run("optimize", "--urdf", urdf, *args, "--out", "o", "--quiet", cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_four_link_urdf_is_not_a_whole_robot(tmp_path: Path) -> None:
    from pinbiped import shipped_urdf

    proc = _run(
        "optimize",
        "--urdf",
        str(shipped_urdf()),
        "--leg",
        "stance_knee,hip",
        "--out",
        "o",
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert "not apart in the plane" in proc.stderr


@pytest.mark.parametrize("kind", ["prismatic", "continuous"])
def test_a_leg_joint_that_is_not_revolute_is_refused(tmp_path: Path, kind: str) -> None:
    text = (_robots() / "bolt_description" / "robots" / "bolt.urdf").read_text()
    urdf = tmp_path / "bolt.urdf"
    urdf.write_text(text.replace('name="FL_KFE" type="revolute"', f'name="FL_KFE" type="{kind}"'))
    proc = _run(
        "optimize", "--urdf", str(urdf), "--leg", "FL_HFE,FL_KFE", "--out", "o", cwd=tmp_path
    )
    assert proc.returncode == 2 and "no revolute joint 'FL_KFE'" in proc.stderr, proc.stderr
    assert not (tmp_path / "o").exists()


@pytest.fixture(scope="module")
def bolt_gait(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bolt")
    assert (
        _run("optimize", "--robot", "bolt", "--out", str(out), "--quiet", cwd=out).returncode == 0
    )
    return out / "gait.json"


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"urdf": 5}, "reduction record's urdf is malformed"),
        ({"posture": [1, 2]}, "reduction record's posture is malformed"),
        ({"sole_depth": "deep"}, "reduction record's sole_depth is malformed"),
        ({"leg": ["FL_HFE"]}, "reduction record's leg is malformed"),
        ({"end_frame": 7}, "reduction record's end_frame is malformed"),
        ({"trunk": "float"}, "reduction record's trunk is malformed"),
    ],
)
@pytest.mark.parametrize("module", ["export", "view"])
def test_a_malformed_reduction_record_is_refused(
    bolt_gait: Path,
    tmp_path: Path,
    module: str,
    change: dict,
    words: str,  # type: ignore[type-arg]
) -> None:
    import json

    for name in ("gait.json", "bolt_drop.urdf"):
        shutil.copy(bolt_gait.parent / name, tmp_path / name)
    doc = json.loads((tmp_path / "gait.json").read_text())
    doc["model"]["reduced_from"] |= change
    doc["model"]["urdf"] = str(tmp_path / "bolt_drop.urdf")
    (tmp_path / "gait.json").write_text(json.dumps(doc))
    before = sorted(p.name for p in tmp_path.iterdir())
    out = ["--out", str(tmp_path / "x.npz")] if module == "export" else ["--html", "x.html"]
    proc = _run(module, str(tmp_path / "gait.json"), *out, cwd=tmp_path)
    assert proc.returncode == 2 and words in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_reduction_record_that_is_not_the_urdfs_is_refused(
    bolt_gait: Path, tmp_path: Path
) -> None:
    import json

    for name in ("gait.json", "bolt_drop.urdf"):
        shutil.copy(bolt_gait.parent / name, tmp_path / name)
    doc = json.loads((tmp_path / "gait.json").read_text())
    doc["model"]["reduced_from"]["sole_depth"] = 0.02
    doc["model"]["urdf"] = str(tmp_path / "bolt_drop.urdf")
    (tmp_path / "gait.json").write_text(json.dumps(doc))
    for module, out in (("export", ["--out", "x.csv"]), ("view", ["--html", "x.html"])):
        proc = _run(module, str(tmp_path / "gait.json"), *out, cwd=tmp_path)
        assert proc.returncode == 2 and "is not the gait's model.reduced_from" in proc.stderr
        assert not (tmp_path / out[1]).exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["view", "{gait}", "--html", "{urdf}"],
        ["export", "{gait}", "--out", "{urdf}", "--format", "npz"],
        ["optimize", "--robot", "bolt", "--out", "{dir}", "--html", "{urdf}"],
    ],
)
def test_an_output_never_replaces_the_gaits_urdf(
    bolt_gait: Path, tmp_path: Path, argv: list[str]
) -> None:
    for name in ("gait.json", "bolt_drop.urdf"):
        shutil.copy(bolt_gait.parent / name, tmp_path / name)
    urdf = tmp_path / "bolt_drop.urdf"
    before = urdf.read_bytes()
    args = [a.format(gait=tmp_path / "gait.json", urdf=urdf, dir=tmp_path) for a in argv]
    proc = _run(args[0], *args[1:], cwd=tmp_path)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert urdf.read_bytes() == before


def test_a_robots_urdf_is_written_only_with_its_gait(tmp_path: Path) -> None:
    """Refused after the reduction (an unreachable Dask scheduler): no folder, no URDF; an
    interrupted solve keeps the previous URDF that the previous gait.json names."""
    proc = _run(
        "optimize",
        "--robot",
        "bolt",
        "--period",
        "0.5,0.6",
        "--dask",
        "tcp://127.0.0.1:1",
        "--out",
        "fresh",
        "--quiet",
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and not (tmp_path / "fresh").exists(), proc.stderr
    assert (
        _run("optimize", "--robot", "bolt", "--out", "o", "--quiet", cwd=tmp_path).returncode == 0
    )
    before = {p.name: p.read_bytes() for p in (tmp_path / "o").iterdir()}
    script = (
        "import sys, pinbiped.optimize as o\n"
        "def stop(*a, **k): raise KeyboardInterrupt\n"
        "o.solve_problem = stop\n"
        "sys.exit(o.main(sys.argv[1:]))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", script, "--robot", "bolt", "--trunk", "lump", "--out", "o"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 130, run.stderr
    assert "bolt_lump.urdf" not in {p.name for p in (tmp_path / "o").iterdir()}
    assert {p.name: p.read_bytes() for p in (tmp_path / "o").iterdir()} == before


@pytest.mark.parametrize("speed", ["1e-300", "1e9"])
def test_an_absurd_playback_speed_is_refused(tmp_path: Path, gait_file: Path, speed: str) -> None:
    proc = _run("view", str(gait_file), "--speed", speed, "--html", "v.html", cwd=tmp_path)
    assert proc.returncode == 2 and f"--speed {float(speed):g}: expected" in proc.stderr
    assert list(tmp_path.iterdir()) == []
