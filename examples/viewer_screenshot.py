"""Screenshot of the meshcat viewer: the benchmark gait mid-walk, seen from the side.

Headless: the gait's HTML animation (``pinbiped.viewer``) is opened in Chromium with
software WebGL, driven by Playwright, paused mid-swing of the second step, and saved
as ``docs/viewer.png``::

    python examples/viewer_screenshot.py                  # solves the benchmark first
    python examples/viewer_screenshot.py results/gait.json --out docs/viewer.png
    python examples/viewer_screenshot.py results/human/gait.json --body robot \
        --out docs/robot_human.png

Needs Debian's ``chromium`` (or ``--chromium PATH``) and ``pip install playwright``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from pinbiped import Gait, shipped_urdf
from pinbiped.viewer import CHROMIUM_FLAGS, GaitScene, RobotScene

REPO = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/lib/chromium/chromium"
FLAGS = CHROMIUM_FLAGS
READY = """() => typeof viewer !== "undefined" && viewer.animator.actions.length > 0
    && viewer.scene_tree.children["meshcat"] !== undefined"""
SEEK = """async (t) => {
    viewer.animator.pause();
    viewer.animator.seek(t);
    await new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r)));
}"""


def benchmark_gait() -> Gait:
    """The paper's benchmark (Table 1, T = 0.6 s, step 0.35 m), solved now (about 1 s)."""
    import pinbiped

    return pinbiped.solve().gait(urdf=str(shipped_urdf()))


def screenshot(scene: GaitScene, out: Path, phase: float = 1.3, chromium: str = CHROMIUM) -> Path:
    """Save a 1280 x 720 PNG of the scene at ``phase`` steps into the walk."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise SystemExit(f"needs playwright: pip install playwright ({exc})") from exc
    if not Path(chromium).is_file():
        raise SystemExit(f"no Chromium at {chromium}: apt-get install chromium, or --chromium")
    period = scene.walk.duration / scene.steps
    with tempfile.TemporaryDirectory() as tmp:
        html = scene.write_html(Path(tmp) / "walk.html")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=list(FLAGS))
            try:
                page = browser.new_page(viewport={"width": 1280, "height": 720})
                page.goto(html.as_uri())
                page.wait_for_function(READY, timeout=30_000)
                page.evaluate(SEEK, phase * period)
                out.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(out))
            finally:
                browser.close()
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("gait", nargs="?", help="a gait.json (default: solve the benchmark)")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "viewer.png", help="PNG file")
    p.add_argument("--steps", type=int, default=3, help="steps in the walk (3)")
    p.add_argument("--chromium", default=CHROMIUM, help=f"Chromium binary ({CHROMIUM})")
    p.add_argument(
        "--body",
        choices=("model", "robot"),
        default="model",
        help="the 4-link model, or the whole robot of a reduced gait with its meshes (model)",
    )
    args = p.parse_args(argv)
    kind = RobotScene if args.body == "robot" else GaitScene
    if args.gait is None:
        scene = kind(benchmark_gait(), steps=args.steps)
    else:
        scene = kind.from_file(args.gait, steps=args.steps)
    print(f"wrote {screenshot(scene, args.out, chromium=args.chromium)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
