"""The command line: reproduce (smoke), run, plot, info, scenarios, and refusals to overwrite."""

import pytest

from fxtrbf.app.cli import main


def test_reproduce_smoke_writes_its_files_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "rep"
    out.mkdir()
    mine = out / "my_notes.txt"
    mine.write_text("keep me")
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html"]) == 0
    for name in ("summary.md", "table2.md", "table2.csv", "table3.md", "table3.csv",
                 "figures/fig05_end_effector_path.png", "figures/fig13_sliding_surface.png",
                 "figures/fig17_q2_increase.png", "results/section5_1_fxtsmc_rbf.npz"):
        assert (out / name).is_file(), name
    summary = (out / "summary.md").read_text()
    assert "of 10 cells" in summary and "Smoke run" in summary
    assert "0.53†" in (out / "table2.md").read_text()
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html"]) == 2
    assert "already holds a reproduction" in capsys.readouterr().err
    assert main(["reproduce", "--out", str(out), "--duration", "0.3", "--quiet", "--no-html",
                 "--force", "--jobs", "1"]) == 0
    assert mine.read_text() == "keep me"


def test_run_then_plot(tmp_path, capsys):
    assert main(["run", "section5", "--controller", "fxtsmc", "--duration", "0.5",
                 "--out", str(tmp_path)]) == 0
    result = tmp_path / "section5_fxtsmc.npz"
    assert result.is_file() and result.with_suffix(".json").is_file()
    assert main(["plot", str(result)]) == 0
    assert result.with_suffix(".png").is_file()
    assert main(["plot", str(result)]) == 2  # the PNG exists: not overwritten
    assert main(["run", "section5", "--controller", "fxtsmc", "--duration", "0.5",
                 "--out", str(tmp_path)]) == 2
    assert "exists" in capsys.readouterr().err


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
