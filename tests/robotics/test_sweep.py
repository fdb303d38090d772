"""Sweeps: the TOML format, the local runner (skip, resume, retry, refuse), Ray."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robotics.experiments.sweep import (
    RunSpec,
    SweepError,
    load_sweep,
    make_config,
    parse_sweep,
    run_specs,
    run_sweep,
)

pytestmark = pytest.mark.robotics

SWEEPS = Path(__file__).resolve().parents[2] / "sweeps"
TINY = {"test_episode_steps": 20}  # test laps of 20 steps: a job takes a few seconds


def test_shipped_sweeps_parse_into_their_configurations() -> None:
    table = load_sweep(SWEEPS / "table51.toml")
    assert table.seeds == (0, 1, 2, 3, 4) and len(table.specs) == 7
    assert [s.preset for s in table.specs] == [s.name for s in table.specs]
    sens = load_sweep(SWEEPS / "sensitivity.toml")
    names = [s.name for s in sens.specs]
    assert "reward_factor-0.0025" in names and "f_max-150" in names
    assert "state_shape-4x8" in names and "state_shape-8x8" in names
    shape = next(s for s in sens.specs if s.name == "state_shape-8x4")
    assert shape.calibrate and shape.group == "state_shape" and shape.point == {
        "state_shape": [8, 4]}
    assert make_config(shape).state_shape == (8, 4)
    assert make_config(next(s for s in sens.specs if s.name == "f_max-400")).f_max == 400.0
    compare = load_sweep(SWEEPS / "compare.toml")
    assert {s.controller for s in compare.specs} == {"rstdp", "dqn"}
    small = sens.shrunk(steps=40, seeds=2)
    assert small.seeds == (0, 1) and {s.steps for s in small.specs} == {40}


def test_grid_is_the_cartesian_product_with_fixed_overrides() -> None:
    sweep = parse_sweep({"sweep": {"seeds": [3, 5], "steps": 100}, "grids": [
        {"name": "g", "preset": "s1_height", "set": {"w_init": 150.0},
         "vary": {"reward_factor": [0.01, 0.02], "f_max": [200.0, 300.0]}}]})
    assert sweep.seeds == (3, 5)
    assert [s.name for s in sweep.specs] == ["g-0.01-200", "g-0.01-300", "g-0.02-200",
                                             "g-0.02-300"]
    config = make_config(sweep.specs[3])
    assert (config.reward_factor, config.f_max, config.w_init, config.steps) == (
        0.02, 300.0, 150.0, 100)


@pytest.mark.parametrize(("data", "message"), [
    ({"runs": [{"name": "a", "preset": "s1_hight"}]}, "configuration 'a': preset 's1_hight'"),
    ({"runs": [{"name": "a", "set": {"stps": 3}}]}, "Did you mean 'steps'"),
    ({"runs": [{"name": "a", "set": {"f_max": "fast"}}]}, "'f_max' needs a number"),
    ({"runs": [{"name": "a"}, {"name": "a"}]}, "name 'a' is used twice"),
    ({"runs": [{"name": "a/b"}]}, "name must be a folder name"),
    ({"runs": [{"name": "a", "controler": "dqn"}]}, "unknown key 'controler'"),
    ({"runs": [{"name": "a", "controller": "ppo"}]}, "controller 'ppo' is not allowed"),
    ({"runs": [{"name": "a", "controller": "dqn", "calibrate": True}]}, "only for rstdp"),
    ({"runs": [{"name": "a", "preset": "s1_height", "scenario": "scenario2"}]},
     "either preset or scenario"),
    ({"sweep": {"seeds": 0}, "runs": [{"name": "a"}]}, "seeds must be an integer >= 1"),
    ({"sweep": {"seeds": [1, 1]}, "runs": [{"name": "a"}]}, "distinct integers"),
    ({"grids": [{"name": "g", "vary": {"f_max": []}}]}, "vary must be a table"),
    ({"sweep": {}}, "has no configuration"),
    ({"run": []}, "unknown table 'run'"),
])
def test_bad_sweep_files_are_refused_with_the_reason(data, message) -> None:
    with pytest.raises(SweepError, match=message):
        parse_sweep(data)


def _tiny(name: str, **values) -> RunSpec:
    return RunSpec(name=name, preset="s1_height", steps=30, values={**TINY, **values})


def test_local_sweep_runs_skips_and_refuses_another_configuration(tmp_path: Path) -> None:
    text = ('[sweep]\nname = "tiny"\nseeds = 2\nsteps = 30\n'
            '[[grids]]\nname = "rf"\npreset = "s1_height"\nset = { test_episode_steps = 20 }\n'
            'vary = { reward_factor = [0.005, 0.02] }\n')
    (tmp_path / "tiny.toml").write_text(text)
    out = tmp_path / "out"
    lines: list[str] = []
    results = run_sweep(tmp_path / "tiny.toml", out, seeds=1, jobs=2, echo=lines.append)
    assert [r.status for r in results] == ["done", "done"]
    assert "Sweep tiny: 2 configurations × 1 seeds = 2 runs" in lines[0]
    metrics = json.loads((out / "rf-0.02" / "seed0" / "metrics.json").read_text())
    assert metrics["train"]["steps"] == 30 and metrics["test"]["steps"] == 40
    assert (out / "sweep.toml").read_text() == text
    status = json.loads((out / "sweep.json").read_text())
    assert [j["status"] for j in status["jobs"]] == ["done", "done"]
    assert "rf-0.02 seed 0" in (out / "logs" / "rf-0.02.seed0.log").read_text()
    # a second call finds both runs finished and starts nothing
    again = run_sweep(tmp_path / "tiny.toml", out, seeds=1, echo=lines.append)
    assert [r.attempts for r in again] == [0, 0] and "all 2 runs are finished" in lines[-2]
    # the same folder with another configuration is refused before anything runs
    with pytest.raises(SweepError, match="holds a run of another configuration \\(steps"):
        run_sweep(tmp_path / "tiny.toml", out, seeds=1, steps=31, echo=lines.append)


def test_failing_job_is_retried_once_then_reported_with_its_log(tmp_path: Path) -> None:
    spec = _tiny("broken")
    run = tmp_path / spec.name / "seed0"
    run.mkdir(parents=True)
    # an unfinished run whose only checkpoint is corrupted: resuming it fails every time
    from robotics.experiments.config import save_config

    save_config(make_config(spec), run / "config.toml")
    (run / "metrics.json").write_text(json.dumps({"seed": 0, "train": {"steps": 10,
                                                                       "target_steps": 30}}))
    (run / "checkpoints" / "step_00000010").mkdir(parents=True)
    (run / "checkpoints" / "step_00000010" / "manifest.json").write_text("{")
    lines: list[str] = []
    [result] = run_specs(tmp_path, [spec], [0], jobs=1, echo=lines.append)
    assert result.status == "failed" and result.attempts == 2
    assert any("retrying" in line for line in lines)
    assert "FAILED twice" in lines[-1] and "CheckpointError" in lines[-1]
    log = (tmp_path / "logs" / "broken.seed0.log").read_text()
    assert log.count("# ") >= 2 and "no readable manifest.json" in log


def test_ray_runs_give_the_local_results(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    specs = [_tiny("a"), _tiny("b", reward_factor=0.05)]
    local = {r.spec.name: r for r in run_specs(tmp_path / "local", specs, [1], jobs=2,
                                               echo=lambda _: None)}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = {r.spec.name: r for r in run_specs(tmp_path / "ray", specs, [1],
                                                    ray="local", echo=lambda _: None)}
    finally:
        ray.shutdown()
    for name in ("a", "b"):
        assert remote[name].status == "done"
        a, b = local[name].metrics, remote[name].metrics
        assert a["test"] == b["test"]
        assert {k: v for k, v in a["train"].items() if "wall" not in k and "ms" not in k
                and "per_s" not in k and "startup" not in k} == {
            k: v for k, v in b["train"].items() if "wall" not in k and "ms" not in k
            and "per_s" not in k and "startup" not in k}
        with (np.load(tmp_path / "local" / name / "seed1" / "weights.npz") as x,
              np.load(tmp_path / "ray" / name / "seed1" / "weights.npz") as y):
            np.testing.assert_array_equal(x["final"], y["final"])
        assert (tmp_path / "ray" / "logs" / f"{name}.seed1.log").exists()


def test_sweep_and_report_commands(tmp_path: Path, capsys) -> None:
    pytest.importorskip("matplotlib")
    from robotics.experiments.cli import main

    (tmp_path / "s.toml").write_text('[[runs]]\nname = "a"\npreset = "s1_height"\n'
                                     'set = { test_episode_steps = 20 }\n')
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "s.toml"), "--out", str(out), "--steps", "30",
                 "--jobs", "1", "--report"]) == 0
    text = capsys.readouterr().out
    assert "Sweep s: 1 configurations × 1 seeds = 1 runs, 30 training steps each" in text
    assert f"Report: {out / 'report.html'}" in text
    assert main(["report", str(out), "--out", str(tmp_path / "r.html")]) == 0
    assert (tmp_path / "r.html").read_text().startswith("<!DOCTYPE html>")
    assert main(["sweep", str(tmp_path / "missing.toml"), "--out", str(out)]) == 2
    assert "cannot read the sweep file" in capsys.readouterr().err
