"""Live cross-check: NEST's rules for delays, multimeters, spike generators, RunManager and
plastic defaults (``rule_cases.py``) give what NEST 3.10 gives, errors included."""

from __future__ import annotations

import pytest

nest = pytest.importorskip("nest")

from rule_cases import CASES, outcome  # noqa: E402

import spikesim  # noqa: E402

pytestmark = pytest.mark.nest
nest.verbosity = nest.VerbosityLevel.ERROR


@pytest.mark.parametrize("name", sorted(CASES))
def test_rule_case_matches_nest(name: str) -> None:
    assert outcome(spikesim, name) == outcome(nest, name)
