"""PyNEST surface that NEST's own tests use: CreateParameter and parameter operators,
nest.math, get(output=...), _to_array, NumProcesses/Rank, rng_types."""

from __future__ import annotations

import json
import operator

import numpy as np
import pytest

import spikesim as nest


def _const(value: float) -> nest.random.Parameter:
    return nest.CreateParameter("constant", {"value": value})


@pytest.mark.parametrize("op", [operator.add, operator.sub, operator.mul, operator.truediv])
@pytest.mark.parametrize(("a", "b"), [("p31", "p5"), (31.0, "p5"), ("p31", 5.0)])
def test_binary_operators_mix_parameters_and_numbers(op, a, b) -> None:
    def make(x):
        return _const(float(x[1:])) if isinstance(x, str) else x

    def value(x):
        return float(x[1:]) if isinstance(x, str) else x

    assert op(make(a), make(b)).GetValue() == op(value(a), value(b))


@pytest.mark.parametrize("op", [operator.eq, operator.ne, operator.lt, operator.le,
                                operator.gt, operator.ge])
@pytest.mark.parametrize(("a", "b"), [(31, 31), (31, 5), (5, 31)])
def test_comparisons_give_parameters_of_one_and_zero(op, a, b) -> None:
    assert op(_const(a), _const(b)).GetValue() == float(op(a, b))
    assert op(_const(a), b).GetValue() == float(op(a, b))
    assert op(a, _const(b)).GetValue() == float(op(a, b))


def test_unary_power_and_unsupported_operators() -> None:
    assert (-_const(31)).GetValue() == -31.0 and (+_const(31)).GetValue() == 31.0
    assert (_const(3) ** 2).GetValue() == 9.0
    for bad in (lambda: _const(3) ** _const(2), lambda: 3 ** _const(2),
                lambda: _const(31) % 5, lambda: 31 % _const(5)):
        with pytest.raises(TypeError):
            bad()
    with pytest.raises(TypeError, match="has no truth value"):
        bool(_const(1) > 0)


def test_create_parameter_checks_names_and_keys() -> None:
    nest.set(rng_seed=3)
    value = nest.CreateParameter("uniform", {"min": 2.0, "max": 3.0}).GetValue()
    assert 2.0 <= value < 3.0
    nodes = nest.Create("iaf_psc_alpha", 50, params={
        "V_m": nest.CreateParameter("normal", {"mean": -70.0, "std": 2.0})})
    assert abs(np.mean(nodes.V_m) + 70.0) < 1.5
    with pytest.raises(nest.NESTErrors.UnaccessedDictionaryEntry,
                       match=r"unaccessed key 'sigma'.*Keys: mean, std"):
        nest.CreateParameter("normal", {"mean": 0.0, "sigma": 1.0})
    for name, params, message in (("uniform", {"min": 0.0, "max": 0.0}, "min .* smaller"),
                                  ("normal", {"std": 0.0}, "std must be > 0"),
                                  ("exponential", {"beta": -1.0}, "beta must be > 0")):
        with pytest.raises(nest.NESTErrors.BadParameter, match=message):
            nest.CreateParameter(name, params)
    with pytest.raises(nest.NESTErrors.UnknownParameter, match="no parameter type 'unifrom'"):
        nest.CreateParameter("unifrom", {})
    with pytest.raises(nest.NESTErrors.NotImplemented, match="spatial"):
        nest.CreateParameter("distance", {})


def test_math_functions_of_parameters() -> None:
    x = _const(0.5)
    assert nest.math.exp(x).GetValue() == pytest.approx(np.exp(0.5))
    assert nest.math.sin(x).GetValue() == pytest.approx(np.sin(0.5))
    assert nest.math.cos(x).GetValue() == pytest.approx(np.cos(0.5))
    assert nest.math.min(x, 0.2).GetValue() == 0.2 and nest.math.max(x, 0.2).GetValue() == 0.5
    nest.set(rng_seed=5)
    redrawn = nest.math.redraw(nest.random.normal(0.0, 1.0), -0.5, 0.5)
    nodes = nest.Create("iaf_psc_alpha", 200, params={"I_e": redrawn})
    currents = np.asarray(nodes.I_e)
    assert currents.min() >= -0.5 and currents.max() <= 0.5 and currents.std() > 0.1
    with pytest.raises(nest.NESTErrors.BadParameter, match="gave no value in"):
        nest.math.redraw(_const(3.0), 0.0, 1.0).GetValue()


def test_node_get_output_formats() -> None:
    nodes = nest.Create("iaf_psc_alpha", 3, params={"V_m": [-70.0, -65.0, -60.0]})
    assert json.loads(nodes.get("V_m", output="json")) == [-70.0, -65.0, -60.0]
    assert json.loads(nodes.get(["V_m", "global_id"], output="json"))["global_id"] == [1, 2, 3]
    pandas = pytest.importorskip("pandas")
    frame = nodes.get(["V_m", "C_m"], output="pandas")
    assert isinstance(frame, pandas.DataFrame) and list(frame.index) == [1, 2, 3]
    assert frame["V_m"].tolist() == [-70.0, -65.0, -60.0]
    assert nodes[0].get("V_m", output="pandas").shape == (1, 1)
    assert json.loads(nest.GetStatus(nodes, "V_m", output="json")) == [-70.0, -65.0, -60.0]


def test_to_array_processes_and_rng_types() -> None:
    nest.local_num_threads = 2
    nodes = nest.Create("parrot_neuron", 5)
    assert nodes[1:4]._to_array() == {"All": [2, 3, 4]}
    assert nodes._to_array("rank") == {"Rank 0": [1, 2, 3, 4, 5]}
    assert nodes._to_array("thread") == {0: [2, 4], 1: [1, 3, 5]}
    with pytest.raises(nest.NESTErrors.BadParameter, match="selection must be"):
        nodes._to_array("node")
    assert nest.NumProcesses() == 1 and nest.Rank() == 0
    assert nest.rng_types == ["Philox_32", "Philox_64", "Threefry_32", "Threefry_64", "mt19937",
                              "mt19937_64"]


@pytest.mark.parametrize("rng_type", ["Philox_32", "Philox_64", "Threefry_32", "Threefry_64",
                                      "mt19937", "mt19937_64"])
def test_rng_type_picks_the_generator_of_random_parameters(rng_type: str) -> None:
    assert nest.rng_type == "mt19937_64" and nest.rng_seed == 143202461  # NEST's defaults
    nodes = nest.Create("iaf_psc_alpha", 2000, {"V_m": nest.random.uniform(-70.0, -60.0)})
    default = np.asarray(nodes.V_m)
    nest.ResetKernel()
    nest.rng_type = rng_type
    nodes = nest.Create("iaf_psc_alpha", 2000, {"V_m": nest.random.uniform(-70.0, -60.0)})
    drawn = np.asarray(nodes.V_m)
    assert nest.rng_type == rng_type
    assert (rng_type == "mt19937_64") == np.array_equal(drawn, default)
    assert drawn.min() >= -70.0 and drawn.max() < -60.0 and abs(drawn.mean() + 65.0) < 0.3
    nest.ResetKernel()
    assert nest.rng_type == "mt19937_64"


def test_unknown_rng_type_is_refused() -> None:
    with pytest.raises(nest.NESTErrors.BadProperty, match="'xoshiro' is not a known RNG type"):
        nest.rng_type = "xoshiro"
    assert nest.rng_type == "mt19937_64"


def test_integers_beyond_64_bits_overflow_as_in_pynest() -> None:
    neuron = nest.Create("iaf_psc_alpha")
    neuron.V_m = 2**63 - 1  # a C long: accepted (as a double)
    for value in (2**63, -(2**63) - 1):
        with pytest.raises(OverflowError, match="does not fit a 64-bit integer"):
            neuron.V_m = value
    assert nest.kernel_status["resolution"] == nest.resolution
