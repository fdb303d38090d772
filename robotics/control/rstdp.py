"""The R-STDP spiking controller of the lane-keeping study, on spikesim's PyNEST surface.

Network (resolution 0.1 ms), written with the calls a PyNEST user would write::

    poisson_generator ×N ──one_to_one──▶ parrot_neuron ×N ──all_to_all──▶ iaf_psc_alpha ×2
                                          (stdp_dopamine_synapse)          (left, right)

N is the number of state cells. Every 50 ms control step (:meth:`RSTDPNetwork.step`):

1. the reward r of the previous step is written into ``n`` of every synapse, ``-c_r·r`` on
   those to the left motor neuron and ``+c_r·r`` on those to the right one (the volume
   transmitter exists, as NEST needs one, but receives no spikes);
2. each generator's rate is set to ``min(count / n_events_max, 1) · f_max`` from its cell;
3. the network is simulated for 50 ms;
4. the two spike counts are read and cleared.

r is the signed distance to the lane centre, positive right of the driving direction: a robot
right of the centre strengthens the right neuron's recently active inputs, which speeds up
the right wheel (:mod:`robotics.control.steering`) and turns it back to the left. Freezing
plasticity writes ``n = 0``: the dopamine synapse changes its weight by ∫ c·(n − b) dt with
``b = 0``, so with ``n = 0`` and no dopamine spikes the weights stay exactly as they are.

spikesim has one kernel per process (as NEST), so one process holds one controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

import spikesim as nest

__all__ = ["NetworkConfig", "RSTDPNetwork"]

SYNAPSE_MODEL = "rstdp_synapse"


@dataclass(frozen=True)
class NetworkConfig:
    """Constants of the R-STDP network (units as in NEST).

    Attributes
    ----------
    n_inputs : int
        State cells, one generator and parrot neuron each.
    f_max : float
        Rate of a saturated cell (Hz).
    n_events_max : float
        Cell count that saturates the rate (events per step).
    reward_factor : float
        c_r: ``n = ±c_r · r`` with r in m.
    w_init, w_min, w_max : float
        Initial weight and bounds (pA).
    w_init_spread : float
        Initial weights are uniform in ``[w_init, w_init + w_init_spread)`` (pA; the original
        code used 200..201, the thesis 200).
    tau_n, tau_c, tau_plus : float
        Dopamine, eligibility and pre-synaptic trace time constants (ms).
    A_plus, A_minus : float
        STDP amplitudes.
    delay : float
        Synaptic delay (ms).
    resolution : float
        Simulation step (ms).
    step_ms : float
        Network time per control step (ms).
    """

    n_inputs: int
    f_max: float = 300.0
    n_events_max: float = 130.0
    reward_factor: float = 0.01
    w_init: float = 200.0
    w_init_spread: float = 0.0
    w_min: float = 0.0
    w_max: float = 3000.0
    tau_n: float = 200.0
    tau_c: float = 1000.0
    tau_plus: float = 20.0
    A_plus: float = 1.0
    A_minus: float = 1.0
    delay: float = 1.0
    resolution: float = 0.1
    step_ms: float = 50.0

    def __post_init__(self) -> None:
        if not (isinstance(self.n_inputs, int) and self.n_inputs >= 1):
            raise ValueError(f"n_inputs must be a positive integer, got {self.n_inputs!r}")
        positive = ("f_max", "n_events_max", "tau_n", "tau_c", "tau_plus", "delay",
                    "resolution", "step_ms")
        for name in positive:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        for name in ("reward_factor", "w_init", "w_init_spread", "w_min", "w_max",
                     "A_plus", "A_minus"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")
        if not self.w_min <= self.w_init <= self.w_init + self.w_init_spread <= self.w_max:
            raise ValueError(
                f"initial weights [{self.w_init}, {self.w_init + self.w_init_spread}] pA must "
                f"lie within [w_min, w_max] = [{self.w_min}, {self.w_max}] pA"
            )
        if self.w_init_spread < 0:
            raise ValueError(f"w_init_spread must be >= 0 pA, got {self.w_init_spread!r}")


class RSTDPNetwork:
    """The spiking network and its per-step protocol (see the module docstring).

    Parameters
    ----------
    config : NetworkConfig
        Network constants.
    seed : int
        Seed (>= 0) of the spikesim kernel's random streams (Poisson spikes and the initial
        weight draw); the kernel's ``rng_seed`` is ``seed + 1``, as NEST's seeds start at 1.

    Notes
    -----
    Building resets spikesim's kernel (``ResetKernel``).
    """

    def __init__(self, config: NetworkConfig, seed: int) -> None:
        self.config = config
        self.plastic = True
        nest.ResetKernel()
        nest.set_verbosity("M_ERROR")
        nest.SetKernelStatus({"resolution": config.resolution, "rng_seed": int(seed) + 1})
        n = config.n_inputs
        generators = nest.Create("poisson_generator", n)
        parrots = nest.Create("parrot_neuron", n)
        motors = nest.Create("iaf_psc_alpha", 2)
        recorders = nest.Create("spike_recorder", 2)
        transmitter = nest.Create("volume_transmitter")
        nest.CopyModel("stdp_dopamine_synapse", SYNAPSE_MODEL, {
            "volume_transmitter": transmitter,
            "A_plus": config.A_plus, "A_minus": config.A_minus,
            "tau_c": config.tau_c, "tau_n": config.tau_n, "tau_plus": config.tau_plus,
            "b": 0.0, "Wmin": config.w_min, "Wmax": config.w_max,
        })
        nest.Connect(generators, parrots, "one_to_one")
        if config.w_init_spread > 0:
            weight = nest.random.uniform(config.w_init, config.w_init + config.w_init_spread)
        else:
            weight = config.w_init
        nest.Connect(parrots, motors, "all_to_all", syn_spec={
            "synapse_model": SYNAPSE_MODEL, "weight": weight, "delay": config.delay})
        nest.Connect(motors, recorders, "one_to_one")
        self._ids = np.array([generators[0].global_id, parrots[0].global_id,
                              motors[0].global_id, recorders[0].global_id])
        self._bind()

    def _bind(self) -> None:
        """Look up the node and connection handles from the first ids of each population."""
        n = self.config.n_inputs
        g0, p0, m0, r0 = (int(i) for i in self._ids)
        self.generators = nest.NodeCollection(list(range(g0, g0 + n)))
        self.parrots = nest.NodeCollection(list(range(p0, p0 + n)))
        self.motors = nest.NodeCollection([m0, m0 + 1])
        self.recorders = nest.NodeCollection([r0, r0 + 1])
        self.connections = nest.GetConnections(self.parrots, self.motors,
                                               synapse_model=SYNAPSE_MODEL)
        targets = np.asarray(self.connections.get("target"))
        sources = np.asarray(self.connections.get("source"))
        self._side = (targets == m0 + 1).astype(np.int64)  # 0 left, 1 right
        self._cell = sources - p0
        self._n_sign = np.where(self._side == 0, -1.0, 1.0)
        # weights as a (2, n) matrix: row = motor neuron, column = state cell
        self._order = np.lexsort((self._cell, self._side))

    # -- the control step ------------------------------------------------------------------
    def rates(self, state: ArrayLike) -> NDArray[np.float64]:
        """Generator rates (Hz) for a state: ``min(count / n_events_max, 1) · f_max``."""
        counts = np.asarray(state, dtype=np.float64).reshape(-1)
        if counts.shape != (self.config.n_inputs,):
            raise ValueError(
                f"state has {counts.size} cells, the network has {self.config.n_inputs} inputs"
            )
        if not np.all(np.isfinite(counts)) or np.any(counts < 0):
            raise ValueError("state cells must be finite counts >= 0")
        cfg = self.config
        return np.minimum(counts / cfg.n_events_max, 1.0) * cfg.f_max

    def step(self, state: ArrayLike, reward: float) -> tuple[int, int]:
        """One control step: write the reward, set the rates, simulate, read the counts.

        Parameters
        ----------
        state : array_like
            The perception's state (``n_inputs`` cells, any shape).
        reward : float
            Reward of the previous step (m, signed distance); ignored when frozen.

        Returns
        -------
        n_left, n_right : int
            Spikes of the two motor neurons during the step.
        """
        if not math.isfinite(reward):
            raise ValueError(f"reward must be finite, got {reward!r}")
        dopamine = self.config.reward_factor * float(reward) if self.plastic else 0.0
        self.connections.set(n=self._n_sign * dopamine)
        self.generators.set(rate=self.rates(state).tolist())
        nest.Simulate(self.config.step_ms)
        counts = self.recorders.get("n_events")
        self.recorders.set(n_events=0)
        return int(counts[0]), int(counts[1])

    # -- state -----------------------------------------------------------------------------
    def weights(self) -> NDArray[np.float64]:
        """Weights (pA) as a (2, n_inputs) array: row 0 to the left, row 1 to the right neuron."""
        w = np.asarray(self.connections.get("weight", output="numpy"), dtype=np.float64)
        return w[self._order].reshape(2, self.config.n_inputs)

    def save(self, path: str | Path) -> Path:
        """Write the whole network state (spikesim snapshot, RNG streams included)."""
        return nest.save(path)

    def load(self, path: str | Path) -> None:
        """Replace the network by one written by :meth:`save` for the same config."""
        nest.load(path)
        self._bind()
        if len(self.connections) != 2 * self.config.n_inputs:
            raise ValueError(
                f"{path}: the snapshot has {len(self.connections)} R-STDP connections, this "
                f"network needs {2 * self.config.n_inputs}"
            )
