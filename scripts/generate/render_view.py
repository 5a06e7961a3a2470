"""Screenshot of a result's 3-D view (view.html) in headless Chromium, for the docs.

By default it shows the Panda on its 0.3 m line (`configs/global/panda_line.yaml`):
the result folder `results/global/panda_line/` is used if it exists, else the run is made first
(about a minute; `--quick` runs short grids instead, a few seconds). The page is paused at
`--time` with its panels shown and written to `docs/figures/view_panda.png`; the script checks
that the arm is really in the picture (the pixels that change when the robot is hidden) and
that the page logged no console error.

Usage: python -m scripts.generate.render_view [RESULT_DIR] [--quick] [--time T] [--optimum K]
       [--size WxH] [--out PNG]
"""

from __future__ import annotations

import argparse
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from ikopt.cli import main as ikopt_main
from ikopt.report.view import VIEW_FILE
from ikopt.results.folder import write_folder_view
from scripts.report import ROOT
from tests.browser import Chromium, file_url, find_chromium

CONFIG = ROOT / "configs/global/panda_line.yaml"
DEFAULT_RESULT = ROOT / "results/global/panda_line"
DEFAULT_OUT = ROOT / "docs/figures/view_panda.png"


def ensure_result(folder: Path | None, quick: bool) -> Path:
    """The result folder to show: the given one, the default one, or a fresh run."""
    if folder is not None:
        return folder
    if quick:
        tmp = Path(tempfile.mkdtemp(prefix="ikopt-view-"))
        config = tmp / "panda_quick.yaml"
        doc = yaml.safe_load(CONFIG.read_text(encoding="utf-8"))
        doc["problem"] = str((CONFIG.parent / doc["problem"]).resolve())
        doc["planner"].update({"levels": [10, 20], "initial_configurations": 12, "n_runs": 6})
        doc["planner"].pop("first_dt", None)
        doc["planner"].pop("final_dt", None)
        config.write_text(yaml.safe_dump(doc), encoding="utf-8")
        out = tmp / "result"
        if ikopt_main(["run", str(config), "--out", str(out), "--no-figures"]) != 0:
            raise SystemExit("the quick run failed")
        return out
    if not (DEFAULT_RESULT / "result.json").is_file():
        args = ["run", str(CONFIG), "--out", str(DEFAULT_RESULT), "--no-figures"]
        if ikopt_main(args) != 0:
            raise SystemExit(f"ikopt {' '.join(args)} failed")
    return DEFAULT_RESULT


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("result", type=Path, nargs="?", default=None)
    parser.add_argument("--quick", action="store_true", help="short grids, a few seconds")
    parser.add_argument("--time", type=float, default=0.5, help="the moment shown [s]")
    parser.add_argument("--optimum", type=int, default=1)
    parser.add_argument("--size", default="1200x760", help="window WIDTHxHEIGHT [px]")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args()
    chromium = find_chromium()
    if chromium is None:
        raise SystemExit("chromium is not installed (apt-get install -y chromium)")
    folder = ensure_result(args.result, args.quick)
    page = folder / VIEW_FILE
    if not page.is_file():
        page = write_folder_view(folder)
    width, height = (int(v) for v in args.size.lower().split("x"))
    fragment = f"optimum={args.optimum}&t={args.time}"
    with Chromium(chromium, width, height) as browser:
        shown = browser.load(file_url(page, fragment, tag="shown"), settle=2.0)
        hidden = browser.load(file_url(page, fragment + "&hide=robot", tag="hidden"), settle=2.0)
    if shown.errors:
        raise SystemExit(f"{page}: console errors: {shown.errors}")
    arm = np.abs(pixels(shown.png) - pixels(hidden.png)).max(axis=2) > 40
    if arm.mean() < 0.01:
        raise SystemExit(f"{page}: the arm covers only {arm.mean():.2%} of the picture")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_bytes(shown.png)
    size = page.stat().st_size
    print(f"{args.out}: {width}x{height}, arm on {arm.mean():.1%} of the pixels; "
          f"{page} is {size / 1e6:.2f} MB")  # fmt: skip
    return 0


if __name__ == "__main__":
    start = time.perf_counter()
    status = main()
    print(f"done in {time.perf_counter() - start:.1f} s")
    sys.exit(status)
