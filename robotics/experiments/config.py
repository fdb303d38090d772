"""The R-STDP experiment's configuration: one flat dataclass, presets per thesis run, TOML.

Every constant of a run is a field of :class:`RSTDPConfig`; a run folder stores it as
``config.toml`` and ``--set key=value`` overrides any field. The presets (:data:`PRESETS`)
are the thesis's seven R-STDP runs of Table 5.1; :func:`preset_for` picks one from a scenario
and a perception.

Event counts per cell
---------------------
The rate of a generator is ``min(count / n_events_max, 1) · f_max``. The thesis tuned
``n_events_max`` for its sensor (130 height band, 20 grid, 5.3 FCN, 5.5 right lane). On ours
only the height band's fits: with the initial weights it drives the motor neurons at 5.2
spikes per 50 ms step along a centre-line lap, while the grid gradient's 20 gives 3.5 (too
quiet to learn) and the FCN's 5.3 gives 35 (inputs saturated, weights pinned at 0 and
3000). The presets follow one rule (:mod:`robotics.experiments.calibrate`): keep the thesis's
value where its drive lies within 5–12 spikes a step (where learning worked here), otherwise
use the value that gives ``calibration_target_spikes`` (8). ``n_events_max_thesis`` keeps the
thesis's value beside it. Measured with ``python -m robotics calibrate``: height band 130
(thesis, 5.2 spikes; 8 spikes would be 99), grid gradient 13, FCN Grid 42 (scenarios 1, 2
and 3), FCN Laplacian 120, right lane 30 (at 225 Hz).

Steering activity and training length
-------------------------------------
The height band preset clips the steering model's activity (``clip_activity``: m = n/n_max
at most 1, so the update weight c stays within [0, 1]); measured over seeds 0–4 (20 000
steps each, ``python -m robotics table --rows s1_height --set clip_activity=...``), the
median test error fell from 0.021 m to 0.017 m with the first lap at the same step. The
other presets keep the original's unclipped model. The right lane trains 25 000 steps
instead of the FCN runs' 17 000: its seeds reached stable lane keeping only at steps
12 400–14 100, and one seed trained for 17 000 steps still left the lane on a test lap.

Scenario 2's training episodes are capped at 4 000 steps, not the thesis's 2 000: at our
speed 2 000 steps are 13.7 m, half of the one-way figure eight, so every training episode
ended before the second loop, which turns the other way, and 2 of 5 seeds left the lane
there on the test lap (``python -m robotics table --rows s2_fcn_grid --seeds 5``). A lap
takes about 3 910 steps.

Vertical field of view
----------------------
±15° (the real VLP-16) everywhere except the grid gradient, which uses ±30°: at ±15° its edge
cells lie 1.1–4 m ahead only and give at most 6 events a cell, and a prototype of this
controller never learned with them; at ±30° the first ring is at ~0.5 m and it learned.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Self

from robotics.control.rstdp import NetworkConfig
from robotics.control.steering import SteeringConfig

__all__ = [
    "PRESETS",
    "SCENARIOS",
    "RSTDPConfig",
    "TomlConfig",
    "load_config",
    "parse_overrides",
    "preset_for",
    "save_config",
]

SCENARIOS = ("scenario1", "scenario2", "scenario3", "right_lane")
PERCEPTIONS = ("height_band", "grid_gradient", "fcn_grid", "fcn_laplacian")
MODES = ("kinematic", "dynamic")


class TomlConfig:
    """Methods shared by the run configs (frozen dataclasses): copies, ``--set``, TOML."""

    def replace(self, **changes: Any) -> Self:
        """A copy with some fields changed (checked like a new config)."""
        unknown = sorted(set(changes) - {f.name for f in fields(self)})
        if unknown:
            raise ValueError(_unknown_message(type(self), unknown[0]))
        return dataclasses.replace(self, **changes)

    def with_overrides(self, assignments: list[str]) -> Self:
        """Apply ``key=value`` strings (the command line's ``--set``), values parsed as TOML."""
        return self.with_values(parse_overrides(assignments))

    def with_values(self, changes: dict[str, Any]) -> Self:
        """A copy with fields set from TOML values (a sweep's ``set`` table), converted to
        each field's type; an unknown key or a wrong type is an error naming the key."""
        field_of = {f.name: f for f in fields(self)}
        unknown = sorted(set(changes) - set(field_of))
        if unknown:
            raise ValueError(_unknown_message(type(self), unknown[0]))
        return self.replace(**{k: _coerce(field_of[k], v) for k, v in changes.items()})

    def to_dict(self) -> dict[str, Any]:
        """Plain values of every field (tuples as lists), in field order."""
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = list(value) if isinstance(value, tuple) else value
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Self:
        """Build from :meth:`to_dict`-style values; unknown keys are an error with a hint."""
        names = {f.name: f for f in fields(cls)}
        for key in data:
            if key not in names:
                raise ValueError(_unknown_message(cls, key))
        values = {k: _coerce(names[k], v) for k, v in data.items()}
        return cls(**values)


@dataclass(frozen=True)
class RSTDPConfig(TomlConfig):
    """All constants of one R-STDP training and test run (units in the field docs).

    World and sensor: ``scenario``, ``perception``, ``state_shape`` (rows, cols),
    ``vertical_fov`` (deg), ``mode``, ``reset_distance`` (m), ``episode_steps`` (training cap,
    50 ms steps), ``test_episode_steps`` (cap of a test lap: large, only a guard against a
    robot that circles forever), ``perception_threads`` (torch threads of the FCN).

    Network (:class:`~robotics.control.rstdp.NetworkConfig`): ``f_max`` (Hz),
    ``n_events_max`` (events), ``n_events_max_thesis`` (the thesis's value, for reference),
    ``reward_factor``, ``w_init``, ``w_init_spread``, ``w_min``, ``w_max`` (pA), ``tau_n``,
    ``tau_c``, ``tau_plus`` (ms), ``A_plus``, ``A_minus``, ``delay``, ``resolution`` (ms).

    Steering (:class:`~robotics.control.steering.SteeringConfig`): ``n_max`` (spikes),
    ``v_max``, ``v_min``, ``c_turn`` (rad/s), ``clip_activity``.

    Training: ``steps`` (50 ms steps), ``deliver_terminal_reward`` (the step that leaves the
    lane still trains on its state and reward, as in the original loop),
    ``test_plastic`` (keep plasticity on during the test laps, as the original did; default
    frozen), ``checkpoint_every`` (steps), ``weight_record_every`` (steps between rows of
    the weight history), ``calibration_target_spikes`` (see the module docstring).
    """

    scenario: str = "scenario1"
    perception: str = "height_band"
    state_shape: tuple[int, int] = (4, 4)
    vertical_fov: float = 15.0
    mode: str = "kinematic"
    reset_distance: float = 0.25
    episode_steps: int = 10_000
    test_episode_steps: int = 100_000
    perception_threads: int = 1
    f_max: float = 300.0
    n_events_max: float = 130.0
    n_events_max_thesis: float = 130.0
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
    n_max: float = 15.0
    v_max: float = 1.5
    v_min: float = 1.0
    c_turn: float = 0.5
    clip_activity: bool = False
    steps: int = 17_000
    deliver_terminal_reward: bool = True
    test_plastic: bool = False
    checkpoint_every: int = 2_000
    weight_record_every: int = 10
    calibration_target_spikes: float = 8.0
    preset: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        if self.scenario not in SCENARIOS:
            raise ValueError(_choice_message("scenario", self.scenario, SCENARIOS))
        if self.perception not in PERCEPTIONS:
            raise ValueError(_choice_message("perception", self.perception, PERCEPTIONS))
        if self.mode not in MODES:
            raise ValueError(_choice_message("mode", self.mode, MODES))
        shape = tuple(self.state_shape)
        if len(shape) != 2 or not all(isinstance(n, int) and 1 <= n <= 64 for n in shape):
            raise ValueError(
                f"state_shape must be two integers (rows, cols) in 1..64, got {self.state_shape!r}"
            )
        object.__setattr__(self, "state_shape", shape)
        if self.vertical_fov not in (15.0, 30.0):
            raise ValueError(f"vertical_fov must be 15 or 30 deg, got {self.vertical_fov!r}")
        if not (math.isfinite(self.reset_distance) and 0 < self.reset_distance <= 2.0):
            raise ValueError(f"reset_distance must be in (0, 2] m, got {self.reset_distance!r}")
        for name in ("episode_steps", "test_episode_steps", "perception_threads", "steps",
                     "checkpoint_every", "weight_record_every"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
        if not (math.isfinite(self.calibration_target_spikes)
                and self.calibration_target_spikes > 0):
            raise ValueError(
                "calibration_target_spikes must be > 0 spikes per step, got "
                f"{self.calibration_target_spikes!r}"
            )
        # the network and steering constants are checked by their own classes
        self.network_config()
        self.steering_config()

    @property
    def n_inputs(self) -> int:
        """Number of state cells (input neurons)."""
        return self.state_shape[0] * self.state_shape[1]

    def network_config(self) -> NetworkConfig:
        """The network's part of this config (the fields both classes share, by name)."""
        return NetworkConfig(n_inputs=self.n_inputs, **self._shared_with(NetworkConfig))

    def steering_config(self) -> SteeringConfig:
        """The steering model's part of this config (the fields both share, by name)."""
        return SteeringConfig(**self._shared_with(SteeringConfig))

    def _shared_with(self, cls: type) -> dict[str, Any]:
        mine = {f.name for f in fields(self)}
        return {f.name: getattr(self, f.name) for f in fields(cls) if f.name in mine}

    def env_kwargs(self, *, test: bool = False) -> dict[str, Any]:
        """Keyword arguments of :class:`~robotics.envs.lane_keeping.LaneKeepingSNNEnv`."""
        kwargs: dict[str, Any] = {"state_shape": self.state_shape}
        if self.perception.startswith("fcn"):
            kwargs["num_threads"] = self.perception_threads
        return {
            "scenario": self.scenario,
            "perception": self.perception,
            "perception_kwargs": kwargs,
            "vertical_fov": self.vertical_fov,
            "mode": self.mode,
            "reset_distance": self.reset_distance,
            "episode_steps": self.test_episode_steps if test else self.episode_steps,
            "info_points": False,
        }

def parse_overrides(assignments: list[str]) -> dict[str, Any]:
    """``key=value`` strings (the command line's ``--set``) as a dict, values parsed as TOML
    (bare words as strings)."""
    changes: dict[str, Any] = {}
    for text in assignments:
        key, sep, raw = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"--set expects key=value, got {text!r}")
        changes[key] = _parse_value(key, raw.strip())
    return changes


def _choice_message(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    hint = difflib.get_close_matches(str(value), allowed, n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    return f"{name} {value!r} is not allowed; allowed: {', '.join(allowed)}.{extra}"


def _unknown_message(cls: type, key: str) -> str:
    names = [f.name for f in fields(cls)]
    hint = difflib.get_close_matches(key, names, n=1)
    extra = f" Did you mean {hint[0]!r}?" if hint else ""
    return f"unknown config key {key!r}.{extra} Keys: {', '.join(names)}"


_KIND_NAMES = {bool: "true or false", int: "an integer", float: "a number",
               tuple: "a list of integers", str: "a string"}


def _coerce(f: dataclasses.Field[Any], value: Any) -> Any:
    """Convert a TOML value to the field's type, with an error naming the key."""
    default = f.default
    kind = type(default)
    try:
        if kind is bool:
            if not isinstance(value, bool):
                raise TypeError
            return value
        if kind is int:
            if isinstance(value, bool) or float(value) != int(value):
                raise TypeError
            return int(value)
        if kind is float:
            if isinstance(value, bool):
                raise TypeError
            return float(value)
        if kind is tuple:
            return tuple(int(v) if float(v) == int(v) else v for v in value)
        if kind is str:
            if not isinstance(value, str):
                raise TypeError
            return value
    except (TypeError, ValueError):
        raise ValueError(
            f"config key {f.name!r} needs {_KIND_NAMES.get(kind, kind.__name__)}, "
            f"got {value!r}"
        ) from None
    return value


def _parse_value(key: str, raw: str) -> Any:
    """Parse the right-hand side of ``key=value`` as a TOML value (bare words as strings)."""
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        if raw and all(c.isalnum() or c in "_-." for c in raw):
            return raw
        raise ValueError(f"--set {key}={raw}: the value is not valid TOML") from None


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {value!r} to TOML")


def save_config(config: TomlConfig, path: str | Path) -> Path:
    """Write ``config`` as TOML (one ``key = value`` line per field); return the path."""
    path = Path(path)
    cls = type(config)
    lines = [f"# run configuration ({cls.__module__}.{cls.__qualname__})"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in config.to_dict().items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def load_config(path: str | Path, cls: type[Any] | None = None) -> Any:
    """Read a config written by :func:`save_config` (or by hand: missing keys take defaults).

    ``cls`` is the config class (default :class:`RSTDPConfig`).
    """
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path} is not valid TOML: {exc}") from None
    return (cls or RSTDPConfig).from_dict(data)


# --- presets: the thesis's R-STDP runs (Table 5.1) -------------------------------------------
# ``n_events_max`` follows the calibration rule (module docstring), ``n_events_max_thesis``
# is the thesis's. Episode caps and reset distances are the thesis's (FCN runs: 1 300 steps, right
# lane 2 000, otherwise 10 000; reset at 0.25 m, right lane 0.15 m), except scenario 2's cap:
# 4 000 steps instead of 2 000 (module docstring).
_PERCEPTION_PRESETS: dict[str, dict[str, Any]] = {
    "height_band": {"state_shape": (4, 4), "vertical_fov": 15.0, "n_events_max": 130.0,
                    "n_events_max_thesis": 130.0, "episode_steps": 10_000, "steps": 20_000,
                    "clip_activity": True},
    "grid_gradient": {"state_shape": (4, 8), "vertical_fov": 30.0, "n_events_max": 13.0,
                      "n_events_max_thesis": 20.0, "episode_steps": 10_000, "steps": 30_000},
    "fcn_grid": {"state_shape": (8, 8), "vertical_fov": 15.0, "n_events_max": 42.0,
                 "n_events_max_thesis": 5.3, "episode_steps": 1_300, "steps": 17_000},
    "fcn_laplacian": {"state_shape": (8, 8), "vertical_fov": 15.0, "n_events_max": 120.0,
                      "n_events_max_thesis": 5.3, "episode_steps": 1_300, "steps": 17_000},
}

_EPISODE_CAPS = {"scenario2": 4_000, "right_lane": 2_000}  # training caps of these scenarios

PRESETS: dict[str, dict[str, Any]] = {
    "s1_height": {"scenario": "scenario1", "perception": "height_band"},
    "s1_grid": {"scenario": "scenario1", "perception": "grid_gradient"},
    "s1_fcn_grid": {"scenario": "scenario1", "perception": "fcn_grid"},
    "s1_fcn_laplacian": {"scenario": "scenario1", "perception": "fcn_laplacian"},
    "s1_right_lane": {"scenario": "right_lane", "perception": "fcn_grid", "f_max": 225.0,
                      "n_events_max": 30.0, "n_events_max_thesis": 5.5,
                      "reset_distance": 0.15, "episode_steps": 2_000, "steps": 25_000},
    "s2_fcn_grid": {"scenario": "scenario2", "perception": "fcn_grid", "episode_steps": 4_000},
    "s3_fcn_grid": {"scenario": "scenario3", "perception": "fcn_grid"},
}


def preset_config(name: str) -> RSTDPConfig:
    """The config of a preset in :data:`PRESETS`."""
    if name not in PRESETS:
        raise ValueError(_choice_message("preset", name, tuple(PRESETS)))
    values = dict(PRESETS[name])
    values = {**_PERCEPTION_PRESETS[values["perception"]], **values}
    return RSTDPConfig(**values, preset=name)


def preset_for(scenario: str, perception: str) -> RSTDPConfig:
    """The preset of a (scenario, perception) pair, or the perception's settings there.

    A pair the thesis did not run (e.g. scenario 3 with the height band) gets the
    perception's preset values with the scenario's reset distance and cap: at most 4 000
    steps on scenario 2, 2 000 on the right lane.
    """
    if scenario not in SCENARIOS:
        raise ValueError(_choice_message("scenario", scenario, SCENARIOS))
    if perception not in PERCEPTIONS:
        raise ValueError(_choice_message("perception", perception, PERCEPTIONS))
    for name, values in PRESETS.items():
        if values["scenario"] == scenario and values["perception"] == perception:
            return preset_config(name)
    values = {**_PERCEPTION_PRESETS[perception], "scenario": scenario, "perception": perception}
    if scenario in _EPISODE_CAPS:
        values["episode_steps"] = min(values["episode_steps"], _EPISODE_CAPS[scenario])
    if scenario == "right_lane":
        values["reset_distance"] = 0.15
    return RSTDPConfig(**values)
