"""Physical constraints in solves: each holds over the whole step by an independent check."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pinbiped import Biped, GaitOptions, GaitProblem, solve_problem
from pinbiped.continuous import toe_heights
from pinbiped.gait import Gait
from pinbiped.impact import impact
from pinbiped.limits import torque_limits
from pinbiped.simulate import confirm_plan

from .conftest import run_command

DENSE = np.linspace(0.0, 0.6, 2001)


def _free_base_reaction(biped: Biped, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The ground's force on the stance foot (x, z) [N] by RNEA on the free-base model: the
    generalised force its base (prismatic x, z at the stance foot) needs to stay at rest."""
    model, data = biped.impact_model, biped.impact_data
    zero = np.zeros(2)
    tau = pin.rnea(model, data, np.r_[zero, q], np.r_[zero, v], np.r_[zero, a])
    return np.asarray(tau[:2])


@pytest.fixture(scope="module")
def unlimited(biped: Biped) -> float:
    return solve_problem(GaitProblem(biped, GaitOptions())).J


def test_friction_03_on_the_benchmark(biped: Biped, unlimited: float) -> None:
    """μ = 0.3: the gait changes, J rises, and the reaction (free-base RNEA on 2001 times)
    and the impact impulse (the QP) are in the cone, the old foot lifting off."""
    mu = 0.3
    solution = solve_problem(GaitProblem(biped, GaitOptions(friction=mu)))
    assert solution.info.success, solution.info.message
    cost = solution.J
    assert cost > unlimited * 1.2
    p, x = solution.problem, solution.x
    q, v, a = (p.joint_trajectory(DENSE, x, d) for d in range(3))
    f = np.array([_free_base_reaction(biped, *s) for s in zip(q, v, a, strict=True)])
    f_n, f_t = f[:, 1], f[:, 0]  # level ground
    weight = biped.total_mass * 9.81
    assert f_n.min() > 0
    assert np.max(np.abs(f_t) - mu * f_n) < 1e-5 * weight  # the exchange's tolerance
    assert np.max(np.abs(f_t) / f_n) > mu - 1e-3  # it binds: the gait is the limit's
    theta_e, rate_e = p._end_state(x)
    hit = impact(biped, theta_e, rate_e)
    assert abs(hit.impulse[0]) <= mu * hit.impulse[1] * (1 + 1e-6)
    assert hit.foot_velocity[1] >= 0
    ground = solution.gait("biped4", verify=False).ground
    assert ground["friction"] == mu
    # The rows hold to 1e-5 m g in force: a ratio to 1e-5 m g / F_n.
    assert ground["friction_margin"] > -1e-5 * weight / f_n[f_n > 0.1 * weight].min()
    assert ground["impulse_friction_margin"] > -1e-6
    assert ground["normal_force_margin"] > 0
    assert min(ground["friction_margin"], ground["impulse_friction_margin"]) < 1e-5  # binds


def test_torque_limit_holds_between_the_check_times(biped: Biped, unlimited: float) -> None:
    solution = solve_problem(GaitProblem(biped, GaitOptions(limits=torque_limits([1.0]))))
    assert solution.info.success, solution.info.message
    u = solution.problem.torques(DENSE, solution.x)
    assert np.abs(u).max() <= 1.0 + 1e-5
    assert np.abs(u).max() > 1.0 - 1e-6  # binding
    cost = solution.J
    assert cost > unlimited


def test_continuous_clearance_rod_model(rod_biped: Biped) -> None:
    """The rod model's optimum dips between the check times; continuously clear, the forward
    simulation touches down at T."""
    plain = solve_problem(GaitProblem(rod_biped, GaitOptions()))
    assert toe_heights(plain.problem, plain.x, DENSE[1:-1]).min() < -1e-6
    solution = solve_problem(GaitProblem(rod_biped, GaitOptions(continuous_clearance=True)))
    assert solution.info.success, solution.info.message
    assert solution.problem.options.extra_times
    assert toe_heights(solution.problem, solution.x, np.linspace(0, 0.6, 20001)[1:-1]).min() > -1e-9
    check = confirm_plan(solution.problem, solution.x)
    assert abs(check["touchdown_time_error"]) < 1e-6
    assert solution.J >= plain.J


def test_knee_range_unwraps_bolt(tmp_path: Path) -> None:
    """Bolt at T = 1 s wraps its swing knee past -π; with --knee-range pi it does not."""
    flexions = []
    for extra in ([], ["--knee-range", "pi"]):
        out = tmp_path / str(len(extra))
        done = run_command(
            "optimize",
            "--robot",
            "bolt",
            "--period",
            "1.0",
            "--out",
            str(out),
            *extra,
            cwd=tmp_path,
        )
        assert done.returncode == 0, done.stdout + done.stderr
        gait = Gait.read(out / "gait.json")
        theta = gait.samples["theta"]
        flexions.append(min((theta[:, 1] - theta[:, 0]).min(), (theta[:, 2] - theta[:, 3]).min()))
    assert flexions[0] < -np.pi - 1e-3
    assert flexions[1] >= -np.pi - 1e-5


def test_infeasible_limit_is_reported(tmp_path: Path) -> None:
    done = run_command(
        "optimize",
        "--torque-limit",
        "0.5",
        "--max-iterations",
        "200",
        "--out",
        str(tmp_path),
        cwd=tmp_path,
    )
    assert done.returncode == 1, done.stdout + done.stderr
    assert "infeasible: no gait within the physical limits found" in done.stdout
    doc = json.loads((tmp_path / "gait.json").read_text())
    assert doc["solver"]["success"] is False
    r = float(done.stdout.split("the least r found is ")[1].split()[0])
    peak = max(p["value"] for k, p in doc["physical"]["peaks"].items() if k.startswith("|u"))
    # The relaxed torque rows bind at 1 + r at the check times; between them the peak is
    # higher (the relaxed problem is not exchanged).
    assert peak >= (1 + r) * (1 - 1e-3)
    assert r > 0.1


def test_the_least_violation_counts_every_run(
    biped: Biped, monkeypatch: pytest.MonkeyPatch
) -> None:
    """least_violation's count (which the infeasible report adds to the solve's) is that of
    every trust-constr run it made, its polishes included, not of its last run alone."""
    from pinbiped import solver

    nits: list[int] = []
    run = solver._trust_constr

    def counted(*args: object, **kwargs: object) -> object:
        res = run(*args, **kwargs)  # type: ignore[arg-type]
        nits.append(int(res.nit))
        return res

    monkeypatch.setattr(solver, "_trust_constr", counted)
    problem = GaitProblem(biped, GaitOptions(limits=torque_limits([0.5])))
    res = solver.least_violation(problem, problem.initial_guess(), maxiter=200)
    assert len(nits) > 1 and res.nit == sum(nits) <= 200


@pytest.mark.parametrize(
    "args",
    [
        ["--friction", "0"],
        ["--friction", "nan"],
        ["--torque-limit", "1", "2"],
        ["--torque-limit", "0"],
        ["--min-normal-force", "5"],
        ["--min-normal-force", "-1", "--friction", "0.5"],
    ],
)
def test_bad_physical_options(tmp_path: Path, args: list[str]) -> None:
    done = run_command("optimize", *args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 2
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / "out" / "gait.json").exists()


def test_gait_file_keeps_the_physical_problem(biped: Biped, tmp_path: Path) -> None:
    options = GaitOptions(
        limits=torque_limits([2.0, 2.0, 3.0, 3.0]),
        friction=0.6,
        knee_range=True,
        extra_times=(0.25, 0.5),
    )
    problem = GaitProblem(biped, options)
    solution = solve_problem(problem, maxiter=5)  # the file, not the optimum, is tested
    gait = solution.gait("urdf/biped4.urdf", verify=False)
    path = gait.write(tmp_path / "gait.json")
    back = Gait.read(path).options()
    assert replace_times(back) == replace_times(solution.problem.options)
    assert back.limits == options.limits and back.friction == 0.6 and back.knee_range


def replace_times(options: GaitOptions) -> GaitOptions:
    from dataclasses import replace

    return replace(options, extra_times=tuple(round(t, 12) for t in options.extra_times))


def test_blas_is_single_threaded_unless_chosen(tmp_path: Path) -> None:
    import subprocess
    import sys

    code = "import os, pinbiped; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in __import__("os").environ.items() if k != "OPENBLAS_NUM_THREADS"}
    for preset, expected in ((None, "1"), ("3", "3")):
        if preset is not None:
            env["OPENBLAS_NUM_THREADS"] = preset
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        assert done.stdout.strip() == expected


def test_blas_runs_one_kernel_on_avx2_machines_unless_chosen() -> None:
    """The kernel OpenBLAS reports it loaded, in fresh processes: Haswell's on an AVX2
    machine whatever its own pick (an AVX-512 or a Zen CPU), or the one the user set."""
    import os
    import subprocess
    import sys

    from pinbiped._startup import _has_avx2_fma

    if not _has_avx2_fma():
        pytest.skip("no AVX2 and FMA: OpenBLAS picks its kernels itself")
    code = (
        "import os, pinbiped, scipy.linalg, numpy as np; from threadpoolctl import threadpool_info;"
        "print(os.environ['OPENBLAS_CORETYPE'], sorted({i.get('architecture', '') for i in "
        "threadpool_info() if i['internal_api'] == 'openblas'}))"
    )
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"}
    for preset, expected in ((None, "Haswell"), ("Sandybridge", "Sandybridge")):
        if preset is not None:
            env["OPENBLAS_CORETYPE"] = preset
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        assert done.stdout.split(" ", 1) == [expected, f"['{expected}']\n"], done.stdout


def test_proxsuite_loads_its_avx2_build_on_avx2_machines_unless_imported_first() -> None:
    """pinbiped first: proxsuite asks a copy of its instructionset module that denies AVX-512
    and loads its AVX2 build (an AVX-512 machine's own pick would be its AVX-512 build);
    proxsuite first: its own module and pick stand."""
    import subprocess
    import sys

    from pinbiped._startup import _has_avx2_fma

    if not _has_avx2_fma():
        pytest.skip("no AVX2 and FMA: proxsuite picks its build itself")
    code = (
        "import sys, {first}, {second}; m = sys.modules['proxsuite.instructionset'];"
        "print(proxsuite._submodule.__name__, hasattr(m, '__file__'), m.has_AVX512F())"
    )
    runs = {}
    for first, second in (("pinbiped", "proxsuite"), ("proxsuite", "pinbiped")):
        done = subprocess.run(
            [sys.executable, "-c", code.format(first=first, second=second)],
            capture_output=True, text=True, check=True,
        )  # fmt: skip
        runs[first] = done.stdout.split()
    assert runs["pinbiped"] == ["proxsuite.proxsuite_pywrap_avx2", "False", "False"]
    assert runs["proxsuite"][1] == "True"  # the compiled module itself
