"""The DQN baseline's configuration: one flat dataclass, two presets, TOML.

Every constant of a DQN run is a field of :class:`DQNConfig`; a run folder stores it as
``config.toml`` and ``--set key=value`` overrides any field, as for the R-STDP runs
(:mod:`robotics.experiments.config`).

Presets (:data:`DQN_PRESETS`)
-----------------------------
``thesis``
    The thesis's Table A.1 on stable-baselines3's DQN: a 512-200-200-3 ReLU network, Adam
    1e-4, batch 32, one gradient step every 4 env steps, one Polyak update (tau 0.001) per
    gradient step, a 5 000-transition buffer, γ 0.99, ε 1.0 for the 1 000 random warm-up
    steps and then linearly to 0.1 over 49 000 steps, 1 000-step episodes, reset at 0.25 m,
    reward ``exp(-d²/2σ²)`` (peak 1). SB3's own loss (Huber), target (max of the target
    network) and gradient clipping (norm 10).
``original``
    What the thesis's original code did where it differs: a Double-DQN target with an MSE
    loss and no gradient clipping (:class:`robotics.control.dqn.OriginalDQN`), weights
    initialised uniform in ±1e-3 (biases 0), ε annealed over 99 000 steps, reset at 0.4 m,
    and the reward as the Gaussian *density* ``exp(-d²/2σ²) / (σ√(2π))`` (peak ≈ 2.66 with
    σ = 0.15 m).

Both use the lane-point occupancy grid (curb height band, binarised 32 × 16 cells);
``occupancy="raw"`` marks every crop point instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from robotics.experiments.config import SCENARIOS, TomlConfig, _choice_message

__all__ = ["DQN_PRESETS", "DQNConfig", "dqn_preset_config"]

ALGORITHMS = ("sb3", "original")
REWARDS = ("gaussian", "density")
OCCUPANCIES = ("lane", "raw")
#: Simulated seconds per DQN decision (the env holds each action for 10 steps of 50 ms).
DECISION_S = 0.5


@dataclass(frozen=True)
class DQNConfig(TomlConfig):
    """All constants of one DQN training and test run (units in the field docs).

    World: ``scenario``, ``vertical_fov`` (deg), ``reset_distance`` (m), ``episode_steps``
    (training cap, 0.5 s steps), ``test_episode_steps`` (guard of a test lap), ``v``,
    ``v_turn`` (rad/s: the three actions are (v ∓ v_turn, v ± v_turn) and (v, v)),
    ``grid_shape`` (rows, cols of the occupancy grid), ``occupancy`` ("lane" or "raw"),
    ``reward`` ("gaussian": peak 1, or "density": the Gaussian density), ``reward_sigma`` (m).

    Agent (stable-baselines3 DQN): ``algorithm`` ("sb3" or "original"), ``net_arch``,
    ``learning_rate``, ``batch_size``, ``train_freq`` (env steps per gradient step),
    ``gradient_steps``, ``tau``, ``target_update_interval`` (env steps per Polyak update),
    ``buffer_size`` (transitions), ``gamma``, ``learning_starts`` (random warm-up steps),
    ``exploration_initial_eps``, ``exploration_final_eps``, ``exploration_steps`` (steps of
    the linear ε decay after the warm-up), ``max_grad_norm`` (SB3's clipping; the original
    algorithm does not clip), ``init_uniform`` (weights uniform in ±this, biases 0; 0 keeps
    torch's default initialisation), ``torch_threads``.

    Training: ``steps`` (0.5 s env steps), ``checkpoint_every`` (steps, a multiple of
    ``train_freq``).
    """

    scenario: str = "scenario1"
    vertical_fov: float = 15.0
    reset_distance: float = 0.25
    episode_steps: int = 1_000
    test_episode_steps: int = 20_000
    v: float = 1.0
    v_turn: float = 0.25
    grid_shape: tuple[int, int] = (32, 16)
    occupancy: str = "lane"
    reward: str = "gaussian"
    reward_sigma: float = 0.15
    algorithm: str = "sb3"
    net_arch: tuple[int, ...] = (200, 200)
    learning_rate: float = 1e-4
    batch_size: int = 32
    train_freq: int = 4
    gradient_steps: int = 1
    tau: float = 0.001
    target_update_interval: int = 4
    buffer_size: int = 5_000
    gamma: float = 0.99
    learning_starts: int = 1_000
    exploration_initial_eps: float = 1.0
    exploration_final_eps: float = 0.1
    exploration_steps: int = 49_000
    max_grad_norm: float = 10.0
    init_uniform: float = 0.0
    torch_threads: int = 1
    steps: int = 170_000
    checkpoint_every: int = 10_000
    preset: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name, allowed in (("scenario", SCENARIOS), ("algorithm", ALGORITHMS),
                              ("reward", REWARDS), ("occupancy", OCCUPANCIES)):
            if getattr(self, name) not in allowed:
                raise ValueError(_choice_message(name, getattr(self, name), allowed))
        for name in ("episode_steps", "test_episode_steps", "batch_size", "train_freq",
                     "gradient_steps", "target_update_interval", "buffer_size", "steps",
                     "checkpoint_every", "torch_threads", "exploration_steps"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not (isinstance(self.learning_starts, int) and self.learning_starts >= 0):
            raise ValueError(f"learning_starts must be an integer >= 0, got "
                             f"{self.learning_starts!r}")
        if self.checkpoint_every % self.train_freq:
            raise ValueError(f"checkpoint_every ({self.checkpoint_every}) must be a multiple "
                             f"of train_freq ({self.train_freq}) so that a resumed run "
                             "continues exactly")
        object.__setattr__(self, "grid_shape", tuple(self.grid_shape))
        object.__setattr__(self, "net_arch", tuple(self.net_arch))
        if len(self.grid_shape) != 2 or not all(isinstance(n, int) and 1 <= n <= 1024
                                                for n in self.grid_shape):
            raise ValueError(f"grid_shape must be two integers (rows, cols) in 1..1024, got "
                             f"{self.grid_shape!r}")
        if not all(isinstance(n, int) and n >= 1 for n in self.net_arch):
            raise ValueError(f"net_arch must be a list of layer widths >= 1, got "
                             f"{self.net_arch!r}")
        if self.vertical_fov not in (15.0, 30.0):
            raise ValueError(f"vertical_fov must be 15 or 30 deg, got {self.vertical_fov!r}")
        checks = {
            "reset_distance": (0 < self.reset_distance <= 2.0, "in (0, 2] m"),
            "reward_sigma": (self.reward_sigma > 0, "> 0 m"),
            "learning_rate": (self.learning_rate > 0, "> 0"),
            "tau": (0 < self.tau <= 1, "in (0, 1]"),
            "gamma": (0 <= self.gamma < 1, "in [0, 1)"),
            "exploration_initial_eps": (0 <= self.exploration_initial_eps <= 1, "in [0, 1]"),
            "exploration_final_eps": (0 <= self.exploration_final_eps <= 1, "in [0, 1]"),
            "max_grad_norm": (self.max_grad_norm > 0, "> 0"),
            "init_uniform": (self.init_uniform >= 0, ">= 0 (0: torch's default)"),
            "v": (abs(self.v) <= 5.0, "within ±5 rad/s"),
            "v_turn": (abs(self.v_turn) <= 5.0, "within ±5 rad/s"),
        }
        for name, (ok, allowed) in checks.items():
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                raise ValueError(f"{name} must be {allowed}, got {value!r}")

    @property
    def perception(self) -> str:
        """Name of the state, as in the R-STDP runs' metrics."""
        return f"occupancy_{self.occupancy}"

    def env_kwargs(self, *, test: bool = False) -> dict[str, Any]:
        """Keyword arguments of :class:`~robotics.envs.lane_keeping.LaneKeepingDQNEnv`."""
        perception_kwargs = {} if self.occupancy == "lane" else {"z_band": None}
        return {
            "scenario": self.scenario,
            "grid_shape": self.grid_shape,
            "v": self.v,
            "v_turn": self.v_turn,
            "reward_sigma": self.reward_sigma,
            "perception_kwargs": perception_kwargs,
            "vertical_fov": self.vertical_fov,
            "reset_distance": self.reset_distance,
            "episode_steps": self.test_episode_steps if test else self.episode_steps,
            "info_points": False,
        }

    def reward_scale(self) -> float:
        """Factor on the env's ``exp(-d²/2σ²)``: 1, or ``1/(σ√(2π))`` for the density."""
        if self.reward == "gaussian":
            return 1.0
        return 1.0 / (self.reward_sigma * math.sqrt(2.0 * math.pi))


DQN_PRESETS: dict[str, dict[str, Any]] = {
    "thesis": {},
    "original": {"algorithm": "original", "init_uniform": 1e-3, "exploration_steps": 99_000,
                 "reset_distance": 0.4, "reward": "density"},
}


def dqn_preset_config(name: str, scenario: str = "scenario1") -> DQNConfig:
    """The config of a preset in :data:`DQN_PRESETS` on ``scenario``."""
    if name not in DQN_PRESETS:
        raise ValueError(_choice_message("preset", name, tuple(DQN_PRESETS)))
    return DQNConfig(scenario=scenario, **DQN_PRESETS[name], preset=name)
