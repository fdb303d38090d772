"""Independent plain-Python reference of NEST 3.10's ``stdp_synapse`` and
``stdp_dopamine_synapse``, together with the kernel schedule that drives them.

Written from the rules in ``shared/spec/nest-models.md`` §1.2, §1.3, §6 (not from spikesim's
code): event lists in (pre, post and dopamine spike stamps in steps), weight_recorder rows
and connection state (weight, c, n, Kplus) out.

The schedule (§6.5): time runs in slices of ``min_delay`` steps. Pre spikes emitted in a
full slice are delivered to the synapse at the start of the next slice (once per unit of
multiplicity, in time order); post spikes are archived at their stamps; dopamine spikes are
appended to the volume transmitter's list at their arrival step; at the end of every full
slice whose end is a multiple of ``deliver_interval·min_delay`` the transmitter triggers
the synapse and resets its list to ``[(t_trig, 0)]``. A ``Simulate`` that ends inside a slice
leaves the slice open; the next call resumes it. Values set between calls replace the
stored state before the pending pre spikes of the last slice are delivered (§6.6).

Also here: a builder that sets up the same experiment in a PyNEST-compatible module
(spikesim, or NEST itself in scratch checks) with spike_generator → parrot_neuron chains.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

EPS = 1e-6  # NEST's kernel stdp_eps (ms)
MS_PER_TIC = 1.0 / 1000.0


def ms(steps: int, tics_per_step: int) -> float:
    """NEST's Time(step(s)).get_ms(): integer tics times ms_per_tic."""
    return (steps * tics_per_step) * MS_PER_TIC


class Archive:
    """Post-synaptic spike history with the K− trace (§6.1)."""

    def __init__(self, tau_minus: float) -> None:
        self.tau_minus = tau_minus
        self.times: list[float] = []
        self.kminus: list[float] = []
        self._last = -1.0
        self._k = 0.0

    def add(self, t: float) -> None:
        """Archive one spike (call m times for multiplicity m)."""
        self._k = self._k * math.exp((self._last - t) / self.tau_minus) + 1.0
        self._last = t
        self.times.append(t)
        self.kminus.append(self._k)

    def k_minus(self, t: float) -> float:
        """K− just before t: the latest entry strictly before t − eps, decayed to t."""
        for ti, ki in zip(reversed(self.times), reversed(self.kminus), strict=True):
            if ti < t - EPS:
                return ki * math.exp((ti - t) / self.tau_minus)
        return 0.0

    def window(self, t1: float, t2: float) -> list[float]:
        """Entries in (t1, t2] as NEST's get_history: t1 + eps <= t_i < t2 + eps."""
        return [ti for ti in self.times if t1 + EPS <= ti < t2 + EPS]


class StdpRef:
    """stdp_synapse (§6.2)."""

    def __init__(self, d: float, weight: float = 1.0, tau_plus: float = 20.0,
                 lam: float = 0.01, alpha: float = 1.0, mu_plus: float = 1.0,
                 mu_minus: float = 1.0, Wmax: float = 100.0, Kplus: float = 0.0) -> None:
        self.d = d
        self.weight = weight
        self.tau_plus = tau_plus
        self.lam = lam
        self.alpha = alpha
        self.mu_plus = mu_plus
        self.mu_minus = mu_minus
        self.Wmax = Wmax
        self.Kplus = Kplus
        self.t_last = 0.0

    def set(self, **kw: float) -> None:
        """SetStatus between runs."""
        for key, value in kw.items():
            setattr(self, {"lambda": "lam"}.get(key, key), value)

    def send(self, t: float, post: Archive, dopa: list | None = None) -> float:
        w, wmax, d = self.weight, self.Wmax, self.d
        for tp in post.window(self.t_last - d, t - d):
            k = self.Kplus * math.exp((self.t_last - (tp + d)) / self.tau_plus)
            x = w / wmax + self.lam * math.pow(1.0 - w / wmax, self.mu_plus) * k
            w = wmax if x >= 1.0 else x * wmax
        km = post.k_minus(t - d)
        x = w / wmax - self.alpha * self.lam * math.pow(w / wmax, self.mu_minus) * km
        w = 0.0 if x <= 0.0 else x * wmax
        self.weight = w
        self.Kplus = self.Kplus * math.exp((self.t_last - t) / self.tau_plus) + 1.0
        self.t_last = t
        return w

    def trigger(self, t: float, post: Archive, dopa: list) -> None:
        raise AssertionError("stdp_synapse has no volume transmitter")

    def state(self) -> dict[str, float]:
        return {"weight": self.weight, "Kplus": self.Kplus}


DOPA_DEFAULTS = {"A_plus": 1.0, "A_minus": 1.5, "tau_plus": 20.0, "tau_c": 1000.0,
                 "tau_n": 200.0, "b": 0.0, "Wmin": 0.0, "Wmax": 200.0}


class DopaRef:
    """stdp_dopamine_synapse (§6.4), one connection; ``dopa`` is the transmitter's list."""

    def __init__(self, d: float, common: dict[str, float], weight: float = 1.0,
                 c: float = 0.0, n: float = 0.0, Kplus: float = 0.0) -> None:
        self.d = d
        self.cp = {**DOPA_DEFAULTS, **common}
        self.weight, self.c, self.n, self.Kplus = weight, c, n, Kplus
        self.t_last = 0.0
        self.idx = 0

    def set(self, **kw: float) -> None:
        for key, value in kw.items():
            setattr(self, key, value)

    def _step(self, c0: float, n0: float, delta: float) -> None:
        cp = self.cp
        k = (cp["tau_c"] + cp["tau_n"]) / (cp["tau_c"] * cp["tau_n"])
        w = self.weight - c0 * (n0 / k * math.expm1(-k * delta)
                                - cp["b"] * cp["tau_c"] * math.expm1(-delta / cp["tau_c"]))
        self.weight = min(max(w, cp["Wmin"]), cp["Wmax"])

    def _advance_n(self, dopa: list) -> None:
        (ta, _), (tb, mb) = dopa[self.idx], dopa[self.idx + 1]
        self.n = self.n * math.exp((ta - tb) / self.cp["tau_n"]) + mb / self.cp["tau_n"]
        self.idx += 1

    def _process(self, t0: float, t1: float, dopa: list) -> None:
        tau_c, tau_n = self.cp["tau_c"], self.cp["tau_n"]

        def more() -> bool:
            return self.idx + 1 < len(dopa) and dopa[self.idx + 1][0] <= t1 + EPS

        if more():
            n0 = self.n * math.exp((dopa[self.idx][0] - t0) / tau_n)
            self._step(self.c, n0, dopa[self.idx + 1][0] - t0)
            self._advance_n(dopa)
            while more():
                cd = self.c * math.exp((t0 - dopa[self.idx][0]) / tau_c)
                self._step(cd, self.n, dopa[self.idx + 1][0] - dopa[self.idx][0])
                self._advance_n(dopa)
            cd = self.c * math.exp((t0 - dopa[self.idx][0]) / tau_c)
            self._step(cd, self.n, t1 - dopa[self.idx][0])
        else:
            n0 = self.n * math.exp((dopa[self.idx][0] - t0) / tau_n)
            self._step(self.c, n0, t1 - t0)
        self.c = self.c * math.exp((t0 - t1) / tau_c)

    def _facilitate(self, t_end: float, post: Archive, dopa: list) -> float:
        t0 = self.t_last
        for tp in post.window(self.t_last - self.d, t_end - self.d):
            self._process(t0, tp + self.d, dopa)
            t0 = tp + self.d
            self.c += self.cp["A_plus"] * self.Kplus * math.exp(
                (self.t_last - t0) / self.cp["tau_plus"])
        return t0

    def send(self, t: float, post: Archive, dopa: list) -> float:
        t0 = self._facilitate(t, post, dopa)
        self._process(t0, t, dopa)
        self.c -= self.cp["A_minus"] * post.k_minus(t - self.d)
        self.Kplus = self.Kplus * math.exp((self.t_last - t) / self.cp["tau_plus"]) + 1.0
        self.t_last = t
        return self.weight

    def trigger(self, t: float, post: Archive, dopa: list) -> None:
        t0 = self._facilitate(t, post, dopa)
        self._process(t0, t, dopa)
        self.n = self.n * math.exp((dopa[self.idx][0] - t) / self.cp["tau_n"])
        self.Kplus = self.Kplus * math.exp((self.t_last - t) / self.cp["tau_plus"])
        self.t_last = t
        self.idx = 0

    def state(self) -> dict[str, float]:
        return {"weight": self.weight, "c": self.c, "n": self.n, "Kplus": self.Kplus}


@dataclass
class Case:
    """One plastic connection pre parrot → post (parrot on receptor 1, or iaf_psc_alpha).

    Spike lists are stamps in steps, a repeated stamp meaning multiplicity. ``dopa`` holds
    arrival steps at the volume transmitter. ``chunks`` are the Simulate durations (ms);
    ``sets[i]`` is applied to the connection before chunk i.
    """

    model: str = "stdp_synapse"
    h: float = 0.1
    md: float = 1.0
    mx: float | None = None
    d: float = 1.0
    pre: list[int] = field(default_factory=list)
    post: list[int] = field(default_factory=list)
    dopa: list[int] = field(default_factory=list)
    syn: dict[str, float] = field(default_factory=dict)  # per-connection (Connect syn_spec)
    common: dict[str, float] = field(default_factory=dict)  # dopamine common properties
    tau_minus: float = 20.0
    deliver_interval: int = 1
    dopa_delay: float | None = None  # dopamine parrot → transmitter; default md
    post_model: str = "parrot_neuron"
    iaf_drive: float = 20000.0
    chunks: list[float] = field(default_factory=lambda: [100.0])
    sets: dict[int, dict[str, float]] = field(default_factory=dict)

    def steps(self, t_ms: float) -> int:
        return round(t_ms / self.h)

    @property
    def tics_per_step(self) -> int:
        return round(self.h * 1000)


def run_reference(case: Case, post_stamps: list[int] | None = None) -> dict[str, Any]:
    """Replay the case through the reference schedule (post_stamps: actual post spikes)."""
    tps = case.tics_per_step
    m = case.steps(case.md)
    d = ms(case.steps(case.d), tps)
    post = Archive(case.tau_minus)
    syn: StdpRef | DopaRef
    if case.model == "stdp_synapse":
        kw = {("lam" if k == "lambda" else k): v for k, v in case.syn.items()}
        syn = StdpRef(d, **kw)
    else:
        syn = DopaRef(d, case.common, **case.syn)
    pre_c = Counter(case.pre)
    post_c = Counter(case.post if post_stamps is None else post_stamps)
    dopa_c = Counter(case.dopa)
    trig = case.deliver_interval * m
    dopa: list[tuple[float, float]] = [(0.0, 0.0)]
    rows: list[tuple[float, float]] = []
    snaps: list[dict[str, float]] = []
    pending: list[int] = []
    queued: list[int] = []
    t = 0
    for i, chunk in enumerate(case.chunks):
        syn.set(**case.sets.get(i, {}))
        end = t + case.steps(chunk)
        while t < end:
            if t % m == 0:
                for s in pending:
                    rows.append((ms(s, tps), syn.send(ms(s, tps), post, dopa)))
                pending = []
            s = t + 1
            for _ in range(post_c.get(s, 0)):
                post.add(ms(s, tps))
            if s in dopa_c:
                dopa.append((ms(s, tps), float(dopa_c[s])))
            queued += [s] * pre_c.get(s, 0)
            t += 1
            if t % m == 0:
                if isinstance(syn, DopaRef) and t % trig == 0:
                    syn.trigger(ms(t, tps), post, dopa)
                    dopa = [(ms(t, tps), 0.0)]
                pending, queued = queued, []
        snaps.append(syn.state())
    return {"rows": rows, "snaps": snaps, "final": syn.state()}


def run_simulator(sim: Any, case: Case) -> dict[str, Any]:
    """Build the case in ``sim`` (spikesim or nest), run it, read everything back."""
    sim.ResetKernel()
    m = case.steps(case.md)
    delays = [case.d, case.md] + ([case.dopa_delay] if case.dopa_delay else [])
    mx = case.mx if case.mx is not None else max(max(delays), 1.0)
    sim.set(resolution=case.h, min_delay=case.md, max_delay=mx)
    wr = sim.Create("weight_recorder")
    model = "plastic_rec"
    if case.model == "stdp_synapse":
        sim.CopyModel("stdp_synapse", model, {"weight_recorder": wr})
    else:
        vt = sim.Create("volume_transmitter", params={"deliver_interval": case.deliver_interval})
        sim.CopyModel("stdp_dopamine_synapse", model,
                      {"weight_recorder": wr, "volume_transmitter": vt, **case.common})

    def generator(stamps: list[int], lead: int) -> Any:
        cnt = sorted(Counter(stamps).items())
        return sim.Create("spike_generator", params={
            "spike_times": [round((s - lead) * case.h, 10) for s, _ in cnt],
            "spike_multiplicities": [k for _, k in cnt]})

    p_pre = sim.Create("parrot_neuron")
    sim.Connect(generator(case.pre, m), p_pre, syn_spec={"delay": case.md})
    if case.post_model == "parrot_neuron":
        p_post = sim.Create("parrot_neuron", params={"tau_minus": case.tau_minus})
        sim.Connect(generator(case.post, m), p_post, syn_spec={"delay": case.md})
        rport = 1
    else:
        p_post = sim.Create("iaf_psc_alpha", params={"tau_minus": case.tau_minus})
        sim.Connect(generator(case.post, m), p_post,
                    syn_spec={"delay": case.md, "weight": case.iaf_drive})
        rport = 0
    if case.dopa:
        dd = case.dopa_delay or case.md
        lead = case.steps(dd) + m
        p_dopa = sim.Create("parrot_neuron")
        sim.Connect(generator(case.dopa, lead), p_dopa, syn_spec={"delay": case.md})
        sim.Connect(p_dopa, vt, syn_spec={"delay": dd})
    sr = sim.Create("spike_recorder")
    sim.Connect(p_pre + p_post, sr, syn_spec={"delay": case.md})
    sim.Connect(p_pre, p_post, syn_spec={"synapse_model": model, "delay": case.d,
                                         "receptor_type": rport, **case.syn})
    conn = sim.GetConnections(p_pre, p_post)
    keys = ["weight", "Kplus"] + (["c", "n"] if case.model != "stdp_synapse" else [])
    snaps = []
    for i, chunk in enumerate(case.chunks):
        if case.sets.get(i):
            conn.set(**case.sets[i])
        sim.Simulate(chunk)
        st = conn.get(keys)
        snaps.append({k: float(np.atleast_1d(st[k])[0]) for k in keys})
    ev = wr.get("events")
    spk = sr.get("events")
    senders = np.asarray(spk["senders"])
    steps = np.rint(np.asarray(spk["times"]) / case.h).astype(int)
    return {
        "rows": list(zip(np.asarray(ev["times"], float).tolist(),
                         np.asarray(ev["weights"], float).tolist(), strict=True)),
        "snaps": snaps,
        "final": snaps[-1],
        "pre_spikes": sorted(steps[senders == p_pre.global_id].tolist()),
        "post_spikes": sorted(steps[senders == p_post.global_id].tolist()),
        "rm": m,
    }


def compare(ref: dict[str, Any], ours: dict[str, Any], rtol: float = 1e-12,
            atol: float = 1e-12) -> list[str]:
    """Differences between the reference's rows/snapshots and the simulator's."""
    out = []
    if len(ref["rows"]) != len(ours["rows"]):
        out.append(f"{len(ref['rows'])} weight_recorder rows expected, got {len(ours['rows'])}")
    else:
        for i, ((ta, wa), (tb, wb)) in enumerate(zip(ref["rows"], ours["rows"], strict=True)):
            if abs(ta - tb) > 1e-9 or not math.isclose(wa, wb, rel_tol=rtol, abs_tol=atol):
                out.append(f"row {i}: expected (t={ta}, w={wa!r}), got (t={tb}, w={wb!r})")
                break
    for i, (sa, sb) in enumerate(zip(ref["snaps"], ours["snaps"], strict=True)):
        for key, va in sa.items():
            if not math.isclose(va, sb[key], rel_tol=rtol, abs_tol=atol):
                out.append(f"after chunk {i}: {key} expected {va!r}, got {sb[key]!r}")
    return out
