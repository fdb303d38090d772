"""The DQN baseline's agents: stable-baselines3's DQN with the thesis's ε schedule, and the
original code's variant.

:class:`LaneDQN` is SB3's :class:`~stable_baselines3.DQN` with one change: ε stays at its
initial value for the random warm-up (``learning_starts``) and then falls linearly to its final
value over ``exploration_steps`` steps, counted in env steps (SB3's own schedule starts at
step 0 and is a fraction of the run's length). Everything else (replay buffer, target
network, Polyak updates, the training loop) is SB3's.

:class:`OriginalDQN` is what the thesis's original code trained: a Double-DQN target (the
online network picks the next action, the target network values it), a mean-squared-error
loss, no gradient clipping, and weights initialised uniform in ±``init_uniform`` (biases 0).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from robotics._extras import needs_extra

with needs_extra(__name__):
    import torch
    from stable_baselines3 import DQN
    from torch.nn import functional as F

__all__ = ["LaneDQN", "OriginalDQN"]


class LaneDQN(DQN):
    """SB3's DQN with ε held during the warm-up, then linear over ``exploration_steps``.

    Parameters
    ----------
    exploration_steps : int
        Env steps of the linear decay after ``learning_starts`` (thesis: 49 000).
    init_uniform : float
        Initialise every weight of the Q network uniform in ±this and the biases to 0 (the
        original code: 1e-3); 0 keeps torch's default initialisation.
    *args, **kwargs
        Those of :class:`stable_baselines3.DQN` (``exploration_fraction`` is unused).
    """

    def __init__(self, *args: Any, exploration_steps: int = 49_000, init_uniform: float = 0.0,
                 **kwargs: Any) -> None:
        self.exploration_steps = int(exploration_steps)
        self.init_uniform = float(init_uniform)
        self.learning_time_s = 0.0  # wall-clock time in gradient steps (s)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.init_uniform > 0:
            with torch.no_grad():
                for name, param in self.q_net.named_parameters():
                    if name.endswith("bias"):
                        param.zero_()
                    else:
                        param.uniform_(-self.init_uniform, self.init_uniform)
            self.q_net_target.load_state_dict(self.q_net.state_dict())
        self.exploration_rate = self.epsilon(self.num_timesteps)

    def epsilon(self, step: int) -> float:
        """ε after ``step`` env steps."""
        start, end = self.exploration_initial_eps, self.exploration_final_eps
        if step < self.learning_starts:
            return start
        fraction = min(1.0, (step - self.learning_starts) / self.exploration_steps)
        return start + fraction * (end - start)

    def _on_step(self) -> None:
        super()._on_step()  # Polyak update of the target network every target_update_interval
        self.exploration_rate = self.epsilon(self.num_timesteps)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """Run the gradient steps (:meth:`_gradient_steps`), timing them."""
        t0 = time.perf_counter()
        self._gradient_steps(gradient_steps, batch_size)
        self.learning_time_s += time.perf_counter() - t0

    def _gradient_steps(self, gradient_steps: int, batch_size: int) -> None:
        super().train(gradient_steps, batch_size)  # SB3's DQN: Huber loss, max target


class OriginalDQN(LaneDQN):
    """The original code's DQN: Double-DQN target, MSE loss, no gradient clipping."""

    def _gradient_steps(self, gradient_steps: int, batch_size: int) -> None:
        """SB3's ``DQN.train`` with the original code's target and loss."""
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            with torch.no_grad():
                next_actions = self.q_net(data.next_observations).argmax(dim=1, keepdim=True)
                next_q = torch.gather(self.q_net_target(data.next_observations), 1, next_actions)
                target_q = data.rewards + (1 - data.dones) * discounts * next_q
            current_q = torch.gather(self.q_net(data.observations), 1, data.actions.long())
            loss = F.mse_loss(current_q, target_q)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", float(np.mean(losses)))
