"""The one-line notice when Numba starts compiling spikesim's kernels."""

from __future__ import annotations

import numba
import pytest

from spikesim import _compile_notice


def _jitted_in(module: str) -> numba.core.registry.CPUDispatcher:
    namespace: dict = {"__name__": module}
    exec("def probe(x):\n    return x + 1\n", namespace)  # a function "defined" in module
    return numba.njit(namespace["probe"])


@pytest.fixture
def fresh_notice(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(_compile_notice._listener, "shown", False)


def test_notice_once_when_a_spikesim_kernel_compiles(fresh_notice, capsys) -> None:
    import spikesim

    before = spikesim.compilations()
    _jitted_in("spikesim.kernel.probe")(1)
    _jitted_in("spikesim.models.probe")(2)
    assert spikesim.compilations() == before + 2
    err = capsys.readouterr().err
    assert err.count(_compile_notice.NOTICE) == 1
    assert err.startswith("[spikesim] compiling the Numba kernels for this machine")


def test_no_notice_for_other_packages_or_compiled_kernels(fresh_notice, capsys) -> None:
    _jitted_in("someone_else.module")(1)
    assert capsys.readouterr().err == ""
    f = _jitted_in("spikesim.kernel.probe")
    f(1)
    capsys.readouterr()
    f(2)  # already compiled for this signature: no compilation, no notice
    assert capsys.readouterr().err == ""


def test_notice_at_import_when_the_cache_is_empty(fresh_notice, capsys, tmp_path) -> None:
    warm = tmp_path / "warm"
    (warm / "kernel_abc").mkdir(parents=True)
    (warm / "kernel_abc" / "scheduler.run-1.py311.nbi").write_bytes(b"")
    _compile_notice.announce_if_cold(warm)
    assert capsys.readouterr().err == ""
    _compile_notice.announce_if_cold(tmp_path / "empty")
    assert capsys.readouterr().err.startswith("[spikesim] compiling the Numba kernels")
    _compile_notice.announce_if_cold(tmp_path / "empty")  # once per process
    assert capsys.readouterr().err == ""
