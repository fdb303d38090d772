"""Calibrate ``n_events_max`` (the cell count that saturates a generator) for our sensor.

The rule (:mod:`robotics.experiments.config` explains why the thesis's values do not all
carry over): drive one lap on the lane centre in each driving direction with the scripted
:class:`~robotics.control.scripted.GeometricController` and record the perception's state at
every step. With the R-STDP network at its initial weights and plasticity frozen, the mean
spike count per 50 ms step (both motor neurons together) over those states is the *drive*.

* If the thesis's ``n_events_max`` gives a drive within :data:`WORKING_RANGE` (5–12 spikes a
  step, where learning worked in our measurements), the preset keeps the thesis's value.
* Otherwise the preset uses the value that gives ``calibration_target_spikes`` (8) spikes a
  step. The drive falls as ``n_events_max`` grows, so a bisection on its logarithm finds it.

    python -m robotics calibrate --scenario scenario1 --perception fcn_grid
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from robotics.control.rstdp import RSTDPNetwork
from robotics.experiments.config import RSTDPConfig, preset_for

__all__ = [
    "WORKING_RANGE",
    "apply_calibration_rule",
    "calibrate_command",
    "calibrate_n_events_max",
    "lap_states",
    "mean_spikes",
]

#: Spikes per step (both motor neurons) in which the thesis's value is kept.
WORKING_RANGE = (5.0, 12.0)


def lap_states(config: RSTDPConfig, every: int = 2) -> NDArray[np.float32]:
    """States (K, rows, cols) seen on a scripted centre-line lap per direction.

    Parameters
    ----------
    config : RSTDPConfig
        Scenario, perception and sensor settings.
    every : int
        Keep every ``every``-th step's state.
    """
    from robotics.control.scripted import GeometricController
    from robotics.envs.lane_keeping import LaneKeepingSNNEnv

    env = LaneKeepingSNNEnv(**config.env_kwargs(test=True))
    driver = GeometricController()
    states = []
    try:
        for direction in env.track.directions:
            obs, _ = env.reset(seed=0, options={"direction": direction})
            k = 0
            while True:
                if k % every == 0:
                    states.append(obs)
                obs, _, terminated, truncated, _ = env.step(
                    np.asarray(driver(env.lane_state), np.float32))
                k += 1
                if terminated or truncated:
                    break
    finally:
        env.close()
    return np.asarray(states, dtype=np.float32)


def mean_spikes(config: RSTDPConfig, states: NDArray[np.float32], n_events_max: float,
                seed: int = 0) -> float:
    """Mean motor spikes per step (both neurons) over ``states``, initial weights, frozen."""
    network = RSTDPNetwork(config.replace(n_events_max=n_events_max).network_config(), seed)
    network.plastic = False
    total = 0
    for state in states:
        n_left, n_right = network.step(state, 0.0)
        total += n_left + n_right
    return total / max(len(states), 1)


def calibrate_n_events_max(config: RSTDPConfig, states: NDArray[np.float32],
                           iterations: int = 14) -> tuple[float, float]:
    """Bisect ``n_events_max`` for ``config.calibration_target_spikes``.

    Returns
    -------
    n_events_max, spikes : float
        The value (rounded to 2 significant digits) and the mean spikes per step it gives.

    Raises
    ------
    ValueError
        When even saturated inputs (``n_events_max`` → the smallest non-zero count) give
        fewer spikes than the target: the perception sees too few cells.
    """
    target = config.calibration_target_spikes
    nonzero = states[states > 0]
    if nonzero.size == 0:
        raise ValueError(f"{config.perception} gave an all-zero state along the whole lap")
    lo, hi = math.log(float(nonzero.min())), math.log(max(float(states.max()), 1.0) * 100.0)
    if mean_spikes(config, states, math.exp(lo)) < target:
        raise ValueError(
            f"{config.perception}: even saturated inputs give fewer than {target} spikes per "
            "step; raise f_max or w_init, or lower calibration_target_spikes"
        )
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        if mean_spikes(config, states, math.exp(mid)) > target:
            lo = mid
        else:
            hi = mid
    value = float(f"{math.exp(0.5 * (lo + hi)):.2g}")
    return value, mean_spikes(config, states, value)


def apply_calibration_rule(config: RSTDPConfig) -> tuple[RSTDPConfig, str]:
    """The rule of this module applied to ``config``'s own ``n_events_max``: kept when its
    drive lies within :data:`WORKING_RANGE`, else replaced by the calibrated value.

    Returns the (possibly changed) config and a one-line account of the decision.
    """
    states = lap_states(config)
    drive = mean_spikes(config, states, config.n_events_max)
    lo, hi = WORKING_RANGE
    if lo <= drive <= hi:
        return config, (f"n_events_max {config.n_events_max:g} kept: {drive:.2f} spikes per "
                        f"step, inside {lo:g}-{hi:g}")
    value, spikes = calibrate_n_events_max(config, states)
    return config.replace(n_events_max=value), (
        f"n_events_max {config.n_events_max:g} gives {drive:.2f} spikes per step, outside "
        f"{lo:g}-{hi:g}: calibrated to {value:g} ({spikes:.2f} spikes per step)")


def calibrate_command(scenario: str, perception: str, overrides: list[str]) -> dict[str, Any]:
    """``python -m robotics calibrate``: print the calibrated value beside the preset's."""
    config = preset_for(scenario, perception).with_overrides(overrides)
    print(f"Driving a scripted centre-line lap per direction on {scenario} "
          f"({perception}, {config.state_shape[0]}x{config.state_shape[1]}, "
          f"±{config.vertical_fov:g}°) ...", flush=True)
    states = lap_states(config)
    counts = states.reshape(len(states), -1)
    print(f"{len(states)} states: cell counts max {counts.max():.1f}, 99th percentile "
          f"{np.percentile(counts, 99):.1f}, mean of non-zero cells "
          f"{counts[counts > 0].mean():.2f}", flush=True)
    value, spikes = calibrate_n_events_max(config, states)
    at_preset = mean_spikes(config, states, config.n_events_max)
    at_thesis = mean_spikes(config, states, config.n_events_max_thesis)
    lo, hi = WORKING_RANGE
    keep = lo <= at_thesis <= hi
    chosen = config.n_events_max_thesis if keep else value
    print(f"n_events_max = {value:g} gives {spikes:.2f} spikes per step (target "
          f"{config.calibration_target_spikes:g}); the preset's {config.n_events_max:g} gives "
          f"{at_preset:.2f}, the thesis's {config.n_events_max_thesis:g} gives {at_thesis:.2f}")
    print(f"rule: the thesis's value gives {at_thesis:.2f} spikes per step, "
          f"{'inside' if keep else 'outside'} {lo:g}-{hi:g}, so n_events_max = {chosen:g}"
          f"{' (the preset)' if chosen == config.n_events_max else ' (the preset differs)'}")
    return {"n_events_max": chosen, "calibrated": value, "spikes": spikes,
            "preset_spikes": at_preset, "thesis_spikes": at_thesis}
