"""The command line: reproduce (smoke), run, plot, info, scenarios, and refusals to overwrite."""

import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

from fxtrbf.app.cli import main


def test_reproduce_smoke_writes_its_files_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html"]) == 0
    for name in ("summary.md", "table2.md", "table2.csv", "table3.md", "table3.csv",
                 "figures/fig05_end_effector_path.png", "figures/fig13_sliding_surface.png",
                 "figures/fig17_q2_increase.png", "results/section5_1_fxtsmc_rbf.npz"):
        assert (out / name).is_file(), name
    summary = (out / "summary.md").read_text()
    assert "of 10 cells" in summary and "Smoke run" in summary
    rows = list(csv.DictReader((out / "metrics.csv").open()))
    assert [row["run"] for row in rows] == ["fxtsmc_rbf", "fxtsmc_rbf_residual", "fxtsmc", "smc"]
    assert json.loads((out / "metrics.json").read_text())["runs"]["smc"]["iae"]
    assert "0.53†" in (out / "table2.md").read_text()
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html"]) == 2
    assert "holds an earlier, complete fxtrbf reproduce output" in capsys.readouterr().err
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html",
                 "--force", "--jobs", "1"]) == 0
    mine = out / "my_notes.txt"
    mine.write_text("keep me")
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html",
                 "--force"]) == 2
    assert "fxtrbf did not write (my_notes.txt)" in capsys.readouterr().err
    assert mine.read_text() == "keep me"


def test_run_then_plot(tmp_path, capsys):
    assert main(["run", "section5", "--controller", "fxtsmc", "--duration", "0.5",
                 "--out", str(tmp_path)]) == 0
    result = tmp_path / "section5_fxtsmc.npz"
    assert result.is_file() and result.with_suffix(".json").is_file()
    row, = csv.DictReader((tmp_path / "metrics.csv").open())
    assert row["controller"] == "FxTSMC" and float(row["iae"]) > 0 and row["window"] == "whole run"
    per_joint = json.loads((tmp_path / "metrics.json").read_text())["runs"]["fxtsmc"]
    assert len(per_joint["mae"]) == 2 and per_joint["window"] is None
    assert main(["plot", str(result)]) == 0
    assert result.with_suffix(".png").is_file()
    assert main(["plot", str(result)]) == 2  # the PNG exists: not overwritten
    assert main(["run", "section5", "--controller", "fxtsmc", "--duration", "0.5",
                 "--out", str(tmp_path)]) == 2
    assert "earlier, complete fxtrbf run output" in capsys.readouterr().err


def test_info_and_errors(capsys):
    assert main(["info", "panda"]) == 0
    assert "panda_joint7" in capsys.readouterr().out
    assert main(["info", "not_a_robot"]) == 2
    assert "valid names" in capsys.readouterr().err
    assert main(["plot", "missing.npz"]) == 2
    assert "not found" in capsys.readouterr().err


def test_scenarios_lists_and_prints(capsys):
    assert main(["scenarios"]) == 0
    assert "section5" in capsys.readouterr().out
    assert main(["scenarios", "section5"]) == 0
    assert "[controllers.fxtsmc_rbf]" in capsys.readouterr().out


def test_unknown_command_exits_nonzero():
    with pytest.raises(SystemExit):
        main(["bogus"])


def test_reproduce_takes_the_factors_the_file_gives(tmp_path):
    from fxtrbf.app.scenario import scenario_path

    text = scenario_path("section5").read_text().replace("factors = [0.9, 1.1]",
                                                          "factors = [0.8, 0.9, 1.2]")
    scenario = tmp_path / "three_factors.toml"
    scenario.write_text(text)
    out = tmp_path / "rep"
    assert main(["reproduce", "--scenario", str(scenario), "--out", str(out), "--duration", "0.2",
                 "--quiet", "--no-html"]) == 0
    for name in ("table_x0.8.md", "table2.md", "table_x1.2.md", "figures/fig_q1_x0.8.png",
                 "figures/fig14_q1_decrease.png", "figures/fig_q2_x1.2.png"):
        assert (out / name).is_file(), name
    assert not (out / "table3.md").exists()
    assert "of 15 cells" in (out / "summary.md").read_text()
    other = (out / "table_x1.2.md").read_text()
    assert "20 % increase" in other and "/ —" in other and "/ 1.3" not in other
    assert "/ 1.3 " in (out / "table2.md").read_text()  # the paper's printed (m1, m2) value


def test_run_refuses_a_folder_of_foreign_files_before_any_work(tmp_path, capsys):
    (tmp_path / "section5_smc.json").write_text("{}")
    for force in ([], ["--force"]):
        assert main(["run", "section5", "--duration", "0.1", "--out", str(tmp_path), *force]) == 2
        assert "fxtrbf did not write (section5_smc.json)" in capsys.readouterr().err
        assert sorted(p.name for p in tmp_path.iterdir()) == ["section5_smc.json"]  # nothing ran


def test_run_and_track_print_the_same_table(tmp_path, capsys):
    assert main(["run", "ur5_payload", "--controller", "fxtsmc_rbf", "--duration", "0.3",
                 "--out", str(tmp_path / "a")]) == 0
    run_out = capsys.readouterr().out
    assert main(["track", "ur5", "--payload", "2", "--duration", "0.3", "--controller", "fxtsmc",
                 "ctc"]) == 0
    track_out = capsys.readouterr().out
    def header(text):
        return [[cell.strip() for cell in line.split("|")] for line in text.splitlines()
                if line.startswith("| controller")]

    assert header(run_out) and header(run_out) == header(track_out)
    rows = [line for line in track_out.splitlines() if line.startswith("| ")]
    assert len({len(line) for line in rows}) == 1  # aligned columns


def test_version_prints_the_package_version(capsys):
    from pathlib import Path

    import tomllib

    from fxtrbf import __version__

    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.strip() == f"fxtrbf {__version__}"
    citation = (Path(__file__).resolve().parents[1] / "CITATION.cff").read_text()
    assert f'version: "{__version__}"' in citation
    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert project["tool"]["setuptools"]["dynamic"]["version"]["attr"] == "fxtrbf.version.__version__"


@pytest.mark.parametrize("argv, status, text", [
    (["info", "paper_arm"], 0, "paper_arm"),
    (["reproduce", "--jobs", "0", "--out", "never"], 2, "jobs (--jobs) must be an integer"),
])
def test_the_command_exits_with_the_status_of_main(tmp_path, argv, status, text):
    # what the `fxtrbf` script runs: console() freezes the collector, then exits
    done = subprocess.run([sys.executable, "-c", "from fxtrbf.app.cli import console; console()",
                           *argv], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert done.returncode == status, done.stderr
    assert text in done.stdout + done.stderr
    assert not (tmp_path / "never").exists()


def test_the_fxtrbf_script_is_console():
    import tomllib  # Python 3.11 on: imported here, so that the file still loads on 3.10

    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert project["project"]["scripts"]["fxtrbf"] == "fxtrbf.app.cli:console"
