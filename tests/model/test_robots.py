"""The three MJCF robots: structure, the report's parameters, and overrides through MjSpec."""

import mujoco
import numpy as np
import pytest

from rollbot_gym.model.robots import ROBOTS, RobotLayout, asset_path, build_model, robot_params


@pytest.mark.parametrize("robot", ROBOTS)
def test_mjcf_loads_standalone_with_the_report_parameters(robot):
    model = mujoco.MjModel.from_xml_path(str(asset_path(robot)))
    p = robot_params(model)
    assert p.robot == robot
    assert p.shell_radius == pytest.approx(0.29)
    assert p.shell_mass == pytest.approx(5.0)
    assert p.shell_inertia == pytest.approx(2.0 / 3.0 * 5.0 * 0.29**2)  # 0.28033 kg m^2, Table 4.1
    np.testing.assert_allclose(model.body_inertia[model.body("shell").id], p.shell_inertia, rtol=1e-12)
    assert p.mass == pytest.approx(1.0)
    assert p.mass_home == pytest.approx(0.14)
    assert model.camera("track").mode == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    for i in range(1, 5):
        joint = model.joint(f"mass{i}")
        assert joint.type == mujoco.mjtJoint.mjJNT_SLIDE
        low, high = joint.range
        assert 0 < low < p.mass_home < high < p.shell_radius  # masses stay inside the shell
        assert model.body(f"mass{i}").mass == pytest.approx(1.0)
        assert model.dof_armature[joint.dofadr[0]] == 0 and model.dof_damping[joint.dofadr[0]] == 0
    if robot == "nominal":
        assert model.ntendon == 0
    else:
        assert p.spring_stiffness == pytest.approx(7.5)
        assert p.spring_free_length == pytest.approx(0.07)
        assert p.spring_base_home == pytest.approx(0.07)
    assert (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "spring_base1") >= 0) == (robot == "vss")


@pytest.mark.parametrize("robot", ROBOTS)
def test_home_keyframe_rests_on_the_floor(robot):
    model = build_model(robot)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    lay = RobotLayout.from_model(model)
    np.testing.assert_allclose(data.qpos[lay.mass_qpos], 0.14)
    np.testing.assert_allclose(data.qpos[lay.base_qpos], 0.07)
    mujoco.mj_forward(model, data)
    assert data.ncon == 1 and {data.contact.geom1[0], data.contact.geom2[0]} == {
        model.geom("floor").id,
        model.geom("shell").id,
    }


def test_every_parameter_can_be_overridden():
    values = dict(
        shell_radius=0.35,
        shell_mass=6.0,
        mass=1.5,
        mass_home=0.15,
        friction=0.8,
        spring_stiffness=120.0,
        spring_free_length=0.05,
        spring_base_home=0.09,
        spring_base_mass=0.02,
    )
    p = robot_params(build_model("vss", **values))
    for name, value in values.items():
        assert getattr(p, name) == pytest.approx(value), name
    assert p.shell_inertia == pytest.approx(2.0 / 3.0 * 6.0 * 0.35**2)
    model = build_model("vss", shell_radius=0.35)
    assert model.jnt_range[model.joint("mass1").id][1] < 0.35
    assert model.key("home").qpos[2] == pytest.approx(0.35)

    spring = robot_params(build_model("spring", spring_base_home=0.05, spring_free_length=0.08))
    assert (spring.spring_base_home, spring.spring_free_length) == pytest.approx((0.05, 0.08))


def test_defaults_come_from_the_files():
    assert robot_params(build_model("spring")) == robot_params(mujoco.MjModel.from_xml_path(str(asset_path("spring"))))


@pytest.mark.parametrize(
    "robot, kwargs, message",
    [
        ("nominal", {"spring_stiffness": 10.0}, "does not apply"),
        ("spring", {"spring_base_mass": 0.1}, "does not apply"),
        ("vss", {"stiffness": 10.0}, "unknown robot parameter"),
        ("vss", {"shell_radius": -0.3}, "shell_radius must be >"),
        ("vss", {"mass": float("nan")}, "mass must be finite"),
        ("vss", {"mass_home": 0.5}, "outside the mass joint range"),
        ("vss", {"spring_base_home": 0.5}, "outside the spring-base range"),
        ("spring", {"spring_stiffness": -1.0}, "spring_stiffness must be >="),
        ("hamster", {}, "unknown robot"),
    ],
)
def test_bad_parameters_raise_clear_errors(robot, kwargs, message):
    with pytest.raises(ValueError, match=message):
        build_model(robot, **kwargs)
