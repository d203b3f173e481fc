"""Robot descriptions (URDF, MJCF) -> the arm model: the shipped arms against an independent
numpy reading of their URDF (FK, Jacobian, g(q), H(q)), the model contract the core classes rely
on, the paper's arm through the same loader, and one clear ValueError per bad description."""

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

from vsd_core import arm, description, dh
from vsd_core.kinematics import ArmModel
from vsd_core.physics import Physics

ARMS = description.shipped_arms()


# ---- an independent reading of a URDF chain: xml.etree and numpy only, never MuJoCo ------------
def _rpy(rpy):
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _origin(el):
    T = np.eye(4)
    o = el.find("origin")
    if o is not None:
        T[:3, :3] = _rpy([float(v) for v in o.get("rpy", "0 0 0").split()])
        T[:3, 3] = [float(v) for v in o.get("xyz", "0 0 0").split()]
    return T


def _axis_rotation(axis, angle):
    """Rodrigues: rotation by ``angle`` about the unit ``axis``."""
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


class UrdfChain:
    """The serial chain base -> tip of a URDF file: revolute and fixed joints, link inertials."""

    def __init__(self, path, base, tip):
        root = ET.parse(path).getroot()
        by_child = {j.find("child").get("link"): j for j in root.findall("joint")}
        self.inertials = {}
        for link in root.findall("link"):
            el = link.find("inertial")
            if el is not None:
                i = el.find("inertia")
                I = np.array([[float(i.get(a)) for a in row] for row in
                              (("ixx", "ixy", "ixz"), ("ixy", "iyy", "iyz"), ("ixz", "iyz", "izz"))])
                self.inertials[link.get("name")] = (float(el.find("mass").get("value")), _origin(el), I)
        joints, link = [], tip
        while link != base:
            j = by_child[link]
            joints.append(j)
            link = j.find("parent").get("link")
        self.joints = []
        for j in reversed(joints):
            axis = j.find("axis")
            self.joints.append(dict(
                type=j.get("type"), child=j.find("child").get("link"), origin=_origin(j),
                axis=np.array([float(v) for v in (axis.get("xyz") if axis is not None else "1 0 0").split()])))
        self.base, self.tip = base, tip

    def frames(self, q):
        """``[(link, T, joint axis in base or None)]`` along the chain at ``q``."""
        T, out, k = np.eye(4), [], 0
        for j in self.joints:
            T = T @ j["origin"]
            axis = None
            if j["type"] == "revolute":
                axis = T[:3, :3] @ (j["axis"] / np.linalg.norm(j["axis"]))
                M = np.eye(4)
                M[:3, :3] = _axis_rotation(j["axis"], q[k])
                T = T @ M
                k += 1
            out.append((j["child"], T.copy(), axis))
        return out

    def forward(self, q):
        T = self.frames(q)[-1][1]
        return T[:3, 3], T[:3, :3]

    def _jacobians(self, q, point_of):
        """Geometric Jacobians (6, n) of a point fixed to each link, in base."""
        frames = self.frames(q)
        out, cols = {}, []
        for link, T, axis in frames:
            if axis is not None:
                cols.append((axis, T[:3, 3]))
            p = point_of(link, T)
            J = np.zeros((6, len(q)))
            for i, (z, o) in enumerate(cols):
                J[:3, i] = np.cross(z, p - o)
                J[3:, i] = z
            out[link] = (J, T)
        return out

    def jacobian(self, q):
        return self._jacobians(q, lambda link, T: T[:3, 3])[self.tip][0]

    def gravity(self, q, g=(0.0, 0.0, -9.81)):
        """g(q): the joint torque that holds the chain at rest, sum of -m_k Jp(com_k)^T g."""
        tau = np.zeros(len(q))
        jac = self._jacobians(q, lambda link, T: (T @ self.inertials[link][1])[:3, 3]
                              if link in self.inertials else T[:3, 3])
        for link, (J, _) in jac.items():
            if link in self.inertials:
                tau -= self.inertials[link][0] * J[:3].T @ np.asarray(g)
        return tau

    def inertia(self, q, armature):
        """H(q) = sum m Jp^T Jp + Jo^T R I R^T Jo over the links (at their centres), + armature."""
        H = np.diag(np.asarray(armature, dtype=float) * np.ones(len(q)))
        jac = self._jacobians(q, lambda link, T: (T @ self.inertials[link][1])[:3, 3]
                              if link in self.inertials else T[:3, 3])
        for link, (J, T) in jac.items():
            if link in self.inertials:
                m, T_c, I = self.inertials[link]
                R = T[:3, :3] @ T_c[:3, :3]
                H += m * J[:3].T @ J[:3] + J[3:].T @ R @ I @ R.T @ J[3:]
        return H


# ---- fixtures -------------------------------------------------------------------------------
@pytest.fixture(scope="module", params=ARMS)
def shipped(request):
    cfg = description.arm_config(request.param)
    robot = description.load_arm(request.param)
    chain = UrdfChain(cfg["description"], cfg["base_link"], cfg["end_effector_link"])
    return request.param, cfg, robot, chain


def _random_q(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.chain.joint_range.T
    return [rng.uniform(np.maximum(lo, -math.pi), np.minimum(hi, math.pi)) for _ in range(n)]


def test_three_real_arms_are_shipped():
    assert set(ARMS) == {"panda", "iiwa14", "gen3"}


# ---- the shipped arms -----------------------------------------------------------------------
def test_model_has_the_contract_of_the_core(shipped):
    name, cfg, robot, urdf = shipped
    m, c = robot.model, robot.chain
    root = ET.parse(cfg["description"]).getroot()
    revolute = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    names = [j.get("name") for j in revolute]
    assert c.joint_names == tuple(names) and m.nq == m.nv == m.nu == m.njnt == len(names) == 7
    assert [m.joint(i).name for i in range(m.njnt)] == names
    assert [m.actuator(i).name for i in range(m.nu)] == names
    assert np.all(m.jnt_type == mujoco.mjtJoint.mjJNT_HINGE) and np.all(m.jnt_limited)
    limits = np.array([[float(j.find("limit").get(a)) for a in ("lower", "upper", "effort")] for j in revolute])
    np.testing.assert_array_equal(m.jnt_range, limits[:, :2])
    np.testing.assert_array_equal(c.joint_range, limits[:, :2])
    np.testing.assert_array_equal(m.actuator_forcerange[:, 1], limits[:, 2])
    np.testing.assert_array_equal(m.actuator_ctrlrange[:, 0], -limits[:, 2])
    np.testing.assert_array_equal(c.effort_limit, limits[:, 2])
    np.testing.assert_array_equal(m.actuator_gear[:, 0], 1.0)
    np.testing.assert_array_equal(m.dof_armature, np.full(7, cfg["joint_armature"]))
    np.testing.assert_allclose(m.key(arm.HOME_KEY).qpos, np.radians(cfg["home_deg"]), atol=1e-15)
    np.testing.assert_array_equal(c.home, m.key(arm.HOME_KEY).qpos)
    site = m.site(arm.EE_SITE)
    assert m.body(int(site.bodyid[0])).name == cfg["end_effector_link"]
    np.testing.assert_array_equal(site.pos, 0.0)
    # The energy check relies on C0 being the only joint-space dissipation; no contacts.
    assert np.all(m.dof_damping == 0.0) and np.all(m.dof_frictionloss == 0.0) and np.all(m.jnt_stiffness == 0.0)
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert m.opt.timestep == 0.001 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -9.81])
    assert c.base_link == cfg["base_link"] and c.end_effector_link == cfg["end_effector_link"]
    assert c.world_to_base is None and c.world_to_base_xyzw() == (0, 0, 0, 0, 0, 0, 1)
    ArmModel(model=m).update(c.home)
    Physics(model=m).step(np.zeros(7))


def test_link_masses_are_the_urdf_inertials(shipped):
    name, cfg, robot, urdf = shipped
    masses = [urdf.inertials[link][0] for link in robot.chain.link_names]
    np.testing.assert_array_equal(robot.chain.link_mass, masses)
    np.testing.assert_array_equal(robot.model.body_mass[[robot.model.body(n).id for n in robot.chain.link_names]],
                                  masses)
    total = {"panda": 16.062132, "iiwa14": 29.9 - 7.050378, "gen3": 6.4909}[name]
    assert robot.chain.total_mass == pytest.approx(total, abs=1e-9)


def test_fk_and_jacobian_equal_the_numpy_urdf_chain(shipped):
    """MuJoCo's ee_site pose and mj_jacSite against composed URDF origins/axes, 200 seeded q."""
    name, cfg, robot, urdf = shipped
    m = robot.model
    d = mujoco.MjData(m)
    site = m.site(arm.EE_SITE).id
    Jp, Jo = np.zeros((3, 7)), np.zeros((3, 7))
    for q in _random_q(robot, 200, seed=12):
        d.qpos[:] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, Jp, Jo, site)
        x, R = urdf.forward(q)
        np.testing.assert_allclose(d.site_xpos[site], x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d.site_xmat[site].reshape(3, 3), R, rtol=0, atol=1e-9)
        np.testing.assert_allclose(np.vstack((Jp, Jo)), urdf.jacobian(q), rtol=0, atol=1e-9)


def test_oracle_jacobian_equals_its_own_finite_differences(shipped):
    """The numpy chain is itself right: its Jacobian is the derivative of its FK."""
    name, cfg, robot, urdf = shipped
    h = 1e-6
    for q in _random_q(robot, 5, seed=3):
        J = urdf.jacobian(q)
        x, R = urdf.forward(q)
        for i in range(7):
            dq = np.zeros(7)
            dq[i] = h
            xp, Rp = urdf.forward(q + dq)
            xm, Rm = urdf.forward(q - dq)
            np.testing.assert_allclose((xp - xm) / (2 * h), J[:3, i], atol=1e-8)
            W = (Rp - Rm) / (2 * h) @ R.T          # skew(w) for a unit joint rate
            np.testing.assert_allclose((W[2, 1], W[0, 2], W[1, 0]), J[3:, i], atol=1e-8)


def test_gravity_equals_mj_inverse_and_the_urdf_masses(shipped):
    """ArmModel.g = inverse dynamics at rest (mj_inverse) = sum of -m Jp(com)^T g of the URDF."""
    name, cfg, robot, urdf = shipped
    model = ArmModel(model=robot.model)
    m = robot.model
    d = mujoco.MjData(m)
    for q in _random_q(robot, 100, seed=4):
        model.update(q)
        d.qpos[:], d.qvel[:], d.qacc[:] = q, 0.0, 0.0
        mujoco.mj_inverse(m, d)
        np.testing.assert_allclose(model.g, d.qfrc_inverse, rtol=0, atol=1e-10)
        np.testing.assert_allclose(model.g, urdf.gravity(q), rtol=0, atol=1e-9)
    assert np.abs(model.g).max() > 1.0


def test_inertia_matrix_equals_the_urdf_inertials(shipped):
    """H(q) from MuJoCo = sum of the URDF links' m Jp^T Jp + Jo^T R I R^T Jo + armature."""
    name, cfg, robot, urdf = shipped
    model = ArmModel(model=robot.model)
    for q in _random_q(robot, 50, seed=5):
        model.update(q)
        np.testing.assert_allclose(model.H, urdf.inertia(q, cfg["joint_armature"]), rtol=0, atol=1e-9)


def test_loads_and_steps_without_warnings(shipped):
    """Menagerie's model test: reset to every keyframe, step with random torques (within the
    limits) and with gravity compensation; no MuJoCo warning, nothing non-finite."""
    name, cfg, robot, urdf = shipped
    m = robot.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(6)
    g = np.zeros(m.nv)
    for k in range(m.nkey):
        mujoco.mj_resetDataKeyframe(m, d, k)
        for _ in range(500):
            d.ctrl[:] = rng.uniform(-1.0, 1.0, m.nu) * m.actuator_ctrlrange[:, 1]
            mujoco.mj_step(m, d)
        mujoco.mj_resetDataKeyframe(m, d, k)
        for _ in range(1000):
            mujoco.mj_forward(m, d)
            mujoco.mj_rne(m, d, 0, g)
            d.ctrl[:] = g - 0.5 * d.qvel
            mujoco.mj_step(m, d)
        np.testing.assert_allclose(d.qpos, m.key(k).qpos, atol=1e-6)
    assert all(w.number == 0 for w in d.warning)
    assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qacc))


def test_home_is_comfortable(shipped):
    """Home: >= 15 deg inside every limit, away from singularities, and holding it needs far
    less than the effort limits."""
    name, cfg, robot, urdf = shipped
    model = ArmModel(model=robot.model).update(robot.chain.home)
    lo, hi = robot.chain.joint_range.T
    assert np.all(np.minimum(robot.chain.home - lo, hi - robot.chain.home) > math.radians(15.0))
    assert np.linalg.svd(model.J, compute_uv=False)[-1] > 0.1
    assert np.all(np.abs(model.g) < 0.6 * robot.chain.effort_limit)


def test_arm_files_name_their_sources():
    """Every number's source is named: each URDF element with numbers carries a [tag] comment,
    every tag is defined in the header, and the README's table lists every arm."""
    readme = (description.arms_dir() / "README.md").read_text()
    for name in ARMS:
        cfg = description.arm_config(name)
        text = Path(cfg["description"]).read_text()
        header = text[:text.index("<robot")]
        defined = set(re.findall(r"^\s+\[(\w+)\]", header, re.M))
        used = set(re.findall(r"<!-- \[(\w+)\]", text))
        assert used and used <= defined, (name, used - defined)
        assert text.count("<inertial>  <!-- [") == len(ET.fromstring(text).findall("link/inertial"))
        assert text.count("\n  <!-- [") == len(ET.fromstring(text).findall("joint"))
        assert f"`{name}`" in readme and Path(cfg["description"]).name in readme


def test_reach_holds_every_reachable_position(shipped):
    """The reach sphere contains the hand at 2000 random q and is within 10 % of the farthest of
    them (a bound from the link lengths, not a fit: 0.914 m for the Panda, whose sampled reach
    from the shoulder is 0.858 m; Franka gives 855 mm)."""
    name, cfg, robot, urdf = shipped
    r = description.reach(robot)
    far = max(np.linalg.norm(urdf.forward(q)[0] - r.centre) for q in _random_q(robot, 2000, seed=8))
    assert far <= r.radius and far > 0.9 * r.radius
    assert r.contains(urdf.forward(robot.chain.home)[0])
    assert not r.contains(r.centre + (r.radius + 0.01, 0.0, 0.0))


# ---- the paper's arm through the same loader (its MJCF) ---------------------------------------
def _paper_mjcf():
    """The DH arm's MJCF with a body at DH frame 7 (a URDF's tool link) for end_effector_link."""
    spec = arm.build_spec(arm.load_description())
    site = spec.site(arm.EE_SITE)
    site.parent.add_body(name="ee_link", pos=site.pos.copy(), quat=site.quat.copy())
    return spec.to_xml()


def test_paper_arm_loads_from_its_mjcf_as_the_dh_model():
    """MJCF text through the loader = the DH model, to the 6 significant digits MuJoCo writes
    MJCF with (quaternions like 0.707107: ~1e-6 m at the hand; the exact check is the URDF's)."""
    desc = arm.load_description()
    robot = description.load(_paper_mjcf(), end_effector_link="ee_link")
    ref = ArmModel(desc)
    model = ArmModel(model=robot.model)
    assert robot.chain.joint_names == arm.JOINT_NAMES and robot.chain.base_link == arm.BASE_FRAME
    np.testing.assert_allclose(robot.chain.effort_limit, desc.effort_limit)
    np.testing.assert_allclose(robot.chain.armature, desc.armature)     # the MJCF's own armature
    np.testing.assert_allclose(robot.chain.home, desc.home, atol=1e-5)   # its "home" keyframe
    reach, dh_reach = description.reach(robot), arm.reach(desc)
    np.testing.assert_allclose(reach.centre, dh_reach.centre, atol=1e-6)
    assert reach.radius == pytest.approx(dh_reach.radius, abs=1e-5)
    np.testing.assert_allclose(robot.chain.joint_range, desc.joint_range, atol=1e-5)
    rng = np.random.default_rng(2)
    for _ in range(100):
        q = rng.uniform(-math.pi, math.pi, 7)
        model.update(q)
        ref.update(q)
        x, R = dh.forward(desc.dh, q)
        np.testing.assert_allclose(model.x, x, rtol=0, atol=1e-5)
        np.testing.assert_allclose(model.R, R, rtol=0, atol=1e-5)
        np.testing.assert_allclose(model.J, dh.jacobian(desc.dh, q), rtol=0, atol=1e-5)
        np.testing.assert_allclose(model.g, ref.g, rtol=0, atol=1e-4)
        np.testing.assert_allclose(model.H, ref.H, rtol=0, atol=1e-5)


def test_mjcf_file_loads_with_its_path(tmp_path):
    path = tmp_path / "paper_arm.xml"
    path.write_text(_paper_mjcf())
    robot = description.load(path=path, end_effector_link="ee_link")
    assert robot.chain.format == "mjcf" and robot.chain.source == str(path) and robot.model.nv == 7
    assert robot.chain.name == "vsd_arm"


def test_paper_arm_urdf_loads_as_the_dh_model():
    """The paper's arm as URDF (vsd_core.urdf, issue 14) through the URDF path of the loader."""
    urdf = pytest.importorskip("vsd_core.urdf")
    if not hasattr(urdf, "to_urdf"):
        pytest.skip("vsd_core.urdf has no to_urdf")
    desc = arm.load_description()
    robot = description.load(urdf.to_urdf(desc), base_link=arm.BASE_FRAME, end_effector_link="ee_link",
                             joint_armature=desc.armature)
    ref = ArmModel(desc)
    model = ArmModel(model=robot.model)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.uniform(-math.pi, math.pi, 7)
        model.update(q)
        ref.update(q)
        np.testing.assert_allclose(model.x, ref.x, rtol=0, atol=1e-9)
        np.testing.assert_allclose(model.J, ref.J, rtol=0, atol=1e-9)
        np.testing.assert_allclose(model.g, ref.g, rtol=0, atol=1e-9)


# ---- descriptions beyond the shipped files ------------------------------------------------------
PANDA = Path(description.arm_config("panda")["description"])


def _panda_text():
    return PANDA.read_text()


def _with_hand(text):
    """The Panda with a hand on link 8: two prismatic fingers and a fixed TCP (a branch)."""
    hand = """
  <joint name="hand_joint" type="fixed"><parent link="panda_link8"/><child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/></joint>
  <link name="hand"><inertial><origin xyz="-0.01 0 0.03"/><mass value="0.73"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/></inertial>
    <visual><geometry><mesh filename="package://franka_description/meshes/visual/hand.dae"/></geometry></visual>
  </link>
  <joint name="finger_left" type="prismatic"><parent link="hand"/><child link="left"/><origin xyz="0 0 0.0584"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="100" velocity="0.2"/></joint>
  <link name="left"><inertial><mass value="0.015"/>
    <inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="finger_right" type="prismatic"><parent link="hand"/><child link="right"/><origin xyz="0 0 0.0584"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="100" velocity="0.2"/>
    <mimic joint="finger_left"/></joint>
  <link name="right"><inertial><mass value="0.015"/>
    <inertia ixx="2e-6" ixy="0" ixz="0" iyy="2e-6" iyz="0" izz="1e-6"/></inertial></link>
  <joint name="tcp_joint" type="fixed"><parent link="hand"/><child link="tcp"/><origin xyz="0 0 0.1034"/></joint>
  <link name="tcp"/>
</robot>"""
    return text.replace("</robot>", hand)


def test_a_gripper_below_the_chain_is_rigid_and_its_mass_is_carried():
    text = _with_hand(_panda_text())
    with pytest.raises(ValueError, match=r"branches at link 'hand' into \['left', 'right', 'tcp'\]"):
        description.load(text)
    robot = description.load(text, end_effector_link="tcp")
    m = robot.model
    assert m.nv == 7 and robot.chain.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert robot.chain.end_effector_link == "tcp"
    assert robot.chain.link_mass[-1] == pytest.approx(0.735522 + 0.73 + 0.03)
    assert m.neq == 0 and m.nmesh == 0
    plain = description.load(_panda_text())
    d, d0 = mujoco.MjData(m), mujoco.MjData(plain.model)
    q = np.radians([10, -40, 5, -120, 15, 100, 30])
    d.qpos[:], d0.qpos[:] = q, q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_kinematics(plain.model, d0)
    flange = d0.site_xmat[0].reshape(3, 3)
    np.testing.assert_allclose(d.site_xpos[0], d0.site_xpos[0] + flange @ [0, 0, 0.1034], atol=1e-12)


PEDESTAL = (  # world -> pedestal -> panda_link0, each offset and rotated, the pedestal with a mass
    '<link name="world"/>\n'
    '  <joint name="to_pedestal" type="fixed"><parent link="world"/><child link="pedestal"/>'
    '<origin xyz="0.4 -0.3 0.2" rpy="0.3 -0.2 0.9"/></joint>\n'
    '  <link name="pedestal"><inertial><mass value="20"/><origin xyz="0 0 0.1"/>'
    '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
    '  <joint name="mount" type="fixed"><parent link="pedestal"/><child link="panda_link0"/>'
    '<origin xyz="0.05 0.1 0.6" rpy="-0.4 0.25 1.2"/></joint>\n'
    '  <link name="panda_link0">')


@pytest.mark.parametrize("base_link", ["panda_link0", None])
def test_a_base_below_offset_links_composes_every_offset(tmp_path, base_link):
    """world -> pedestal -> panda_link0, each fixed joint with an offset and a rotation of its
    own (issue 26): world_to_base is the pose of the base composed through every link above it
    (the numpy reading of the URDF, never MuJoCo), and the base's TF tree (ArmFrames: world ->
    base, the fixed links below it, the joints) puts every link where that reading and MuJoCo's
    own compile of the raw URDF do, at random q. Without base_link the base is the pedestal
    (the root link below the world) and panda_link0 a fixed link below it."""
    from vsd_core import quaternion, urdf
    from vsd_core.frames import ArmFrames
    text = _panda_text().replace('<link name="panda_link0">', PEDESTAL, 1)
    path = tmp_path / "pedestal.urdf"
    path.write_text(text)
    robot = description.load(text, base_link=base_link)
    base = base_link or "pedestal"
    assert robot.chain.base_link == base
    chain = UrdfChain(path, "world", "panda_link8")
    reading = {link: T for link, T, _ in chain.frames(np.zeros(7))}
    pos, quat = robot.chain.world_to_base
    np.testing.assert_allclose(pos, reading[base][:3, 3], atol=1e-12)
    np.testing.assert_allclose(quaternion.to_matrix(quat), reading[base][:3, :3], atol=1e-12)

    spec = mujoco.MjSpec.from_string(text)
    spec.compiler.fusestatic = False
    raw = spec.compile()
    d = mujoco.MjData(raw)
    frames = ArmFrames(robot.model, robot.chain.world_to_base_xyzw(), base)
    rng = np.random.default_rng(26)
    for _ in range(5):
        q = rng.uniform(robot.chain.joint_range[:, 0], robot.chain.joint_range[:, 1])
        d.qpos[:] = 0.0
        for name, v in zip(robot.chain.joint_names, q):
            d.qpos[raw.jnt_qposadr[raw.joint(name).id]] = v
        mujoco.mj_kinematics(raw, d)
        world = {urdf.WORLD_FRAME: np.eye(4)}
        left = frames.transforms(q)
        while left:
            ready = [tr for tr in left if tr[0] in world]
            assert ready, [tr[:2] for tr in left]
            for parent, child, t, xi in ready:
                T = np.eye(4)
                T[:3, :3], T[:3, 3] = quaternion.to_matrix(xi), t
                world[child] = world[parent] @ T
            left = [tr for tr in left if tr[1] not in world]
        expected = {link: T for link, T, _ in chain.frames(q)}
        for link in ["panda_link0", *robot.chain.link_names]:
            np.testing.assert_allclose(world[link], expected[link], atol=1e-9, err_msg=link)
            body = raw.body(link).id
            np.testing.assert_allclose(world[link][:3, 3], d.xpos[body], atol=1e-9, err_msg=link)
            np.testing.assert_allclose(world[link][:3, :3], d.xmat[body].reshape(3, 3), atol=1e-9,
                                       err_msg=link)


def test_a_fixed_world_joint_is_world_to_base_and_base_is_the_model_frame():
    """URDF world -> base fixed joint: reported as world_to_base; the model's frame stays
    base_link (same FK as without it) and gravity is turned into base_link."""
    text = _panda_text().replace(
        '<link name="panda_link0">',
        '<link name="world"/>\n  <joint name="mount" type="fixed"><parent link="world"/><child link="panda_link0"/>'
        '<origin xyz="0.5 -0.2 0.8" rpy="1.5707963267948966 0 0"/></joint>\n  <link name="panda_link0">')
    robot = description.load(text)
    plain = description.load(_panda_text())
    assert robot.chain.base_link == "panda_link0"
    pos, quat = robot.chain.world_to_base
    np.testing.assert_allclose(pos, [0.5, -0.2, 0.8], atol=1e-12)
    np.testing.assert_allclose(quat, [math.sqrt(0.5), math.sqrt(0.5), 0, 0], atol=1e-12)
    np.testing.assert_allclose(robot.chain.world_to_base_xyzw(),
                               [0.5, -0.2, 0.8, math.sqrt(0.5), 0, 0, math.sqrt(0.5)], atol=1e-12)
    np.testing.assert_allclose(robot.model.opt.gravity, [0.0, -9.81, 0.0], atol=1e-12)   # wall mount
    a, b = ArmModel(model=robot.model), ArmModel(model=plain.model)
    q = np.radians([10, -40, 5, -120, 15, 100, 30])
    a.update(q)
    b.update(q)
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)
    np.testing.assert_allclose(a.J, b.J, atol=1e-12)
    assert np.abs(a.g - b.g).max() > 1.0          # the wall-mounted arm hangs differently


def test_mjcf_actuators_damping_and_home_are_replaced_by_the_contract():
    """An MJCF with position servos, joint damping, gravity compensation, fluid density, gravity
    switched off, a home keyframe and a table: the chain keeps its range, armature and home; the
    servos become torque motors with their force limits, the passive forces and options go."""
    spec = arm.build_spec(arm.load_description())
    for act in list(spec.actuators):
        spec.delete(act)
    for j in spec.joints:
        j.damping = [2.0, 0.0, 0.0]
        act = spec.add_actuator(name="servo_" + j.name, target=j.name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_position(kp=100.0, kv=10.0)
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-33.0, 33.0]
    spec.worldbody.add_body(name="table").add_geom(size=[0.5, 0.5, 0.02], type=mujoco.mjtGeom.mjGEOM_BOX)
    spec.body("link3").gravcomp = 1.0
    spec.option.density = 1.2
    spec.option.disableflags = int(mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    robot = description.load(spec.to_xml(), base_link="base_link", end_effector_link="link7")
    m = robot.model
    assert np.all(m.body_gravcomp == 0.0) and m.opt.density == 0.0 and m.opt.disableflags == 0
    assert [m.actuator(i).name for i in range(m.nu)] == list(arm.JOINT_NAMES)
    np.testing.assert_array_equal(robot.chain.effort_limit, 33.0)
    np.testing.assert_array_equal(m.actuator_biastype, mujoco.mjtBias.mjBIAS_NONE)
    assert np.all(m.dof_damping == 0.0) and m.nbody == 9 and m.nkey == 1
    np.testing.assert_allclose(robot.chain.home, arm.load_description().home, atol=1e-5)   # 6 digits of MJCF


def test_urdf_meshes_are_dropped():
    text = _panda_text().replace(
        '<link name="panda_link1">',
        '<link name="panda_link1">\n'
        '    <visual><geometry><mesh filename="package://x/meshes/link1.dae"/></geometry></visual>'
        '\n    <collision><geometry><mesh filename="package://x/meshes/link1.stl"/></geometry></collision>')
    assert description.load(text).model.nmesh == 0


def test_armature_and_home_arguments():
    robot = description.load(_panda_text(), joint_armature=[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
                             home=np.radians([0, -45, 0, -135, 0, 90, 45]))
    np.testing.assert_allclose(robot.model.dof_armature, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7])
    np.testing.assert_allclose(description.load(_panda_text(), joint_armature=0.02).chain.armature, 0.02)
    default = description.load(_panda_text())
    np.testing.assert_array_equal(default.chain.armature, description.DEFAULT_ARMATURE)
    lo, hi = default.chain.joint_range.T
    np.testing.assert_array_equal(default.chain.home, np.clip(0.0, lo, hi))


def test_from_parameters_follows_the_ros_conventions():
    assert description.from_parameters({}) is None
    assert description.from_parameters({"arm": "", "robot_description": "", "joint_armature": []}) is None
    robot = description.from_parameters({"arm": "panda", "joint_armature": [0.2]})
    np.testing.assert_array_equal(robot.chain.armature, 0.2)
    np.testing.assert_allclose(robot.chain.home, np.radians([0, -45, 0, -135, 0, 90, 45]))
    text = description.from_parameters({"robot_description": _panda_text(), "end_effector_link": "panda_link7"})
    assert text.chain.end_effector_link == "panda_link7" and text.chain.source == "<robot_description>"
    path = description.from_parameters({"robot_description_file": str(PANDA)})
    assert path.chain.source == str(PANDA)
    with pytest.raises(ValueError, match="only one of"):
        description.from_parameters({"arm": "panda", "robot_description_file": str(PANDA)})
    with pytest.raises(ValueError, match="need a robot description"):
        description.from_parameters({"base_link": "panda_link0"})
    with pytest.raises(ValueError, match="unknown arm 'ur5'.*'gen3', 'iiwa14', 'panda'"):
        description.from_parameters({"arm": "ur5"})


# ---- bad descriptions: one ValueError that names the problem ------------------------------------
def _edit_joint(text, joint, old, new):
    start = text.index(f'<joint name="{joint}"')
    end = text.index("</joint>", start)
    block = text[start:end]
    assert old in block
    return text[:start] + block.replace(old, new) + text[end:]


PANDA_J3_LIMIT = '<limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.175"/>'


def _joint3(old, new):
    """An edit of the Panda URDF's joint 3."""
    return lambda text: _edit_joint(text, "panda_joint3", old, new)


BAD_URDF = {
    "no position limits": (_joint3(PANDA_J3_LIMIT, '<limit effort="87" velocity="2.175"/>'),
                           r"joint 'panda_joint3' has no position limits"),
    "no effort limit": (_joint3(PANDA_J3_LIMIT, '<limit lower="-2.8973" upper="2.8973" velocity="2.175"/>'),
                        r"joint 'panda_joint3' has no effort limit"),
    "no limit": (_joint3(PANDA_J3_LIMIT, ""), r"joint 'panda_joint3' has no <limit>"),
    "zero effort": (_joint3('effort="87"', 'effort="0"'), r"'panda_joint3' has effort limit 0.0"),
    "inverted limits": (_joint3('lower="-2.8973" upper="2.8973"', 'lower="1" upper="-1"'),
                        r"'panda_joint3' has position limits \[1.0, -1.0\]"),
    "continuous": (_joint3('type="revolute"', 'type="continuous"'), r"joint 'panda_joint3' is continuous"),
    "prismatic": (_joint3('type="revolute"', 'type="prismatic"'), r"joint 'panda_joint3' is prismatic"),
    "planar": (_joint3('type="revolute"', 'type="planar"'), r"joint 'panda_joint3' is planar"),
    "mimic": (_joint3(PANDA_J3_LIMIT, PANDA_J3_LIMIT + '<mimic joint="panda_joint2"/>'),
              r"joint 'panda_joint3' mimics joint 'panda_joint2'"),
    "malformed XML": (lambda t: t[:len(t) // 2], r"not well-formed XML"),
    "not a robot": (lambda t: "<sdf version='1.9'><model name='x'/></sdf>", r"root element is <sdf>"),
    "empty": (lambda t: "  ", r"robot description is empty"),
    "a file name": (lambda t: "config/arms/panda.urdf",
                    r"not XML \(it starts 'config/arms/panda.urdf'\); a file name goes in robot_description_file"),
}


@pytest.mark.parametrize("case", sorted(BAD_URDF))
def test_bad_urdf_raises_one_clear_error(case):
    edit, message = BAD_URDF[case]
    with pytest.raises(ValueError, match=message):
        description.load(edit(_panda_text()))


@pytest.mark.parametrize("links, message", [
    (("nope", None), r"no link 'nope' \(base_link\); links: \['panda_link0'"),
    ((None, "gripper"), r"no link 'gripper' \(end_effector_link\)"),
    (("panda_link5", "panda_link2"), r"no chain from 'panda_link5' to 'panda_link2'"),
    ((None, "panda_link5"), r"has 5 joints \['panda_joint1', .*'panda_joint5'\]; at least 6"),
    (("panda_link2", None), r"from 'panda_link2' to 'panda_link8' has 5 joints"),
    (("world", None), r"base_link 'world' is the description's world"),
])
def test_bad_chain_raises_one_clear_error(links, message):
    with pytest.raises(ValueError, match=message):
        description.load(_panda_text(), base_link=links[0], end_effector_link=links[1])


def test_a_chain_that_starts_mid_arm_makes_the_joints_above_it_rigid():
    robot = description.load(_with_hand(_panda_text()), base_link="panda_link1", end_effector_link="tcp")
    assert robot.chain.joint_names == tuple(f"panda_joint{i}" for i in range(2, 8)) and robot.model.nv == 6
    pos, _ = robot.chain.world_to_base
    np.testing.assert_allclose(pos, [0.0, 0.0, 0.333], atol=1e-12)
    ArmModel(model=robot.model).update(robot.chain.home)
    Physics(model=robot.model).step(np.zeros(6))
    with pytest.raises(ValueError, match=r"joint 'finger_left' is prismatic"):
        description.load(_with_hand(_panda_text()), base_link="panda_link0", end_effector_link="left")


def test_missing_file_and_both_or_neither_source():
    with pytest.raises(ValueError, match=r"robot description file '/nonexistent/arm.urdf' does not exist"):
        description.load(path="/nonexistent/arm.urdf")
    with pytest.raises(ValueError, match="either as text or as a file"):
        description.load(_panda_text(), path=PANDA)
    with pytest.raises(ValueError, match="either as text or as a file"):
        description.load()
    with pytest.raises(ValueError, match=r"unknown arm"):
        description.load_arm("nope")


@pytest.mark.parametrize("kwargs, message", [
    (dict(joint_armature=[0.1, 0.2]), r"joint_armature must be one number or 7 numbers \(one per joint\), got 2"),
    (dict(joint_armature=-0.1), r"joint_armature must be >= 0"),
    (dict(joint_armature=[math.nan]), r"joint_armature contains NaN"),
    (dict(joint_armature="x"), r"joint_armature must be one number or 7 numbers"),
    (dict(home=[0.0] * 6), r"home must be 7 finite joint angles"),
    (dict(home=[0.0] * 7), r"home \[.*\] rad is outside the joint limits"),
    (dict(timestep=0.0), r"timestep must be > 0"),
    (dict(integrator="rk5"), r"integrator must be one of"),
    (dict(gravity=(0, 0)), r"gravity must be 3 finite numbers"),
])
def test_bad_arguments_raise_one_clear_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        description.load(_panda_text(), **kwargs)


def _mjcf_case(edit):
    spec = arm.build_spec(arm.load_description())
    edit(spec)
    return spec.to_xml()


def _drop_actuator(spec, name):
    spec.delete(spec.actuator(name))
    for key in list(spec.keys):     # its ctrl no longer fits
        spec.delete(key)


def _set(obj, **attrs):
    for k, v in attrs.items():
        setattr(obj, k, v)


BALL, SLIDE = mujoco.mjtJoint.mjJNT_BALL, mujoco.mjtJoint.mjJNT_SLIDE
BAD_MJCF = {
    "slide": (lambda s: _set(s.joint("joint3"), type=SLIDE), r"joint 'joint3' is prismatic \(slide\)"),
    "ball": (lambda s: (_drop_actuator(s, "joint3"),
                        _set(s.joint("joint3"), type=BALL, limited=mujoco.mjtLimited.mjLIMITED_FALSE)),
             r"joint 'joint3' is a ball joint"),
    "unlimited": (lambda s: _set(s.joint("joint3"), limited=mujoco.mjtLimited.mjLIMITED_FALSE),
                  r"joint 'joint3' is continuous \(no position limits\)"),
    "coupled": (lambda s: s.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1="joint3", name2="joint2",
                                         objtype=mujoco.mjtObj.mjOBJ_JOINT),
                r"joint 'joint2' is coupled to joint 'joint3' by an equality constraint \(mimic\)"),
    "no effort": (lambda s: _drop_actuator(s, "joint3"), r"joint 'joint3' has no effort limit"),
    "unnamed": (lambda s: (_drop_actuator(s, "joint3"), _set(s.joint("joint3"), name="")),
                r"link 'link3' has a joint without a name"),
    "two roots": (lambda s: s.worldbody.add_body(name="table"),
                  r"2 root links \['base_link', 'table'\]: set base_link"),
}


@pytest.mark.parametrize("case", sorted(BAD_MJCF))
def test_bad_mjcf_raises_one_clear_error(case):
    edit, message = BAD_MJCF[case]
    with pytest.raises(ValueError, match=message):
        description.load(_mjcf_case(edit), end_effector_link="link7")


def test_a_description_mujoco_cannot_compile_says_so():
    text = _edit_joint(_panda_text(), "panda_joint3", 'type="revolute"', 'type="floating"')
    with pytest.raises(ValueError, match=r"MuJoCo cannot compile the robot description: .*free joint"):
        description.load(text)
