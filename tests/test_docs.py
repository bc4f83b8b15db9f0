"""The code of docs/your_loop.md runs as written, and does what the page says."""

import re
from pathlib import Path

import numpy as np
import pytest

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


def _python_blocks(page: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "docs" / page).read_text(), re.S)


def test_the_campaign_page_runs_with_its_api(tmp_path, monkeypatch):
    """The Python block of docs/campaigns.md, shrunk to 2 short samples in this process."""
    (block,) = _python_blocks("campaigns.md")
    small = block.replace("samples=16)", "samples=2, duration=0.5)").replace("workers=2", "workers=1")
    assert small != block
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    namespace["__name__"] = "__main__"
    exec(compile(small, "docs/campaigns.md", "exec"), namespace)
    assert len(namespace["results"].samples) == 2
    assert (tmp_path / "runs" / "ur5" / "manifest.json").is_file()


@pytest.mark.filterwarnings("error::RuntimeWarning")  # its figures too: no degenerate axis
def test_the_tuning_page_runs_with_its_api(tmp_path, monkeypatch):
    """The Python block of docs/tuning.md, shrunk to 2 short trials without validation."""
    (block,) = _python_blocks("tuning.md")
    small = (block.replace('trials=30)', 'trials=2, duration=0.3)')
             .replace('workers=2)', 'workers=1, validate=False)')
             .replace("print(validation.success_rate(tuned.name))", "assert validation is None"))
    assert small.count("duration=0.3") == 1 and "validate=False" in small
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(small, "docs/tuning.md", "exec"), namespace)
    assert len(namespace["study"].trials) == 2
    assert (tmp_path / "tune_s5" / "best_gains.toml").is_file()


def test_the_hardware_page_runs_as_written(capsys):
    (block,) = _python_blocks("hardware.md")
    namespace: dict = {}
    exec(compile(block, "docs/hardware.md", "exec"), namespace)
    result = namespace["result"]
    assert result.metadata["loop"] == "robot"
    assert [e["kind"] for e in result.metadata["safety"]["events"]] == ["finished"]
    assert metrics_max(result) < 2e-3
    assert "finished" in capsys.readouterr().out


def metrics_max(result) -> float:
    from fxtrbf import metrics

    return float(metrics.rmse(result, window=(1.0, 3.0)).max())
