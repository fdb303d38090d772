"""``Simulate``, ``Prepare``/``Run``/``Cleanup``, ``RunManager``, ``ResetKernel``, kernel status."""

from __future__ import annotations

import contextlib
import os
import platform
import sys
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from spikesim.api.connections import CONNECTION_RULES
from spikesim.api.models import MAX_SYNAPSE_MODELS, node_models, synapse_models
from spikesim.api.state import kernel
from spikesim.errors import BadProperty, KernelException, UnknownParameter, did_you_mean
from spikesim.kernel import scheduler
from spikesim.kernel.rng import BIT_GENERATORS

_SETTABLE = ("resolution", "rng_seed", "rng_type", "min_delay", "max_delay", "print_time",
             "local_num_threads", "total_num_virtual_procs", "overwrite_files", "data_path",
             "data_prefix", "tics_per_ms", "dict_miss_is_error", "keep_source_table",
             "use_compressed_spikes", "verbosity", "use_wfr", "wfr_comm_interval", "wfr_tol",
             "wfr_max_iterations", "wfr_interpolation_order")


def Simulate(t: float) -> None:
    """Simulate ``t`` ms (a multiple of the resolution): Prepare, Run, Cleanup."""
    kernel.steps_of_run(t)
    Prepare()
    try:
        Run(t)
    finally:
        Cleanup()


def Prepare() -> None:
    """Build connection indices, buffers and derived constants before ``Run``."""
    kernel.prepare()


def Run(t: float) -> None:
    """Advance the prepared network by ``t`` ms.

    With ``print_time = True`` a progress line on stderr shows the model time, the wall time
    and the real-time factor while the run goes on (rewritten in place at most four times a
    second on a terminal, a new line every 10 s otherwise), then one line for the whole run.
    """
    if not kernel.print_time:
        kernel.run(t)
        return
    tty = sys.stderr.isatty()
    start = time.perf_counter()
    t0 = kernel.biological_time
    dt = kernel.grid.resolution
    shown = {"at": start, "width": 0}

    def progress(done: int, total: int) -> None:
        now = time.perf_counter()
        if done == total or now - shown["at"] < (0.25 if tty else 10.0):
            return
        shown["at"] = now
        factor = done * dt / (1e3 * (now - start))
        line = (f"[spikesim] [{100 * done // total:3d} %] model time {t0 + done * dt:.1f} of "
                f"{t0 + total * dt:.1f} ms, {now - start:.1f} s, real-time factor {factor:.3g}")
        if tty:
            print("\r" + line, end="", file=sys.stderr, flush=True)
            shown["width"] = len(line)
        else:
            print(line, file=sys.stderr, flush=True)

    kernel.run(t, progress=progress)
    wall = time.perf_counter() - start
    line = f"[spikesim] simulated {t0:.1f} → {kernel.biological_time:.1f} ms in {wall:.3f} s"
    print(("\r" if shown["width"] else "") + line.ljust(shown["width"]), file=sys.stderr)


def Cleanup() -> None:
    """End the run phase (writes ascii recorder files)."""
    kernel.cleanup()


@contextlib.contextmanager
def RunManager() -> Iterator[None]:
    """``with RunManager(): Run(t) ...``: many cheap runs between one Prepare and Cleanup."""
    Prepare()
    try:
        yield
    finally:
        Cleanup()


def ResetKernel() -> None:
    """Delete every node, connection and setting; restore all defaults."""
    kernel.reset()


def build_info() -> dict[str, Any]:
    """What this build supports, with the keys of NEST's ``nest.build_info``.

    ``have_threads`` is True: spikesim accepts any ``local_num_threads`` and its results do
    not depend on it (see ``SetKernelStatus``). ``have_gsl`` is
    True: the models NEST integrates with GSL (``iaf_cond_alpha``, ``aeif_cond_alpha``) take
    GSL's RKF45 steps here (``spikesim.models.gsl_odeiv``), so scripts that check it before
    using them run. No MPI and none of the other libraries NEST can link (Boost, HDF5,
    MUSIC, libneurosim, SIONlib).
    """
    from spikesim import __version__

    machine = platform.machine() or "unknown"
    return {
        "version": f"spikesim {__version__} (the PyNEST 3.10 interface)",
        "built": "",
        "exitcode": 0,
        "have_boost": False,
        "have_gsl": True,
        "have_hdf5": False,
        "have_libneurosim": False,
        "have_mpi": False,
        "have_music": False,
        "have_sionlib": False,
        "have_threads": True,
        "host": f"{machine}-{sys.platform}",
        "hostcpu": machine,
        "hostos": sys.platform,
        "ndebug": True,
        "threads_model": "none",
    }


def NumProcesses() -> int:
    """Number of MPI processes: spikesim runs in one (PyNEST's ``NumProcesses``)."""
    return 1


def Rank() -> int:
    """MPI rank of this process: always 0 (PyNEST's ``Rank``)."""
    return 0


def GetKernelStatus(keys: str | list[str] | None = None) -> Any:
    """Kernel properties: all (dict), one key (value) or a list (list of values, as PyNEST)."""
    status = _status()
    if keys is None:
        return status
    if isinstance(keys, str):
        if keys not in status:
            raise UnknownParameter(
                f"the kernel has no property '{keys}'.{did_you_mean(keys, status)}"
            )
        return status[keys]
    return [GetKernelStatus(k) for k in keys]


def _status() -> dict[str, Any]:
    from spikesim import __version__
    from spikesim.api.verbosity import get_verbosity

    g = kernel.grid
    return {
        "resolution": g.resolution,
        "tics_per_ms": g.tics_per_ms,
        "tics_per_step": g.tics_per_step,
        "ms_per_tic": g.ms_per_tic,
        "rng_seed": kernel.rng_seed,
        "rng_type": kernel.rng_type,
        "rng_types": list(BIT_GENERATORS),
        "biological_time": kernel.biological_time,
        "min_delay": kernel.min_delay_ms,
        "max_delay": kernel.max_delay_ms,
        "print_time": kernel.print_time,
        "local_num_threads": kernel.local_num_threads,
        "total_num_virtual_procs": kernel.local_num_threads,
        "num_processes": 1,
        "local_spike_counter": int(kernel.ks[scheduler.K_SPIKES]),
        "memory_size": _memory_size_kb(),
        "max_num_syn_models": MAX_SYNAPSE_MODELS,
        "to_do": 0,
        "mpi_rank": 0,
        "network_size": kernel.n_nodes,
        "num_connections": kernel.num_connections(),
        "node_models": list(node_models()),
        "synapse_models": list(synapse_models()),
        "connection_rules": list(CONNECTION_RULES),
        "overwrite_files": kernel.overwrite_files,
        "data_path": kernel.data_path,
        "data_prefix": kernel.data_prefix,
        "prepared": kernel.prepared,
        "dict_miss_is_error": True,
        "keep_source_table": True,
        "use_compressed_spikes": True,
        "recording_backends": ["ascii", "memory"],
        "T_max": g.steps_to_ms(2**62),
        "T_min": -g.steps_to_ms(2**62),
        "verbosity": get_verbosity(),
        **kernel.waveform_relaxation,
        "version": __version__,
    }


def _memory_size_kb() -> int:
    """Resident memory of this process in kB (NEST's ``memory_size``), -1 if unknown."""
    try:
        with open("/proc/self/statm") as statm:
            resident_pages = int(statm.read().split()[1])
    except (OSError, IndexError, ValueError):
        return -1
    return resident_pages * os.sysconf("SC_PAGE_SIZE") // 1024


def SetKernelStatus(params: dict[str, Any]) -> None:
    """Set kernel properties (``resolution``, ``rng_seed``, ``min_delay``/``max_delay``, ...)."""
    for key in params:
        if key == "biological_time" and params[key] == 0.0 and kernel.biological_time == 0.0:
            continue  # NEST accepts 0 (it resets the clock; at 0 there is nothing to reset)
        if key not in _SETTABLE:
            status = _status()
            if key in status:
                raise BadProperty(f"kernel property '{key}' is read-only.")
            raise UnknownParameter(
                f"the kernel has no property '{key}'.{did_you_mean(key, _SETTABLE)} "
                f"Settable: {', '.join(_SETTABLE)}."
            )
    _set_threads(params)
    if "tics_per_ms" in params and "resolution" not in params:
        raise BadProperty("tics_per_ms must be set together with resolution.")
    if "resolution" in params:
        if "tics_per_ms" in params:
            kernel.grid.tics_per_ms = float(params["tics_per_ms"])
        kernel.set_resolution(params["resolution"])
        wfr = kernel.waveform_relaxation
        if wfr["wfr_comm_interval"] < kernel.grid.resolution or not wfr["use_wfr"]:
            wfr["wfr_comm_interval"] = kernel.grid.resolution
    _set_waveform_relaxation(params)
    if "rng_type" in params:
        kernel.set_rng_type(params["rng_type"])
    if "rng_seed" in params:
        kernel.set_seed(params["rng_seed"])
    if "min_delay" in params or "max_delay" in params:
        kernel.set_delay_extrema(params.get("min_delay"), params.get("max_delay"))
    for key in ("print_time", "overwrite_files"):
        if key in params:
            setattr(kernel, key, bool(params[key]))
    for key in ("data_path", "data_prefix"):
        if key in params:
            setattr(kernel, key, str(params[key]))
    if "verbosity" in params:
        from spikesim.api.verbosity import set_verbosity

        set_verbosity(params["verbosity"])


def _set_waveform_relaxation(params: dict[str, Any]) -> None:
    """NEST's waveform-relaxation keys, with its rules and order (``use_wfr`` only before any
    node exists; ``wfr_comm_interval`` only with ``use_wfr``, before any connection and not
    below the resolution, and the resolution when ``use_wfr`` is off). spikesim has no model
    that uses waveform relaxation, so the values change nothing but are kept."""
    wfr = kernel.waveform_relaxation
    if "use_wfr" in params:
        if kernel.n_nodes > 0:
            raise KernelException("Cannot enable/disable usage of waveform relaxation after "
                                  "nodes have been created. Please call ResetKernel first.")
        wfr["use_wfr"] = bool(params["use_wfr"])
        if not wfr["use_wfr"]:
            wfr["wfr_comm_interval"] = kernel.grid.resolution
    if "wfr_comm_interval" in params:
        interval = float(params["wfr_comm_interval"])
        if not wfr["use_wfr"]:
            raise KernelException("Cannot set waveform communication interval when usage of "
                                  "waveform relaxation is disabled. Set use_wfr to true first.")
        if kernel.num_connections():
            raise KernelException("Cannot change waveform communication interval after "
                                  "connections have been created. Please call ResetKernel first.")
        if interval < kernel.grid.resolution:
            raise KernelException(
                f"wfr_comm_interval ({interval} ms) must be greater than or equal to the "
                f"resolution ({kernel.grid.resolution} ms).")
        wfr["wfr_comm_interval"] = interval
    if "wfr_tol" in params:
        if not float(params["wfr_tol"]) >= 0.0:
            raise KernelException(f"wfr_tol must be zero or positive, got {params['wfr_tol']}.")
        wfr["wfr_tol"] = float(params["wfr_tol"])
    if "wfr_max_iterations" in params:
        if int(params["wfr_max_iterations"]) <= 0:
            raise KernelException("wfr_max_iterations must be positive, got "
                                  f"{params['wfr_max_iterations']}. To disable waveform "
                                  "relaxation set use_wfr instead.")
        wfr["wfr_max_iterations"] = int(params["wfr_max_iterations"])
    if "wfr_interpolation_order" in params:
        if int(params["wfr_interpolation_order"]) not in (0, 1, 3):
            raise KernelException("wfr_interpolation_order must be 0, 1 or 3, got "
                                  f"{params['wfr_interpolation_order']}.")
        wfr["wfr_interpolation_order"] = int(params["wfr_interpolation_order"])


def _set_threads(params: dict[str, Any]) -> None:
    """``local_num_threads`` / ``total_num_virtual_procs``, with NEST's checks and errors.

    spikesim accepts any thread count (one process: both keys are the same number) and
    gives the same results for every count: with k > 1 the neuron updates, the delivery of
    spikes and the Poisson trains run on k threads (one range of neurons or target ids
    each, so every target sees its input in the same order; at most as many at once as
    Numba has workers). Node ids map to
    virtual processes as in NEST (``vp = global_id % total_num_virtual_procs``), so the
    ``vp`` and ``thread`` of nodes read back as NEST's. As in NEST the count can only
    change while no node exists, no delay extremum was set, nothing was simulated and no
    model default was changed.
    """
    threads = kernel.local_num_threads
    for key in ("local_num_threads", "total_num_virtual_procs"):
        if key in params:
            value = params[key]
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise BadProperty(f"{key} must be an integer >= 1, got {value!r}.")
    if "total_num_virtual_procs" in params:
        vps = int(params["total_num_virtual_procs"])
        if int(params.get("local_num_threads", vps)) != vps:
            raise BadProperty(
                "Requested total_num_virtual_procs is incompatible with the number of "
                "processes and threads. It must be an integer multiple of num_processes and "
                "equal to local_num_threads * num_processes. Value unchanged.")
        threads = vps
    elif "local_num_threads" in params:
        threads = int(params["local_num_threads"])
    if threads == kernel.local_num_threads:
        return
    errors = [text for condition, text in (
        (kernel.n_nodes > 0, "Nodes exist."),
        (kernel.delay_extrema_set, "Delay extrema have been set."),
        (kernel.simulated, "Network has been simulated."),
        (kernel.model_defaults_modified, "Model defaults were modified."),
    ) if condition]
    if errors:
        raise KernelException("Number of threads unchanged. Error conditions: "
                              + " ".join(errors))
    kernel.local_num_threads = threads


def set(**kwargs: Any) -> None:
    """``nest.set(resolution=0.1, ...)``: kernel properties as keyword arguments."""
    SetKernelStatus(kwargs)


def get(*keys: str) -> Any:
    """``nest.get("biological_time")``: kernel properties."""
    if not keys:
        return GetKernelStatus()
    if len(keys) == 1:
        return GetKernelStatus(keys[0])
    return {k: GetKernelStatus(k) for k in keys}
