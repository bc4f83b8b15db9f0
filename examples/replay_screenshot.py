"""HTML replays of a 25 s run of the paper's arm and of UR5, their file sizes, and screenshots
of them taken in headless chromium (the pictures of docs/playback.md).

    python examples/replay_screenshot.py --out docs/img
"""

import argparse
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

from fxtrbf import FixedTimeSMCRBF, RobotModel, load_scenario, simulate
from fxtrbf.analysis.playback import export_html
from fxtrbf.sim.reference import default_sinusoid

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=25.0, help="simulated time per run [s]")
parser.add_argument("--out", default=None, help="folder for the screenshots (default: none)")
args = parser.parse_args()
warnings.simplefilter("ignore")

runs = {"paper_arm": load_scenario("section5").run("fxtsmc_rbf", duration=args.duration)}
ur5 = RobotModel.load("ur5")
runs["ur5"] = simulate(ur5, FixedTimeSMCRBF(ur5), default_sinusoid(ur5), duration=args.duration)
with tempfile.TemporaryDirectory() as folder:
    for name, result in runs.items():
        html = export_html(result, Path(folder) / f"{name}.html")
        print(f"{name}: {args.duration:g} s at 1 kHz ({len(result)} samples) -> replay at 30 fps, "
              f"{html.stat().st_size / 1e6:.2f} MB")
        chromium = shutil.which("chromium")
        if args.out and chromium:
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory() as profile:
                subprocess.run(
                    [chromium, "--headless", "--no-sandbox", "--disable-gpu",
                     "--enable-unsafe-swiftshader", "--disable-quic", "--no-first-run",
                     "--disable-background-networking", "--disable-component-update",
                     "--disable-sync", f"--user-data-dir={profile}",
                     f"--virtual-time-budget={int(min(args.duration, 12.0) * 1000)}",
                     "--window-size=900,600", f"--screenshot={out / f'replay_{name}.png'}",
                     html.as_uri()],
                    check=True, capture_output=True, timeout=180)
            print(f"  screenshot {out / f'replay_{name}.png'}")
