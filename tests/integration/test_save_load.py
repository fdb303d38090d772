"""Save/restore: bit-identical continuation in a fresh process, clear errors for bad files."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import numpy as np
import pytest

import spikesim as nest
from spikesim.errors import KernelException

SCRIPT = textwrap.dedent(
    """
    import sys
    import numpy as np
    import spikesim as nest

    def build():
        pg = nest.Create("poisson_generator", 8, {"rate": 400.0})
        par = nest.Create("parrot_neuron", 8)
        out = nest.Create("iaf_psc_alpha", 2)
        vt = nest.Create("volume_transmitter")
        wr = nest.Create("weight_recorder")
        nest.CopyModel("stdp_dopamine_synapse", "dopa",
                       {"volume_transmitter": vt, "weight_recorder": wr, "Wmax": 3000.0})
        nest.Connect(pg, par, "one_to_one")
        nest.Connect(par, out, "all_to_all", {"synapse_model": "dopa", "weight": 200.0})
        nest.Connect(par[:4], out, "all_to_all", {"synapse_model": "stdp_synapse",
                                                  "weight": 50.0, "delay": 1.5})
        sr = nest.Create("spike_recorder")
        nest.Connect(out + par, sr)
        mm = nest.Create("multimeter", params={"interval": 0.1,
                                                "record_from": ["V_m", "I_syn_ex"]})
        nest.Connect(mm, out)
        return out, sr, mm, wr

    def loop(k0, k1, out):
        for k in range(k0, k1):
            nest.GetConnections(target=out[0], synapse_model="dopa").set(n=np.sin(k) * 0.1)
            nest.GetConnections(target=out[1], synapse_model="dopa").set(n=-np.sin(k) * 0.1)
            nest.Simulate(50.0 if k % 2 else 37.3)

    def result(sr, mm, wr):
        conns = nest.GetConnections()
        ev = mm.events
        return np.concatenate([sr.events["times"], sr.events["senders"], ev["V_m"],
                               ev["I_syn_ex"], wr.events["weights"], conns.get("weight"),
                               nest.GetConnections(synapse_model="dopa").get("c"),
                               nest.GetConnections(synapse_model="stdp_synapse").get("Kplus"),
                               [nest.biological_time]])

    mode, path = sys.argv[1], sys.argv[2]
    if mode == "full":
        out, sr, mm, wr = build()
        loop(0, 12, out)
        np.save(path, result(sr, mm, wr))
    elif mode == "first":
        out, sr, mm, wr = build()
        loop(0, 5, out)
        np.save(path + ".ids.npy", np.concatenate([out.tolist(), sr.tolist(), mm.tolist(),
                                                   wr.tolist()]))
        nest.save(path)
    else:
        nest.load(path)
        ids = np.load(path + ".ids.npy")
        out, sr, mm, wr = (nest.NodeCollection(ids[:2]), nest.NodeCollection(ids[2:3]),
                           nest.NodeCollection(ids[3:4]), nest.NodeCollection(ids[4:5]))
        loop(5, 12, out)
        np.save(path + ".resumed.npy", result(sr, mm, wr))
    """
)


def _run(tmp_path: Path, *args: str) -> None:
    script = tmp_path / "scenario.py"
    script.write_text(SCRIPT)
    subprocess.run([sys.executable, str(script), *args], check=True, timeout=600)


def test_restored_run_continues_bit_identically(tmp_path: Path) -> None:
    full = tmp_path / "full.npy"
    snap = tmp_path / "snap.npz"
    _run(tmp_path, "full", str(full))
    _run(tmp_path, "first", str(snap))
    _run(tmp_path, "second", str(snap))
    expected = np.load(full)
    resumed = np.load(str(snap) + ".resumed.npy")
    assert expected.shape == resumed.shape
    assert expected.tobytes() == resumed.tobytes()


def _small_network() -> nest.NodeCollection:
    n = nest.Create("iaf_psc_alpha", 3, {"I_e": 500.0})
    sr = nest.Create("spike_recorder")
    nest.Connect(n, sr)
    nest.Simulate(20.0)
    return n


def test_truncated_file_raises_and_changes_nothing(tmp_path: Path) -> None:
    _small_network()
    path = nest.save(tmp_path / "state")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    nest.ResetKernel()
    marker = nest.Create("parrot_neuron", 5)
    with pytest.raises(KernelException, match="truncated or corrupted"):
        nest.load(path)
    assert nest.network_size == 5
    assert marker.get("model") == ("parrot_neuron",) * 5


def test_corrupted_array_is_detected_by_checksum(tmp_path: Path) -> None:
    _small_network()
    path = nest.save(tmp_path / "state.npz")
    with zipfile.ZipFile(path) as zin:
        entries = {name: zin.read(name) for name in zin.namelist()}
    # the largest array: its last byte is data, not header padding
    victim = max((name for name in entries if name != "meta.npy"), key=lambda n: len(entries[n]))
    raw = bytearray(entries[victim])
    raw[-1] ^= 0xFF
    entries[victim] = bytes(raw)
    with zipfile.ZipFile(path, "w") as zout:
        for name, blob in entries.items():
            zout.writestr(name, blob)
    nest.ResetKernel()
    with pytest.raises(KernelException, match="checksum mismatch"):
        nest.load(path)
    assert nest.network_size == 0


def test_foreign_file_and_missing_file(tmp_path: Path) -> None:
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, x=np.arange(3))
    with pytest.raises(KernelException, match="not a spikesim snapshot"):
        nest.load(foreign)
    with pytest.raises(FileNotFoundError):
        nest.load(tmp_path / "missing.npz")


def test_save_refused_inside_run_manager(tmp_path: Path) -> None:
    _small_network()
    with nest.RunManager(), pytest.raises(nest.NESTErrors.KernelStateError, match="Prepare"):
        nest.save(tmp_path / "x")


def test_round_trip_keeps_models_and_parameters(tmp_path: Path) -> None:
    nest.CopyModel("iaf_psc_alpha", "my_iaf", {"tau_m": 12.5})
    n = nest.Create("my_iaf", 2, {"E_L": -65.0})
    nest.Simulate(3.0)
    v_before = n.get("V_m")
    path = nest.save(tmp_path / "models")
    nest.ResetKernel()
    nest.load(path)
    restored = nest.NodeCollection(n.tolist())
    assert restored.get("model") == ("my_iaf", "my_iaf")
    assert restored.get("tau_m") == (12.5, 12.5)
    assert restored.get("V_m") == v_before
    assert nest.biological_time == pytest.approx(3.0)
    assert "my_iaf" in nest.node_models
