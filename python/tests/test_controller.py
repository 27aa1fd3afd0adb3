"""tst.Controller.step on good and hostile inputs: bad inputs raise, never crash; every
output is finite and inside the actuator limits."""

import copy
import math

import pytest

import tst

LIMITS = dict(reel=0.5, travel=0.5)


def finite_tree(x):
    if isinstance(x, dict):
        return all(finite_tree(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(finite_tree(v) for v in x)
    if isinstance(x, float):
        return math.isfinite(x)
    return True


def check_outputs(out):
    assert set(out) == {"reel_rate_cmd_m_s", "offset_cmd_u_m", "offset_cmd_v_m", "mode", "telemetry"}
    assert finite_tree(out)
    assert abs(out["reel_rate_cmd_m_s"]) <= LIMITS["reel"] + 1e-6
    assert abs(out["offset_cmd_u_m"]) <= LIMITS["travel"] + 1e-6
    assert abs(out["offset_cmd_v_m"]) <= LIMITS["travel"] + 1e-6


@pytest.fixture
def scenario(detumble_path):
    return tst.Scenario.load(str(detumble_path))


def test_default_inputs_standby(scenario):
    c = tst.Controller(scenario)
    out = c.step(tst.Controller.default_inputs())
    assert out["mode"] == "Standby"
    check_outputs(out)
    assert c.config["offset_enabled"] is True


def test_closed_loop_through_sensors_detumbles(scenario):
    """The controller fed by tst.Sensors from a hand-made truth: a steady tow."""
    c = tst.Controller(scenario)
    sensors = tst.Sensors(scenario, seed=1)
    truth = {
        "t_s": 0.0, "q_nb1": [1.0, 0.0, 0.0, 0.0], "omega_b1_rad_s": [0.0, 0.0, 0.001],
        "omega_on_n_rad_s": [0.0, 0.0, 0.001], "q_nb2": [1.0, 0.0, 0.0, 0.0],
        "r21_n_m": [52.2, 0.0, 0.0], "e_n": [-1.0, 0.0, 0.0], "tension_n": 13.3,
        "len_m": 50.0, "len_rate_m_s": 0.0, "offset_m": [0.0, 0.0],
    }
    modes = set()
    for k in range(100):
        truth["t_s"] = k * 0.1
        out = c.step(sensors.sample(truth))
        check_outputs(out)
        held = sensors.write(out)
        assert abs(held["reel_rate_m_s"]) <= 0.5
        modes.add(out["mode"])
    assert modes & {"Check", "Detumble", "Stable"}


def test_nan_and_infinite_sensor_values(scenario):
    c = tst.Controller(scenario)
    inp = tst.Controller.default_inputs()
    for k in range(30):
        bad = copy.deepcopy(inp)
        bad["t_us"] = 100_000 * k
        bad["tension"] = {"t_us": 100_000 * k, "tension_n": math.nan, "valid": True}
        bad["tug"]["q_nb1"] = [math.nan, math.inf, -math.inf, 0.0]
        bad["tug"]["valid"] = True
        bad["winch"]["length_m"] = math.inf
        bad["offset"]["u_m"] = math.nan
        bad["pose"] = {"t_us": 100_000 * k, "q_b1b2": [math.nan] * 4, "r_b1_m": [1e300, 0.0, 0.0], "valid": True}
        check_outputs(c.step(bad))


@pytest.mark.parametrize(
    "mutate,exc",
    [
        (lambda d: d.pop("tension"), TypeError),  # missing key
        (lambda d: d["tension"].pop("valid"), TypeError),  # missing nested key
        (lambda d: d.__setitem__("t_us", "soon"), TypeError),  # wrong type
        (lambda d: d.__setitem__("t_us", 1.5), TypeError),  # float for an integer
        (lambda d: d.__setitem__("t_us", -1), (TypeError, ValueError)),  # negative u64
        (lambda d: d.__setitem__("t_us", 2**70), (TypeError, ValueError)),  # too large
        (lambda d: d["tug"].__setitem__("q_nb1", [1.0, 0.0, 0.0]), TypeError),  # short array
        (lambda d: d["tug"].__setitem__("q_nb1", None), TypeError),
        (lambda d: d["pose"].__setitem__("valid", "yes"), TypeError),
        (lambda d: d.__setitem__("command", "LaunchMissiles"), (TypeError, ValueError)),
        (lambda d: d.__setitem__("read_errors", 0xFFFFFFFF), (TypeError, ValueError)),
    ],
)
def test_malformed_inputs_raise(scenario, mutate, exc):
    c = tst.Controller(scenario)
    d = tst.Controller.default_inputs()
    mutate(d)
    with pytest.raises(exc):
        c.step(d)
    # the controller is still usable afterwards
    check_outputs(c.step(tst.Controller.default_inputs()))


@pytest.mark.parametrize("thing", [None, 3, "inputs", [1, 2, 3], object()])
def test_not_a_dict(scenario, thing):
    c = tst.Controller(scenario)
    with pytest.raises((TypeError, ValueError)):
        c.step(thing)


def test_telecommand(scenario):
    c = tst.Controller(scenario)
    d = tst.Controller.default_inputs()
    d["command"] = "AbortToSafe"
    out = c.step(d)
    assert out["telemetry"]["command"]["command"] == "AbortToSafe"
    d["command"] = {"SetPrecheckBudget": {"budget_s": 60.0}}
    check_outputs(c.step(d))


def test_config_dict_and_errors():
    c = tst.Controller({"tick_s": 0.1})
    assert c.config["tick_s"] == pytest.approx(0.1)
    assert tst.Controller().config["offset_enabled"] is True
    assert tst.Controller(offset_enabled=False).config["offset_enabled"] is False
    assert tst.Controller({"tick_s": 0.1}, offset_enabled=False).config["offset_enabled"] is False
    assert tst.Controller({"offset_enabled": False}).config["offset_enabled"] is False
    with pytest.raises(tst.ConfigError) as e:
        tst.Controller({"tick_s": -1.0})
    assert e.value.field == "tick_s"
    with pytest.raises(tst.ConfigError) as e:
        tst.Controller({"tick_z": 0.1})
    assert e.value.field == "tick_z"
    with pytest.raises(TypeError):
        tst.Controller({"tick_s": "fast"})
    with pytest.raises(TypeError):
        tst.Controller(42)


def test_sensors_refuse_bad_truth(scenario):
    s = tst.Sensors(scenario)
    good = {
        "t_s": 0.0, "q_nb1": [1.0, 0.0, 0.0, 0.0], "omega_b1_rad_s": [0.0, 0.0, 0.0],
        "omega_on_n_rad_s": [0.0, 0.0, 0.001], "q_nb2": [1.0, 0.0, 0.0, 0.0],
        "r21_n_m": [52.2, 0.0, 0.0], "e_n": [-1.0, 0.0, 0.0], "tension_n": 13.3,
        "len_m": 50.0, "len_rate_m_s": 0.0, "offset_m": [0.0, 0.0],
    }
    assert s.sample(good)["tension"]["valid"] is True
    for key, value in [("tension_n", math.nan), ("q_nb1", [0.0, 0.0, 0.0, 0.0]), ("t_s", -1.0)]:
        bad = dict(good, **{key: value})
        with pytest.raises(ValueError):
            s.sample(bad)
    with pytest.raises(TypeError):
        s.sample({k: v for k, v in good.items() if k != "e_n"})
    with pytest.raises(TypeError):
        s.sample(dict(good, extra=1))


def _leaves(d, path=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(d, (list, tuple)):
        for i, v in enumerate(d):
            yield from _leaves(v, path + (i,))
    else:
        yield path


def _set(d, path, value):
    for p in path[:-1]:
        d = d[p]
    if isinstance(d, tuple):
        raise TypeError
    d[path[-1]] = value


def test_random_hostile_inputs_never_crash(scenario):
    """500 inputs, each with a few leaves replaced by anything: step raises TypeError or
    ValueError, or returns finite outputs inside the limits; never a crash."""
    import random

    rng = random.Random(22)
    junk = [None, "x", b"\x00", -1, 2**64, 2**63 - 1, math.nan, math.inf, -math.inf, 1e300,
            -1e-300, True, [], {}, [1.0] * 7, {"a": 1}, 0.0, 1, 0.5]
    c = tst.Controller(scenario)
    template = tst.Controller.default_inputs()

    def as_lists(x):
        if isinstance(x, dict):
            return {k: as_lists(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [as_lists(v) for v in x]
        return x

    paths = list(_leaves(as_lists(template)))
    raised = 0
    for k in range(500):
        d = as_lists(template)
        d["t_us"] = 100_000 * k
        for path in rng.sample(paths, rng.randint(1, 4)):
            _set(d, path, rng.choice(junk))
        try:
            out = c.step(d)
        except (TypeError, ValueError):
            raised += 1
            continue
        check_outputs(out)
    assert 0 < raised < 500
