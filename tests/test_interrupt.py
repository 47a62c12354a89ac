"""Interrupted and failed runs leave the previous complete gait.json or nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pinbiped.gait import Gait
from pinbiped.optimize import main

# Runs the optimiser CLI with os.replace wrapped so that SIGTERM arrives in the
# middle of the atomic write: the temporary file is complete, the rename not done.
_TERM_DURING_WRITE = """
import os, signal, sys
import pinbiped.files as files
real_replace = os.replace
def replace(src, dst):
    os.kill(os.getpid(), signal.SIGTERM)
    real_replace(src, dst)
files.os.replace = replace
from pinbiped.optimize import main
sys.exit(main(sys.argv[1:]))
"""


# The same, SIGTERM arriving only as the file named by $TERM_AT is renamed into place.
_TERM_AT_RENAME = _TERM_DURING_WRITE.replace(
    "    os.kill(", "    if os.path.basename(dst) == os.environ['TERM_AT']:\n        os.kill("
)


def _previous(tmp_path: Path) -> tuple[Path, bytes]:
    out = tmp_path / "res"
    assert main(["--out", str(out), "--quiet"]) == 0
    return out, (out / "gait.json").read_bytes()


def test_sigterm_during_the_write_keeps_the_previous_file(tmp_path: Path) -> None:
    out, before = _previous(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", _TERM_DURING_WRITE, "--out", str(out), "--period", "0.5"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 130, proc.stderr
    assert "interrupted" in proc.stderr and "Traceback" not in proc.stderr
    assert (out / "gait.json").read_bytes() == before
    assert sorted(p.name for p in out.iterdir()) == ["gait.json"]  # no temporary file left


ROBOT = ["--robot", "bolt", "--period", "0.4", "--step-length", "0.156"]


@pytest.mark.parametrize(
    ("target", "extra"),
    [("gait.json", []), ("gait.html", ["--html"]), ("gait.json", ROBOT), ("bolt_drop.urdf", ROBOT)],
)
def test_a_signal_as_the_files_are_renamed_in_waits_for_them_all(
    tmp_path: Path, target: str, extra: list[str]
) -> None:
    """From the first rename of the run's files on (the --html page, gait.json, a robot's
    URDF, which gait.json names), a signal waits until all are renamed into place: then the
    run names them, with status 130."""
    out = tmp_path / "res"
    assert main(["--out", str(out), "--quiet", *extra]) == 0
    before = {p.name: p.stat().st_ino for p in out.iterdir()}
    proc = subprocess.run(
        [sys.executable, "-c", _TERM_AT_RENAME, "--out", str(out), *extra, "--period", "0.5"],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "TERM_AT": target},
    )
    assert proc.returncode == 130, proc.stderr
    assert "interrupted;" in proc.stderr and "written whole" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr
    after = {p.name: p.stat().st_ino for p in out.iterdir()}
    assert sorted(after) == sorted(before)  # no temporary file left
    assert all(after[name] != before[name] for name in after), (before, after)  # all renamed
    assert all(str(out / name) in proc.stderr for name in after), proc.stderr
    assert Gait.read(out / "gait.json").problem["period"] == 0.5


def test_an_ignored_sigint_stays_ignored_as_the_files_are_renamed_in(tmp_path: Path) -> None:
    """A run started with SIGINT ignored (as a background job of a shell without job
    control is) finishes though one arrives at gait.json's rename."""
    out = tmp_path / "res"
    proc = subprocess.run(
        [sys.executable, "-c", _TERM_AT_RENAME.replace("SIGTERM", "SIGINT"), "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "TERM_AT": "gait.json"},
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    assert proc.returncode == 0, proc.stderr
    assert "interrupted" not in proc.stderr and "wrote" in proc.stdout
    Gait.read(out / "gait.json")


def test_sigterm_at_any_time_leaves_a_complete_file_or_none(tmp_path: Path) -> None:
    out, before = _previous(tmp_path)
    # A slow case (uniform rods, T = 1.0 s: several hundred iterations), stopped midway.
    rod = Path(__file__).resolve().parent.parent / "urdf" / "biped4_rod.urdf"
    args = ["--out", str(out), "--urdf", str(rod), "--period", "1.0", "--quiet"]
    command = [sys.executable, "-m", "pinbiped.optimize", *args]
    proc = subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    time.sleep(5.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    # interrupted (or killed before Python ran pinbiped's first line), or, on a fast
    # machine, done: a signal after the write is ignored (cli._finished), not a -15
    assert proc.returncode in (130, -signal.SIGTERM, 0, 1), err
    assert sorted(p.name for p in out.iterdir()) == ["gait.json"]
    if proc.returncode == -signal.SIGTERM or "no gait.json written" in err or "nothing" in err:
        assert (out / "gait.json").read_bytes() == before  # "nothing written", "no gait.json"
    else:
        Gait.read(out / "gait.json")  # a complete file, new (or the previous one)


def test_a_signal_after_a_command_is_done_is_ignored(tmp_path: Path) -> None:
    """Once a command's main has returned (its files written), ``python -m`` ignores
    SIGINT and SIGTERM while Python exits: the start-up handler would otherwise say
    "nothing written" and exit 130, and the default one kill it (-15)."""
    (tmp_path / "sitecustomize.py").write_text(
        "import atexit, signal, sys\n"
        "atexit.register(lambda: sys.stderr.write(\n"
        "    f'ignored {[signal.getsignal(s) == signal.SIG_IGN for s in (2, 15)]}'\n"
        "))\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    command = [sys.executable, "-m", "pinbiped.make_urdf", str(tmp_path / "b.urdf"), "--quiet"]
    proc = subprocess.run(command, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.endswith("ignored [True, True]"), proc.stderr  # SIGINT, SIGTERM


def test_failed_write_leaves_the_previous_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out, before = _previous(tmp_path)

    def half_then_fail(self: Path, text: str, encoding: str | None = None) -> int:
        with open(self, "w", encoding=encoding) as fh:
            fh.write(text[: len(text) // 2])
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_text", half_then_fail)
    assert main(["--out", str(out), "--period", "0.5", "--quiet"]) == 2
    monkeypatch.undo()
    assert (out / "gait.json").read_bytes() == before
    assert sorted(p.name for p in out.iterdir()) == ["gait.json"]


def test_non_converged_run_says_so_and_suggests(tmp_path: Path, capsys) -> None:
    out = tmp_path / "res"
    assert main(["--out", str(out), "--max-iterations", "10"]) == 1
    text = capsys.readouterr().out
    assert "NOT converged" in text and "iteration limit (10)" in text and "try " in text
    doc = json.loads((out / "gait.json").read_text())
    assert doc["solver"]["success"] is False and doc["solver"]["status"] == 0
    assert "try " in doc["solver"]["message"]


_CTRL_C_IDLE_POOL = """
import os, signal, time
from pinbiped.processes import process_pool
for _ in range(20):
    with process_pool(2) as pool:
        pool.submit(abs, -1)  # the workers start now: the Ctrl-C may reach them booting
        try:
            os.killpg(0, signal.SIGINT)  # Ctrl-C in a terminal reaches the whole group
            time.sleep(5)
        except KeyboardInterrupt:
            print("parent interrupted")
"""


def test_ctrl_c_leaves_pool_workers_quiet() -> None:
    """Idle workers of a solve's or a sweep's pool print no KeyboardInterrupt traceback, and
    the pool's shutdown returns (a worker that the Ctrl-C ended while it held the task
    queue's lock left the other blocked on it, and shutdown waited for ever: about one
    pool in 200 before _WorkerPool.shutdown killed such workers)."""
    proc = subprocess.run(
        [sys.executable, "-c", _CTRL_C_IDLE_POOL],
        capture_output=True,
        text=True,
        timeout=60,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # if pytest runs as `&`
    )
    assert proc.stdout.split() == ["parent", "interrupted"] * 20, proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr


# simulate with SIGTERM raised in the middle of its walk, or of its (atomic) writes.
_TERM_SIMULATE = """
import os, signal, sys
import pinbiped.files as files
import pinbiped.simulate as sim
when = sys.argv.pop(1)
if when == "walk":
    real_walk = sim.walk
    def walk(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGTERM)
        return real_walk(*args, **kwargs)
    sim.walk = walk
else:
    real_replace = os.replace
    def replace(src, dst):
        os.kill(os.getpid(), signal.SIGTERM)
        real_replace(src, dst)
    files.os.replace = replace
sys.exit(sim.main(sys.argv[1:]))
"""


@pytest.mark.parametrize("when", ["walk", "write"])
def test_sigterm_in_simulate_keeps_the_previous_walk(tmp_path: Path, when: str) -> None:
    out, _ = _previous(tmp_path)
    gait = out / "gait.json"
    walk = tmp_path / "walk"
    from pinbiped.simulate import main as simulate

    assert (
        simulate([str(gait), "--steps", "2", "--no-return-map", "--out", str(walk), "--quiet"]) == 0
    )
    before = {p.name: p.read_bytes() for p in walk.iterdir()}
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            _TERM_SIMULATE,
            when,
            str(gait),
            "--steps",
            "3",
            "--no-return-map",
            "--html",
            "--out",
            str(walk),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 130, proc.stderr
    assert "interrupted" in proc.stderr and "Traceback" not in proc.stderr
    assert {p.name: p.read_bytes() for p in walk.iterdir()} == before  # no temporary file


def test_sigterm_while_optimize_writes_its_html_keeps_the_previous_files(tmp_path: Path) -> None:
    out, before = _previous(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-c", _TERM_DURING_WRITE, "--out", str(out), "--html"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 130, proc.stderr
    assert (out / "gait.json").read_bytes() == before
    assert sorted(p.name for p in out.iterdir()) == ["gait.json"]


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads /proc/PID/maps")
@pytest.mark.parametrize(("module", "status"), [("optimize", 130), ("simulate", 130), ("view", 0)])
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_a_command_starts(
    tmp_path: Path, module: str, status: int, sig: signal.Signals
) -> None:
    """While Python still imports NumPy, SciPy and Pinocchio (before main), a Ctrl-C or
    SIGTERM ends the command with its status and one line, nothing written."""
    args = {"optimize": [], "simulate": ["gait.json"], "view": ["gait.json"]}[module]
    out = [] if module == "view" else ["--out", str(tmp_path / "o")]
    proc = subprocess.Popen(
        [sys.executable, "-m", f"pinbiped.{module}", *args, *out],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    # Signal once NumPy is loaded: pinbiped's __init__ has installed its start-up handlers
    # (they come first) and SciPy and Pinocchio, imported after NumPy, take ~0.3-1 s more.
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and "_multiarray_umath" not in maps.read_text():
        time.sleep(0.005)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert "Traceback" not in err and len(err.strip().splitlines()) <= 1, err
    assert not (tmp_path / "o").exists()


# A command whose interruption a library turns into another error, as NumPy's comparison of
# structured arrays (inside np.unique(axis=0)) does when the KeyboardInterrupt arrives in it.
_CONVERTED = """
import os, signal, sys, time
from pinbiped.cli import command, report
from pinbiped.errors import InputError
@command("demo")
def main(argv=None):
    try:
        try:
            if sys.argv[1] == "signal":
                os.kill(os.getpid(), getattr(signal, sys.argv[2]))
                time.sleep(30)
            raise KeyboardInterrupt
        except KeyboardInterrupt:
            raise TypeError("Cannot compare structured arrays") from None
    except TypeError as exc:
        if sys.argv[3] == "report":  # as a command reports a bad input: exit status 2
            return report("demo", InputError(str(exc)))
        raise
sys.exit(main())
"""


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_an_interruption_a_library_turned_into_another_error_is_an_interruption(
    sig: str,
) -> None:
    """After a signal, any exception ends the command as the interruption it is: status 130
    and one line, no traceback. Without one, the same error is a traceback, as ever."""

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-c", _CONVERTED, *args],
            capture_output=True,
            text=True,
            timeout=60,
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        )

    line = "demo: interrupted (any file written is complete)"
    for how in ("raise", "report"):  # the error escapes, or the command reports it
        signalled = run("signal", sig, how)
        assert signalled.returncode == 130, signalled.stderr
        assert signalled.stderr.strip() == line
    unsignalled = run("none", sig, "raise")
    assert unsignalled.returncode == 1 and "TypeError" in unsignalled.stderr
    reported = run("none", sig, "report")
    assert reported.returncode == 2 and reported.stderr.startswith("demo: error: Cannot")


def test_a_command_runs_from_a_thread(tmp_path: Path) -> None:
    """Signal handlers are the main thread's: a script that calls a command's main from a
    worker thread gets the run (and the main thread's handlers untouched), not a ValueError."""
    import threading

    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    status: list[int] = []
    thread = threading.Thread(
        target=lambda: status.append(main(["--out", str(tmp_path / "o"), "--quiet"]))
    )
    thread.start()
    thread.join()
    assert status == [0]
    assert Gait.read(tmp_path / "o" / "gait.json").J > 0
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
