"""Where the W1 control step spends its time: Linux ``perf`` samples by function of the
compiled loop (the R-STDP controller's workload of ``w1_closed_loop.py --thesis``).

Numba's code carries no symbols for ``perf``. The compiled loop's object code is in its cache
file, though (``<cache>/spikesim/numba/<digest>/spikesim-loops_*/<loop>.run-*.nbc``), and the
address of the loop's ``run`` in this process is that of offset 0 of the object's ``.ltext``
section: each sampled address minus that one, looked up in the object's symbol table
(``nm -S``), names the function (``_advance``, ``trigger_all``, …; what LLVM inlined counts
for its caller). Samples outside the loop are Python, numpy and libm.

    python benchmarks/profile_loop.py                 # plastic, 3000 control steps
    python benchmarks/profile_loop.py --static --steps 1000

Needs ``perf`` (``apt install linux-perf``) with permission to attach to this process, and
``nm`` (binutils). This machine's speed changes by about 1.5x within seconds: compare shares,
or alternate runs of two versions, never single timings.
"""

from __future__ import annotations

import argparse
import bisect
import collections
import gc
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import w1_closed_loop as w1


def loop_run_overload() -> tuple[int, str, bool]:
    """Address of the compiled loop's ``run`` in this process, the name of its module and
    whether it was loaded from the cache (only then is its code laid out as the cache
    file's)."""
    from numba.core.registry import CPUDispatcher

    for obj in gc.get_objects():
        if (isinstance(obj, CPUDispatcher) and obj.py_func.__name__ == "run"
                and "._loop_" in obj.py_func.__module__):
            cres = next(iter(obj.overloads.values()))
            address = cres.library.get_pointer_to_function(cres.fndesc.llvm_func_name)
            loaded = sum(obj.stats.cache_hits.values()) > 0
            return address, obj.py_func.__module__.rsplit(".", 1)[-1].lstrip("_"), loaded
    raise RuntimeError("no compiled spikesim loop in this process")


def loop_object(module: str, out: Path) -> Path:
    """Write the object code of loop ``module``'s ``run`` (from Numba's cache) to ``out``."""
    cache = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "spikesim" / "numba"
    files = sorted(cache.glob(f"*/spikesim-loops_*/{module}.run-*.nbc"),
                   key=lambda p: p.stat().st_mtime)
    if not files:
        raise RuntimeError(f"no cache file of {module}.run under {cache}")
    raw = files[-1].read_bytes()
    elf = raw[raw.index(b"\x7fELF"):]
    sh_offset = struct.unpack_from("<Q", elf, 0x28)[0]
    sh_entry_size, sh_count = struct.unpack_from("<HH", elf, 0x3A)
    out.write_bytes(elf[:sh_offset + sh_entry_size * sh_count])
    return out


def function_table(obj: Path) -> list[tuple[int, int, str]]:
    """(offset, size, short name) of every function in ``obj``, sorted by offset."""
    table = []
    for line in subprocess.run(["nm", "-S", str(obj)], capture_output=True, text=True,
                               check=True).stdout.splitlines():
        fields = line.split()
        if len(fields) == 4 and fields[2] in "TWtw":
            table.append((int(fields[0], 16), int(fields[1], 16), short_name(fields[3])))
    return sorted(table)


def short_name(mangled: str) -> str:
    """``module.function`` of a Numba symbol (``_ZN`` and length-prefixed parts, as
    ``_ZN8spikesim6kernel9archiving5pruneB…``); the Python wrapper of a function gets the
    prefix ``cpython.``."""
    parts = []
    i = 3 if mangled.startswith("_ZN") else len(mangled)
    while i < len(mangled) and mangled[i].isdigit():
        j = i
        while mangled[j].isdigit():
            j += 1
        length = int(mangled[i:j])
        parts.append(mangled[j:j + length])
        i = j + length
    if not parts:
        return mangled[:60]
    prefix = "cpython." if parts[0] == "cpython" else ""
    return prefix + ".".join(parts[-2:])


def main() -> None:
    """Command line."""
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=3000, help="control steps sampled")
    ap.add_argument("--static", action="store_true", help="static synapses instead of R-STDP")
    ap.add_argument("--rows", type=int, default=12, help="functions listed")
    args = ap.parse_args()
    missing = [tool for tool in ("perf", "nm") if shutil.which(tool) is None]
    if missing:
        sys.exit(f"profile_loop.py needs {' and '.join(missing)} (linux-perf, binutils)")
    import spikesim as sim

    sim.verbosity = sim.VerbosityLevel.ERROR
    plastic = not args.static
    rates = w1.rate_schedule(20 + args.steps, max_rate=w1.THESIS_MAX_RATE)
    handles = w1.build(sim, plastic, w1.THESIS_WEIGHT)
    dopamine = (np.random.default_rng(7).uniform(-0.05, 0.05, (len(rates) + 1, 128))
                if plastic else None)
    w1.control_steps(sim, handles, rates[:20], False, dopamine)  # compile or load, warm up
    base, module, loaded = loop_run_overload()
    if not loaded:
        sys.exit("the loop was compiled in this process (now cached): run this again, so that "
                 "its code is loaded from the cache file that the profile reads")
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "perf.data"
        perf = subprocess.Popen(["perf", "record", "-F", "5000", "-o", str(data), "-p",
                                 str(os.getpid())], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(1.0)  # perf attaches
        start = time.perf_counter()
        w1.control_steps(sim, handles, rates[20:], False,
                         None if dopamine is None else dopamine[20:])
        us = (time.perf_counter() - start) / args.steps * 1e6
        perf.send_signal(2)
        perf.wait()
        table = function_table(loop_object(module, Path(tmp) / "loop.o"))
        ips = [int(line.split()[0], 16) - base for line in subprocess.run(
            ["perf", "script", "-i", str(data), "-F", "ip"], capture_output=True, text=True,
            check=True).stdout.splitlines() if line.strip()]
    starts = [t[0] for t in table]
    shares: collections.Counter[str] = collections.Counter()
    for offset in ips:
        i = bisect.bisect_right(starts, offset) - 1
        inside = offset >= 0 and i >= 0 and offset < table[i][0] + table[i][1]
        shares[table[i][2] if inside else "(outside the loop: Python, numpy, libm)"] += 1
    total = max(len(ips), 1)
    print(f"W1 {'plastic' if plastic else 'static'} (thesis workload): {us:.1f} µs per "
          f"control step, {len(ips)} samples")
    for name, count in shares.most_common(args.rows):
        print(f"  {100 * count / total:5.1f} %  {us * count / total:7.1f} µs  {name}")


if __name__ == "__main__":
    main()
