"""Execute the tutorial notebook from a clean kernel and store its outputs in place.

The one command that regenerates ``examples/tutorial.ipynb``'s stored outputs,
from the repository root::

    python examples/run_tutorial.py            # execute, write the notebook back, print the time
    python examples/run_tutorial.py --check    # execute a copy; exit 1 on an error or stale outputs

The notebook runs in a fresh ``python3`` kernel (nbclient) with the working
directory at the repository root and this checkout first on ``PYTHONPATH``, so
the kernel imports this ``pinbiped`` whether or not the package is installed.
Each cell may take at most ``--timeout`` seconds. The notebook is written
back only if every cell ran, atomically (a temporary file renamed into place).
Needs ``pip install nbclient nbformat ipykernel``.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from pinbiped._startup import blas_environment

try:
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError
except ImportError as exc:  # one line, as every command of the project says what is missing
    raise SystemExit(
        f"run_tutorial.py: {exc.name} is missing: pip install '.[test]' (nbclient, ipykernel)"
    ) from None

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "examples" / "tutorial.ipynb"
KERNEL = "python3"
CELL_TIMEOUT = 300  # s, per cell; the whole notebook takes well under a minute


def kernel_environment() -> None:
    """This checkout first on the kernel's import path; pinbiped's BLAS settings (see
    :func:`pinbiped._startup.blas_environment`). The kernel inherits the environment."""
    path = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = str(ROOT) if not path else os.pathsep.join([str(ROOT), path])
    for name, value in blas_environment().items():
        os.environ.setdefault(name, value)


def execute(source: Path, timeout: int = CELL_TIMEOUT) -> nbformat.NotebookNode:
    """The notebook at ``source`` executed from a clean kernel, cwd the repository root.

    Raises:
        CellExecutionError: a cell raised; CellTimeoutError: a cell ran over ``timeout``.
    """
    nb = nbformat.read(source, as_version=4)
    kernel_environment()
    client = NotebookClient(
        nb,
        timeout=timeout,
        kernel_name=KERNEL,
        resources={"metadata": {"path": str(ROOT)}},
        record_timing=False,  # no timestamps in the stored cells
    )
    client.execute()
    return nb


def write_atomically(nb: nbformat.NotebookNode, path: Path) -> None:
    """Write ``nb`` to a temporary file beside ``path``, then rename it into place
    (keeping the file's permissions; a new file gets the umask's)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as out:
            nbformat.write(nb, out)
        if path.exists():
            mode = path.stat().st_mode & 0o777
        else:
            umask = os.umask(0)
            os.umask(umask)
            mode = 0o666 & ~umask
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# Times differ from run to run: "0.11 s", "in 7.0 s" are compared as "<t> s".
SECONDS = re.compile(r"\b\d+(\.\d+)? s\b")


def _texts(nb: nbformat.NotebookNode) -> list[list[str]]:
    """Per code cell: what it printed (the streams joined, since the kernel splits them
    where it flushes), then the text of each thing it showed; times masked."""
    out = []
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        streams = {"stdout": "", "stderr": ""}
        shown = []
        for o in cell.outputs:
            if o.output_type == "stream":
                streams[o.name] += "".join(o.text)
            else:
                shown.append("".join(o.get("data", {}).get("text/plain", "")))
        texts = [streams["stdout"], streams["stderr"], *shown]
        out.append([SECONDS.sub("<t> s", t) for t in texts])
    return out


def stale_outputs(stored: nbformat.NotebookNode, fresh: nbformat.NotebookNode) -> list[str]:
    """The cells whose stored text output differs from a fresh run's (times aside)."""
    diffs = []
    for k, (old, new) in enumerate(zip(_texts(stored), _texts(fresh), strict=True), start=1):
        if old != new:
            diffs.append(f"code cell {k}: stored {old!r}, now {new!r}")
    return diffs


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--check",
        action="store_true",
        help="execute a copy in a temporary file, write nothing; exit 1 if a cell fails",
    )
    p.add_argument("--notebook", type=Path, default=NOTEBOOK, help="the notebook (tutorial)")
    p.add_argument("--timeout", type=int, default=CELL_TIMEOUT, help="seconds per cell (300)")
    args = p.parse_args(argv)
    start = time.perf_counter()
    try:
        nb = execute(args.notebook, args.timeout)
    except (CellExecutionError, CellTimeoutError) as exc:
        print(f"{args.notebook.name}: a cell failed:\n{exc}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - start
    if args.check:
        size = len(nbformat.writes(nb).encode())  # the bytes it would be written as
        stale = stale_outputs(nbformat.read(args.notebook, as_version=4), nb)
        if stale:
            print(
                f"{args.notebook.name}: the stored outputs are not this run's (regenerate them "
                f"with python examples/run_tutorial.py); the first difference:\n{stale[0]}",
                file=sys.stderr,
            )
            return 1
        print(
            f"{args.notebook.name}: every cell ran in {seconds:.1f} s ({size / 1e6:.2f} MB), "
            "its outputs as stored"
        )
        return 0
    write_atomically(nb, args.notebook)
    size = args.notebook.stat().st_size
    print(f"wrote {args.notebook.name} in {seconds:.1f} s ({size / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
