"""The generic engine on a toy system with an exact solution (two masses and a
spring-damper, C units we did not build with pythonfmu), its pre-flight
checks, its stepping API and whole-system state."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.cosim import ConfigurationError, Connection, Execution, InputOverride, ParameterEvent, ParameterEvents, System, Unit, simulate

from .third_party.toy_units import build_toy_units, exact_solution

TOY = {"m1": 1.0, "m2": 2.0, "k0": 20.0, "k": 50.0, "c": 2.0, "x1": 0.1}
STOP = 2.0


@pytest.fixture(scope="module")
def toy_fmus(tmp_path_factory):
    return build_toy_units(tmp_path_factory.mktemp("toy"))


def toy_system(fmus, **connection) -> System:
    mass, coupling, _ = fmus
    units = [
        Unit("mass1", mass, {"m": TOY["m1"], "k0": TOY["k0"], "x0": TOY["x1"]}),
        Unit("mass2", mass, {"m": TOY["m2"]}),
        Unit("spring", coupling, {"k": TOY["k"], "c": TOY["c"]}),
    ]
    connections = [
        Connection(("mass1", "x"), ("spring", "x1"), **connection), Connection(("mass1", "v"), ("spring", "v1"), **connection),
        Connection(("mass2", "x"), ("spring", "x2"), **connection), Connection(("mass2", "v"), ("spring", "v2"), **connection),
        Connection(("spring", "F1"), ("mass1", "F")), Connection(("spring", "F2"), ("mass2", "F")),
    ]
    return System(units, connections)


def toy_error(fmus, algorithm: str, predictor: str, h: float) -> float:
    result = simulate(toy_system(fmus), stop_time=STOP, step_size=h, algorithm=algorithm, predictor=predictor)
    exact = np.array([exact_solution(t, **TOY) for t in result.time])
    return float(max(np.abs(result["mass1.x"] - exact[:, 0]).max(), np.abs(result["mass2.x"] - exact[:, 2]).max()) / TOY["x1"])


# (algorithm, predictor policy) -> order of accuracy; documented in docs/engine.md
ORDERS = {("jacobi", "hold"): 1, ("gauss-seidel", "hold"): 1, ("jacobi", "linear"): 2, ("gauss-seidel", "linear"): 2}


@pytest.mark.parametrize("algorithm, predictor", list(ORDERS))
def test_order_of_accuracy_against_the_exact_solution(toy_fmus, algorithm, predictor):
    steps = (0.004, 0.002, 0.001)
    errors = [toy_error(toy_fmus, algorithm, predictor, h) for h in steps]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    expected = ORDERS[(algorithm, predictor)]
    assert all(abs(p - expected) < 0.25 for p in orders), (errors, orders)
    assert errors[-1] < (0.02 if expected == 1 else 2e-4)


def test_an_input_its_unit_extrapolates_itself_is_held_and_judged_as_linear(toy_fmus):
    # predictor "self": the unit gets the value of the communication point (as under "hold"), and the
    # coupling defect is that of the linear extrapolation such a unit does, not half the change
    held = simulate(toy_system(toy_fmus, predictor="hold"), stop_time=0.2, step_size=0.002, predictor="hold")
    by_self = simulate(toy_system(toy_fmus, predictor="self"), stop_time=0.2, step_size=0.002, predictor="hold")
    assert np.array_equal(held["mass1.x"], by_self["mass1.x"])
    with Execution(toy_system(toy_fmus, predictor="self"), stop_time=1.0, predictor="hold") as ex:
        ex.initialize()
        names = ex.algorithm.continuous_names
        k = names.index(("spring", "x1"))
        values = [ex.value("spring", "x1")]
        for _ in range(3):
            ex.step(0.002)
            values.append(ex.value("spring", "x1"))
        before, now, after = values[-3:]
        expected = abs(now + 0.5 * (now - before) - 0.5 * (now + after))
        assert ex.algorithm.coupling_defect()[k] == pytest.approx(expected, rel=1e-9)
        assert expected < 0.5 * 0.5 * abs(after - now)  # half the second difference, well below half the change (hold)


def test_the_gauss_seidel_order_follows_the_declared_dependencies(toy_fmus):
    with Execution(toy_system(toy_fmus)) as ex:
        # the spring's forces depend on its inputs: it steps first, the masses follow its end-of-step forces
        assert [u.name for u in ex.algorithm.step_units] == ["spring", "mass1", "mass2"]
        names = {c.label: ex.algorithm.predictors[id(c)].name for c in ex.bound.connections}
    assert names["spring.F1 -> mass1.F"] == "trapezoid" and names["mass1.x -> spring.x1"] == "linear"


def test_stepping_api_values_and_unit_conversion(toy_fmus):
    with Execution(toy_system(toy_fmus), stop_time=1.0) as ex:
        ex.initialize()
        assert ex.value("spring", "x1") == pytest.approx(100.0)  # 0.1 m arrives as 100 mm
        ex.step_until(0.5, 0.001)
        assert ex.time == pytest.approx(0.5) and ex.steps == 500
        x1 = ex.value("mass1", "x")
        ex.step(0.001)
        assert ex.time == pytest.approx(0.501)
    assert x1 == pytest.approx(exact_solution(0.5, **TOY)[0], abs=1e-4)


def test_an_input_override_holds_its_value(toy_fmus):
    override = InputOverride("mass2", "F", 0.0, start=0.0)
    result = simulate(toy_system(toy_fmus), stop_time=0.5, step_size=0.001, manipulators=[override])
    assert np.all(result["mass2.x"] == 0.0)  # no force reaches mass 2
    assert np.abs(result["mass1.x"]).max() > 0.05


def _problems(system: System, **kwargs) -> str:
    with pytest.raises(ConfigurationError) as info:
        Execution(system, **kwargs)
    return str(info.value)


def test_pre_flight_names_every_problem(toy_fmus, tmp_path):
    mass, coupling, gain = toy_fmus
    base = toy_system(toy_fmus)
    msg = _problems(System(base.units, [*base.connections, Connection(("mass1", "xx"), ("spring", "k"))]))
    assert "connection mass1.xx -> spring.k: mass1 (Mass.fmu) has no variable 'xx'" in msg
    assert "connection mass1.xx -> spring.k: spring.k is an parameter, expected an input" in msg
    msg = _problems(System(base.units, [*base.connections, Connection(("spring", "F1"), ("spring", "x1"))]))
    assert "connection spring.F1 -> spring.x1: unit 'N' of spring.F1 is incompatible with 'mm' of spring.x1" in msg
    assert "spring.x1 is fed by two connections: mass1.x -> spring.x1 and spring.F1 -> spring.x1" in msg
    msg = _problems(System([*base.units, Unit("ghost", tmp_path / "missing.fmu")], base.connections))
    assert "ghost:" in msg and "missing.fmu: no such FMU file" in msg
    msg = _problems(System([Unit("mass1", mass, {"m": "heavy", "nothing": 1.0, "x": 1.0})]))
    assert "mass1: parameter 'm' must be a finite number, got 'heavy'" in msg
    assert "mass1 (Mass.fmu): no parameter 'nothing'" in msg and "mass1 (Mass.fmu): 'x' is an output, not a parameter" in msg
    msg = _problems(toy_system(toy_fmus, predictor="cubic"))
    assert "connection mass1.x -> spring.x1: unknown predictor 'cubic' (known: hold, linear, trapezoid, self, sample)" in msg
    msg = _problems(toy_system(toy_fmus, predictor="trapezoid"))  # the masses step after the spring
    assert "connection mass1.x -> spring.x1: the trapezoid predictor needs mass1 to step before spring (gauss-seidel)" in msg
    loop = System([Unit("a", gain), Unit("b", gain)], [Connection(("a", "y"), ("b", "u")), Connection(("b", "y"), ("a", "u"))])
    assert "algebraic loop of direct-feedthrough outputs: " in _problems(loop)
    assert "a.y -> b.y -> a.y" in _problems(loop) or "b.y -> a.y -> b.y" in _problems(loop)


def test_events_are_checked_before_the_first_step(toy_fmus):
    events = ParameterEvents([ParameterEvent(15.0, "mass1", "mass", 2.0), ParameterEvent(1.0, "mass1", "m", 2.0), ParameterEvent(1.0, "cart", "m", 1.0)])
    msg = _problems(toy_system(toy_fmus), manipulators=[events])
    assert "event at 15 s: mass1 (Mass.fmu) has no parameter 'mass'" in msg
    assert "event at 1 s: mass1 parameter 'm' is fixed, not tunable" in msg
    assert "event at 1 s: no unit 'cart'" in msg


def test_whole_system_state_restores_bit_exactly(fmu_dir):
    from orchestrator.apps.scenario import load_scenario
    from orchestrator.rover.topology import rover_system

    from .runs import SCENARIO_DIR

    scenario = load_scenario(SCENARIO_DIR / "front_steer.toml")
    spec = scenario.system(fmu_dir)
    rover = rover_system(spec, scenario.inputs(spec.rover))
    try:
        with Execution(rover.system, files=rover.files) as ex:
            ex.initialize()
            ex.step_until(1.2, 0.005)  # across the steering switch at 1 s
            state = ex.save_state()
            first = []
            for _ in range(100):
                ex.step(0.005)
                first.append(ex.signals().copy())
            ex.restore_state(state)
            assert ex.time == pytest.approx(1.2)
            again = []
            for _ in range(100):
                ex.step(0.005)
                again.append(ex.signals().copy())
            ex.free_state(state)
    finally:
        rover.close()
    assert np.array_equal(np.array(first), np.array(again))


def test_an_algorithm_is_given_by_name_or_by_class_and_the_results_agree(toy_fmus):
    from orchestrator.cosim import GaussSeidel, RunSettings

    class Counting(GaussSeidel):  # a user's own algorithm: Gauss-Seidel that counts its steps
        name = "counting gauss-seidel"
        steps = 0

        def step(self, t: float, h: float) -> None:
            type(self).steps += 1
            super().step(t, h)

    settings = RunSettings(stop_time=0.2, step_size=0.002)
    by_name = simulate(toy_system(toy_fmus), settings)
    by_class = simulate(toy_system(toy_fmus), settings, algorithm=Counting)
    assert Counting.steps == 100 and by_class.metadata["coupling"] == "counting gauss-seidel"
    assert np.array_equal(by_name["mass1.x"], by_class["mass1.x"])
    with pytest.raises(ValueError, match="algorithm must be one of gauss-seidel, jacobi or a CouplingAlgorithm subclass"):
        Execution(toy_system(toy_fmus), algorithm="newton")
    with pytest.raises(TypeError, match="no run setting 'stop'"):
        settings.replace(stop=1.0)


def test_a_manipulator_must_offer_the_whole_protocol(toy_fmus):
    from orchestrator.cosim import Manipulator

    class Partial:  # only what the old protocol declared
        def check(self, bound):
            return []

        def apply(self, execution, t):
            pass

    with pytest.raises(TypeError, match="Partial is not a manipulator: it lacks next_time, state, restore"):
        Execution(toy_system(toy_fmus), manipulators=[Partial()])

    class Nudge(Manipulator):  # the base class gives the rest
        def apply(self, execution, t):
            execution.override_input("mass2", "F", 0.0)

    result = simulate(toy_system(toy_fmus), stop_time=0.1, step_size=0.001, manipulators=[Nudge()])
    assert np.all(result["mass2.x"] == 0.0)
