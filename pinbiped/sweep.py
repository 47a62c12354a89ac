"""Sweeps: one optimal gait per (period, knee lock), each the lowest objective found.

Every point is solved from the default start and ``restarts`` seeded random
perturbations of it, then re-solved from its neighbours' optima (the
neighbour's knots rescaled in time to this period) and from the optima of
the other knee locks at the same period, until no point improves.
Jobs are deterministic (fixed seeds, one process each), so the results do
not depend on the executor: inline, a local process pool, or Dask.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import BrokenExecutor, CancelledError, Executor
from contextlib import contextmanager, suppress
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

from .adjustments import Tolerances
from .errors import ExecutorError, InputError
from .files import write_json
from .gait import Gait, SolverInfo
from .model import Biped
from .problem import LOCK_MODES, GaitOptions, GaitProblem
from .processes import process_pool
from .simulate import confirm_plan
from .solver import improves

__all__ = ["SweepPoint", "executor_for", "parse_locks", "parse_periods", "run_sweep"]


MAX_SWEEP_POINTS = 1000  # periods in one sweep (each a solve of ~0.1-10 s)


def parse_periods(text: str) -> list[float]:
    """``0.4:1.0:0.05`` (start:stop:step, inclusive) or ``0.5,0.6`` or ``0.6`` [s]."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if not step > 0 or stop < start:
                raise ValueError
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            if n > MAX_SWEEP_POINTS:
                raise InputError(
                    f"--period {text!r}: {n} periods, over the {MAX_SWEEP_POINTS} a sweep takes"
                )
            values = [round(start + k * step, 12) for k in range(n)]
        else:
            if text.count(",") >= MAX_SWEEP_POINTS:
                raise InputError(
                    f"--period: more than the {MAX_SWEEP_POINTS} periods a sweep takes"
                )
            values = [float(v) for v in text.split(",")]
    except (ValueError, OverflowError):
        raise InputError(
            f"--period {text!r}: expected seconds as S, S1,S2,... or START:STOP:STEP "
            "with STEP > 0 and STOP >= START"
        ) from None
    if not values or not all(np.isfinite(v) and v > 0 for v in values):
        raise InputError(f"--period {text!r}: periods must be positive numbers of seconds")
    return sorted(set(values))


def parse_locks(text: str) -> list[str]:
    """``none``, ``stance``, ``both`` or a comma list of them."""
    locks = [v.strip() for v in text.split(",")]
    bad = [v for v in locks if v not in LOCK_MODES]
    if bad:
        raise InputError(f"--lock-knee {text!r}: choose from {', '.join(LOCK_MODES)}")
    return list(dict.fromkeys(locks))


@dataclass(frozen=True)
class SweepPoint:
    """One solved point of a sweep."""

    options: GaitOptions
    J: float  # Eq. (7) [N² m² s]
    objective: float  # the minimised one: J, mechanical work [J] or cost of transport [-]
    info: SolverInfo
    knots: np.ndarray
    start: str  # which start gave this optimum

    @property
    def success(self) -> bool:
        """Whether its solve converged (``info.success``)."""
        return self.info.success

    @property
    def name(self) -> str:
        """The folder name of its run, e.g. ``T0.600_none``."""
        return f"T{self.options.period:.3f}_{self.options.lock_knee}"


def _rescaled(knots: np.ndarray, old_period: float, new_period: float) -> np.ndarray:
    """The same path in time scaled to a new period: θ^(k) scaled by (T_old / T_new)^k."""
    factor = (old_period / new_period) ** np.arange(knots.shape[1])
    return knots * factor[None, :, None]


def solve_point(
    urdf: str,
    options: GaitOptions,
    starts: Sequence[tuple[str, np.ndarray | None]],
    maxiter: int = 3000,
    tolerances: Tolerances | None = None,
) -> SweepPoint:
    """Solve from each start (knots, or None for the default); keep the lowest objective that
    converged (or, if none did, the first start's). The model is loaded from ``urdf`` with
    ``tolerances`` (see :class:`~pinbiped.model.Biped`)."""
    from .solver import solve_problem

    problem = GaitProblem(Biped.from_urdf(urdf, tolerances), options)
    best: SweepPoint | None = None
    for label, knots in starts:
        x0 = None if knots is None else problem.x_from_knots(knots)
        sol = solve_problem(problem, x0, maxiter=maxiter)
        solved = replace(options, ground_rows=sol.problem.options.ground_rows)
        point = SweepPoint(solved, sol.J, sol.objective, sol.info, problem.knots(sol.x), label)
        if best is None or improves(point.success, point.objective, best.success, best.objective):
            best = point
    assert best is not None
    return best


def _first_starts(biped: Biped, options: GaitOptions, restarts: int) -> list[tuple[str, Any]]:
    problem = GaitProblem(biped, options)
    starts: list[tuple[str, Any]] = [("default", None)]
    for k, x in enumerate(problem.random_starts(restarts)):
        starts.append((f"restart {k + 1}", problem.knots(x)))
    return starts


class _Progress:
    """A bar per phase (the first solves, then each round of re-solves), on a terminal only.

    A phase's total is known when it starts, so no bar ever goes backwards.
    """

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet or not sys.stderr.isatty()
        self.start = time.perf_counter()
        self.label, self.total, self.done = "", 0, 0

    def phase(self, label: str, total: int) -> None:
        if self.total and not self.quiet:
            sys.stderr.write("\n")
        self.label, self.total, self.done = label, total, 0

    def tick(self, what: str) -> None:
        self.done += 1
        if self.quiet:
            return
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        secs = time.perf_counter() - self.start
        sys.stderr.write(
            f"\r{self.label:<18} [{'#' * filled}{'.' * (width - filled)}] "
            f"{self.done}/{self.total} {what:<16} {secs:6.1f} s"
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.total and not self.quiet:
            sys.stderr.write("\n")


DASK_CONNECT_TIMEOUT = 5.0  # s: an unreachable --dask scheduler is reported after this
# What a lost executor raises from a job's future: a killed pool worker (BrokenExecutor),
# a lost Dask scheduler (FutureCancelledError, a CancelledError) or its connection (OSError).
_LOST = (BrokenExecutor, CancelledError, OSError)


class SweepLostError(ExecutorError):
    """The executor went away mid-sweep: the best points found by then, the grid's options
    not solved, and why."""

    def __init__(self, points: list[SweepPoint], missing: list[GaitOptions], reason: str) -> None:
        super().__init__(reason)
        self.points, self.missing, self.reason = points, missing, reason


class _LostError(Exception):
    """From :func:`_map`: the jobs finished when the executor went away (None: not)."""

    def __init__(self, done: list[SweepPoint | None], reason: str) -> None:
        super().__init__(reason)
        self.done, self.reason = done, reason


def _map(
    executor: Executor | Any | None,
    fn: Callable[..., SweepPoint],
    jobs: list[tuple[Any, ...]],
    progress: _Progress,
    finished: Callable[[int, SweepPoint], None] | None = None,
) -> list[SweepPoint]:
    """Run jobs inline, on a concurrent.futures executor, or on a dask Client; keep order.
    ``finished(k, point)`` is called as each job's result comes in.

    Raises _LostError, with the jobs finished by then (None for the others), if the
    executor goes away; ``finished`` is called for those too (the ones found finished
    after the first lost result as well).
    """
    if executor is None:
        out = []
        for k, job in enumerate(jobs):
            out.append(fn(*job))
            if finished is not None:
                finished(k, out[-1])
            progress.tick(out[-1].name)
        return out
    futures = [executor.submit(fn, *job) for job in jobs]
    done: list[SweepPoint | None] = [None] * len(jobs)
    try:
        for k, fut in enumerate(futures):
            point = done[k] = fut.result()
            if finished is not None:
                finished(k, point)
            progress.tick(point.name)
    except _LOST as exc:
        for k, fut in enumerate(futures):
            if done[k] is None and (point := _salvaged(fut)) is not None:
                done[k] = point
                if finished is not None:  # an atlas writes its cell: the resume keeps it
                    finished(k, point)
        raise _LostError(done, _lost_reason(exc)) from None
    return [pt for pt in done if pt is not None]


def _salvaged(fut: Any) -> SweepPoint | None:
    """A lost executor's finished job's result, or None. A Dask client cancels its futures
    as it notices the lost scheduler, so a future found finished may be cancelled by the
    time its result is fetched."""
    with suppress(*_LOST):
        if fut.done() and not fut.cancelled() and fut.exception() is None:
            return cast(SweepPoint, fut.result())
    return None


def _lost_reason(exc: BaseException) -> str:
    """One line on how the executor was lost."""
    if isinstance(exc, BrokenExecutor):
        return "a worker process died (killed, or out of memory) mid-sweep"
    if isinstance(exc, CancelledError) or type(exc).__module__.startswith("distributed"):
        # a Dask future cancelled, or its connection closed (CommClosedError) mid-fetch
        return "the connection to the Dask scheduler was lost mid-sweep"
    return f"the executor failed mid-sweep ({type(exc).__name__}: {' '.join(str(exc).split())})"


def _dask_client(address: str) -> Any:
    """A Client of the scheduler at ``address``, or InputError within DASK_CONNECT_TIMEOUT."""
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise InputError("--dask needs dask.distributed: pip install distributed") from exc
    for name in [*logging.root.manager.loggerDict, "distributed"]:  # their tracebacks: one
        if name.startswith("distributed"):  # line here, when the scheduler is lost
            logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT)
    except MemoryError:  # it read a huge message length: not Dask's protocol
        raise InputError(f"--dask {address}: what answers there is not a Dask scheduler") from None
    except (OSError, ValueError, TypeError, TimeoutError) as exc:
        why = " ".join(str(exc).split())[:200]
        raise InputError(f"--dask {address}: no Dask scheduler there ({why})") from None


@contextmanager
def executor_for(workers: int, dask_address: str | None = None) -> Iterator[Any]:
    """Where a sweep's or an atlas' solves run: a Client of the Dask scheduler at
    ``dask_address``, a local process pool of ``workers`` (> 1), or None (inline);
    closed when the block ends."""
    if dask_address is not None:
        client = _dask_client(dask_address)
        try:
            yield client
        finally:
            with suppress(Exception):  # the client of a lost scheduler may fail to close
                client.close(timeout=DASK_CONNECT_TIMEOUT)
        return
    executor = process_pool(workers) if workers > 1 else None
    try:
        yield executor
    finally:
        if executor is not None:
            executor.shutdown(cancel_futures=True)


def run_sweep(
    urdf: str,
    base: GaitOptions,
    periods: Iterable[float],
    locks: Iterable[str],
    restarts: int = 2,
    workers: int = 1,
    dask_address: str | None = None,
    quiet: bool = False,
    maxiter: int = 3000,
    rounds: int = 3,
    tolerances: Tolerances | None = None,
) -> list[SweepPoint]:
    """Solve every (period, lock) combination; see the module docstring."""
    grid = [replace(base, period=p, lock_knee=lk) for lk in locks for p in periods]
    biped = Biped.from_urdf(urdf, tolerances)
    for opt in grid:
        GaitProblem(biped, opt).initial_guess()  # reachable, before any work
    with executor_for(workers, dask_address) as executor:
        progress = _Progress(quiet)
        try:
            jobs = [
                (urdf, opt, _first_starts(biped, opt, restarts), maxiter, tolerances)
                for opt in grid
            ]
            progress.phase("solves", len(jobs))
            try:
                points = _map(executor, solve_point, jobs, progress)
            except _LostError as exc:
                finished = [pt for pt in exc.done if pt is not None]
                missing = [opt for opt, pt in zip(grid, exc.done, strict=True) if pt is None]
                raise SweepLostError(finished, missing, exc.reason) from None
            for round_ in range(rounds):
                jobs, index = [], []
                for i, opt in enumerate(grid):
                    starts = []
                    for j in (i - 1, i + 1):
                        nb = points[j] if 0 <= j < len(grid) else None
                        if nb is None or nb.options.lock_knee != opt.lock_knee or not nb.success:
                            continue
                        starts.append(
                            (
                                f"from T = {nb.options.period:g} s",
                                _rescaled(nb.knots, nb.options.period, opt.period),
                            )
                        )
                    for other in points:  # the same period with another knee lock
                        o = other.options
                        if (
                            o.period == opt.period
                            and o.lock_knee != opt.lock_knee
                            and other.success
                        ):
                            starts.append((f"from knee lock {o.lock_knee}", other.knots))
                    if starts:
                        jobs.append((urdf, opt, starts, maxiter, tolerances))
                        index.append(i)
                improved = False
                progress.phase(f"re-solves, round {round_ + 1}", len(jobs))
                lost = None
                try:
                    solved: list[SweepPoint | None] = list(
                        _map(executor, solve_point, jobs, progress)
                    )
                except _LostError as exc:
                    solved, lost = exc.done, f"{exc.reason} (in re-solve round {round_ + 1})"
                for i, new in zip(index, solved, strict=True):
                    old = points[i]
                    if new is not None and improves(
                        new.success, new.objective, old.success, old.objective
                    ):
                        points[i] = new
                        improved = True
                if lost is not None:
                    raise SweepLostError(points, [], lost)
                if not improved:
                    break
        finally:
            progress.close()
    return points


def write_sweep(
    urdf: str,
    points: list[SweepPoint],
    out: Path,
    missing: Sequence[GaitOptions] = (),
    tolerances: Tolerances | None = None,
) -> Path:
    """``out/runs/<name>/gait.json`` per point, ``out/sweep.json`` and ``out/J_vs_T.png``.

    ``missing``: grid points not solved (the executor was lost), listed in sweep.json.
    """
    from .plots import j_vs_t_figure, objective_label

    runs = []
    biped = Biped.from_urdf(urdf, tolerances)
    for pt in points:
        problem = GaitProblem(biped, pt.options)
        x = problem.x_from_knots(pt.knots)
        info = replace(pt.info, message=f"{pt.info.message} [best of the sweep: {pt.start}]")
        gait = Gait.from_solution(problem, x, info, urdf)
        gait.verification = confirm_plan(problem, x)
        path = gait.write(out / "runs" / pt.name / "gait.json")
        runs.append(
            {
                "period": pt.options.period,
                "lock_knee": pt.options.lock_knee,
                "J": pt.J,
                "objective": pt.objective,
                "success": pt.success,
                "iterations": pt.info.iterations,
                "seconds": pt.info.seconds,
                "start": pt.start,
                "gait": str(path.relative_to(out)),
            }
        )
    opt = points[0].options
    doc = {
        "format": "pinbiped.sweep/1",
        "urdf": urdf,
        "objective": opt.objective,
        "weights": list(opt.weights),
        "runs": runs,
        "missing": [{"period": o.period, "lock_knee": o.lock_knee} for o in missing],
    }
    path = write_json(out / "sweep.json", doc)
    slope = f", slope {np.degrees(opt.slope):.3g}°" if opt.slope else ""
    j_vs_t_figure(
        runs,
        out / "J_vs_T.png",
        f"{biped.name}: step {opt.step_length:.3g} m{slope}",
        objective_label(opt.objective, opt.weights),
    )
    return path
