import tomllib
from importlib import resources

import pytest

import semidamp as sd


def test_builtins_listed_with_descriptions():
    names = dict(sd.list_scenarios())
    for n in ("paper-fig4", "paper-fig5", "paper-fig8"):
        assert n in names and names[n]


@pytest.mark.parametrize("name", [n for n, _ in sd.list_scenarios()])
def test_each_builtin_sets_its_own_duration(name):
    text = resources.files("semidamp.scenarios").joinpath(f"{name}.toml").read_text()
    assert "duration" in tomllib.loads(text).get("sim", {})
    assert sd.load_scenario(name).name == name


def test_paper_parameters_of_section_5_1():
    for n, bf, lam in (("paper-fig4", 1.0, 0.0), ("paper-fig5", 900.0, 0.0), ("paper-fig8", 1.0, 8.99e5)):
        s = sd.load_scenario(n)
        assert (s.plant.mass, s.plant.friction) == (1.0, 0.0)
        assert (s.environment.stiffness, s.environment.damping, s.environment.unilateral) == (1e4, 20.0, False)
        assert (s.initial.position, s.initial.velocity) == (-1.0, 0.0)
        assert s.trajectory.polynomial() == (-1.0, 0.0, 1.0)
        c = s.controller
        assert (c.kp1, c.kd, c.kp2, c.force_desired, c.period) == (5000.0, 100.0, 100.0, 10.0, 0.0)
        assert (c.bf, c.lam) == (bf, lam)


def test_fig8_lambda_follows_the_rule_fixed_in_advance():
    s5, s8 = sd.load_scenario("paper-fig5"), sd.load_scenario("paper-fig8")
    assert s8.controller.bf + s8.controller.lam * s8.x_fd == pytest.approx(s5.controller.bf, rel=1e-12)


def test_trajectory_kinds():
    s = sd.load_scenario("paper-fig4", {"trajectory.kind": "constant_velocity", "trajectory.start": -0.01,
                                        "trajectory.velocity": 0.03})
    assert s.trajectory.polynomial() == (-0.01, 0.03)
    s = sd.load_scenario("paper-fig4", {"trajectory.kind": "polynomial", "trajectory.coefficients": [0, 1, 2, 3]})
    assert s.trajectory.polynomial() == (0.0, 1.0, 2.0, 3.0)


def test_scenario_from_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text('[scenario]\ndescription = "mine"\n[controller]\nbf = 3\n[sim]\nduration = 0.5\n')
    s = sd.load_scenario(f)
    assert s.name == "mine" and s.controller.bf == 3.0 and s.sim.duration == 0.5
