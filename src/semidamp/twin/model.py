"""The MJCF of the twin, generated in code: the CB3 UR10, its tool, its servos and an environment body.

**The arm** (:mod:`semidamp.twin.ur10` has the table and its sources). Body i carries
joint i about its local z axis; the fixed transform from body i to body i+1 is the
DH step Trans_z(d_i)·Trans_x(a_i)·Rot_x(α_i), so the model's flange frame is the DH
frame {6} exactly. Each link has the table's mass at the table's centre of mass and the
inertia of its cylinder; collision geometry is one capsule per link. Joint position,
speed and torque limits are the UR10's. Every arm body has ``gravcomp = 1``: the
controller compensates gravity exactly, as a UR does with its model and payload.

**The servos.** Per joint two actuators driven by the same control, the joint velocity
reference q̇_r: one with an integrator state (q_r = ∫ q̇_r, limited to the joint range)
and the torque k_p (q_r − q), one with k_v (q̇_r − q̇) — a position-controlled joint
with velocity feed-forward, as a UR's speed mode is: under a load it deflects by
τ/k_p and does not creep. With k_v = M_ii/τ_s and k_p = k_v/τ_i (M_ii the joint's
inertia at the start configuration, arm + rotor) each joint follows q̇_r through
q̇/q̇_r = (k_v s + k_p)/(M_ii s² + k_v s + k_p) ≈ 1/(τ_s s + 1): a first-order lag of
τ_s = :data:`SERVO_LAG` (1 ms), the slow pole at 1/τ_i (τ_i = 20 ms) cancelled by the
zero. The torque is clamped to the joint's limit. MuJoCo's ``implicitfast``
integrator takes the velocity terms implicitly (stable for any k_v); the position term
is explicit and stable for h/√(τ_s τ_i) ≪ 1.

**The environment** is a body, not contact parameters: a face of mass m_p on a slide
joint along the contact axis with the joint spring ``stiffness`` = k_e [N/m] and
``damping`` = b_e [N·s/m] (rest position at the surface point, weight compensated). The
tool's tip meets it through a stiff, frictional (μ = 0.5) contact pair. MuJoCo's soft
contact has an apparent stiffness that scales with the mass in contact (k_c ≈
d/(1−d) · m_eff/(d τ_c)², impedance d = 0.99), which is why it does not express k_e; it
is kept ≫ k_e with a time constant tied to the environment's own frequency ω_e =
√(k_e/m_p): τ_c = :data:`CONTACT_TIME`/ω_e (:func:`contact_time`), so that k_c ≈ 100 k_e
for m_eff ≈ m_p whatever the environment (statically the contact takes 0.05 % of x:
the calibration test), and the results do not depend on the physics step (a time
constant of two steps, MuJoCo's default floor, made the plate's impact — and every
figure after it — move by ±30 % as the step changed from 0.05 to 0.4 ms; with τ_c tied
to the environment they agree to 0.2 %). τ_c itself still matters at the plate's
impact: its peak is 336 N at τ_c = 1/ω_e, 345 N at 0.6/ω_e.

**The physics step** h (:func:`physics_step`) divides the servo tick (2 ms) and is
≤ 1 ms and ≤ 0.4 τ_c (MuJoCo's stability floor for a soft contact is τ_c/2; at that
floor one plate run landed on another branch; it also resolves the face's oscillator,
h ω_e ≤ 0.4): 0.25 ms for the balloon, 0.22 ms for the plate.

The two
environments of the paper (:data:`ENVIRONMENTS`):

- balloon: m_p = 0.001 kg: the latex under a 2 cm contact patch weighs 0.24 g (0.2 mm
  at 930 kg/m³) and the air that moves with it less; 1 g is a rounded upper bound. The
  scenario's damping note assumes ≈ 10 g (to turn ζ = 0.1 into b_e = 0.9 N·s/m); the
  twin report runs the ideal semi-active case with 1, 3 and 10 g at two physics steps:
  the heavier faces ring at ω_e after the ideal actuator's speed jumps and the sampled
  peak then moves by ~1 % with the step (by ±100 % with a stiffer contact, τ_c =
  0.6/ω_e, where a 3 g face sent the learner off), the 1 g face by 0.1 %;
- plate: m_p = 0.034 kg, the modal mass of the clamped 2 mm aluminium plate of radius
  0.1 m in the scenario's stiffness argument (Rayleigh, static deflection shape
  (1 − r²/a²)²: m_eq = M/5 with M = ρπa²t = 0.17 kg).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np

from . import ur10
from ._mj import require_mujoco
from .environment import (CONTACT_TIME, ENVIRONMENTS, Environment,  # noqa: F401  (CONTACT_TIME re-exported)
                          contact_time, environment_for, physics_step)

__all__ = ["Environment", "ENVIRONMENTS", "environment_for", "mjcf", "build", "Twin", "contact_stiffness",
           "tool_orientation",
           "DEFAULT_WORK_POINT", "SERVO_LAG", "SERVO_INTEGRAL", "physics_step", "contact_time"]

#: The servos' velocity lag τ_s [s] and the time constant of their position term τ_i [s].
SERVO_LAG, SERVO_INTEGRAL = 0.001, 0.02
#: Where the TCP works when the surface point does not say (its projection on the surface) [m].
DEFAULT_WORK_POINT = (-0.70, -0.164, 0.0)
#: The seed of the start-pose search: the UR "tool down" pose [rad].
SEED = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)
_CONTACT_IMPEDANCE = 0.99
_FACE = (0.15, 0.15, 0.005)        # half sizes of the environment's face [m]


def _f(v) -> str:
    return " ".join(repr(float(c)) for c in np.ravel(v))


def _quat_x(a: float) -> str:
    return _f((math.cos(a / 2), math.sin(a / 2), 0.0, 0.0))


def _sub(parent, tag: str, **attrs) -> ET.Element:
    return ET.SubElement(parent, tag, {k.rstrip("_"): str(v) for k, v in attrs.items()})


def _link(parent, i: int) -> ET.Element:
    """Body i+1 (0-based i) with its joint, inertia and capsule."""
    name = ur10.JOINT_NAMES[i]
    place = {} if i == 0 else {"pos": _f((ur10.A[i - 1], 0.0, ur10.D[i - 1])), "quat": _quat_x(ur10.ALPHA[i - 1])}
    body = _sub(parent, "body", name=f"link{i + 1}", gravcomp="1", **place)
    lim = ur10.JOINT_RANGE[i]
    _sub(body, "joint", name=name, axis="0 0 1", range=_f((-lim, lim)), armature=repr(ur10.ARMATURE[i]),
         actuatorfrcrange=_f((-ur10.JOINT_TORQUE[i], ur10.JOINT_TORQUE[i])))
    R = ur10.rot_x(ur10.ALPHA[i])
    origin = np.array([ur10.A[i], 0.0, ur10.D[i]])           # DH frame {i+1} in this body
    com, inertia = ur10.link_inertia(i)
    I = R @ inertia @ R.T
    _sub(body, "inertial", pos=_f(origin + R @ com), mass=repr(ur10.MASS[i]),
         fullinertia=_f((I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2])))
    r, length, axis = ur10.LINK_CYLINDERS[i]
    if i in (1, 2):                                            # the tubes span the link
        a0 = origin + R @ np.array([0.0, com[1], com[2]])
        a1 = origin + R @ np.array([-ur10.A[i], com[1], com[2]])
    else:
        c, u = origin + R @ com, R[:, axis]
        a0, a1 = c - 0.5 * length * u, c + 0.5 * length * u
    _sub(body, "geom", name=f"link{i + 1}_capsule", type="capsule", fromto=_f((*a0, *a1)), size=repr(r),
         class_="arm")
    return body


def _tool(link6) -> None:
    s, p = ur10.SENSOR, ur10.PROBE
    _sub(link6, "site", name="flange", pos=_f((0, 0, ur10.D[5])), size="0.005")
    sensor = _sub(link6, "body", name="ft_sensor", pos=_f((0, 0, ur10.D[5])), gravcomp="1")
    _sub(sensor, "inertial", pos=_f((0, 0, s["height"] / 2)), mass=repr(s["mass"]),
         diaginertia=_f(np.diag(ur10.cylinder_inertia(s["mass"], s["radius"], s["height"], 2))))
    _sub(sensor, "geom", name="ft_sensor", type="cylinder", pos=_f((0, 0, s["height"] / 2)),
         size=_f((s["radius"], s["height"] / 2)), class_="arm")
    tool = _sub(sensor, "body", name="tool", pos=_f((0, 0, s["height"])), gravcomp="1")
    _sub(tool, "site", name="ft", size="0.004")
    L, rt = p["length"], p["tip_radius"]
    _sub(tool, "inertial", pos=_f((0, 0, L / 2)), mass=repr(p["mass"]),
         diaginertia=_f(np.diag(ur10.cylinder_inertia(p["mass"], p["shaft_radius"], L, 2))))
    _sub(tool, "geom", name="probe", type="capsule", fromto=_f((0, 0, 0, 0, 0, L - rt)),
         size=repr(p["shaft_radius"]), contype="0", conaffinity="0", rgba="0.7 0.7 0.7 1")
    _sub(tool, "geom", name="tool_tip", type="sphere", pos=_f((0, 0, L - rt)), size=repr(rt),
         contype="0", conaffinity="0", rgba="0.9 0.5 0.1 1")
    _sub(tool, "site", name="tcp", pos=_f((0, 0, L)), size="0.003")


def mjcf(env: Environment, *, normal=(0.0, 0.0, -1.0), point=DEFAULT_WORK_POINT, gains=None,
         timestep: float = 0.0005, start=None) -> str:
    """The MJCF text of the twin.

    Parameters
    ----------
    env : Environment
        The environment body.
    normal : 3 floats
        Unit contact axis a (from the tool into the surface), base frame.
    point : 3 floats
        The surface point under the TCP [m] (the face's rest position).
    gains : sequence of (k_p, k_v) or None
        Servo gains per joint [N·m/rad, N·m·s/rad]; None: unit gains (for sizing).
    timestep : float
        Physics step [s], ≤ 2 ms.
    start : dict or None
        ``qpos``, ``qvel``, ``act``, ``ctrl`` of the keyframe ``start`` (arm joints, then
        the environment's slide joint for qpos/qvel; ctrl: the position servos', then
        the velocity servos').
    """
    if not (0 < timestep <= 0.002):
        raise ValueError(f"timestep={timestep!r}: must be in (0, 0.002] s")
    a = np.asarray(normal, dtype=float)
    root = ET.Element("mujoco", model="ur10_cb3_twin")
    _sub(root, "compiler", angle="radian", autolimits="true")
    _sub(root, "option", timestep=repr(float(timestep)), integrator="implicitfast")
    default = _sub(root, "default")
    arm = _sub(default, "default", class_="arm")
    _sub(arm, "geom", contype="2", conaffinity="0", rgba="0.55 0.6 0.65 1")
    world = _sub(root, "worldbody")
    _sub(world, "light", pos="0 0 3", dir="0 0 -1")
    _sub(world, "geom", name="base", type="cylinder", pos="0 0 0.038", size="0.075 0.038", class_="arm")
    parent = world
    for i in range(6):
        parent = _link(parent, i)
    _tool(parent)
    face = _sub(world, "body", name="environment", pos=_f(point), zaxis=_f(-a), gravcomp="1")
    _sub(face, "joint", name="environment", type="slide", axis="0 0 -1", stiffness=repr(float(env.stiffness)),
         damping=repr(float(env.damping)), springref="0")
    hx, hy, hz = _FACE
    m = env.mass
    _sub(face, "inertial", pos=_f((0, 0, -hz)), mass=repr(float(m)),
         diaginertia=_f((m * (hy * hy + hz * hz) / 3, m * (hx * hx + hz * hz) / 3, m * (hx * hx + hy * hy) / 3)))
    _sub(face, "geom", name="face", type="box", pos=_f((0, 0, -hz)), size=_f(_FACE), contype="0",
         conaffinity="2", rgba="0.3 0.5 0.8 0.8")
    contact = _sub(root, "contact")
    tc = max(2.0 * timestep, contact_time(env))
    d = _CONTACT_IMPEDANCE
    _sub(contact, "pair", geom1="tool_tip", geom2="face", condim="3",
         friction=_f((env.friction, env.friction, 0.005, 0.0001, 0.0001)), solref=_f((tc, 1.0)),
         solimp=_f((d, d, 0.001, 0.5, 2.0)))
    act = _sub(root, "actuator")
    gains = [(1.0, 1.0)] * 6 if gains is None else gains
    for i, (kp, kv) in enumerate(gains):
        lim, name = ur10.JOINT_RANGE[i], ur10.JOINT_NAMES[i]
        _sub(act, "general", name=f"{name}_position", joint=name, dyntype="integrator", gaintype="fixed",
             biastype="affine", gainprm=repr(float(kp)), biasprm=_f((0.0, -kp, 0.0)), actlimited="true",
             actrange=_f((-lim, lim)), ctrlrange=_f((-ur10.JOINT_SPEED[i], ur10.JOINT_SPEED[i])))
    for i, (kp, kv) in enumerate(gains):
        name = ur10.JOINT_NAMES[i]
        _sub(act, "velocity", name=f"{name}_velocity", joint=name, kv=repr(float(kv)),
             ctrlrange=_f((-ur10.JOINT_SPEED[i], ur10.JOINT_SPEED[i])))
    sensors = _sub(root, "sensor")
    _sub(sensors, "force", name="ft_force", site="ft")
    _sub(sensors, "torque", name="ft_torque", site="ft")
    if start is not None:
        kf = _sub(root, "keyframe")
        _sub(kf, "key", name="start", qpos=_f(start["qpos"]), qvel=_f(start["qvel"]), act=_f(start["act"]),
             ctrl=_f(start["ctrl"]))
    ET.indent(root)
    header = ("<!-- The CB3 UR10 twin of semidamp (semidamp.twin.model), generated in code from Universal\n"
              "     Robots' 'DH parameters for calculations of kinematics and dynamics' (UR10 rows); link\n"
              "     inertias are uniform-cylinder approximations (see semidamp.twin.ur10). -->\n")
    return header + ET.tostring(root, encoding="unicode") + "\n"


def tool_orientation(normal) -> np.ndarray:
    """The start orientation of the tool [3×3, base frame]: its z axis along the contact
    axis a, its x axis along the base y axis projected across a (the base x axis where
    a is along y)."""
    a = np.asarray(normal, dtype=float)
    a = a / np.linalg.norm(a)
    ref = np.array([0.0, 1.0, 0.0]) if abs(a[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = ref - (ref @ a) * a
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(a, x), a])


class Twin:
    """A compiled twin: MuJoCo model and data at the start keyframe, with its parts.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    xml : str
        The MJCF it was compiled from (what ``--export-mjcf`` writes).
    env : Environment
    normal, point : numpy arrays
        The contact axis a and the surface point s under the TCP, base frame.
    q0, qdot0 : numpy arrays
        Start joint angles [rad] and velocities [rad/s].
    gains : list of (k_p, k_v)
    site_tcp, site_ft, joint_env, geom_face, geom_tip : int
        MuJoCo ids of the TCP site, the F/T site, the environment's slide joint, its face
        and the tool's tip.
    start_tcp, start_R : numpy arrays
        The TCP's start position [m] and orientation (3×3).
    """

    def __init__(self, xml: str, env: Environment, normal, point, q0, qdot0, gains) -> None:
        mj = require_mujoco()
        self.xml, self.env, self.gains = xml, env, gains
        self.normal, self.point = np.asarray(normal, dtype=float), np.asarray(point, dtype=float)
        self.q0, self.qdot0 = np.asarray(q0, dtype=float), np.asarray(qdot0, dtype=float)
        self.model = mj.MjModel.from_xml_string(xml)
        self.data = mj.MjData(self.model)
        self.site_tcp = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_SITE, "tcp")
        self.site_ft = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_SITE, "ft")
        self.joint_env = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_JOINT, "environment")
        self.geom_face = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_GEOM, "face")
        self.geom_tip = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_GEOM, "tool_tip")
        self.reset()
        self.start_tcp = self.data.site_xpos[self.site_tcp].copy()
        self.start_R = self.data.site_xmat[self.site_tcp].reshape(3, 3).copy()

    def reset(self) -> None:
        """Back to the start keyframe (forward dynamics evaluated)."""
        mj = require_mujoco()
        key = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_KEY, "start")
        if key >= 0:
            mj.mj_resetDataKeyframe(self.model, self.data, key)
        mj.mj_forward(self.model, self.data)

    @property
    def deflection(self) -> float:
        """The environment's deflection along a [m] (> 0 pushed in)."""
        return float(self.data.qpos[self.model.jnt_qposadr[self.joint_env]])


def _joint_inertia(xml: str, q0) -> np.ndarray:
    mj = require_mujoco()
    m = mj.MjModel.from_xml_string(xml)
    d = mj.MjData(m)
    d.qpos[:6] = q0
    mj.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mj.mj_fullM(m, d, M)
    return np.diag(M)[:6].copy()




def build(env: Environment, *, normal=(0.0, 0.0, -1.0), point=None, x0: float = -0.01, v0: float = 0.0,
          period: float = 0.01, servo_lag: float = SERVO_LAG, timestep: float | None = None) -> Twin:
    """Generate, size and compile the twin.

    Parameters
    ----------
    env : Environment
    normal : 3 floats
        Contact axis a, base frame (unit).
    point : 3 floats or None
        A surface point [m]; the face is placed at the projection of
        :data:`DEFAULT_WORK_POINT` onto the surface plane through it (None: the origin).
    x0 : float
        Start position along the axis [m] (< 0: above the surface, the scenario's
        ``initial.position``); the TCP starts at s + x0·a with the tool axis along a.
    v0 : float
        Start speed along the axis [m/s] (the joints move at J⁻¹ (v0 a, 0)).
    period : float
        The control period [s] (the physics step divides it).
    servo_lag : float
        τ_s [s] (module docstring).
    timestep : float or None
        Physics step [s]; default :func:`physics_step`.
    """
    if not (servo_lag > 0 and math.isfinite(servo_lag)):
        raise ValueError(f"servo_lag={servo_lag!r}: must be > 0 and finite")
    h = physics_step(env, period) if timestep is None else float(timestep)
    a = np.asarray(normal, dtype=float)
    a = a / np.linalg.norm(a)
    s = np.zeros(3) if point is None else np.asarray(point, dtype=float)
    w = np.asarray(DEFAULT_WORK_POINT, dtype=float)
    s = w - ((w - s) @ a) * a                                  # the surface point under the TCP
    R0 = tool_orientation(a)
    q0 = ur10.inverse_kinematics(s + x0 * a, R0, SEED)
    _, J = ur10.dh_jacobian(q0, ur10.tcp_offset())
    qdot0 = np.linalg.solve(J, np.concatenate([v0 * a, np.zeros(3)]))
    I = _joint_inertia(mjcf(env, normal=a, point=s, timestep=h), q0)
    gains = [(float(i / (servo_lag * SERVO_INTEGRAL)), float(i / servo_lag)) for i in I]
    start = {"qpos": [*q0, 0.0], "qvel": [*qdot0, 0.0], "act": q0, "ctrl": [*qdot0, *qdot0]}
    xml = mjcf(env, normal=a, point=s, gains=gains, timestep=h, start=start)
    return Twin(xml, env, a, s, q0, qdot0, gains)


def contact_stiffness(twin: Twin) -> float:
    """The tool–face contact's apparent stiffness at the start pose [N/m] (MuJoCo's soft
    contact: d/(1−d) · m_eff / (d² τ²) with the impedance d, time constant τ = 2 steps
    and m_eff the mass in contact, 1/m_eff = 1/m_p + a·(J M⁻¹ Jᵀ) a at the tip).
    Compare it with k_e: the twin's x carries the contact's share k_e/(k_e + k_c)."""
    mj = require_mujoco()
    m, d = twin.model, twin.data
    jac = np.zeros((3, m.nv))
    mj.mj_jacSite(m, d, jac, None, twin.site_tcp)
    Minv = np.zeros((m.nv, m.nv))
    mj.mj_solveM(m, d, Minv, np.eye(m.nv))
    u = jac[:, :6] @ Minv[:6, :6] @ jac[:, :6].T
    inv_m = 1.0 / twin.env.mass + float(twin.normal @ u @ twin.normal)
    tau = 2.0 * m.opt.timestep
    imp = _CONTACT_IMPEDANCE
    return imp / (1.0 - imp) / inv_m / (imp * imp * tau * tau)
