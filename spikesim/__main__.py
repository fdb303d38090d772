"""``python -m spikesim run SCRIPT [ARGS...]``: run an unchanged PyNEST script on spikesim.

Inside the script ``import nest`` gives spikesim, and ``import nest.raster_plot``,
``nest.voltage_trace``, ``nest.random`` or ``nest.math`` give spikesim's modules of those
names; nothing called ``nest`` is installed, so the real NEST stays importable everywhere
else. The script runs as ``__main__`` with ``sys.argv = [SCRIPT, *ARGS]`` and its folder
first on ``sys.path``, as ``python SCRIPT`` would run it.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import runpy
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

__all__ = ["main", "run_script"]


class _NestAlias(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Resolves ``nest`` and ``nest.<name>`` to ``spikesim`` and ``spikesim.<name>``."""

    def find_spec(self, name: str, path: object = None,
                  target: object = None) -> importlib.machinery.ModuleSpec | None:
        if name != "nest" and not name.startswith("nest."):
            return None
        real = "spikesim" + name[len("nest"):]
        if importlib.util.find_spec(real) is None:
            return None
        return importlib.machinery.ModuleSpec(name, self, is_package=name == "nest")

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        return importlib.import_module("spikesim" + spec.name[len("nest"):])

    def exec_module(self, module: ModuleType) -> None:
        """The spikesim module is imported already."""


def run_script(script: str | Path, args: Sequence[str] = ()) -> None:
    """Run ``script`` as ``__main__`` with ``import nest`` resolving to spikesim."""
    path = Path(script)
    if not path.is_file():
        raise FileNotFoundError(f"no script {path}")
    alias = _NestAlias()
    # a real NEST imported earlier in this process is set aside for the run, then restored
    real = {n: sys.modules.pop(n) for n in list(sys.modules) if n == "nest"
            or n.startswith("nest.")}
    sys.meta_path.insert(0, alias)
    saved_argv, saved_path = sys.argv, list(sys.path)
    sys.argv = [str(path), *args]
    sys.path.insert(0, str(path.resolve().parent))
    try:
        runpy.run_path(str(path), run_name="__main__")
    finally:
        sys.argv, sys.path[:] = saved_argv, saved_path
        sys.meta_path.remove(alias)
        for name in [n for n in sys.modules if n == "nest" or n.startswith("nest.")]:
            del sys.modules[name]
        sys.modules.update(real)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m spikesim``."""
    ap = argparse.ArgumentParser(prog="python -m spikesim", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a PyNEST script with `import nest` giving spikesim")
    run.add_argument("script", help="the Python script")
    run.add_argument("args", nargs=argparse.REMAINDER, help="the script's own arguments")
    options = ap.parse_args(argv)
    run_script(options.script, options.args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
