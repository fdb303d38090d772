"""The steering-wheel model: spike counts of two motor neurons → wheel angular velocities.

From Kaiser et al. (2016), "Towards a framework for end-to-end control of a simulated vehicle
with spiking neural networks", as used by the R-STDP lane keeper. Per 50 ms step, with the
spike counts ``n_l`` and ``n_r`` of the left and right motor neuron:

.. math::

    m_{l,r} = n_{l,r} / n_{max}, \\quad a = m_l - m_r, \\quad
    V = v_{max} - |a| (v_{max} - v_{min}), \\quad S = c_{turn} a,

    c = \\sqrt{(m_l^2 + m_r^2) / 2}, \\quad v \\leftarrow c V + (1 - c) v, \\quad
    s \\leftarrow c S + (1 - c) s,

and the wheel commands are ``left = v + s``, ``right = v - s`` (rad/s). A busy network
(large ``c``) steers at once; a quiet one keeps the previous command. The original code does
not clip ``m``, so ``c`` can exceed 1 (the update then overshoots); ``clip_activity=True``
clips ``m`` to [0, 1]. After a reset ``v = v_min`` and ``s = 0``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

__all__ = ["SteeringConfig", "SteeringWheel"]


@dataclass(frozen=True)
class SteeringConfig:
    """Constants of the steering-wheel model.

    Attributes
    ----------
    n_max : float
        Spike count that means full activity (spikes per step); the original code computes
        it as ``50 // 2 - 10 = 15``.
    v_max : float
        Forward wheel speed when going straight (rad/s).
    v_min : float
        Forward wheel speed at full turn (rad/s); also the speed after a reset.
    c_turn : float
        Turn command per unit of activity difference (rad/s).
    clip_activity : bool
        Clip ``m`` to [0, 1] (the original does not).
    max_wheel_speed : float
        Limit of each wheel command (rad/s); commands beyond it are clipped to it (the
        lane-keeping env accepts ±4 rad/s by default).
    """

    n_max: float = 15.0
    v_max: float = 1.5
    v_min: float = 1.0
    c_turn: float = 0.5
    clip_activity: bool = False
    max_wheel_speed: float = 4.0

    def __post_init__(self) -> None:
        for name in ("n_max", "v_max", "v_min", "c_turn", "max_wheel_speed"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value)):
                raise ValueError(f"steering {name} must be a finite number, got {value!r}")
        if self.n_max <= 0:
            raise ValueError(f"steering n_max must be > 0 spikes, got {self.n_max!r}")
        if not 0 < self.v_min <= self.v_max:
            raise ValueError(
                f"steering speeds need 0 < v_min <= v_max (rad/s), got v_min={self.v_min!r}, "
                f"v_max={self.v_max!r}"
            )
        if self.max_wheel_speed <= 0:
            raise ValueError(
                f"steering max_wheel_speed must be > 0 rad/s, got {self.max_wheel_speed!r}"
            )


class SteeringWheel:
    """The model's memory (``v``, ``s``) and its update; see the module docstring."""

    def __init__(self, config: SteeringConfig | None = None) -> None:
        self.config = config or SteeringConfig()
        self.v = self.config.v_min
        self.s = 0.0

    def reset(self) -> None:
        """Forget the previous command: ``v = v_min``, ``s = 0``."""
        self.v = self.config.v_min
        self.s = 0.0

    def __call__(self, n_left: float, n_right: float) -> tuple[float, float]:
        """Update with one step's spike counts; return (left, right) wheel speeds (rad/s)."""
        cfg = self.config
        m_l, m_r = n_left / cfg.n_max, n_right / cfg.n_max
        if cfg.clip_activity:
            m_l, m_r = min(max(m_l, 0.0), 1.0), min(max(m_r, 0.0), 1.0)
        a = m_l - m_r
        target_v = cfg.v_max - abs(a) * (cfg.v_max - cfg.v_min)
        target_s = cfg.c_turn * a
        c = math.sqrt((m_l * m_l + m_r * m_r) / 2.0)
        self.v = c * target_v + (1.0 - c) * self.v
        self.s = c * target_s + (1.0 - c) * self.s
        lim = cfg.max_wheel_speed
        left = min(max(self.v + self.s, -lim), lim)
        right = min(max(self.v - self.s, -lim), lim)
        return left, right

    def state_dict(self) -> dict[str, float]:
        """The memory, for checkpoints."""
        return {"v": self.v, "s": self.s}

    def load_state_dict(self, state: dict[str, float]) -> None:
        """Restore the memory written by :meth:`state_dict`."""
        self.v, self.s = float(state["v"]), float(state["s"])

    def __repr__(self) -> str:
        return f"SteeringWheel({asdict(self.config)}, v={self.v:.4g}, s={self.s:.4g})"
