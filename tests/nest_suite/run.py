"""Run NEST 3.10's own pytests under NEST and under spikesim, and count how many pass.

The yardstick of spikesim's NEST parity: NEST's ``testsuite/pytests``, unchanged, run twice,
once with the real ``nest`` and once with a ``nest`` that is spikesim (a shim package put
first on ``sys.path``; nothing named ``nest`` is installed). A test *counts* when it passes
under NEST and uses only what spikesim implements. Not counted: tests that create a model
spikesim does not have (``UnknownModelName``, also when a file fails to import for it, or a
test parametrised over NEST's model list that spikesim's shorter list does not generate);
tests that use ``nest.spatial`` or precise spike times; tests that use, when run under
NEST (which records the models given to ``Create``, ``CopyModel``, ``SetDefaults``,
``GetDefaults``, ``Connect`` and ``TripartiteConnect``), a model spikesim does not have;
tests that skip themselves for a library spikesim does not link (GSL, MPI, MUSIC, HDF5,
Boost); the MPI, spatial and structural-plasticity folders and the files that need
external libraries (SONATA, conngen).
Tests skipped for want of threads do count: NEST's scripts set them. The figure is

    passed under spikesim / counted

per file and in total, printed and written to ``OUT/summary.md`` and ``OUT/summary.json``.
It is a measurement, not a test of the project's CI: it needs a NEST source checkout (for
its test files), the ``nest`` extra (``pip install "spikesim[nest]"``) and about half an hour.

Usage::

    git clone --branch v3.10 https://github.com/nest/nest-simulator /tmp/nest-simulator
    python tests/nest_suite/run.py --nest-source /tmp/nest-simulator --out out/nest_suite
    python tests/nest_suite/run.py --nest-source ... --only connect/test_connect_one_to_one.py
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tarfile
import textwrap
import time
from collections import defaultdict
from pathlib import Path

SUITE = "testsuite/pytests"
NOT_COUNTED_DIRS = ("mpi_direct", "mpi_indirect", "spatial", "structural_plasticity")
NOT_COUNTED_FILES = (
    "connect/test_connect_conngen.py",  # the external conngen library
    "connect/test_sonata.py",  # SONATA files and HDF5
)

SHIM = '''\
"""``import nest`` gives spikesim (written by tests/nest_suite/run.py)."""
import sys

import spikesim

sys.modules[__name__] = spikesim
'''

PLUGIN = '''\
"""Write every test's outcome to $NEST_SUITE_REPORT (written by tests/nest_suite/run.py).

With $NEST_SUITE_RECORD_MODELS set (the run under NEST), also the node and synapse models
each test uses: the models given to Create, CopyModel (the model copied; a copy stands for
it), SetDefaults, GetDefaults and the synapse models of Connect and TripartiteConnect.
"""
import json
import os

import pytest

_results = {}
_models = {}
_current = [None]
_copies = {}


# what spikesim does not implement, recognised in a failure message or a skip reason
FAILS_UNSUPPORTED = ("UnknownModelName", "has no attribute 'spatial'",
                     "cannot import name 'spatial'", "precise_times")
SKIPS_UNSUPPORTED = ("GSL", "MPI", "MUSIC", "HDF5", "Boost", "boost", "libneurosim")


def pytest_runtest_logreport(report):
    entry = _results.setdefault(report.nodeid, {"outcome": "passed", "unsupported": False})
    if report.failed:
        entry["outcome"] = "error" if report.when != "call" else "failed"
        text = report.longreprtext
        errors = [line[1:].strip() for line in text.splitlines() if line.startswith("E ")]
        entry["message"] = (errors[-1] if errors else text.strip()[-300:])[:300]
        if any(marker in text for marker in FAILS_UNSUPPORTED):
            entry["unsupported"] = True
    elif report.skipped and entry["outcome"] == "passed":
        entry["outcome"] = "skipped"
        text = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        entry["message"] = str(text)[:300]
        if any(marker in entry["message"] for marker in SKIPS_UNSUPPORTED):
            entry["unsupported"] = True


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    _current[0] = item.nodeid


def _use(name):
    if isinstance(name, str) and _current[0] is not None:
        _models.setdefault(_current[0], set()).add(_copies.get(name, name))


def _use_syn_spec(spec):
    if isinstance(spec, str):
        _use(spec)
    elif isinstance(spec, dict):
        _use(spec.get("synapse_model", "static_synapse"))
        for part in spec.values():
            if isinstance(part, dict):
                _use_syn_spec(part)
    elif spec is not None and hasattr(spec, "syn_specs"):  # CollocatedSynapses
        for part in spec.syn_specs:
            _use_syn_spec(part)


def _record_models(nest):
    def wrap(name, note):
        original = getattr(nest, name)

        def recorded(*args, **kwargs):
            note(*args, **kwargs)
            return original(*args, **kwargs)

        nest.__dict__[name] = recorded  # NEST's module refuses setattr

    def copy_model(existing, new, *args, **kwargs):
        _copies[new] = _copies.get(existing, existing)
        _use(existing)

    wrap("Create", lambda model, *a, **k: _use(model))
    wrap("CopyModel", copy_model)
    wrap("SetDefaults", lambda model, *a, **k: _use(model))
    wrap("GetDefaults", lambda model, *a, **k: _use(model))
    wrap("Connect", lambda *a, **k: _use_syn_spec(k.get("syn_spec", a[3] if len(a) > 3
                                                        else None)))
    wrap("TripartiteConnect", lambda *a, **k: _use_syn_spec(k.get("syn_specs", a[5] if len(a) > 5
                                                                  else None)))


def pytest_configure(config):
    if os.environ.get("NEST_SUITE_RECORD_MODELS"):
        import nest

        _record_models(nest)


def pytest_collectreport(report):
    if report.failed:
        unsupported = any(marker in report.longreprtext for marker in FAILS_UNSUPPORTED)
        key = "unsupported_files" if unsupported else "broken_files"
        _results.setdefault(key, []).append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    for nodeid, models in _models.items():
        if nodeid in _results:
            _results[nodeid]["models"] = sorted(models)
    with open(os.environ["NEST_SUITE_REPORT"], "w") as f:
        json.dump(_results, f, indent=1)
'''


def extract_suite(source: Path, tag: str, dest: Path) -> Path:
    """Copy NEST's ``testsuite/pytests`` at ``tag`` (or the working tree) into ``dest``."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    if (source / ".git").exists() or source.suffix == ".git" or (source / "HEAD").exists():
        archive = dest / "suite.tar"
        with archive.open("wb") as f:
            subprocess.run(
                ["git", f"--git-dir={_git_dir(source)}", "archive", tag, SUITE],
                stdout=f,
                check=True,
            )
        with tarfile.open(archive) as tar:
            tar.extractall(dest, filter="data")
        archive.unlink()
    else:
        shutil.copytree(source / SUITE, dest / SUITE)
    return dest / SUITE


def _git_dir(source: Path) -> Path:
    return source / ".git" if (source / ".git").exists() else source


def select_files(suite: Path, only: list[str] | None) -> list[str]:
    """Test files (relative to the suite) whose tests can count."""
    files = []
    for path in sorted(suite.rglob("test_*.py")):
        rel = path.relative_to(suite).as_posix()
        if rel.split("/")[0] in NOT_COUNTED_DIRS or rel in NOT_COUNTED_FILES:
            continue
        if only and rel not in only:
            continue
        files.append(rel)
    return files


def run_pytest(
    simulator: str, suite: Path, files: list[str], out: Path, timeout: int
) -> dict[str, dict]:
    """Run the files under one simulator; return nodeid → outcome."""
    work = out / simulator
    work.mkdir(parents=True, exist_ok=True)
    (work / "nest_suite_report.py").write_text(PLUGIN)
    paths = [str(work)]
    if simulator == "spikesim":
        shim = work / "shim" / "nest"
        shim.mkdir(parents=True, exist_ok=True)
        (shim / "__init__.py").write_text(SHIM)
        paths.insert(0, str(shim.parent))
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*paths, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["NEST_SUITE_REPORT"] = str(work / "report.json")
    env.setdefault("OMP_NUM_THREADS", "1")
    if simulator == "nest":
        env["NEST_SUITE_RECORD_MODELS"] = "1"
    cmd = [
        sys.executable, "-m", "pytest", "-q", "-p", "nest_suite_report", "-p", "no:cacheprovider",
        f"--rootdir={suite}", "-c", os.devnull, f"--timeout={timeout}", "-o", "addopts=",
        "--continue-on-collection-errors",
        *files,
    ]
    t0 = time.perf_counter()
    with (work / "pytest.log").open("w") as log:
        subprocess.run(cmd, cwd=suite, env=env, stdout=log, stderr=subprocess.STDOUT, check=False)
    print(f"{simulator}: {len(files)} files in {time.perf_counter() - t0:.0f} s "
          f"(log: {work / 'pytest.log'})", flush=True)
    report = work / "report.json"
    return json.loads(report.read_text()) if report.exists() else {}


def spikesim_models() -> set[str]:
    """Names of spikesim's node and synapse models."""
    import spikesim

    return {*spikesim.node_models, *spikesim.synapse_models}


def summarize(nest: dict[str, dict], ours: dict[str, dict], models: set[str]) -> dict:
    """Per-file and total counts of the tests that count and of those spikesim passes.

    A test that used, under NEST, a model outside ``models`` does not count."""
    per_file: dict[str, dict[str, int]] = defaultdict(
        lambda: {"nest_passed": 0, "counted": 0, "passed": 0, "unsupported": 0}
    )
    failing = []
    broken_files = set(ours.get("broken_files", []))
    for nodeid, result in nest.items():
        if nodeid.endswith("_files") or result["outcome"] != "passed":
            continue
        file = nodeid.split("::")[0]
        row = per_file[file]
        row["nest_passed"] += 1
        # a test spikesim's run did not generate, in a file that imported or failed to for
        # a missing model, is one parametrised over NEST's model list or one of such a file
        missing = {"outcome": "missing", "unsupported": file not in broken_files}
        mine = ours.get(nodeid, missing)
        if mine["unsupported"] or set(result.get("models", ())) - models:
            row["unsupported"] += 1
            continue
        row["counted"] += 1
        if mine["outcome"] == "passed":
            row["passed"] += 1
        else:
            failing.append({"test": nodeid, "outcome": mine["outcome"],
                            "message": mine.get("message", "")})
    counted = sum(r["counted"] for r in per_file.values())
    passed = sum(r["passed"] for r in per_file.values())
    return {
        "counted": counted,
        "passed": passed,
        "percent": round(100.0 * passed / counted, 1) if counted else None,
        "per_file": dict(sorted(per_file.items())),
        "failing": failing,
    }


def write_report(summary: dict, out: Path) -> None:
    """summary.json and a markdown table, per directory and per file."""
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    per_dir: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    for name, row in summary["per_file"].items():
        d = per_dir[name.split("/")[0]]
        d[0] += row["counted"]
        d[1] += row["passed"]
    lines = [
        f"NEST 3.10 pytests under spikesim: **{summary['passed']} of {summary['counted']} "
        f"counted tests pass ({summary['percent']} %)**",
        "",
        "| directory | counted | pass under spikesim |",
        "|---|---|---|",
        *(f"| {d} | {c} | {p} |" for d, (c, p) in sorted(per_dir.items())),
        "",
        "| file | passed under NEST | not counted (model missing) | counted | pass |",
        "|---|---|---|---|---|",
        *(f"| {n} | {r['nest_passed']} | {r['unsupported']} | {r['counted']} | {r['passed']} |"
          for n, r in summary["per_file"].items()),
    ]
    (out / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[: 5 + len(per_dir)]))


def main(argv: list[str] | None = None) -> int:
    """Command line; returns 0 (a measurement, it fails only when it cannot run)."""
    ap = argparse.ArgumentParser(description=textwrap.dedent(__doc__ or "").split("\n")[0])
    ap.add_argument("--nest-source", type=Path, required=True,
                    help="a NEST source checkout (git work tree or bare repository)")
    ap.add_argument("--tag", default="v3.10", help="git tag of the suite (default v3.10)")
    ap.add_argument("--out", type=Path, default=Path("out/nest_suite"),
                    help="folder for the suite copy, logs and summary")
    ap.add_argument("--only", nargs="*", default=None,
                    help="run only these files (relative to testsuite/pytests)")
    ap.add_argument("--timeout", type=int, default=300, help="seconds per test (default 300)")
    ap.add_argument("--reuse-nest", action="store_true",
                    help="reuse OUT/nest/report.json from an earlier run instead of running NEST")
    args = ap.parse_args(argv)
    try:
        import nest  # noqa: F401
    except ImportError:
        print('error: the real NEST is needed beside spikesim: pip install "spikesim[nest]"',
              file=sys.stderr)
        return 2
    out = args.out.resolve()
    nest_report = out / "nest" / "report.json"
    if args.reuse_nest and not nest_report.exists():
        print(f"error: --reuse-nest but there is no {nest_report}", file=sys.stderr)
        return 2
    suite = out / "suite" / SUITE
    if not (args.reuse_nest and suite.exists()):
        suite = extract_suite(args.nest_source.resolve(), args.tag, out / "suite")
    files = select_files(suite, args.only)
    print(f"{len(files)} test files of NEST {args.tag} -> {out}", flush=True)
    if args.reuse_nest:
        nest_results = json.loads(nest_report.read_text())
    else:
        nest_results = run_pytest("nest", suite, files, out, args.timeout)
    ours = run_pytest("spikesim", suite, files, out, args.timeout)
    write_report(summarize(nest_results, ours, spikesim_models()), out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
