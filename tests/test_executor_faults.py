"""Executors that fail: an unreachable or lost Dask scheduler, a killed pool worker or start
worker, a killed parent. Each ends in one line and keeps what was finished; no worker
outlives its parent."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

import pinbiped.processes
import pinbiped.solver
import pinbiped.sweep
from pinbiped.optimize import main

PERIODS = "0.5:0.8:0.1"


def _refused_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_unreachable_dask_is_one_line_within_the_timeout(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(pinbiped.sweep, "DASK_CONNECT_TIMEOUT", 1.0)
    start = time.perf_counter()
    out = tmp_path / "o"
    address = f"tcp://127.0.0.1:{_refused_port()}"
    assert main(["--period", "0.5,0.6", "--dask", address, "--out", str(out)]) == 2
    assert time.perf_counter() - start < 20
    err = capsys.readouterr().err.strip()
    assert "no Dask scheduler there" in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_a_server_that_is_not_dask_is_one_line(tmp_path: Path, capsys) -> None:
    """What answers is not Dask's protocol (garbage, a huge message length): refused."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def answer() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            conn.sendall(b"\xff" * 64)

    threading.Thread(target=answer, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    try:
        code = main(["--period", "0.5,0.6", "--dask", address, "--out", str(tmp_path / "o")])
    finally:
        server.close()
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert f"--dask {address}" in err and len(err.splitlines()) == 1


def _dies_at_07(urdf, options, starts, maxiter=3000, tolerances=None):  # type: ignore[no-untyped-def]
    if options.period == pytest.approx(0.7):
        os.kill(os.getpid(), signal.SIGKILL)
    return _SOLVE_POINT(urdf, options, starts, maxiter, tolerances)


_SOLVE_POINT = pinbiped.sweep.solve_point


def _kept_and_missing(out: Path) -> tuple[list[float], list[float]]:
    doc = json.loads((out / "sweep.json").read_text())
    for run in doc["runs"]:
        assert (out / run["gait"]).is_file()
    return [r["period"] for r in doc["runs"]], [m["period"] for m in doc["missing"]]


def test_a_killed_pool_worker_keeps_the_finished_points(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGKILL of the worker solving T = 0.7 s: one line, exit 1, the others kept."""
    monkeypatch.setattr(pinbiped.sweep, "solve_point", _dies_at_07)  # forked workers see it
    out = tmp_path / "o"
    code = main(["--period", PERIODS, "--workers", "2", "--out", str(out), "--quiet"])
    assert code == 1
    err = capsys.readouterr().err.strip()
    assert "a worker process died" in err and len(err.splitlines()) == 1, err
    kept, missing = _kept_and_missing(out)
    assert 0.7 in missing and sorted(kept + missing) == pytest.approx([0.5, 0.6, 0.7, 0.8])


def _start_dies(urdf, options, x0, maxiter, tolerances):  # type: ignore[no-untyped-def]
    if x0 is not None or options.row_scale != 1.0:  # a restart: a random start or a path
        os.kill(os.getpid(), signal.SIGKILL)
    return _SOLVE_START(urdf, options, x0, maxiter, tolerances)


_SOLVE_START = pinbiped.solver._solve_start


def test_a_killed_restart_worker_is_one_line(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(pinbiped.solver, "_solve_start", _start_dies)
    out = tmp_path / "o"
    assert main(["--restarts", "2", "--workers", "2", "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert "a worker process died" in err and len(err.splitlines()) == 1, err
    assert not (out / "gait.json").exists()


_TEST_PROCESS = os.getpid()


def _other_start_dies(*args, **kwargs):  # type: ignore[no-untyped-def]
    assert os.getpid() != _TEST_PROCESS, "an other start was solved in the test's process"
    os.kill(os.getpid(), signal.SIGKILL)


def test_a_killed_start_worker_of_one_gait_is_one_line(
    tmp_path: Path, capsys, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A worker solving one of a gait's other starts (here the raised weights of a zero
    weight) killed: one line, exit 1, no file."""
    monkeypatch.setattr(pinbiped.solver, "free_cores", lambda: 2)  # as a lone process has
    monkeypatch.setattr(pinbiped.solver, "_other_start", _other_start_dies)
    out = tmp_path / "o"
    argv = ["--weights", "0", "1", "1", "1", "--period", "0.5", "--out", str(out), "--quiet"]
    assert main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert "a worker process died" in err and len(err.splitlines()) == 1, err
    assert not (out / "gait.json").exists()
    assert pinbiped.processes._TASKS == ()  # the tasks are not kept past the map


def test_forked_map_keeps_the_order_and_forks_only_when_it_may() -> None:
    """Results in task order from other processes (closures need not be picklable); in
    this process with one worker or beside another thread (free_cores is 1 there)."""
    from pinbiped.processes import forked_map, free_cores

    here = os.getpid()
    tasks = [lambda k=k: (k, os.getpid()) for k in range(5)]
    results = forked_map(tasks, 2)
    assert [k for k, _ in results] == list(range(5))
    assert all(pid != here for _, pid in results)
    assert all(pid == here for _, pid in forked_map(tasks, 1))
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert free_cores() == 1
    finally:
        stop.set()
        other.join()


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except FileNotFoundError:
        return False


def _children(pid: int) -> list[int]:
    return [int(k) for k in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]


def _still_alive(pids: list[int], wait: float = 10.0) -> list[int]:
    """Those of ``pids`` still running after up to ``wait`` seconds."""
    deadline = time.monotonic() + wait
    while any(_alive(p) for p in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    return [p for p in pids if _alive(p)]


class _Future:
    """A stand-in future: its result, or what fetching it raises."""

    def __init__(self, result: object = None, raises: BaseException | None = None) -> None:
        self._result, self._raises = result, raises

    def done(self) -> bool:
        return True

    def cancelled(self) -> bool:
        return False

    def exception(self) -> BaseException | None:
        return None

    def result(self) -> object:
        if self._raises is not None:
            raise self._raises
        return self._result


def test_a_future_cancelled_while_the_lost_sweep_salvages_is_not_kept() -> None:
    """The race a fresh-clone CI hit: a Dask client cancels its futures as it notices the
    lost scheduler, so a future found finished (and not cancelled) may raise a cancellation
    when its result is fetched. The point is not kept; the sweep is still lost, in one line."""
    from concurrent.futures import CancelledError

    point = SimpleNamespace(name="a point")
    futures = iter(
        [
            _Future(point),
            _Future(raises=OSError("Stream is closed")),  # the lost connection
            _Future(raises=CancelledError("scheduler-connection-lost")),  # the race
            _Future(point),
        ]
    )

    class Executor:
        def submit(self, fn: object, *job: object) -> _Future:
            return next(futures)

    with pytest.raises(pinbiped.sweep._LostError) as lost:
        pinbiped.sweep._map(Executor(), print, [()] * 4, pinbiped.sweep._Progress(quiet=True))
    assert lost.value.done == [point, None, None, point]
    assert lost.value.reason == "the executor failed mid-sweep (OSError: Stream is closed)"


def test_a_job_finished_after_the_lost_one_reaches_the_finished_callback() -> None:
    """An atlas writes each cell from ``finished``: a job that had finished behind the
    first lost result is salvaged and passed to it too, so the resume keeps its cell
    (it was kept in memory alone, and solved again on resume)."""
    first, behind = SimpleNamespace(name="first"), SimpleNamespace(name="behind")
    futures = iter([_Future(first), _Future(raises=OSError("Stream is closed")), _Future(behind)])

    class Executor:
        def submit(self, fn: object, *job: object) -> _Future:
            return next(futures)

    seen: list[tuple[int, object]] = []
    with pytest.raises(pinbiped.sweep._LostError) as lost:
        pinbiped.sweep._map(
            Executor(),
            print,
            [()] * 3,
            pinbiped.sweep._Progress(quiet=True),
            lambda k, point: seen.append((k, point)),
        )
    assert seen == [(0, first), (2, behind)]
    assert lost.value.done == [first, None, behind]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_pool_workers_die_with_their_parent(tmp_path: Path) -> None:
    run = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pinbiped.optimize",
            "--period",
            "0.5:1.2:0.1",
            "--workers",
            "2",
            "--out",
            str(tmp_path / "o"),
            "--quiet",
        ],
        start_new_session=True,
    )
    kids: list[int] = []
    deadline = time.monotonic() + 60
    while len(kids) < 2 and time.monotonic() < deadline:
        kids = _children(run.pid)
        time.sleep(0.02)
    assert len(kids) == 2, "the pool did not start"
    run.kill()
    run.wait()
    assert not _still_alive(kids)


# Forks two workers that mark that they run, then sleep; SIGTERM, as the CLI, interrupts.
_SLEEPING_WORKERS = """
import pathlib, sys, time
from pinbiped.cli import interruptible
from pinbiped.processes import forked_map
def task(name):
    pathlib.Path(sys.argv[1], name).touch()
    time.sleep(300)
with interruptible():
    try:
        forked_map([lambda: task("a"), lambda: task("b")], 2)
    except KeyboardInterrupt:
        sys.exit(130)
"""


def test_an_interrupted_parent_does_not_wait_for_its_forked_workers(tmp_path: Path) -> None:
    """A SIGTERM to the parent alone (not its process group) ends forked_map at once: its
    workers are killed, not waited for (their tasks would take 300 s)."""
    run = subprocess.Popen(
        [sys.executable, "-c", _SLEEPING_WORKERS, str(tmp_path)], start_new_session=True
    )
    deadline = time.monotonic() + 60
    while len(list(tmp_path.iterdir())) < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    kids = _children(run.pid)
    assert len(list(tmp_path.iterdir())) == 2 and kids, "the workers did not start"
    run.send_signal(signal.SIGTERM)
    assert run.wait(timeout=120) == 130  # a hang guard: waiting for the tasks takes 300 s
    assert not _still_alive(kids)


def _points_in_memory(dask_scheduler) -> int:  # type: ignore[no-untyped-def]
    return sum(
        ts.state == "memory" and ts.key.startswith("solve_point")
        for ts in dask_scheduler.tasks.values()
    )


def test_a_lost_dask_scheduler_keeps_the_finished_points(tmp_path: Path) -> None:
    """A real scheduler and worker; the scheduler is killed while the sweep runs."""
    pytest.importorskip("distributed")
    port = _refused_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    scheduler = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "distributed.cli.dask_scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-dashboard",
        ],
        **quiet,  # type: ignore[call-overload]
    )
    worker = None
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", port)) == 0:
                    break
            time.sleep(0.1)
        worker = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "distributed.cli.dask_worker",
                address,
                "--nworkers",
                "1",
                "--nthreads",
                "1",
                "--no-dashboard",
            ],
            **quiet,  # type: ignore[call-overload]
        )
        out = tmp_path / "o"
        run = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "pinbiped.optimize",
                "--period",
                "0.5:1.2:0.05",  # 15 points of 3 starts each on one worker: ~20-60 s
                "--restarts",
                "2",
                "--dask",
                address,
                "--out",
                str(out),
                "--quiet",
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        from distributed import Client

        # Until two points are solved: the sweep has then fetched the first (with one, the
        # scheduler could be killed while the sweep's client was still fetching it).
        with Client(address, timeout=30) as watch:
            while run.poll() is None and watch.run_on_scheduler(_points_in_memory) < 2:
                time.sleep(0.1)
        os.killpg(scheduler.pid, signal.SIGKILL)
        _, err = run.communicate(timeout=120)
    finally:
        for proc in (scheduler, worker):
            if proc is not None and proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
    assert run.returncode == 1, err
    assert "the connection to the Dask scheduler was lost" in err, err
    assert len(err.strip().splitlines()) == 1, err
    kept, missing = _kept_and_missing(out)
    assert kept and missing and len(kept) + len(missing) == 15


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_the_viewers_server_dies_with_a_killed_view(tmp_path: Path) -> None:
    pytest.importorskip("meshcat")
    out = tmp_path / "o"
    assert main(["--out", str(out), "--quiet"]) == 0
    view = subprocess.Popen(
        [sys.executable, "-m", "pinbiped.view", str(out / "gait.json")],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert view.stdout is not None and view.stdout.readline().startswith("http")
        servers = _children(view.pid)
        assert servers, "no meshcat server child"
    finally:
        view.kill()
        view.wait()
    assert not _still_alive(servers)
