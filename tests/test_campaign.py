"""Campaigns: sampling, the paired runs, storage, resume after kills, Dask, report, bad files."""

import json
import os
import pickle
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fxtrbf import jit
from fxtrbf.app.campaign import (
    Distribution,
    load_campaign,
    load_results,
    packaged_campaigns,
    run_campaign,
)
from fxtrbf.app.campaign.sampling import draw_samples, unit_points
from fxtrbf.app.campaign.store import METRICS, CampaignStore
from fxtrbf.app.output import check_complete
from fxtrbf.errors import (
    CampaignDatabaseError,
    InvalidParameter,
    InvalidScenario,
    OutputExists,
)
from fxtrbf.sim.result import Result

CAMPAIGN = """
name = "tiny"
scenario = "section5"
controllers = ["fxtsmc_rbf_residual", "fxtsmc"]
samples = {samples}
seed = 3
chunk = {chunk}
worst = 1
{extra}
[[uncertainty]]
parameter = "mass_scale"
link = "*"
distribution = "normal"
mean = 1.0
std = 0.1
low = 0.7
high = 1.3

[[uncertainty]]
parameter = "friction"
joint = "joint2"
distribution = "uniform"
low = 0.0
high = 0.5
"""


def write_campaign(folder: Path, samples=3, chunk=1, extra="", name="tiny.toml") -> Path:
    path = folder / name
    path.write_text(CAMPAIGN.format(samples=samples, chunk=chunk, extra=extra))
    return path


def comparable(results):
    """Everything a campaign computed except wall-clock times."""
    def plain(values):
        return [None if np.isnan(v) else v for v in values.tolist()]

    return {c: {m.name: plain(results.metrics[c][m.name]) for m in METRICS if m.name != "wall_time"}
            | {"status": results.status[c].tolist()} for c in results.controllers}


# ---------------------------------------------------------------- distributions and sampling
def test_truncated_distributions_stay_in_their_bounds_and_keep_their_shape():
    u = (np.arange(1000) + 0.5) / 1000
    normal = Distribution("normal", low=0.9, high=1.3, mean=1.0, std=0.1).values(u)
    assert normal.min() >= 0.9 and normal.max() <= 1.3
    assert abs(np.median(normal) - 1.02) < 0.02  # truncated more below than above: median moves up
    lognormal = Distribution("lognormal", low=0.0, high=5.0, median=0.5, sigma=0.7).values(u)
    assert abs(np.median(lognormal) - 0.5) < 0.01 and lognormal.max() <= 5.0
    uniform = Distribution("uniform", low=-1.0, high=3.0).values(u)
    np.testing.assert_allclose(uniform, -1.0 + 4.0 * u)


@pytest.mark.parametrize("kwargs, match", [
    ({"kind": "beta"}, "one of"),
    ({"kind": "uniform", "low": 0.0}, "finite low and high"),
    ({"kind": "uniform", "low": 2.0, "high": 1.0}, "low < high"),
    ({"kind": "normal", "std": 0.0}, "std > 0"),
    ({"kind": "lognormal", "median": -1.0}, "median > 0"),
    ({"kind": "normal", "mean": 0.0, "std": 1.0, "low": 50.0, "high": 60.0}, "almost none"),
])
def test_bad_distributions_are_refused(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        Distribution(**kwargs)


@pytest.mark.parametrize("sampler", ["sobol", "latin_hypercube", "random"])
def test_samplers_are_seeded_and_stratified(sampler):
    a, b = unit_points(sampler, 64, 3, seed=5), unit_points(sampler, 64, 3, seed=5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, unit_points(sampler, 64, 3, seed=6))
    assert np.all((a > 0) & (a < 1))
    if sampler != "random":  # each column has one point in each of 8 equal bins, 8 times
        for column in a.T:
            np.testing.assert_array_equal(np.bincount((column * 8).astype(int), minlength=8),
                                          np.full(8, 8))


def test_samples_follow_the_file_and_plants_are_paired(tmp_path):
    spec = load_campaign(write_campaign(tmp_path, samples=8))
    assert spec.columns == ["mass_scale[link1]", "mass_scale[link2]", "friction[joint2]"]
    samples = draw_samples(spec)
    assert samples.shape == (8, 3)
    assert np.all((samples[:, :2] >= 0.7) & (samples[:, :2] <= 1.3))
    values = dict(zip(spec.columns, samples[0]))
    scenario = spec.scenario_for(values, 0)
    assert scenario.plant.mass_scale["link2"] == pytest.approx(values["mass_scale[link2]"])
    assert scenario.plant.friction == (0.0, pytest.approx(values["friction[joint2]"]))
    assert scenario.plant.mass_ramp is not None  # base_plant = "scenario" keeps the m2 ramp
    nominal = scenario.build_nominal()
    plant = scenario.plant.build(nominal).at(0.0)
    assert plant.friction[1] == pytest.approx(nominal.friction[1] + values["friction[joint2]"])


def test_sensor_noise_differs_between_samples_but_not_between_controllers(tmp_path):
    extra = ('\n[[uncertainty]]\nparameter = "position_noise"\ndistribution = "uniform"\n'
             'low = 0.0\nhigh = 1e-4\n')
    spec = load_campaign(write_campaign(tmp_path, extra=extra))
    values = dict(zip(spec.columns, draw_samples(spec)[0]))
    first, again, second = (spec.scenario_for(values, 0), spec.scenario_for(values, 0),
                            spec.scenario_for(values, 1))
    assert first.sensing == again.sensing
    assert first.sensing.seed != second.sensing.seed
    assert first.sensing.position_noise == pytest.approx(values["position_noise"])


def test_the_spec_and_every_model_kind_survive_a_pickle(tmp_path, paper_arm):
    from fxtrbf.robot.model import RobotModel
    from fxtrbf.robot.paper_arm import paper_arm_urdf
    from fxtrbf.robot.perturb import LinearRamp, TimeVaryingMass, add_payload, scale_link_com

    spec = load_campaign(write_campaign(tmp_path))
    assert pickle.loads(pickle.dumps(spec)) == spec
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(paper_arm_urdf())
    models = [
        RobotModel.load("ur5"), RobotModel.load("panda"), RobotModel.load("kinova"),
        RobotModel.from_urdf(str(urdf), gravity=(0.0, -9.81, 0.0)),
        RobotModel.from_urdf_string(paper_arm_urdf(), gravity=(0.0, -9.81, 0.0)),
        scale_link_com(add_payload(paper_arm, "link2", 1.0), "link1", 1.1),
        TimeVaryingMass(paper_arm, "link2", LinearRamp(1.0, 1.2, 0.0, 1.0)).at(0.5),
    ]
    rng = np.random.default_rng(0)
    for model in models:
        copy = pickle.loads(pickle.dumps(model))
        q, v = rng.uniform(-1, 1, model.n), rng.uniform(-1, 1, model.n)
        np.testing.assert_array_equal(copy.mass(q), model.mass(q))
        np.testing.assert_array_equal(copy.bias(q, v), model.bias(q, v))
        np.testing.assert_array_equal(copy.friction, model.friction)


# ---------------------------------------------------------------- bad campaign files
BAD_FILES = [
    ('scenario = "nope"', "scenario"),
    ('controllers = ["ctc"]', "not a controller"),
    ("samples = 0", "samples"),
    ('sampler = "halton"', "sampler"),
    ("chunk = 0", "chunk"),
    ("bogus = 1", "unknown key"),
    ('[[uncertainty]]\nparameter = "mass"\ndistribution = "uniform"\nlow = 0.5\nhigh = 1.5',
     "parameter"),
    ('[[uncertainty]]\nparameter = "mass_scale"\nlink = "elbow"\ndistribution = "uniform"\n'
     'low = 0.5\nhigh = 1.5', "elbow"),
    ('[[uncertainty]]\nparameter = "mass_scale"\nlink = "link1"\ndistribution = "normal"\n'
     'mean = 1.0\nstd = 0.2', "truncate it"),
    ('[[uncertainty]]\nparameter = "payload_mass"\ndistribution = "uniform"\nlow = -1.0\nhigh = 1.0',
     "must be >= 0"),
    ('[[uncertainty]]\nparameter = "payload_mass"\nlink = "link2"\ndistribution = "uniform"\n'
     'low = 0.0\nhigh = 1.0', "whole arm"),
    ('[[uncertainty]]\nparameter = "friction"\njoint = "joint9"\ndistribution = "uniform"\n'
     'low = 0.0\nhigh = 1.0', "joint9"),
    ('[[uncertainty]]\nparameter = "friction"\njoint = "joint2"\ndistribution = "uniform"\n'
     'low = 0.0\nhigh = 1.0', "sampled twice"),
    ('[[uncertainty]]\nparameter = "friction"\njoint = "joint1"\ndistribution = "uniform"\n'
     'low = 0.0', "both low and high"),
    ('[[uncertainty]]\nparameter = "delay"\ndistribution = "lognormal"\nmedian = 1.0\nsigma = 0.0',
     "sigma"),
    ('[[uncertainty]]\nparameter = "payload_com_z"\ndistribution = "uniform"\nlow = 0.0\nhigh = 0.1',
     "without payload_mass"),
    ('[[uncertainty]]\nparameter = "disturbance_frequency"\ndistribution = "uniform"\nlow = 0.5\n'
     'high = 2.0', "without disturbance_amplitude"),
    ('[sensing]\nvelocity = "low_pass"\n[[uncertainty]]\nparameter = "velocity_noise"\n'
     'distribution = "uniform"\nlow = 0.0\nhigh = 0.01', "the sample .* is refused"),
]


@pytest.mark.parametrize("line, match", BAD_FILES, ids=[m for _, m in BAD_FILES])
def test_bad_campaign_files_name_the_key(tmp_path, line, match):
    text = CAMPAIGN.format(samples=2, chunk=1, extra="")
    if line.startswith("[") or line.startswith("bogus"):
        text += "\n" + line + "\n"
    else:
        key = line.split(" = ")[0]
        text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(key + " "))
        text = line + "\n" + text
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidScenario, match=match) as error:
        load_campaign(path)
    assert str(path) in str(error.value)


def test_campaign_files_that_are_not_toml_or_not_there(tmp_path):
    with pytest.raises(InvalidScenario, match="packaged campaigns"):
        load_campaign(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe name = 1")
    with pytest.raises(InvalidScenario, match="UTF-8"):
        load_campaign(bad)
    bad.write_text("name = ")
    with pytest.raises(InvalidScenario, match="not valid TOML"):
        load_campaign(bad)


def test_bad_options_fail_before_any_work(tmp_path):
    path = write_campaign(tmp_path)
    for kwargs, error in (({"workers": 0}, InvalidParameter), ({"workers": True}, InvalidParameter),
                          ({"samples": -1}, InvalidScenario), ({"duration": float("nan")}, InvalidScenario),
                          ({"resume": True, "force": True}, InvalidParameter),
                          ({"scheduler": "tcp://127.0.0.1:1"}, InvalidParameter)):
        with pytest.raises(error):
            run_campaign(path, tmp_path / "out", **({"duration": 0.2} | kwargs))
    assert not (tmp_path / "out" / "campaign.sqlite").exists()
    (tmp_path / "file").write_text("mine")
    with pytest.raises(OutputExists, match="is a file"):
        run_campaign(path, tmp_path / "file", duration=0.2)
    assert (tmp_path / "file").read_text() == "mine"


# ---------------------------------------------------------------- running, storing, reporting
def test_a_campaign_runs_every_pair_and_reports(tmp_path):
    out = tmp_path / "out"
    results = run_campaign(write_campaign(tmp_path), out, duration=1.0)
    assert set(results.controllers) == {"fxtsmc_rbf_residual", "fxtsmc"}
    for c in results.controllers:
        assert list(results.status[c]) == ["finished"] * 3
        assert np.all(results.metrics[c]["rmse"] > 0)
    # the adaptive controller beats plain FxTSMC on each plant (the network learns the change)
    assert np.all(results.effective_rmse("fxtsmc_rbf_residual") < results.effective_rmse("fxtsmc"))
    manifest = check_complete(out)
    names = {f["name"] for f in manifest["files"]}
    assert {"campaign.sqlite", "runs.csv", "report.md", "figures/rmse_ecdf.png"} <= names
    report = (out / "report.md").read_text()
    assert "## Paired win rates" in report and "100 %" in report
    assert len((out / "runs.csv").read_text().splitlines()) == 1 + 3 * 2
    worst = sorted((out / "worst").glob("*.npz"))
    assert len(worst) == 2  # one per controller
    replay = Result.load(worst[0])
    assert replay.metadata["campaign"]["name"] == "tiny" and np.all(np.isfinite(replay.ee))
    # the stored run of that sample is the replay's (same plant, same run)
    again = load_results(out)
    assert comparable(again) == comparable(results)


def test_a_diverging_sample_is_stored_as_diverged_and_loses(tmp_path):
    extra = ('\n[[uncertainty]]\nparameter = "disturbance_amplitude"\njoint = "joint1"\n'
             'distribution = "uniform"\nlow = 4000.0\nhigh = 5000.0\n')
    results = run_campaign(write_campaign(tmp_path, samples=2, extra=extra), tmp_path / "out",
                           duration=1.0)
    for c in results.controllers:
        assert list(results.status[c]) == ["diverged", "diverged"]
        assert np.all(results.metrics[c]["diverged_at"] < 1.0)
        assert results.success_rate(c)[0] == 0.0
    assert "| 2 |" in (tmp_path / "out" / "report.md").read_text()  # the diverged column


def test_rows_are_unique_and_a_repeated_chunk_adds_nothing(tmp_path):
    store = CampaignStore.create(tmp_path / "c.sqlite", "fingerprint", "text", ["x"],
                                 np.array([[1.0], [2.0]]), "0", {"controllers": ["a"]})
    row = {"sample": 0, "controller": "a", "status": "finished", "rmse": 0.1, "rmse_joints": [0.1]}
    assert store.add_runs([row]) == 1
    assert store.add_runs([row, dict(row, rmse=0.2)]) == 0
    assert store.runs()[0]["rmse"] == 0.1 and len(store.runs()) == 1
    store.close()


@pytest.mark.parametrize("content", [b"not a database at all" * 100, "foreign", "other_schema"])
def test_corrupt_or_foreign_databases_are_refused(tmp_path, content):
    path = write_campaign(tmp_path)
    out = tmp_path / "out"
    run_campaign(path, out, duration=0.3, report=False)
    database = out / "campaign.sqlite"
    if content == "foreign":
        database.unlink()
        with sqlite3.connect(database) as db:
            db.execute("CREATE TABLE meta (key TEXT, value TEXT)")
            db.execute("INSERT INTO meta VALUES ('format', 'something-else')")
    elif content == "other_schema":
        with sqlite3.connect(database) as db:
            db.execute("UPDATE meta SET value = '99' WHERE key = 'schema'")
    else:
        database.write_bytes(content)
    with pytest.raises(CampaignDatabaseError):
        run_campaign(path, out, duration=0.3, resume=True)
    with pytest.raises(CampaignDatabaseError):
        load_results(out)


def test_resume_refuses_another_campaign_and_leaves_a_complete_folder_complete(tmp_path):
    path = write_campaign(tmp_path)
    out = tmp_path / "out"
    run_campaign(path, out, duration=0.3)
    with pytest.raises(CampaignDatabaseError, match="another campaign"):
        run_campaign(path, out, duration=0.3, samples=4, resume=True)
    check_complete(out)
    with pytest.raises(OutputExists, match="--resume"):
        run_campaign(path, out, duration=0.3)
    results = run_campaign(path, out, duration=0.3, samples=4, force=True)
    assert len(results.samples) == 4
    check_complete(out)


# ---------------------------------------------------------------- kills and resume
def _driver(path, out, *extra, duration=3.0):
    return subprocess.Popen(
        [sys.executable, "-m", "fxtrbf.app.cli", "campaign", str(path), "--out", str(out),
         "--duration", str(duration), "--quiet", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _rows(database: Path) -> int:
    try:
        with sqlite3.connect(f"file:{database}?mode=ro", uri=True, timeout=5) as db:
            return db.execute("SELECT count(*) FROM runs").fetchone()[0]
    except sqlite3.Error:
        return 0


def _wait_for_rows(database: Path, count: int, process, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while _rows(database) < count:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no rows in time"
        time.sleep(0.02)


def test_a_driver_killed_mid_campaign_resumes_to_the_same_results(tmp_path):
    path = write_campaign(tmp_path, samples=20)  # 40 runs: enough left when the kill comes
    out = tmp_path / "out"
    driver = _driver(path, out)
    _wait_for_rows(out / "campaign.sqlite", 3, driver)
    driver.send_signal(signal.SIGKILL)
    driver.wait(timeout=30)
    assert driver.returncode == -signal.SIGKILL
    stored = _rows(out / "campaign.sqlite")
    assert 3 <= stored < 40
    assert not (out / "manifest.json").exists()
    with sqlite3.connect(out / "campaign.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    resumed = run_campaign(path, out, duration=3.0, resume=True)
    check_complete(out)
    fresh = run_campaign(path, tmp_path / "fresh", duration=3.0)
    assert comparable(resumed) == comparable(fresh)
    with sqlite3.connect(out / "campaign.sqlite") as db:
        assert db.execute("SELECT count(*) FROM runs").fetchone()[0] == 40


def _children(pid: int) -> list[int]:
    """The worker processes of the driver ``pid``: forked (its own command line) or spawned."""
    found = []
    driver = Path(f"/proc/{pid}/cmdline").read_bytes()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
                cmdline = Path(f"/proc/{entry}/cmdline").read_bytes()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid and (
                    cmdline == driver or b"spawn_main" in cmdline):
                found.append(int(entry))
    return found


LOADED_IN_WORKERS = """
from fxtrbf.app.executors import local_pool

def loaded():  # in a worker, before its first run
    from fxtrbf.sim import closed_loop
    return bool(closed_loop.run_ticks.signatures)

with local_pool(2) as pool:
    print(all(pool.submit(loaded).result(timeout=300) for _ in range(2)))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux") or not jit.ENABLED,
                    reason="the workers are forked, kernels loaded, on Linux with the compiler on")
def test_a_local_worker_starts_with_every_kernel_loaded():
    # a fresh driver (this test process has its kernels loaded already): its workers are forked
    # once it has loaded every kernel, so that a worker's first run loads nothing
    done = subprocess.run([sys.executable, "-c", LOADED_IN_WORKERS], capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"


@pytest.mark.skipif(not sys.platform.startswith("linux") or not jit.ENABLED,
                    reason="the workers are forked, kernels loaded, on Linux with the compiler on")
def test_a_pool_that_compiles_first_says_so(monkeypatch):
    import warnings

    from fxtrbf.app.executors import FirstCompile, local_pool

    with warnings.catch_warnings():
        warnings.simplefilter("error", FirstCompile)  # the kernels are cached: nothing to say
        with local_pool(1):
            pass
    monkeypatch.setattr(jit, "cached", lambda kernel: False)  # as on a fresh install
    with pytest.warns(FirstCompile, match="compiling the kernels once"):
        with local_pool(1):
            pass


def _held_locks() -> list[str]:
    """In a worker: the output folders whose locks it holds."""
    from fxtrbf.app import output

    return list(output._HELD)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork and flock: Linux")
def test_a_forked_worker_leaves_the_output_lock_to_its_driver(tmp_path):
    from fxtrbf.app.executors import local_pool
    from fxtrbf.app.output import OutputFolder

    folder = OutputFolder(tmp_path / "out", "campaign")  # this process locks it
    with local_pool(1) as pool:
        assert pool._mp_context.get_start_method() == "fork"
        assert pool.submit(_held_locks).result(timeout=120) == []  # the worker holds no lock
    folder.finish()


DRIVER_WITH_WORKERS = """
import time
from fxtrbf.app.executors import local_pool

def nap(seconds):
    time.sleep(seconds)
    return seconds

with local_pool(2) as pool:
    for future in [pool.submit(nap, 0.5) for _ in range(200)]:
        future.result()
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forked workers: Linux")
def test_the_workers_of_a_killed_driver_end_with_it():
    driver = subprocess.Popen([sys.executable, "-c", DRIVER_WITH_WORKERS])
    try:
        deadline = time.monotonic() + 120
        while len(_children(driver.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = _children(driver.pid)
        assert len(workers) == 2, "the driver started no workers"
    finally:
        driver.kill()
        driver.wait(timeout=30)

    def alive(pid: int) -> bool:
        try:
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except OSError:
            return False

    deadline = time.monotonic() + 20
    while any(map(alive, workers)) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = [pid for pid in workers if alive(pid)]
    for pid in left:  # do not leave them to the next test
        os.kill(pid, signal.SIGKILL)
    assert not left, "workers outlived their killed driver"


def test_a_killed_worker_is_replaced_and_the_campaign_completes(tmp_path):
    # 80 runs of 20 s: ~2 s of work for two workers, so that the kill comes while they work
    # (20 runs of 3 s had all been done when the kill came, on a fast machine).
    path = write_campaign(tmp_path, samples=40)
    out = tmp_path / "out"
    driver = _driver(path, out, "--workers", "2", duration=20.0)
    _wait_for_rows(out / "campaign.sqlite", 2, driver)
    workers = _children(driver.pid)
    assert workers, "no worker processes found"
    assert _rows(out / "campaign.sqlite") < 80, "the campaign ended before the kill: make it longer"
    os.kill(workers[0], signal.SIGKILL)
    _, stderr = driver.communicate(timeout=300)
    assert driver.returncode == 0, stderr
    assert "a worker died" in stderr
    check_complete(out)
    with sqlite3.connect(out / "campaign.sqlite") as db:
        assert db.execute("SELECT count(*), count(DISTINCT sample || controller) FROM runs"
                          ).fetchone() == (80, 80)


# ---------------------------------------------------------------- the same numbers everywhere
def test_one_worker_two_workers_and_dask_give_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    path = write_campaign(tmp_path, samples=4, chunk=1)
    one = run_campaign(path, tmp_path / "one", duration=1.0, report=False)
    two = run_campaign(path, tmp_path / "two", duration=1.0, workers=2, report=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, host="127.0.0.1") as cluster, \
            distributed.Client(cluster) as client:
        local = run_campaign(path, tmp_path / "dask", duration=1.0, report=False,
                             executor=client.get_executor(pure=False))
    assert comparable(one) == comparable(two) == comparable(local)
    np.testing.assert_array_equal(one.parameters, local.parameters)


def test_a_campaign_on_separate_dask_scheduler_and_worker_processes(tmp_path):
    pytest.importorskip("distributed")
    scheduler_file = tmp_path / "scheduler.json"
    bin_dir = Path(sys.executable).parent
    scheduler = subprocess.Popen(
        [str(bin_dir / "dask"), "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(scheduler_file)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline and scheduler.poll() is None
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen(
            [str(bin_dir / "dask"), "worker", address, "--nworkers", "1", "--nthreads", "1",
             "--host", "127.0.0.1", "--no-dashboard"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        path = write_campaign(tmp_path, samples=4, chunk=2)
        cli = subprocess.run(
            [sys.executable, "-m", "fxtrbf.app.cli", "campaign", str(path), "--out",
             str(tmp_path / "cluster"), "--duration", "1", "--scheduler", address, "--quiet"],
            capture_output=True, text=True, timeout=300)
        assert cli.returncode == 0, cli.stderr
        local = run_campaign(path, tmp_path / "local", duration=1.0, report=False)
        assert comparable(load_results(tmp_path / "cluster")) == comparable(local)
    finally:
        for process in (worker, scheduler):
            if process is not None:
                process.terminate()
                try:
                    process.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    process.kill()


def test_the_packaged_campaigns_load():
    assert set(packaged_campaigns()) >= {"section5_campaign", "ur5_payload_campaign"}
    for name in packaged_campaigns():
        spec = load_campaign(name, samples=2)
        assert spec.samples == 2 and draw_samples(spec).shape == (2, len(spec.columns))


def test_a_lognormal_scale_factor_is_accepted_without_truncation(tmp_path):
    extra = ('\n[[uncertainty]]\nparameter = "inertia_scale"\nlink = "link1"\n'
             'distribution = "lognormal"\nmedian = 1.0\nsigma = 0.1\n')
    spec = load_campaign(write_campaign(tmp_path, extra=extra))
    assert np.all(draw_samples(spec)[:, -1] > 0)


def test_a_spec_changed_in_python_is_another_campaign(tmp_path):
    import dataclasses

    spec = load_campaign(write_campaign(tmp_path), duration=0.3)
    out = tmp_path / "out"
    run_campaign(spec, out, report=False)
    changed = dataclasses.replace(spec, seed=9)
    assert changed.fingerprint != spec.fingerprint
    with pytest.raises(CampaignDatabaseError, match="another campaign"):
        run_campaign(changed, out, resume=True)
    # comments and report settings are not part of it
    assert dataclasses.replace(spec, worst=5, success_rmse=0.5).fingerprint == spec.fingerprint


@pytest.mark.parametrize("field, value", [("samples", 0), ("chunk", 0), ("samples", 2.5),
                                          ("sampler", "halton"), ("base_plant", "nomnal")])
def test_campaign_specs_check_their_fields(tmp_path, field, value):
    import dataclasses

    spec = load_campaign(write_campaign(tmp_path))
    with pytest.raises(InvalidParameter, match=field):
        dataclasses.replace(spec, **{field: value})


def test_the_report_command_reproduces_the_overrides(tmp_path):
    results_dir = tmp_path / "out"
    run_campaign(write_campaign(tmp_path), results_dir, duration=0.25, samples=2)
    report = (results_dir / "report.md").read_text()
    assert "--samples 2 --duration 0.25" in report


def test_unfinished_runs_are_grouped_by_reason_with_a_count_and_an_example():
    from fxtrbf.app.campaign.report import group_reasons

    status = np.array(["finished", "failed", "failed", "diverged", "failed", ""], dtype=object)
    messages = np.array(["", "plant: too stiff for RK4 at 1 ms: substeps >= 3",
                         "plant: too stiff for RK4 at 1 ms: substeps >= 12",
                         "the position error reached 3.2 rad > error_bound=1 at t=0.41 s",
                         "InvalidParameter: payload mass 1e7 kg", ""], dtype=object)
    groups = group_reasons(status, messages)
    assert [(g[0], g[2], g[3]) for g in groups] == [("failed", 2, 1), ("diverged", 1, 3),
                                                    ("failed", 1, 4)]
    assert groups[0][1] == "plant: too stiff for RK# at # ms: substeps >= #"
    assert groups[0][4] == messages[1]
