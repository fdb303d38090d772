"""NEST's rules for delays, multimeters, spike generators, RunManager and plastic defaults,
checked against the numbers NEST 3.10 gives (``tests/nest_crosscheck/rule_cases.py``; the
same cases run live against NEST in ``tests/nest_crosscheck/test_rule_cases.py``). An error
is compared by its class."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

import spikesim

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "nest_crosscheck"))
from rule_cases import CASES, outcome

#: ``outcome(nest, name)`` with NEST 3.10.0 (regenerate with the cases' module when a case
#: changes)
NEST_3_10 = {
    'copy_model_with_negative_wmax': 'BadProperty',
    'default_delay_at_h_not_dividing_1ms': [1.2, 1.2],
    'generator_window_set_inside_run_manager': -60.796660059,
    'hand_set_max_delay_at_h_0_3': [0.3, 7.2],
    'multimeter_default_interval_at_h_0_3': [1.0, [1.2, 2.4, 3.6, 4.8]],
    'multimeter_interval_set_after_connect': 'BadProperty',
    'multimeter_offset_below_one_step': 'BadProperty',
    'multimeter_offset_of_one_step': [1.1],
    'multimeter_offset_of_two_steps_after_a_run':
        [[2.2, 2.7, 3.2, 3.7], [2.6, 3.1, 3.6], [2.6, 3.1, 3.6]],
    'multimeter_window_changed_between_runs':
        [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0],
    'neuron_constants_set_inside_run_manager': -62.09653523,
    'recorder_set_inside_run_manager': 'BadProperty',
    'refractory_time_set_inside_run_manager': [4.8, 11.6, 18.4, 25.2, 32.0, 42.8],
    'shift_now_spikes_with_origin': [[6.1, 8.0], [1.0, 2.1, 4.0]],
    'spike_time_rounding_to_zero': [[2.0], [0.0, 1.0]],
    'spike_time_zero': 'BadProperty',
    'spike_times_reset_keeps_multiplicities': [[5.0, 5.0, 5.0], [3, 2, 1]],
    'weight_recorder_ports_of_multapses':
        [[0, 1, 2, 3, 4, 5, 6, 7, 0, 1, 2, 3, 4, 5, 6, 7], [0, 1, 2, 3, 4, 5, 6, 7]],
}


def test_every_case_has_nests_result() -> None:
    assert set(NEST_3_10) == set(CASES)


@pytest.mark.parametrize("name", sorted(NEST_3_10))
def test_rule_case_gives_nests_result(name: str) -> None:
    assert outcome(spikesim, name) == NEST_3_10[name]
