"""Without the optional packages, robotics imports what it can and names the extra otherwise."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# run in a fresh interpreter where the extras' packages cannot be found, as after a bare
# `pip install spikesim`
HIDE_EXTRAS = textwrap.dedent(
    """
    import sys
    from importlib.machinery import PathFinder

    HIDDEN = set(sys.argv[1].split(","))

    class WithoutExtras(PathFinder):
        @classmethod
        def find_spec(cls, name, path=None, target=None):
            if name.split(".")[0] in HIDDEN:
                return None
            return PathFinder.find_spec(name, path, target)

    sys.meta_path[:] = [WithoutExtras if f is PathFinder else f for f in sys.meta_path]
    """
)

IMPORT_ALL = textwrap.dedent(
    """
    import importlib, json, pkgutil
    import robotics
    result = {}
    for info in pkgutil.walk_packages(robotics.__path__, "robotics."):
        if info.name.endswith("__main__"):
            continue
        try:
            importlib.import_module(info.name)
            result[info.name] = None
        except ModuleNotFoundError as exc:
            result[info.name] = [exc.name, str(exc)]
    print(json.dumps(result))
    """
)


EVERY_EXTRA = "pybullet,gymnasium,torch,stable_baselines3,PIL,tqdm,matplotlib"


def _run(code: str, *args: str, hidden: str = EVERY_EXTRA) -> subprocess.CompletedProcess[str]:
    """Run ``code`` in a fresh interpreter that cannot find the ``hidden`` packages."""
    return subprocess.run(
        [sys.executable, "-c", HIDE_EXTRAS + "sys.argv[1:2] = []\n" + code, hidden, *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def test_every_module_imports_or_names_its_extra() -> None:
    proc = _run(IMPORT_ALL)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.splitlines()[-1])
    for module in (
        "robotics.world.tracks",
        "robotics.experiments.config",
        "robotics.experiments.cli",
        "robotics.control.rstdp",
        "robotics.perception.height_band",
        "robotics.sensors.raycast",
    ):
        assert result[module] is None, (module, result[module])  # needs no extra
    expected = {
        "robotics.world.scene": ("pybullet", "robotics"),
        "robotics.sensors.lidar": ("pybullet", "robotics"),
        "robotics.envs": ("gymnasium", "robotics"),
        "robotics.control.dqn": ("torch", "fcn"),
        "robotics.perception.fcn": ("torch", "fcn"),
    }
    for module, (package, extra) in expected.items():
        name, message = result[module]
        assert name == package
        assert message.startswith(
            f'{module} needs {package}, which is not installed: pip install "spikesim[{extra}]"'
        )
    assert "--index-url https://download.pytorch.org/whl/cpu" in result["robotics.control.dqn"][1]
    raw = {m: r for m, r in result.items() if r is not None and "spikesim[" not in r[1]}
    assert raw == {}  # no module fails with Python's bare "No module named ..."


def test_the_dqn_baseline_names_its_own_extra() -> None:
    proc = _run(IMPORT_ALL, hidden="stable_baselines3")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.splitlines()[-1])
    assert result["robotics.envs"] is None and result["robotics.world.scene"] is None
    for module in ("robotics.control.dqn", "robotics.experiments.dqn_run"):
        name, message = result[module]
        assert name.startswith("stable_baselines3")
        assert message == (
            f"{module} needs stable_baselines3, which is not installed: "
            'pip install "spikesim[dqn]"'
        )


def test_command_line_names_the_extra() -> None:
    code = "import sys, runpy; sys.argv = ['robotics'] + sys.argv[1:]; "
    code += "runpy.run_module('robotics', run_name='__main__')"
    proc = _run(code, "train", "rstdp", "--steps", "10", "--out", "unused")
    assert proc.returncode == 2
    hint = 'error: robotics.envs needs gymnasium, which is not installed: pip install "spikesim['
    assert hint in proc.stderr
    assert "Traceback" not in proc.stderr


def test_other_missing_modules_are_not_disguised() -> None:
    from robotics._extras import needs_extra

    with (
        pytest.raises(ModuleNotFoundError, match=r"No module named 'no_such_package'"),
        needs_extra("robotics.example"),
    ):
        import no_such_package  # noqa: F401
