"""Output folders: checked before work, written atomically, complete only with their manifest.

The rules of :class:`fxtrbf.app.output.OutputFolder` on their own, then through the commands that
use them (``reproduce``, ``run``, ``track``, ``plot``, ``play --html``), with short runs.
"""

import json
import os
import shutil
import zipfile

import pytest

from fxtrbf import plots
from fxtrbf.app import reproduce as reproduce_module
from fxtrbf.app.cli import main
from fxtrbf.app.output import LEDGER, MANIFEST, OutputFolder, check_complete
from fxtrbf.app.reproduce import reproduce
from fxtrbf.app.scenario import Scenario, scenario_path
from fxtrbf.errors import IncompleteOutput, OutputExists, OutputNotWritable, SimulationDiverged
from fxtrbf.files import atomic_path, is_partial
from fxtrbf.sim.result import Result

SHORT = 0.2  # s per run: every run here is a smoke run


def files_in(folder):
    """Every file below ``folder`` (relative POSIX names), hidden ones included."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def assert_whole(path):
    """``path`` is a complete file of its kind (not cut off mid-write)."""
    data = path.read_bytes()
    assert data, path
    if path.suffix == ".png":
        assert data.startswith(b"\x89PNG") and data.endswith(b"IEND\xaeB`\x82"), path
    elif path.suffix == ".npz":
        with zipfile.ZipFile(path) as archive:
            assert archive.testzip() is None, path
    elif path.suffix == ".json":
        json.loads(data)
    else:
        assert data.endswith(b"\n") or path.suffix == ".html", path


def assert_no_truncated_files(folder):
    names = files_in(folder)
    assert not [n for n in names if is_partial(n)], names  # no temporary file left behind
    for name in names:
        if name != LEDGER:
            assert_whole(folder / name)


def scenario_with(tmp_path, old, new, name="changed.toml"):
    text = scenario_path("section5").read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new))
    return path


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """One good smoke reproduction (no HTML), shared by the tests that only read or copy it."""
    out = tmp_path_factory.mktemp("output") / "rep"
    reproduce(out, duration=SHORT, progress=False, html=False)
    return out


# ---------------------------------------------------------------------- the folder's rules
def test_a_file_as_out_is_refused(tmp_path, capsys):
    target = tmp_path / "results"
    target.write_text("a file")
    with pytest.raises(OutputExists, match="is a file; name a folder"):
        OutputFolder(target, "run")
    assert main(["run", "section5", "--controller", "smc", "--duration", "0.1",
                 "--out", str(target)]) == 2
    assert "is a file" in capsys.readouterr().err
    assert target.read_text() == "a file"


def test_foreign_files_are_never_replaced(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    for force in (False, True):
        with pytest.raises(OutputExists, match=r"fxtrbf did not write \(notes.txt\)"):
            OutputFolder(tmp_path, "run", force=force)
    assert files_in(tmp_path) == ["notes.txt"]
    # nor among fxtrbf's own output
    out = tmp_path / "out"
    OutputFolder(out, "run").write_text("a.md", "ours\n")
    (out / "b.txt").write_text("theirs")
    with pytest.raises(OutputExists, match=r"--force replaces only fxtrbf's own output"):
        OutputFolder(out, "run", force=True)
    assert (out / "a.md").read_text() == "ours\n" and (out / "b.txt").read_text() == "theirs"


def test_an_earlier_output_needs_force_and_is_then_replaced_whole(tmp_path):
    first = OutputFolder(tmp_path, "run")
    first.write_text("old.md", "old\n")
    first.write_text("sub/old.csv", "a,b\n")
    with pytest.raises(OutputExists, match="earlier, unfinished fxtrbf run output"):
        OutputFolder(tmp_path, "run")
    first.finish()
    with pytest.raises(OutputExists, match="earlier, complete fxtrbf run output.*--force"):
        OutputFolder(tmp_path, "track")
    second = OutputFolder(tmp_path, "track", force=True)
    assert files_in(tmp_path) == [LEDGER]  # nothing of the old run is left, manifest first
    second.write_text("new.md", "new\n")
    second.finish()
    assert [f["name"] for f in check_complete(tmp_path)["files"]] == ["new.md"]
    assert check_complete(tmp_path)["command"] == "track"


def test_a_folder_a_command_left_before_writing_is_taken_over(tmp_path):
    OutputFolder(tmp_path, "run")  # then the command failed before its first file
    OutputFolder(tmp_path, "run").write_text("a.md", "a\n")  # no --force needed
    assert files_in(tmp_path) == [LEDGER, "a.md"]


def test_an_unwritable_folder_fails_before_any_simulation(tmp_path, monkeypatch, capsys):
    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated although the output folder cannot be written")

    monkeypatch.setattr(reproduce_module, "_run_all", no_simulation)
    monkeypatch.setattr(Scenario, "run", no_simulation)
    under_a_file = tmp_path / "file" / "out"  # the parent is a file: unwritable even for root
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputNotWritable, match="cannot write to"):
        reproduce(under_a_file, duration=SHORT, progress=False)
    assert main(["run", "section5", "--out", str(under_a_file), "--duration", "0.1"]) == 2
    assert "choose a folder you can write" in capsys.readouterr().err

    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as root: a read-only folder is still writable")
        with pytest.raises(OutputNotWritable, match="Permission denied"):
            reproduce(locked / "rep", duration=SHORT, progress=False)
        with pytest.raises(OutputNotWritable):
            reproduce(locked, duration=SHORT, progress=False)
    finally:
        locked.chmod(0o700)


def test_atomic_path_leaves_the_old_file_or_the_new_one(tmp_path):
    target = tmp_path / "figure.png"
    target.write_bytes(b"old")
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as temporary:
        assert temporary.parent == tmp_path and temporary.suffix == ".png"
        temporary.write_bytes(b"half a")
        raise KeyboardInterrupt
    assert files_in(tmp_path) == ["figure.png"] and target.read_bytes() == b"old"
    with atomic_path(target) as temporary:
        temporary.write_bytes(b"new")
    assert files_in(tmp_path) == ["figure.png"] and target.read_bytes() == b"new"


# ---------------------------------------------------------------------- reproduce
def test_a_good_reproduction_is_complete(reproduced):
    manifest = check_complete(reproduced)
    assert manifest["command"] == "reproduce" and manifest["diverged"] == []
    assert manifest["runs"] == 44 and manifest["duration"] == SHORT
    listed = sorted(f["name"] for f in manifest["files"])
    assert listed == [n for n in files_in(reproduced) if n not in (LEDGER, MANIFEST)]
    assert {"summary.md", "table2.csv", "figures/fig13_sliding_surface.png",
            "results/section5_1_fxtsmc_rbf.npz", "results/section5_1_fxtsmc_rbf.json"} <= set(listed)
    assert_no_truncated_files(reproduced)


@pytest.mark.parametrize("tamper", ["change", "remove", "manifest"])
def test_a_tampered_reproduction_is_not_complete(reproduced, tmp_path, tamper):
    copy = tmp_path / "copy"
    shutil.copytree(reproduced, copy)
    check_complete(copy)
    if tamper == "change":
        table = copy / "table2.md"
        table.write_text(table.read_text().replace("|", "!", 1))  # same size, other content
        match = "table2.md is missing or changed"
    elif tamper == "remove":
        (copy / "figures" / "fig05_end_effector_path.png").unlink()
        match = "fig05_end_effector_path.png is missing or changed"
    else:
        (copy / MANIFEST).write_text((copy / MANIFEST).read_text()[:100])
        match = "is not an fxtrbf manifest"
    with pytest.raises(IncompleteOutput, match=match):
        check_complete(copy)


def test_force_replaces_an_earlier_reproduction_whole(reproduced, tmp_path):
    out = tmp_path / "rep"
    shutil.copytree(reproduced, out)
    with pytest.raises(OutputExists, match="earlier, complete fxtrbf reproduce output"):
        reproduce(out, duration=SHORT, progress=False, html=False)
    other = scenario_with(tmp_path, "factors = [0.9, 1.1]", "factors = [0.8]")
    reproduce(out, scenario=other, duration=SHORT, progress=False, html=False, force=True)
    names = files_in(out)
    assert "table_x0.8.md" in names
    assert not {"table2.md", "table3.csv", "figures/fig14_q1_decrease.png"} & set(names)  # old
    listed = {f["name"] for f in check_complete(out)["files"]}
    assert listed == set(names) - {LEDGER, MANIFEST}


@pytest.mark.parametrize("jobs,where", [(1, "run"), (2, "run"), (1, "figure"), (2, "figure")])
def test_ctrl_c_mid_reproduce_leaves_no_manifest_and_no_truncated_file(tmp_path, monkeypatch,
                                                                       jobs, where):
    calls = {"count": 0}
    if where == "run":  # after the Section 5.1 results and figures, during the table runs
        advance = reproduce_module.Progress.advance

        def interrupted(self, count=1, label=None):
            calls["count"] += 1
            if calls["count"] == 7:
                raise KeyboardInterrupt
            advance(self, count, label)

        monkeypatch.setattr(reproduce_module.Progress, "advance", interrupted)
    else:  # in the middle of writing the third figure (drawn by a worker, written here)
        write_bytes = OutputFolder.write_bytes

        def interrupted(self, name, data):
            calls["count"] += 1
            if calls["count"] == 3:
                with self.atomic(name) as temporary:
                    temporary.write_bytes(data[:len(data) // 2])
                    raise KeyboardInterrupt
            return write_bytes(self, name, data)

        monkeypatch.setattr(OutputFolder, "write_bytes", interrupted)
    out = tmp_path / "rep"
    with pytest.raises(KeyboardInterrupt):
        reproduce(out, duration=SHORT, jobs=jobs, progress=False, html=False)
    assert calls["count"] >= 3
    assert not (out / MANIFEST).exists()
    assert_no_truncated_files(out)
    with pytest.raises(IncompleteOutput, match="was interrupted or failed"):
        check_complete(out)
    with pytest.raises(OutputExists, match="earlier, unfinished fxtrbf reproduce output"):
        reproduce(out, duration=SHORT, progress=False, html=False)


# ---------------------------------------------------------------------- run, track, plot, play
def test_run_saves_a_diverged_record_and_finishes_its_folder(tmp_path, capsys):
    scenario = scenario_with(tmp_path, "error_bound = 1.0", "error_bound = 1e-9\nduration = 0.3",
                             name="fragile.toml")
    scenario.write_text(scenario.read_text().replace("duration = 25.0", ""))
    out = tmp_path / "runs"
    assert main(["run", str(scenario), "--controller", "smc", "--out", str(out)]) == 1
    captured = capsys.readouterr()
    assert "diverged: partial record" in captured.out
    assert f"smc diverged; the partial records are saved in {out}" in captured.err
    result = Result.load(out / "section5_smc.npz")
    assert "diverged" in result.metadata and 0 < len(result) < 300
    manifest = check_complete(out)
    assert manifest["diverged"] == ["smc"] and manifest["command"] == "run"


def test_track_saves_a_diverged_record(tmp_path, monkeypatch, capsys):
    from fxtrbf.app import track

    simulate = track.simulate
    runs = []

    def diverging(plant, controller, *args, **kwargs):  # the first run (smc) diverges
        result = simulate(plant, controller, *args, **kwargs)
        runs.append(controller)
        if len(runs) == 1:
            result.metadata["diverged"] = "error passed its bound (injected)"
            raise SimulationDiverged("smc diverged (injected)", result)
        return result

    monkeypatch.setattr(track, "simulate", diverging)
    out = tmp_path / "runs"
    assert main(["track", "paper_arm", "--duration", "0.3", "--controller", "smc", "fxtsmc",
                 "--out", str(out)]) == 1
    assert "smc diverged; the partial records are saved" in capsys.readouterr().err
    assert check_complete(out)["diverged"] == ["smc"]
    assert {"paper_arm_smc.npz", "paper_arm_fxtsmc.json"} <= set(files_in(out))
    runs.clear()
    assert main(["track", "paper_arm", "--duration", "0.3", "--controller", "smc"]) == 1
    assert "nothing was saved (pass --out" in capsys.readouterr().err


def test_track_without_out_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["track", "paper_arm", "--duration", "0.3", "--controller", "fxtsmc"]) == 0
    assert files_in(tmp_path) == []


def test_track_out_is_complete_and_refused_again_without_force(tmp_path, capsys):
    out = tmp_path / "runs"
    command = ["track", "paper_arm", "--duration", "0.3", "--controller", "fxtsmc", "--out", str(out)]
    assert main(command) == 0
    assert [f["name"] for f in check_complete(out)["files"]] == [
        "metrics.csv", "metrics.json", "paper_arm_fxtsmc.json", "paper_arm_fxtsmc.npz"]
    assert main(command) == 2
    assert "pass --force to replace it whole" in capsys.readouterr().err
    assert main([*command, "--force"]) == 0
    check_complete(out)


def test_plot_and_play_html_write_one_file_atomically(tmp_path, monkeypatch, capsys):
    from fxtrbf.analysis import playback

    assert main(["run", "section5", "--controller", "smc", "--duration", "0.2",
                 "--out", str(tmp_path / "runs")]) == 0
    result = tmp_path / "runs" / "section5_smc.npz"
    figure = tmp_path / "overview.png"
    save = plots.save

    def interrupted(figure, path):
        path.write_bytes(b"\x89PNG half")
        raise KeyboardInterrupt

    monkeypatch.setattr(plots, "save", interrupted)
    assert main(["plot", str(result), "--out", str(figure)]) == 130
    assert not figure.exists() and files_in(tmp_path).count("overview.png") == 0
    monkeypatch.setattr(plots, "save", save)
    assert main(["plot", str(result), "--out", str(figure)]) == 0
    assert_whole(figure)

    page = tmp_path / "replay.html"
    page.write_text("<html>an earlier replay</html>")
    monkeypatch.setattr(playback, "replay_html", lambda *a, **k: "<html>new</html>\n")
    assert main(["play", str(result), "--html", str(page)]) == 2  # exists: refused
    assert main(["play", str(result), "--html", str(page), "--force"]) == 0
    assert page.read_text() == "<html>new</html>\n"

    def interrupted_page(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(playback, "replay_html", interrupted_page)
    assert main(["play", str(result), "--html", str(page), "--force"]) == 130
    assert page.read_text() == "<html>new</html>\n"  # the earlier file, whole
    assert not [n for n in files_in(tmp_path) if is_partial(n)]
    capsys.readouterr()


def test_a_plot_beside_a_result_is_replaced_with_its_folder(tmp_path, monkeypatch):
    from fxtrbf.analysis import playback

    out = tmp_path / "runs"
    command = ["run", "section5", "--controller", "smc", "--duration", "0.2", "--out", str(out)]
    assert main(command) == 0
    assert main(["plot", str(out / "section5_smc.npz")]) == 0  # beside the result
    monkeypatch.setattr(playback, "replay_html", lambda *a, **k: "<html></html>\n")
    assert main(["play", str(out / "section5_smc.npz"), "--html", str(out / "r" / "replay.html")]) == 0
    check_complete(out)  # the manifest still holds: it lists what run wrote
    assert main([*command, "--force"]) == 0  # the plot and the replay are fxtrbf's: replaced too
    assert files_in(out) == [LEDGER, MANIFEST, "metrics.csv", "metrics.json", "section5_smc.json",
                             "section5_smc.npz"]


def test_two_commands_into_one_folder_are_refused_while_the_first_runs(tmp_path):
    import subprocess
    import sys
    import time

    from fxtrbf.app.output import OutputFolder
    from fxtrbf.errors import OutputExists

    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-c",
                              f"from fxtrbf.app.output import OutputFolder\n"
                              f"folder = OutputFolder({str(out)!r}, 'campaign')\n"
                              "print('locked', flush=True)\nimport time\ntime.sleep(30)"],
                             stdout=subprocess.PIPE, text=True)
    try:
        assert first.stdout.readline().strip() == "locked"
        with pytest.raises(OutputExists, match="another fxtrbf command is writing"):
            OutputFolder(out, "campaign", resume=True)
    finally:
        first.kill()
        first.wait(timeout=30)
    time.sleep(0.1)
    OutputFolder(out, "campaign", resume=True).finish()  # the lock died with its process
