import math

import pytest

import semidamp as sd
from semidamp.params import ControllerParams, EnvironmentParams, ParameterError, PlantParams, SimParams
from semidamp.scenarios import parse_override


@pytest.mark.parametrize("key, value, match", [
    ("plant.mass", -1.0, r"plant\.mass=-1\.0: must be > 0"),
    ("plant.mass", 0.0, r"plant\.mass=0\.0: must be > 0"),
    ("plant.friction", float("nan"), r"plant\.friction=nan: must not be NaN"),
    ("controller.kp1", float("nan"), r"controller\.kp1=nan"),
    ("controller.period", -1e-3, r"controller\.period=-0\.001: must be >= 0"),
    ("controller.bv_max", float("nan"), r"controller\.bv_max=nan: must not be NaN"),
    ("controller.force_desired", 0.0, r"controller\.force_desired=0\.0"),
    ("environment.stiffness", float("inf"), r"environment\.stiffness=inf: must be finite"),
    ("environment.unilateral", 1, r"environment\.unilateral=1: must be true or false"),
    ("sim.duration", -2.0, r"sim\.duration=-2\.0"),
    ("controller.kp2", "abc", r"controller\.kp2='abc': must be a number"),
    ("controller.nonsense", 1.0, r"controller\.nonsense=1\.0: unknown configuration key"),
    ("nosection.kp", 1.0, r"nosection\.kp=1\.0: unknown configuration key"),
    ("trajectory.kind", "spline", r"trajectory\.kind='spline': must be one of"),
])
def test_bad_values_name_key_and_value(key, value, match):
    with pytest.raises(ParameterError, match=match):
        sd.load_scenario("paper-fig4", {key: value})


def test_bv_max_accepts_inf_from_toml_text():
    key, value = parse_override("controller.bv_max=inf")
    assert key == "controller.bv_max" and math.isinf(value)
    scn = sd.load_scenario("paper-fig8", ["controller.bv_max=inf"])
    assert math.isinf(scn.controller.bv_max)


def test_override_parsing_types():
    assert parse_override("environment.unilateral=true") == ("environment.unilateral", True)
    assert parse_override("trajectory.kind=polynomial") == ("trajectory.kind", "polynomial")
    assert parse_override("trajectory.coefficients=[0, 1.5]") == ("trajectory.coefficients", [0, 1.5])
    with pytest.raises(ParameterError, match="key=value"):
        parse_override("controller.kp1")


def test_controller_mass_defaults_to_plant_mass():
    scn = sd.load_scenario("paper-fig4", {"plant.mass": 2.5})
    assert scn.controller.mass == 2.5
    scn = sd.load_scenario("paper-fig4", {"plant.mass": 2.5, "controller.mass": 10.0})
    assert scn.controller.mass == 10.0


def test_dataclasses_are_frozen_and_validated_directly():
    p = PlantParams(mass=2.0)
    with pytest.raises(Exception):
        p.mass = 3.0
    with pytest.raises(ParameterError, match="environment.damping"):
        EnvironmentParams(damping=-1.0)
    with pytest.raises(ParameterError, match="sim.max_events"):
        SimParams(max_events=0)
    assert ControllerParams(kp1=1).kp1 == 1.0 and isinstance(ControllerParams(kp1=1).kp1, float)


def test_unknown_scenario_and_bad_file(tmp_path):
    with pytest.raises(ParameterError, match="no such built-in scenario"):
        sd.load_scenario("does-not-exist")
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\nmass = 1")
    with pytest.raises(ParameterError, match="invalid TOML"):
        sd.load_scenario(bad)
    bad.write_text("[plant]\nweight = 1\n")
    with pytest.raises(ParameterError, match=r"plant\.weight=1: unknown configuration key"):
        sd.load_scenario(bad)


def test_params_reexports_the_config_schema():
    import semidamp.config as config
    import semidamp.params as params
    old_names = ["ParameterError", "PlantParams", "EnvironmentParams", "ControllerParams", "TrajectoryParams",
                 "InitialParams", "SimParams", "TRAJECTORY_KINDS", "EstimatorParams", "SensorParams",
                 "ActuatorParams", "ESTIMATOR_METHODS", "Scenario", "SECTIONS"]
    assert set(old_names) <= set(params.__all__)
    for name in params.__all__:
        assert getattr(params, name) is getattr(config, name), name


@pytest.mark.parametrize("control_period, sensor, message", [
    # a channel with its own period, checked by SensorParams itself (any loop)
    (0.0, {"position_period": 0.01, "position_cutoff": 50.0},
     "sensor.position_cutoff=50.0: must be below the Nyquist frequency 50 Hz of samples every 0.01 s"),
    # a channel sampled every control period, checked by the Scenario
    (0.008, {"velocity_cutoff": 70.0},
     "sensor.velocity_cutoff=70.0: must be below the Nyquist frequency 62.5 Hz of samples every 0.008 s"),
    # the channel's own period wins over the control period
    (0.001, {"force_period": 0.01, "force_cutoff": 60.0},
     "sensor.force_cutoff=60.0: must be below the Nyquist frequency 50 Hz of samples every 0.01 s"),
])
def test_nyquist_rule_names_key_value_and_limit(control_period, sensor, message):
    from semidamp.params import Scenario, SensorParams
    with pytest.raises(ParameterError, match="^" + message.replace(".", r"\.") + "$") as info:
        Scenario("s", controller=ControllerParams(period=control_period), sensor=SensorParams(**sensor))
    key = "sensor." + next(k for k in sensor if k.endswith("_cutoff"))
    assert (info.value.key, info.value.value) == (key, sensor[key[7:]])


def test_nyquist_rule_accepts_cutoffs_below_the_limit():
    from semidamp.config.validation import check_nyquist
    from semidamp.params import Scenario, SensorParams
    check_nyquist("sensor.force_cutoff", 49.999, 0.01)
    check_nyquist("sensor.force_cutoff", 1e6, 0.0)        # not sampled: nothing to alias
    check_nyquist("sensor.force_cutoff", 0.0, 1.0)        # no filter
    Scenario("s", controller=ControllerParams(period=0.008), sensor=SensorParams(force_cutoff=62.4))
    Scenario("s", sensor=SensorParams(force_cutoff=1e4))  # continuous loop: sensor settings unused
