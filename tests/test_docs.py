"""The code of docs/your_loop.md runs as written, and does what the page says."""

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def test_your_loop_page_runs_as_written(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "docs" / "your_loop.md").read_text(), re.S)
    assert len(blocks) == 3
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block in blocks[1:]:  # the first is the one-line signature
        exec(compile(block, "docs/your_loop.md", "exec"), namespace)
    arm, t, reference = namespace["arm"], namespace["t"], namespace["reference"]
    assert np.abs(arm.q - reference.sample(t)[0]).max() < 2e-3  # it tracks, payload and noise
    assert namespace["controller"].saturated_ticks == 0
    assert (tmp_path / "weights.npz").is_file()
    assert np.linalg.norm(namespace["restarted"].weights) > 0  # something was learned and kept
