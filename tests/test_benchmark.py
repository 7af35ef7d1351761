"""fusionodom benchmark: content-addressed store, resume, Ray vs in-process, the table."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import math

import numpy as np
import pytest

from fusionodom.benchmark import (
    BenchmarkConfig,
    Executor,
    TaskGraph,
    TaskStore,
    benchmark_profile,
    plan_benchmark,
    run_benchmark,
)
from fusionodom.benchmark.aggregate import Stat, pool_logs, undertrained_models
from fusionodom.benchmark.graph import Task
from fusionodom.benchmark.report import findings
from fusionodom.cli import main
from fusionodom.errors import ConfigError, FusionOdomError, OutputExistsError
from fusionodom.io import RadarLog
from fusionodom.sim import SensorConfig
from fusionodom.sim.splits import SplitRecipe, SplitSpec

HAVE_TRAIN = importlib.util.find_spec("fusionodom.train") is not None
TINY_SENSOR = SensorConfig(num_azimuths=128, num_bins=512, bin_size_m=0.2)

# Tiny learned models (as tests/learned_fixtures.py): a handful of steps each.
_OPTIM = {"batch_size": 4, "epochs": 1, "num_workers": 0, "device": "cpu", "lr": 3e-3}
TINY_MASK = {
    "net": {"backbone": "test_resnet", "stride": 8, "aspp_channels": 16, "norm": "group"},
    "cart_pixels": 64,
    "resolution_m": 0.5,
    "matcher": {"max_translation_m": 6.0, "n_angles": 90},
    "optim": _OPTIM,
}
TINY_DAVE = {
    "net": {"backbone": "test_resnet", "hidden": [32, 32], "head_hidden": 16, "bins": 31,
            "norm": "group"},
    "input": {"kind": "ncc", "n_rows": 16, "max_range_m": 40.0, "range_step_m": 0.2,
              "max_lag": 12},
    "optim": _OPTIM,
}


def tiny_config(**kw) -> BenchmarkConfig:
    recipe = SplitRecipe(
        train=SplitSpec(name="train", routes=("campus",), minutes=0.05, log_seconds=3),
        val=SplitSpec(name="val", routes=("tunnel",), minutes=0.05, log_seconds=3),
        test=SplitSpec(name="test", routes=("tunnel", "campus"), minutes=0.1, log_seconds=3),
    )
    base = dict(
        profile="cpu",
        seeds=2,
        recipe=recipe,
        sensor=TINY_SENSOR,
        learned=HAVE_TRAIN,
        mask_overrides=TINY_MASK,
        dave_overrides=TINY_DAVE,
        train_steps=2,
        estimator_options={"correlative": {"cart_pixels": 64, "cart_resolution_m": 0.5}},
    )
    return BenchmarkConfig(**{**base, **kw})


def _rows(outcome) -> list[dict]:
    return [r.to_dict() for r in outcome.table]


@pytest.fixture(scope="module")
def ray_session():
    """One local two-CPU Ray instance for the Ray tests, started as the executor does."""
    with Executor(workers=2).ray_session() as ray:
        yield ray


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted in-process run (one torch thread, as a Ray worker has)."""
    out = tmp_path_factory.mktemp("bench_ref")
    outcome = run_benchmark(tiny_config(), out, executor=Executor(threads=1, progress=False))
    return out, outcome


def test_task_keys_are_content_addresses():
    log = Task("simulate", {"route": "tunnel", "seed": 1})
    same = Task("simulate", {"seed": 1, "route": "tunnel"})
    other = Task("simulate", {"route": "tunnel", "seed": 2})
    assert log.key == same.key and log.key != other.key
    # A task's key changes with any upstream change (its deps' keys are hashed).
    ev = Task("evaluate", {"rows": {}}, {"log": log})
    ev2 = Task("evaluate", {"rows": {}}, {"log": other})
    assert ev.key != ev2.key
    graph = TaskGraph([ev, Task("evaluate", {"rows": {}}, {"log": same})])
    assert len(graph) == 2  # the equal simulate and evaluate tasks are one each
    assert list(graph)[0].kind == "simulate"  # dependencies first


def test_pool_logs_weights_by_segments():
    a = {"translation_error_pct": 2.0, "rotation_error_deg_per_km": 10.0, "segments": 3,
         "catastrophic_frames": 1, "frames": 10}
    b = {"translation_error_pct": 6.0, "rotation_error_deg_per_km": 30.0, "segments": 1,
         "catastrophic_frames": 4, "frames": 20}
    p = pool_logs([a, b])
    assert p["translation_error_pct"] == pytest.approx((3 * 2 + 6) / 4)
    assert p["rotation_error_deg_per_km"] == pytest.approx((3 * 10 + 30) / 4)
    assert (p["catastrophic_frames"], p["frames"]) == (5, 30)
    s = Stat.of([1.0, 3.0, None])
    assert s.mean == 2.0 and s.std == pytest.approx(math.sqrt(2.0))
    assert Stat.of([4.0]).std is None


def test_benchmark_table_and_outputs(reference):
    out, outcome = reference
    names = [r.name for r in outcome.table]
    learned = ["no-doppler-400", "no-doppler-200", "full-scan", "2-channel-doppler", "fused"]
    project = ["2-channel-doppler+doppler", "kalman", "pose-graph"]
    assert names == (
        ["raw", *learned, "doppler", "dave", *project] if HAVE_TRAIN else ["raw", "doppler"]
    ) + ["raw+doppler", "raw+doppler kalman", "raw+doppler pose-graph", "raw (unmodulated)"]
    # Every row: both seeds scored, std over the two seeds, frames = both test logs.
    for r in outcome.table:
        t = r.stats["translation_error_pct"]
        assert len(t.values) == 2 and all(v is not None for v in t.values)
        assert t.std == pytest.approx(np.std(t.values, ddof=1))
        assert r.stats["frames"].mean == 2 * 11  # two 12-scan test logs per seed
    # The pooled value of a seed is the segment-weighted mean of its logs' results.
    store = TaskStore(out)
    seed0 = [i for i in outcome.plan.items if i.seed == 0]
    per_log = [store.result(i.tasks[0].key)["rows"]["raw"] for i in seed0]
    assert outcome.table[0].stats["translation_error_pct"].values[0] == pytest.approx(
        pool_logs(per_log)["translation_error_pct"]
    )
    data = json.loads((out / "results.json").read_text())
    assert [r["name"] for r in data["rows"]] == names
    assert data["rows"][0]["paper_rdd"] == {"translation_error_pct": 58.35,
                                            "rotation_error_deg_per_km": 34.83}
    md = (out / "results.md").read_text()
    assert "58.35" in md and "± " in md and "real RDD" in md
    # The rows on unmodulated logs say so, in the table, the text and results.json.
    nomod = ["no-doppler-400", "raw (unmodulated)"] if HAVE_TRAIN else ["raw (unmodulated)"]
    assert [r["name"] for r in data["rows"] if r["sensor"]] == nomod
    assert all(r["sensor"]["overrides"] == {"doppler_beta_s": 0.0} for r in data["rows"]
               if r["sensor"])
    assert f"Rows {', '.join(f'`{n}`' for n in nomod)} are trained and scored on unmodulated" in md
    assert data["sensor_notes"] and "doppler_beta_s = 0" in data["sensor_notes"][0]
    assert sorted(f"figures/{p.name}" for p in (out / "figures").iterdir()) == sorted(
        data["figures"]
    )
    assert len(data["figures"]) == 3  # forward motion, softmax weight, trajectories
    # The test logs are the planned ones: disjoint seeds per benchmark seed.
    logs = {RadarLog(store.path(i.tasks[0].deps["log"].key) / "log").path for i in
            outcome.plan.items}
    assert len(logs) == 4


def test_ray_two_workers_equals_in_process(reference, ray_session, tmp_path):
    _, ref = reference
    outcome = run_benchmark(tiny_config(), tmp_path, executor=Executor(workers=2, progress=False))
    assert outcome.summary.backend.startswith("ray")
    assert _rows(outcome) == _rows(ref)


def test_interrupted_run_resumes_without_repeating_tasks(reference, tmp_path):
    _, ref = reference

    class InterruptedRunError(Exception):
        pass

    first: list[str] = []

    def stop_after_three(task, n):
        first.append(task.key)
        if n == 3:
            raise InterruptedRunError

    with pytest.raises(InterruptedRunError):
        run_benchmark(tiny_config(), tmp_path,
                      executor=Executor(threads=1, progress=False, after_task=stop_after_three))
    with pytest.raises(OutputExistsError, match="--resume"):
        run_benchmark(tiny_config(), tmp_path, executor=Executor(threads=1, progress=False))
    outcome = run_benchmark(tiny_config(), tmp_path, resume=True,
                            executor=Executor(threads=1, progress=False))
    s = outcome.summary
    assert len(first) == 3
    assert set(s.reused) == set(first)  # finished tasks kept...
    assert not set(s.executed) & set(first)  # ...and never run again
    assert len(s.executed) + len(s.reused) == len(TaskGraph(outcome.plan.roots))
    assert _rows(outcome) == _rows(ref)
    # A third run does nothing but rewrite the table.
    again = run_benchmark(tiny_config(), tmp_path, resume=True,
                          executor=Executor(threads=1, progress=False))
    assert again.summary.executed == () and _rows(again) == _rows(ref)


def test_another_configuration_never_mixes(reference, tmp_path):
    """Changing one option in the same directory re-runs exactly what it touches."""
    out, ref = reference
    cfg = tiny_config()
    other = dataclasses.replace(cfg, step=2)
    p1, p2 = plan_benchmark(cfg), plan_benchmark(other)
    k1 = {t.key for t in TaskGraph(p1.roots)}
    k2 = {t.key for t in TaskGraph(p2.roots)}
    # The simulated logs and the trainings are shared; every evaluate task differs.
    assert k1 & k2 == {k for k in k1 if not k.startswith("evaluate-")}
    assert any(k.startswith("evaluate-") for k in k1)


def test_findings_check_each_claim_with_numbers(reference):
    _, outcome = reference
    lines = findings(outcome.table, outcome.by_route)
    assert len(lines) == 4  # beats raw, beats no-doppler-200, fused catastrophic, campus
    if not HAVE_TRAIN:
        assert sum("Not measured" in line or "not measured" in line for line in lines) == 4
        return
    m2 = next(r for r in outcome.table if r.name == "2-channel-doppler")
    raw = next(r for r in outcome.table if r.name == "raw")
    a, b = (r.stats["translation_error_pct"].mean for r in (m2, raw))
    assert f"({a:.2f} % vs {b:.2f} %" in lines[0]
    assert lines[0].startswith("- *Does `2-channel-doppler` beat `raw`?* " +
                               ("Yes" if a < b else "**No**"))


def test_cli_benchmark_help_lists_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["benchmark", "--help"])
    text = capsys.readouterr().out
    for opt in ("--workers", "--address", "--resume", "--logs-train", "--seeds", "--profile"):
        assert opt in text


def test_make_splits_with_two_workers_matches_sequential(ray_session, tmp_path):
    args = ["--train-minutes", "0.05", "--val-minutes", "0", "--test-minutes", "0.05",
            "--log-seconds", "3", "--azimuths", "128", "--bins", "512", "--bin-size", "0.2",
            "--quiet"]
    assert main(["make-splits", "--out", str(tmp_path / "seq"), *args]) == 0
    assert main(["make-splits", "--out", str(tmp_path / "par"), "--workers", "2", *args]) == 0
    seq = json.loads((tmp_path / "seq" / "splits.json").read_text())
    par = json.loads((tmp_path / "par" / "splits.json").read_text())
    assert seq == par and len(seq["logs"]) == 2
    for e in seq["logs"]:
        a, b = RadarLog(tmp_path / "seq" / e["path"]), RadarLog(tmp_path / "par" / e["path"])
        assert len(a) == len(b) == e["scans"]
        assert np.array_equal(a[len(a) - 1].power, b[len(b) - 1].power)


def test_simulate_many_logs_with_two_workers_matches_one_by_one(ray_session, tmp_path):
    small = ["--azimuths", "128", "--bins", "512", "--bin-size", "0.2", "--quiet"]
    assert main(["simulate", "--route", "tunnel", "campus", "--seed", "3", "--duration", "1",
                 "--out", str(tmp_path / "many"), "--workers", "2", *small]) == 0
    assert main(["simulate", "--route", "campus", "--seed", "3", "--duration", "1",
                 "--out", str(tmp_path / "one"), *small]) == 0
    many = sorted(p.name for p in (tmp_path / "many").iterdir())
    assert many == ["campus_s3", "tunnel_s3"]
    a, b = RadarLog(tmp_path / "many" / "campus_s3"), RadarLog(tmp_path / "one")
    assert len(a) == len(b) == 4
    assert all(np.array_equal(a[i].power, b[i].power) for i in range(len(a)))


def test_users_own_test_logs(reference, tmp_path):
    """--logs-test: the same rows on given logs, equal to the simulated run's for them."""
    out, ref = reference
    store = TaskStore(out)
    seed0 = [i for i in ref.plan.items if i.seed == 0]
    logs = [str(store.path(i.tasks[0].deps["log"].key) / "log") for i in seed0]
    cfg = dataclasses.replace(tiny_config(), learned=False, seeds=1, test_logs=tuple(logs))
    outcome = run_benchmark(cfg, tmp_path, executor=Executor(threads=1, progress=False))
    assert outcome.summary.executed[0].startswith("log-")
    got = {r.name: r.stats["translation_error_pct"].values[0] for r in outcome.table}
    want = {r.name: r.stats["translation_error_pct"].values[0] for r in ref.table
            if r.name in got}
    assert got == want and "raw" in got
    assert "WARNING: rows raw (unmodulated) are defined on logs simulated by another " \
        "sensor" in (tmp_path / "results.md").read_text()
    with pytest.raises(FusionOdomError, match="nowhere"):
        plan_benchmark(dataclasses.replace(cfg, test_logs=(str(tmp_path / "nowhere"),)))


def test_a_failing_ray_task_raises_its_own_error(ray_session, tmp_path):
    from fusionodom.benchmark.plan import simulate_calls
    from fusionodom.errors import ConfigError

    calls = simulate_calls([("autobahn", 1, 1.0, tmp_path / "x")], TINY_SENSOR, force=False)
    with pytest.raises(ConfigError, match=r"route .* \(got 'autobahn'\)"):
        Executor(workers=2, progress=False).map(calls)


def test_degraded_runs_are_warned_about(reference, tmp_path):
    """Unreadable scans in a test log: the rows on it are flagged, in results and on stderr."""
    import shutil

    out, ref = reference
    src = TaskStore(out).path(ref.plan.items[0].tasks[0].deps["log"].key) / "log"
    log = shutil.copytree(src, tmp_path / "broken")
    pngs = sorted((log / "radar").glob("*.png"))
    for p in pngs[2:6]:  # 4 of 12 scans unreadable: over the 20 % limit
        p.write_bytes(b"not a png")
    cfg = dataclasses.replace(tiny_config(), learned=False, seeds=1, test_logs=(str(log),))
    outcome = run_benchmark(cfg, tmp_path / "b", executor=Executor(threads=1, progress=False))
    assert {w.split("`")[1] for w in outcome.warnings} == {r.name for r in outcome.table}
    assert all(w.startswith("WARNING: ") and "unreadable" in w for w in outcome.warnings)
    data = json.loads((tmp_path / "b" / "results.json").read_text())
    assert data["degraded"] and data["warnings"] == list(outcome.warnings)
    assert "degraded" in (tmp_path / "b" / "results.md").read_text()


@pytest.mark.skipif(not HAVE_TRAIN, reason="needs fusionodom.train (torch)")
def test_models_stopped_inside_their_first_epoch_are_warned_about(reference, tmp_path):
    """A training whose budget ended inside its first epoch is named in a WARNING line."""
    import shutil

    out, outcome = reference
    trainings = {
        dep.key: dep.label
        for item in outcome.plan.items
        for t in item.tasks
        for dep in t.deps.values()
        if dep.kind == "train"
    }
    # The reference's tiny trainings each finish their (one-batch) epoch: no warning.
    assert undertrained_models(outcome.plan, TaskStore(out)) == []
    copy = tmp_path / "bench"
    shutil.copytree(out, copy)
    key = sorted(trainings)[0]
    result_file = TaskStore(copy).path(key) / "result.json"
    result = json.loads(result_file.read_text())
    result["history"] = [{**result["history"][0], "partial": True, "scans_per_s": 2.1}]
    result_file.write_text(json.dumps(result))
    (warning,) = undertrained_models(outcome.plan, TaskStore(copy))
    assert warning.startswith(f"WARNING: {trainings[key]} stopped inside its first epoch")
    assert "2.1 scans/s" in warning


@pytest.mark.skipif(not HAVE_TRAIN, reason="needs fusionodom.train (torch)")
@pytest.mark.parametrize("name", ["cpu", "paper"])
def test_scan_matching_rows_match_the_mask_training_profile(name):
    """raw and the mask rows differ by the mask alone: the masks' image and de-skew."""
    from fusionodom.estimators import CorrelativeConfig
    from fusionodom.train import profile

    mask = profile("mask", name)
    opts = benchmark_profile(name).estimator_options["correlative"]
    cfg = CorrelativeConfig(**{k: v for k, v in opts.items() if k != "deskew"},
                            deskew=dataclasses.replace(CorrelativeConfig().deskew,
                                                       **opts["deskew"]))
    assert (cfg.cart_pixels, cfg.cart_resolution_m) == (mask.cart_pixels, mask.resolution_m)
    assert cfg.deskew.velocity_source == mask.deskew.velocity_source == "previous"
    # Both keep the refine pass: without it the previous-estimate de-skew diverges
    # after one failed frame (benchmark/config.py), in the masks' training and their rows.
    assert cfg.deskew.refine and mask.deskew.refine
    assert cfg.deskew == mask.deskew


@pytest.mark.skipif(not HAVE_TRAIN, reason="needs fusionodom.train (torch)")
def test_cpu_profile_budget_is_epochs_not_wall_clock():
    """A cpu rerun trains the same steps on a busy machine: no minutes budget."""
    from fusionodom.benchmark.tasks import resolve_train_config

    config = benchmark_profile("cpu")
    assert config.train_minutes is None and config.train_steps is None
    epochs = {
        model: resolve_train_config({"model": model, "profile": "cpu", "seed": 0,
                                     "overrides": overrides})[0].optim.epochs
        for model, overrides in (("mask:no-doppler-200", config.mask_overrides),
                                 ("dave", config.dave_overrides))
    }
    assert epochs == {"mask:no-doppler-200": 3, "dave": 16}


def test_learned_rows_get_the_options_and_their_inference_defaults_are_in_the_key():
    """A trained estimator's inference-time settings (τ_p, DAVE-NN's rotation) are keyed."""
    options = {"correlative": {"cart_pixels": 64, "cart_resolution_m": 0.5,
                               "covariance_temperature": 0.004}}
    plan = plan_benchmark(tiny_config(learned=True, estimator_options=options))
    evaluates = [t for t in TaskGraph(plan.roots) if t.kind == "evaluate"
                 and "kalman" in t.params["rows"]]
    assert evaluates
    task = evaluates[0]
    # The learned kalman row's mask estimator gets the benchmark's options ...
    assert task.params["rows"]["kalman"]["pipeline"]["estimator_options"]["correlative"] == (
        options["correlative"])
    # ... and its resolved config (without the model) holds them and every default.
    resolved = task.params["resolved"]["kalman"]
    assert resolved["correlative"]["covariance_temperature"] == 0.004
    assert resolved["dave"]["rotation"] == "unobserved"  # DaveConfig's default
    # Another inference-time option is another task.
    other = {"correlative": {**options["correlative"], "covariance_temperature": 0.002}}
    plan2 = plan_benchmark(tiny_config(learned=True, estimator_options=other))
    keys2 = {t.key for t in TaskGraph(plan2.roots) if t.kind == "evaluate"}
    assert task.key not in keys2


@pytest.mark.skipif(not HAVE_TRAIN, reason="needs fusionodom.train")
def test_a_mask_trained_on_other_images_than_the_rows_options_is_refused_when_planned():
    """Caught before any training: the trained mask would refuse the rows' options."""
    masks = {**TINY_MASK, "cart_pixels": 32}
    with pytest.raises(ConfigError, match="cart_pixels=64 \\(checkpoint: 32\\)"):
        plan_benchmark(tiny_config(learned=True, mask_overrides=masks))


def test_evaluate_keys_hold_the_resolved_defaults():
    """A changed library default (not only a changed option) makes another task."""
    from fusionodom import create_estimator
    from fusionodom.estimators.learned.checkpoint import as_plain

    plan = plan_benchmark(tiny_config(learned=False))
    evaluates = [t for t in TaskGraph(plan.roots) if t.kind == "evaluate"]
    resolved = evaluates[0].params["resolved"]
    doppler_rows = [name for name, r in resolved.items() if "doppler" in r]
    assert doppler_rows and all(
        resolved[n]["doppler"] == as_plain(create_estimator("doppler").config)
        for n in doppler_rows
    )
    # The row's options are in the resolved config, defaults filled in around them.
    correlative = next(r["correlative"] for r in resolved.values() if "correlative" in r)
    assert (correlative["cart_pixels"], correlative["cart_resolution_m"]) == (64, 0.5)
    same_grid = create_estimator("correlative", cart_pixels=64, cart_resolution_m=0.5)
    assert correlative["matcher"] == as_plain(same_grid.config.matcher)


def test_evaluate_tasks_of_fewer_rows_are_answered_by_finished_ones(reference, tmp_path,
                                                                    monkeypatch):
    """A row leaving an evaluate task: the smaller task takes its rows' finished results,
    equal to running it again."""
    import shutil

    from fusionodom.benchmark import plan as plan_module
    from fusionodom.benchmark.adopt import find_donors
    from fusionodom.benchmark.rows import rows_for

    out, ref = reference
    cfg = dataclasses.replace(tiny_config(), learned=False)
    monkeypatch.setattr(plan_module, "rows_for", lambda learned: tuple(
        r for r in rows_for(learned) if r.name != "raw+doppler kalman"))
    graph = TaskGraph(plan_benchmark(cfg).roots)
    adopted_dir, fresh_dir = tmp_path / "adopted", tmp_path / "fresh"
    shutil.copytree(out / "tasks", adopted_dir / "tasks")
    donors = find_donors(graph, TaskStore(adopted_dir))
    # The training-free tasks of the modulated logs (2 seeds x 2 logs) lost the row.
    evaluates = [t for t in graph if t.kind == "evaluate" and not TaskStore(out).done(t.key)]
    assert len(evaluates) == 4 and sorted(donors) == sorted(t.key for t in evaluates)
    # Without the donors the same tasks run again.
    shutil.copytree(out / "tasks", fresh_dir / "tasks",
                    ignore=lambda d, names: [n for n in names if n in set(donors.values())])
    a = run_benchmark(cfg, adopted_dir, executor=Executor(threads=1, progress=False))
    f = run_benchmark(cfg, fresh_dir, executor=Executor(threads=1, progress=False))
    assert not any(k.startswith("evaluate") for k in a.summary.executed)
    assert sorted(k for k in f.summary.executed if k.startswith("evaluate")) == sorted(donors)
    sa, sf = TaskStore(adopted_dir), TaskStore(fresh_dir)
    for t in evaluates:
        ra, rf = sa.result(t.key), sf.result(t.key)
        assert ra["adopted_from"] == donors[t.key] and "adopted_from" not in rf
        assert ra["rows"] == rf["rows"] and "raw+doppler kalman" not in ra["rows"]
        with np.load(sa.path(t.key) / "frames.npz") as za, \
                np.load(sf.path(t.key) / "frames.npz") as zf:
            assert sorted(za.files) == sorted(zf.files)
            assert all(np.array_equal(za[k], zf[k]) for k in za.files)
        for csv in (sf.path(t.key) / "rows").iterdir():
            assert (sa.path(t.key) / "rows" / csv.name).read_text() == csv.read_text()
    assert _rows(a) == _rows(f)
    assert "taken from finished tasks" in (adopted_dir / "results.md").read_text()
    # Another step is another evaluation: no donor.
    other = TaskGraph(plan_benchmark(dataclasses.replace(cfg, step=2)).roots)
    assert find_donors(other, TaskStore(out)) == {}
    # So is another resolved config of a row both have (a changed estimator option) ...
    opts = {"correlative": {**cfg.estimator_options["correlative"],
                            "covariance_temperature": 0.004}}
    other = TaskGraph(plan_benchmark(dataclasses.replace(cfg, estimator_options=opts)).roots)
    assert find_donors(other, TaskStore(out)) == {}
    # ... and another log (test logs of another length: every log dependency differs).
    test = dataclasses.replace(cfg.recipe.test, log_seconds=cfg.recipe.test.log_seconds + 1)
    longer = dataclasses.replace(cfg, recipe=dataclasses.replace(cfg.recipe, test=test))
    assert find_donors(TaskGraph(plan_benchmark(longer).roots), TaskStore(out)) == {}
