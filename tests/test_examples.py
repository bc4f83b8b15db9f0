"""Every example runs on its own (shortened), and the README's Python snippet runs as written."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.py"))


@pytest.mark.parametrize("example", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(example):
    duration = "4" if example.stem == "panda_circle" else "2"
    completed = subprocess.run([sys.executable, str(example), "--duration", duration],
                               capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.strip(), "the example printed nothing"


def readme_python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_snippet_runs_as_written(tmp_path, monkeypatch):
    blocks = readme_python_blocks()
    assert blocks, "the README has no python block"
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    assert namespace["results"]["fxtsmc_rbf"].metadata["controller"] == "fxtsmc_rbf"
    assert (tmp_path / "ur5_fxtsmc_rbf.png").is_file()


def test_readme_composition_snippet_runs_as_written():
    blocks = [block for block in readme_python_blocks() if "SlidingMode" in block]
    assert len(blocks) == 1, "the README's composition example is missing"
    namespace: dict = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    result = namespace["result"]
    assert result.metadata["loop"] == "compiled"
    assert result.metadata["controller_label"].startswith("sliding_mode")


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    commands = re.findall(r"```(?:bash|sh)\n(.*?)```", text, flags=re.S)
    assert "fxtrbf reproduce" in commands[0]
    assert "pytest" in commands[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert 'pip install -q -e ".[test]"' in ci and "python -m pytest" in ci
    assert 'pip install -e ".[test]"' in commands[1] and "python -m pytest" in commands[1]


def test_every_relative_link_in_the_docs_resolves():
    broken = []
    for page in [*ROOT.glob("*.md"), *(ROOT / "docs").rglob("*.md")]:
        for link in re.findall(r"\]\(([^)#]+)", page.read_text()):
            if not link.startswith("http") and not (page.parent / link).exists():
                broken.append(f"{page.relative_to(ROOT)} -> {link}")
    assert not broken, broken
