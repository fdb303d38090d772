"""``python -m spikesim run``: unchanged PyNEST scripts, ``nest.raster_plot`` and
``nest.voltage_trace`` as modules."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spikesim as nest

pytest.importorskip("matplotlib")

SCRIPT = '''\
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

import nest
import nest.raster_plot
import nest.voltage_trace

nest.ResetKernel()
nest.set_verbosity("M_WARNING")
neuron = nest.Create("iaf_psc_alpha", params={"I_e": 400.0})
vm = nest.Create("voltmeter")
sr = nest.Create("spike_recorder")
nest.Connect(vm, neuron)
nest.Connect(neuron, sr)
nest.Simulate(100.0)
nest.voltage_trace.from_device(vm)
nest.raster_plot.from_device(sr, hist=True)
plt.savefig(sys.argv[1])
print("spikes", sr.n_events, "module", nest.__name__, "args", sys.argv[1:])
'''


def test_a_pynest_script_runs_unchanged(tmp_path: Path) -> None:
    script = tmp_path / "script.py"
    script.write_text(SCRIPT)
    figure = tmp_path / "out.png"
    done = subprocess.run([sys.executable, "-m", "spikesim", "run", str(script), str(figure),
                           "--flag"], capture_output=True, text=True, timeout=600, check=True)
    assert "module spikesim args ['" + str(figure) + "', '--flag']" in done.stdout
    assert int(done.stdout.split()[1]) > 0 and figure.stat().st_size > 10_000


def test_run_script_in_process_restores_the_import_system(tmp_path: Path) -> None:
    from spikesim.__main__ import run_script

    script = tmp_path / "s.py"
    script.write_text("import nest.math\nimport nest\nRESULT = nest.math.exp\n"
                      "assert nest.NumProcesses() == 1\n")
    def nest_modules() -> dict[str, object]:
        return {n: m for n, m in sys.modules.items() if n == "nest" or n.startswith("nest.")}

    before = nest_modules()  # a real NEST imported by other tests is set aside and restored
    run_script(script)
    assert nest_modules() == before
    with pytest.raises(FileNotFoundError, match="no script"):
        run_script(tmp_path / "missing.py")


@pytest.fixture
def pyplot():
    """matplotlib's pyplot on the Agg backend; every figure a test opens is closed after it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    yield plt
    plt.close("all")


def test_raster_plot_of_an_empty_ascii_recording_says_there_is_nothing(tmp_path: Path,
                                                                       pyplot) -> None:
    # a recorder without events (NEST's brunel_alpha_nest.py simulated for 10 ms): NEST
    # raises "No data to plot."; reading the header-only file must not fail before that
    nest.set(data_path=str(tmp_path))
    n = nest.Create("iaf_psc_alpha")
    sr = nest.Create("spike_recorder", params={"record_to": "ascii"})
    nest.Connect(n, sr)
    nest.Simulate(10.0)
    with pytest.raises(nest.NESTErrors.BadParameter, match="no events to plot"):
        nest.raster_plot.from_device(sr, hist=True)
    with pytest.raises(ValueError, match="no events to plot"):  # NEST raises a ValueError
        nest.raster_plot.from_file(sr.filenames)


def test_plot_modules_read_devices_files_and_data(tmp_path: Path, pyplot) -> None:
    nest.set(data_path=str(tmp_path))
    n = nest.Create("iaf_psc_alpha", 2, params={"I_e": [400.0, 500.0]})
    sr = nest.Create("spike_recorder", params={"record_to": "ascii"})
    vm = nest.Create("voltmeter", params={"record_to": "ascii"})
    mem = nest.Create("voltmeter")
    nest.Connect(n, sr)
    nest.Connect(vm, n)
    nest.Connect(mem, n)
    nest.Simulate(60.0)
    ax = nest.raster_plot.from_device(sr)  # reads the ascii file
    assert len(ax.lines[0].get_xdata()) == len(np.loadtxt(sr.filenames[0], skiprows=3))
    data = np.loadtxt(sr.filenames[0], skiprows=3)
    ax = nest.raster_plot.from_data(data, sel=[n[0].global_id])
    assert set(ax.lines[0].get_ydata()) == {n[0].global_id}
    ax = nest.voltage_trace.from_file(vm.filenames[0])
    assert len(ax.lines) == 2
    ax = nest.voltage_trace.from_device(mem, neurons=n[1:], timeunit="s")
    assert len(ax.lines) == 1 and ax.lines[0].get_xdata().max() < 0.06
    assert len(nest.raster_plot.extract_events(data, time=(0.0, 20.0))) < len(data)
    for reader in (nest.raster_plot.from_file_numpy, nest.raster_plot.from_file_pandas):
        ax = reader(sr.filenames)  # PyNEST's two readers of a list of files
        assert len(ax.lines[0].get_xdata()) == len(data)
    with pytest.raises(nest.NESTErrors.BadParameter, match="needs a spike_recorder"):
        nest.raster_plot.from_device(mem)
