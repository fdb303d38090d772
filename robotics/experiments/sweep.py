"""Sweeps: many independent train + test runs from one TOML file, on local cores or Ray.

``python -m robotics sweep FILE --out DIR [--steps N] [--seeds K] [--jobs J] [--ray ADDR]``

A sweep file lists configurations, each trained and tested once per seed::

    [sweep]
    name = "sensitivity"
    description = "R-STDP on scenario 1 around the FCN Grid preset"
    seeds = 3                  # seeds 0, 1, 2 (or a list: [0, 4, 7])
    steps = 17000              # optional: every run's training steps

    [[runs]]                   # one configuration
    name = "base"
    preset = "s1_fcn_grid"     # an R-STDP preset (`python -m robotics presets`)

    [[runs]]
    name = "dqn"
    controller = "dqn"         # "rstdp" (default) or "dqn"
    preset = "thesis"          # for dqn: thesis (default) or original
    scenario = "scenario1"

    [[grids]]                  # the cartesian product of the values in `vary`
    name = "reward_factor"
    preset = "s1_fcn_grid"
    set = { f_max = 300.0 }    # fixed overrides of config keys (any key of the config)
    vary = { reward_factor = [0.005, 0.01, 0.02] }

A configuration is ``preset`` (R-STDP: a preset name; DQN: ``thesis`` or ``original``) or,
for R-STDP, ``scenario`` and ``perception`` (the preset of that pair); ``set`` overrides any
config key; ``steps`` its training steps; ``calibrate = true`` applies the calibration rule
of :mod:`robotics.experiments.calibrate` to the configuration's ``n_events_max`` before
training (kept when its drive is within 5–12 spikes a step, else calibrated): for a changed
state resolution, whose cells see other event counts. A grid point's name is the grid's
name and its values, e.g. ``reward_factor-0.005`` or ``resolution-8x4``.

Every (configuration, seed) pair is one job with its own run folder ``DIR/<name>/seed<k>/``
(the layout of ``python -m robotics table``) and log ``DIR/logs/<name>.seed<k>.log``. A
finished run (its ``metrics.json`` has a test section) is skipped, an unfinished one resumes
from its last checkpoint, and a run whose folder holds another configuration is refused. A
job that fails is retried once (resuming); if it fails again it is reported with its log
and the sweep's exit status is 1. The sweep file as run is kept as ``DIR/sweep.toml`` and
the status of every job in ``DIR/sweep.json``.

Local runs (the default) start one Python process per job, ``--jobs`` at a time (default:
all cores): a crash of one job (a segfault, the kernel's OOM killer) cannot take the others
down, which a :class:`concurrent.futures.ProcessPoolExecutor` would (it marks every pending
job broken). With ``--ray ADDRESS`` each job is a Ray task (one CPU, a fresh worker process)
that receives the run folder's files, runs the same job command in a temporary folder on
whichever node Ray picks, and sends the folder back; ``--ray local`` starts a Ray instance
on this machine. Every random stream is fixed by the seed, so a configuration and seed give
the same results wherever they run.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
import threading
import time
import tomllib
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from itertools import product
from pathlib import Path
from typing import Any

from robotics._extras import needs_extra

__all__ = [
    "RunSpec",
    "Sweep",
    "SweepError",
    "load_sweep",
    "make_config",
    "run_specs",
    "run_sweep",
]

CONTROLLERS = ("rstdp", "dqn")
_SWEEP_KEYS = {"name", "description", "seeds", "steps"}
_ENTRY_KEYS = {"name", "controller", "preset", "scenario", "perception", "steps", "set",
               "calibrate"}
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.=+-]*$")
# numeric libraries start one thread per core unless told; a job is one core's work
_ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1"}


class SweepError(ValueError):
    """A sweep file or run folder that cannot be used (the message says why and where)."""


@dataclass(frozen=True)
class RunSpec:
    """One configuration of a sweep, trained and tested once per seed.

    ``values`` are config overrides (key → TOML value); ``group`` and ``point`` name the
    grid a configuration comes from and its varied values (empty for a ``[[runs]]`` entry).
    """

    name: str
    controller: str = "rstdp"
    preset: str = ""
    scenario: str = ""
    perception: str = ""
    steps: int | None = None
    values: dict[str, Any] = field(default_factory=dict)
    calibrate: bool = False
    group: str = ""
    point: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> str:
        """The spec as one line of JSON (what a job process receives)."""
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> RunSpec:
        return cls(**json.loads(text))


@dataclass(frozen=True)
class Sweep:
    """A parsed sweep file: its name, description, seeds and configurations."""

    name: str
    description: str
    seeds: tuple[int, ...]
    specs: tuple[RunSpec, ...]
    source: str = ""  # the file's text

    def shrunk(self, *, steps: int | None = None, seeds: int | None = None) -> Sweep:
        """This sweep with every run's training steps and/or the seeds 0..K-1 replaced."""
        specs = self.specs
        if steps is not None:
            _check_int("--steps", steps, 1)
            specs = tuple(replace(s, steps=steps) for s in specs)
        chosen = self.seeds
        if seeds is not None:
            _check_int("--seeds", seeds, 1)
            chosen = tuple(range(seeds))
        return Sweep(self.name, self.description, chosen, specs, self.source)


def _check_int(what: str, value: Any, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise SweepError(f"{what} must be an integer >= {minimum}, got {value!r}")


# --- reading a sweep file ---------------------------------------------------------------------
def load_sweep(path: str | Path) -> Sweep:
    """Read and check a sweep file: every configuration is built once, so a typo in a key or
    value is reported (with the entry's name) before any run starts."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SweepError(f"cannot read the sweep file {path}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"{path} is not valid TOML: {exc}") from None
    return parse_sweep(data, where=str(path), source=text)


def parse_sweep(data: dict[str, Any], *, where: str = "sweep", source: str = "") -> Sweep:
    """Build a :class:`Sweep` from a sweep file's TOML tables (see the module docstring)."""
    unknown = sorted(set(data) - {"sweep", "runs", "grids"})
    if unknown:
        raise SweepError(f"{where}: unknown table {unknown[0]!r}; a sweep file has [sweep], "
                         "[[runs]] and [[grids]]")
    head = data.get("sweep", {})
    _check_keys(head, _SWEEP_KEYS, f"{where} [sweep]")
    seeds = _seeds(head.get("seeds", 1), where)
    steps = head.get("steps")
    if steps is not None:
        _check_int(f"{where} [sweep] steps", steps, 1)
    specs: list[RunSpec] = []
    for i, entry in enumerate(data.get("runs", [])):
        specs.append(_entry_spec(entry, f"{where} [[runs]] #{i + 1}", steps))
    for i, grid in enumerate(data.get("grids", [])):
        specs.extend(_grid_specs(grid, f"{where} [[grids]] #{i + 1}", steps))
    if not specs:
        raise SweepError(f"{where} has no configuration: add [[runs]] or [[grids]] entries")
    seen: dict[str, int] = {}
    for spec in specs:
        seen[spec.name] = seen.get(spec.name, 0) + 1
    doubled = [name for name, count in seen.items() if count > 1]
    if doubled:
        raise SweepError(f"{where}: the configuration name {doubled[0]!r} is used twice "
                         "(names are folder names and must be unique)")
    for spec in specs:
        make_config(spec)  # a wrong key or value fails here, before any work
    name = str(head.get("name", Path(where).stem))
    return Sweep(name, str(head.get("description", "")), seeds, tuple(specs), source)


def _check_keys(table: Any, allowed: set[str], where: str) -> None:
    if not isinstance(table, dict):
        raise SweepError(f"{where} must be a table, got {table!r}")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise SweepError(f"{where}: unknown key {unknown[0]!r}; allowed: "
                         f"{', '.join(sorted(allowed))}")


def _seeds(value: Any, where: str) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        _check_int(f"{where} [sweep] seeds", value, 1)
        return tuple(range(value))
    if (isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool)
                                                  and v >= 0 for v in value)
            and len(set(value)) == len(value)):
        return tuple(value)
    raise SweepError(f"{where} [sweep] seeds must be a count >= 1 or a list of distinct "
                     f"integers >= 0, got {value!r}")


def _entry_spec(entry: Any, where: str, steps: int | None, **extra: Any) -> RunSpec:
    _check_keys(entry, _ENTRY_KEYS | set(extra.pop("allowed", ())), where)
    name = entry.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        raise SweepError(f"{where}: name must be a folder name (letters, digits, _ . = + -), "
                         f"got {name!r}")
    controller = entry.get("controller", "rstdp")
    if controller not in CONTROLLERS:
        raise SweepError(f"{where} ({name}): controller {controller!r} is not allowed; "
                         f"allowed: {', '.join(CONTROLLERS)}")
    values = entry.get("set", {})
    if not isinstance(values, dict):
        raise SweepError(f"{where} ({name}): set must be a table of config keys, got {values!r}")
    run_steps = entry.get("steps", steps)
    if run_steps is not None:
        _check_int(f"{where} ({name}) steps", run_steps, 1)
    calibrate = entry.get("calibrate", False)
    if not isinstance(calibrate, bool) or (calibrate and controller != "rstdp"):
        raise SweepError(f"{where} ({name}): calibrate must be true or false, and only for "
                         f"rstdp, got {calibrate!r}")
    for key in ("preset", "scenario", "perception"):
        if not isinstance(entry.get(key, ""), str):
            raise SweepError(f"{where} ({name}): {key} must be a string, got {entry[key]!r}")
    if controller == "rstdp" and entry.get("preset") and (entry.get("scenario")
                                                          or entry.get("perception")):
        raise SweepError(f"{where} ({name}): give either preset or scenario and perception")
    return RunSpec(name=name, controller=controller, preset=entry.get("preset", ""),
                   scenario=entry.get("scenario", ""), perception=entry.get("perception", ""),
                   steps=run_steps, values=dict(values), calibrate=calibrate, **extra)


def _grid_specs(grid: Any, where: str, steps: int | None) -> list[RunSpec]:
    _check_keys(grid, _ENTRY_KEYS | {"vary"}, where)
    vary = grid.get("vary")
    if not (isinstance(vary, dict) and vary and all(isinstance(v, list) and v
                                                    for v in vary.values())):
        raise SweepError(f"{where}: vary must be a table of key = [values, ...], got {vary!r}")
    base = {k: v for k, v in grid.items() if k != "vary"}
    name = base.get("name")
    specs = []
    keys = list(vary)
    for combo in product(*(vary[k] for k in keys)):
        point = dict(zip(keys, combo, strict=True))
        label = "-".join(_label(v) for v in combo)
        entry = {**base, "name": f"{name}-{label}", "set": {**base.get("set", {}), **point}}
        specs.append(_entry_spec(entry, where, steps, group=str(name), point=point))
    return specs


def _label(value: Any) -> str:
    """A value as part of a folder name: 0.005, 300, 8x4, true."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return "x".join(_label(v) for v in value)
    if isinstance(value, float):
        return format(value, "g")
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", str(value))


# --- one configuration --------------------------------------------------------------------
def make_config(spec: RunSpec) -> Any:
    """The run config of a spec (without calibration): preset, then ``set`` and ``steps``.

    Raises :class:`SweepError` naming the configuration when a key or value is wrong.
    """
    from robotics.experiments.config import preset_config, preset_for
    from robotics.experiments.dqn_config import dqn_preset_config

    try:
        if spec.controller == "dqn":
            config = dqn_preset_config(spec.preset or "thesis", spec.scenario or "scenario1")
        elif spec.preset:
            config = preset_config(spec.preset)
        else:
            config = preset_for(spec.scenario or "scenario1", spec.perception or "height_band")
        config = config.with_values(spec.values)
        if spec.steps is not None:
            config = config.replace(steps=spec.steps)
    except (TypeError, ValueError) as exc:
        raise SweepError(f"configuration {spec.name!r}: {exc}") from None
    return config


def check_run_folder(spec: RunSpec, run_dir: Path) -> None:
    """Refuse a run folder that holds a run of another configuration than ``spec``'s.

    With ``calibrate`` the stored ``n_events_max`` is the calibrated one and is not compared.
    """
    from robotics.experiments.config import load_config
    from robotics.experiments.dqn_config import DQNConfig

    stored = run_dir / "config.toml"
    if not stored.exists():
        return
    cls = DQNConfig if spec.controller == "dqn" else None
    try:
        found = load_config(stored, cls).to_dict()
    except ValueError as exc:
        raise SweepError(f"{run_dir} holds a run this code cannot read ({exc}); move it away "
                         "or pick another --out") from None
    wanted = make_config(spec).to_dict()
    if spec.calibrate:
        found.pop("n_events_max", None)
        wanted.pop("n_events_max", None)
    differ = sorted(k for k in wanted if found.get(k) != wanted[k])
    if differ:
        key = differ[0]
        raise SweepError(f"{run_dir} holds a run of another configuration ({key} = "
                         f"{found.get(key)!r} there, {wanted[key]!r} in the sweep); pick "
                         "another --out or delete that folder")


def run_one(spec: RunSpec, seed: int, run_dir: Path) -> dict[str, Any]:
    """Train (or resume), test and draw one run in this process; return its metrics.

    The job process's body: the training log goes to standard output.
    """
    from robotics.experiments.run_folder import run_job

    check_run_folder(spec, run_dir)
    if spec.controller == "dqn":
        from robotics.experiments.dqn_run import evaluate_dqn, train_dqn
        from robotics.experiments.figures import make_dqn_figures

        train, evaluate, figures = train_dqn, evaluate_dqn, make_dqn_figures
    else:
        from robotics.experiments.figures import make_figures
        from robotics.experiments.rstdp_run import evaluate_rstdp, train_rstdp

        train, evaluate, figures = train_rstdp, evaluate_rstdp, make_figures

    def configure() -> Any:
        config = make_config(spec)
        if spec.calibrate:
            from robotics.experiments.calibrate import apply_calibration_rule

            config, account = apply_calibration_rule(config)
            print(account, flush=True)
        return config

    finished = _finished(run_dir)
    if finished:
        return finished
    print(f"{spec.name} seed {seed} -> {run_dir}", flush=True)
    return run_job(run_dir, seed, configure, train, evaluate, figures, log=print)


# --- running many -------------------------------------------------------------------------
@dataclass
class JobResult:
    """How one (configuration, seed) job ended: ``done`` (with metrics) or ``failed``."""

    spec: RunSpec
    seed: int
    status: str
    metrics: dict[str, Any] = field(default_factory=dict)
    attempts: int = 0
    wall_s: float = 0.0
    log: str = ""


def run_dir_of(out: Path, spec: RunSpec, seed: int) -> Path:
    """``OUT/<name>/seed<k>``: the run folder of a job."""
    return out / spec.name / f"seed{seed}"


def log_of(out: Path, spec: RunSpec, seed: int) -> Path:
    """``OUT/logs/<name>.seed<k>.log``: the log of a job's attempts."""
    return out / "logs" / f"{spec.name}.seed{seed}.log"


def _job_command(spec: RunSpec, seed: int, run_dir: Path) -> list[str]:
    return [sys.executable, "-m", "robotics.experiments.sweep", "--job", spec.to_json(),
            "--seed", str(seed), str(run_dir)]


def _job_env() -> dict[str, str]:
    env = dict(os.environ)
    for key, value in _ONE_THREAD.items():
        env.setdefault(key, value)
    return env


def _run_local(spec: RunSpec, seed: int, run_dir: Path, log: Path) -> tuple[int, float]:
    """Run the job command as a child process, appending its output to ``log``; return its
    exit status and wall time (s)."""
    log.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with log.open("a") as fh:
        fh.write(f"# {time.strftime('%Y-%m-%d %H:%M:%S')} {spec.name} seed {seed}\n")
        fh.flush()
        done = subprocess.run(_job_command(spec, seed, run_dir), stdout=fh,
                              stderr=subprocess.STDOUT, env=_job_env(), check=False)
    return done.returncode, time.perf_counter() - t0


def _pack(folder: Path) -> bytes:
    """A folder's files as an uncompressed tar archive (empty when there is none)."""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        if folder.exists():
            tar.add(folder, arcname=".")
    return buffer.getvalue()


def _unpack(data: bytes, folder: Path) -> None:
    """Replace ``folder`` by the files of a :func:`_pack` archive."""
    staging = folder.with_name(folder.name + ".incoming")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(data), mode="r") as tar:
        tar.extractall(staging, filter="data")
    shutil.rmtree(folder, ignore_errors=True)
    staging.replace(folder)


def ray_task(spec_json: str, seed: int, packed: bytes) -> tuple[int, float, bytes, str]:
    """A Ray task: run one job on a copy of its run folder; return (exit status, wall time
    (s), the folder's files, the log text)."""
    spec = RunSpec.from_json(spec_json)
    with tempfile.TemporaryDirectory(prefix="robotics-sweep-") as tmp:
        run_dir = Path(tmp) / spec.name / f"seed{seed}"
        _unpack(packed, run_dir)
        log = Path(tmp) / "job.log"
        status, wall = _run_local(spec, seed, run_dir, log)
        return status, wall, _pack(run_dir), log.read_text()


class _RayBackend:
    """Submits jobs as Ray tasks; each returns a :class:`concurrent.futures.Future`."""

    def __init__(self, address: str) -> None:
        with needs_extra(__name__):
            import ray
        self.ray = ray
        self.connected_here = not ray.is_initialized()
        if self.connected_here:
            if address == "local":
                ray.init(include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
        self.task = ray.remote(num_cpus=1, max_calls=1)(ray_task)

    def close(self) -> None:
        """Disconnect from Ray (stopping a local instance) if this backend connected."""
        if self.connected_here:
            self.ray.shutdown()

    def submit(self, spec: RunSpec, seed: int, run_dir: Path, log: Path,
               ) -> Future[tuple[int, float]]:
        ref = self.task.remote(spec.to_json(), seed, _pack(run_dir))
        result: Future[tuple[int, float]] = Future()

        def collect(done: Future[tuple[int, float, bytes, str]]) -> None:
            log.parent.mkdir(parents=True, exist_ok=True)
            try:
                status, wall, packed, text = done.result()
                _unpack(packed, run_dir)
                with log.open("a") as fh:
                    fh.write(text)
                result.set_result((status, wall))
            except Exception as exc:  # a lost node or worker: the job failed
                with log.open("a") as fh:
                    fh.write(f"# the Ray task failed: {exc!r}\n")
                result.set_result((-1, 0.0))

        ref.future().add_done_callback(collect)
        return result


class _LocalBackend:
    """Runs each job as a child process, ``jobs`` at a time."""

    def __init__(self, jobs: int) -> None:
        self.pool = ThreadPoolExecutor(max_workers=jobs)

    def submit(self, spec: RunSpec, seed: int, run_dir: Path, log: Path,
               ) -> Future[tuple[int, float]]:
        return self.pool.submit(_run_local, spec, seed, run_dir, log)

    def close(self) -> None:
        """Wait for the running jobs to end."""
        self.pool.shutdown(wait=True)


def run_specs(out: Path, specs: Sequence[RunSpec], seeds: Iterable[int], *,
              jobs: int | None = None, ray: str | None = None, retries: int = 1,
              echo: Callable[[str], None] = print) -> list[JobResult]:
    """Run every (spec, seed) job not finished yet; return every job's result.

    Jobs go seed by seed (every configuration's first seed first), so a sweep stopped early
    has every configuration. A job that exits non-zero is submitted again up to ``retries``
    times (it resumes from its checkpoint), then reported ``failed``.
    """
    out.mkdir(parents=True, exist_ok=True)
    pending: list[tuple[RunSpec, int]] = []
    results: list[JobResult] = []
    for seed in seeds:
        for spec in specs:
            run_dir = run_dir_of(out, spec, seed)
            check_run_folder(spec, run_dir)
            metrics = _finished(run_dir)
            if metrics:
                results.append(JobResult(spec, seed, "done", metrics))
            else:
                pending.append((spec, seed))
    if not pending:
        echo(f"all {len(results)} runs are finished in {out}")
        return results
    jobs = jobs or os.cpu_count() or 1
    _check_int("--jobs", jobs, 1)
    where = f"the Ray cluster at {ray}" if ray else f"{jobs} local processes"
    echo(f"{len(pending)} runs to go ({len(results)} already finished) on {where} -> {out}")
    backend: Any = _RayBackend(ray) if ray else _LocalBackend(jobs)
    started: dict[Future[tuple[int, float]], tuple[RunSpec, int, int]] = {}
    lock = threading.Lock()

    def submit(spec: RunSpec, seed: int, attempt: int) -> None:
        run_dir = run_dir_of(out, spec, seed)
        future = backend.submit(spec, seed, run_dir, log_of(out, spec, seed))
        with lock:
            started[future] = (spec, seed, attempt)

    for spec, seed in pending:
        submit(spec, seed, 1)
    done_count = 0
    try:
        while True:
            with lock:
                waiting = list(started)
            if not waiting:
                break
            future = next(as_completed(waiting))
            with lock:
                spec, seed, attempt = started.pop(future)
            status, wall = future.result()
            run_dir = run_dir_of(out, spec, seed)
            metrics = _finished(run_dir)
            log = log_of(out, spec, seed)
            if status == 0 and metrics:
                done_count += 1
                results.append(JobResult(spec, seed, "done", metrics, attempt, wall, str(log)))
                test = metrics["test"]
                echo(f"[{done_count}/{len(pending)}] {spec.name} seed {seed}: e = "
                     f"{test['mean_abs_error_m']:.4f} m, test laps completed "
                     f"{test['lap_completed']}, stable from step "
                     f"{metrics['train'].get('stable_step')} ({wall:.0f} s)")
            elif attempt <= retries:
                echo(f"{spec.name} seed {seed} failed (exit status {status}); retrying, "
                     f"log {log}")
                submit(spec, seed, attempt + 1)
            else:
                done_count += 1
                results.append(JobResult(spec, seed, "failed", {}, attempt, wall, str(log)))
                echo(f"[{done_count}/{len(pending)}] {spec.name} seed {seed} FAILED twice "
                     f"(exit status {status}); its log: {log}\n{_tail(log)}")
    finally:
        backend.close()
    return results


def _finished(run_dir: Path) -> dict[str, Any]:
    """The metrics of a finished run (one with a test section), else {}."""
    path = run_dir / "metrics.json"
    if not path.exists():
        return {}
    with contextlib.suppress(ValueError):
        metrics = json.loads(path.read_text())
        if metrics.get("test"):
            return metrics
    return {}


def _tail(log: Path, lines: int = 15) -> str:
    if not log.exists():
        return "(no log)"
    text = log.read_text(errors="replace").splitlines()[-lines:]
    return "\n".join("    " + line for line in text)


def run_sweep(path: str | Path, out: str | Path, *, steps: int | None = None,
              seeds: int | None = None, jobs: int | None = None, ray: str | None = None,
              echo: Callable[[str], None] = print) -> list[JobResult]:
    """``python -m robotics sweep``: run a sweep file's jobs into ``out``; see the module
    docstring. Writes ``OUT/sweep.toml`` (the file as run) and ``OUT/sweep.json``."""
    sweep = load_sweep(path).shrunk(steps=steps, seeds=seeds)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.toml").write_text(sweep.source)
    echo(f"Sweep {sweep.name}: {len(sweep.specs)} configurations × {len(sweep.seeds)} seeds = "
         f"{len(sweep.specs) * len(sweep.seeds)} runs"
         + (f", {steps} training steps each" if steps is not None else ""))
    t0 = time.perf_counter()
    results = run_specs(out, sweep.specs, sweep.seeds, jobs=jobs, ray=ray, echo=echo)
    status = {"name": sweep.name, "description": sweep.description,
              "seeds": list(sweep.seeds), "steps_override": steps,
              "configurations": [asdict(s) for s in sweep.specs],
              "jobs": [{"name": r.spec.name, "seed": r.seed, "status": r.status,
                        "attempts": r.attempts, "wall_s": r.wall_s, "log": r.log}
                       for r in results],
              "wall_s": time.perf_counter() - t0}
    (out / "sweep.json").write_text(json.dumps(status, indent=1) + "\n")
    failed = [r for r in results if r.status == "failed"]
    echo(f"Sweep {sweep.name}: {len(results) - len(failed)} of {len(results)} runs finished "
         f"in {time.perf_counter() - t0:.0f} s" + (f", {len(failed)} failed" if failed else "")
         + f"; report: python -m robotics report {out}")
    return results


def _job_main(argv: list[str] | None = None) -> int:
    """``python -m robotics.experiments.sweep --job SPEC --seed K RUN``: one job."""
    ap = argparse.ArgumentParser(prog="python -m robotics.experiments.sweep",
                                 description="run one job of a sweep (started by the sweep)")
    ap.add_argument("--job", required=True, help="the configuration as JSON (RunSpec)")
    ap.add_argument("--seed", type=int, required=True, help="the run's seed")
    ap.add_argument("run", help="the run folder")
    args = ap.parse_args(argv)
    metrics = run_one(RunSpec.from_json(args.job), args.seed, Path(args.run))
    test = metrics["test"]
    e = test["mean_abs_error_m"]
    print(f"finished: e = {e:.4f} m" if math.isfinite(e) else "finished", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(_job_main())
