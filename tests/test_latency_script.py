"""benchmarks/latency.py runs end to end and writes consistent results (no timing thresholds)."""

import itertools
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("paper_arm", "panda")
CONTROLLERS = ("FxTSMC-RBF (residual)", "FxTSMC-RBF (paper)", "FxTSMC", "CTC")


def test_latency_script_writes_every_row(tmp_path):
    process = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "latency.py"), "--ticks", "2000",
         "--out", str(tmp_path)],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert process.returncode == 0, process.stderr[-3000:]
    results = json.loads((tmp_path / "latency.json").read_text())
    assert (tmp_path / "latency.md").read_text().startswith("Measured with")
    assert results["machine"] and results["date"]

    rows = {(row["robot"], row["controller"], row["call"], row["gc"]): row for row in results["rows"]}
    expected = set(itertools.product(ROBOTS, CONTROLLERS, ("update", "step"), ("on", "off")))
    assert set(rows) == expected
    for key, row in rows.items():
        assert row["ticks"] == 2000, key
        assert 0 < row["p50_us"] <= row["p99_us"] <= row["p999_us"] <= row["max_us"], key
        for field in ("retained_bytes_per_tick", "retained_blocks_per_tick", "transient_bytes_per_tick",
                      "loop_peak_bytes"):
            assert isinstance(row[field], (int, float)), (key, field)
