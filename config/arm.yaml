# The paper's 7-DOF arm (Table 1) as one description: vsd_core.arm.load_description()
# reads this file and vsd_core.arm.build_model() turns it into the MuJoCo model.
# Lengths in m, angles in deg, masses in kg, inertias in kg m^2, torques in N m.
# Poses are the end-effector frame (DH frame 7, site "ee_site") in "base_link" (z up).

# Standard DH (Table 1): frame i = frame i-1 * Rz(q_i + theta_offset) Tz(d) Tx(a) Rx(alpha).
# d1 = 0.2 (shoulder height), l1 = l2 = 0.3 (upper arm, forearm), l3 = 0.155 (hand).
# At q = 0 the arm is stretched horizontally along -y at shoulder height.
dh:
  - {theta_offset_deg:  90.0, d: 0.2,   a: 0.0,   alpha_deg:  90.0}  # joint1, d1
  - {theta_offset_deg: -90.0, d: 0.0,   a: 0.0,   alpha_deg:  90.0}  # joint2
  - {theta_offset_deg:  90.0, d: 0.3,   a: 0.0,   alpha_deg: -90.0}  # joint3, l1
  - {theta_offset_deg:   0.0, d: 0.0,   a: 0.0,   alpha_deg:  90.0}  # joint4 (elbow)
  - {theta_offset_deg:   0.0, d: 0.3,   a: 0.0,   alpha_deg: -90.0}  # joint5, l2
  - {theta_offset_deg: -90.0, d: 0.0,   a: 0.0,   alpha_deg: -90.0}  # joint6
  - {theta_offset_deg:   0.0, d: 0.0,   a: 0.155, alpha_deg:   0.0}  # joint7, l3

# Link i is the body moved by joint i. Its frame is DH frame i-1 turned by
# q_i + theta_offset about z_(i-1); the link runs from its origin to (a_i, 0, d_i).
# The paper gives no masses: these are human-arm-like (total 5.8 kg, an adult arm is
# ~4-5 kg plus a shoulder housing). Each link is a solid capsule of the given radius
# along its segment (a sphere where the segment is empty), and "inertia" holds that
# capsule's principal moments about its centre of mass, in link-frame axes:
#   cylinder part m_c = m V_c / V, hemispheres m_s = m - m_c,
#   axial = m_c r^2/2 + 2 m_s r^2/5,
#   transverse = m_c (L^2/12 + r^2/4) + m_s (2 r^2/5 + L^2/4 + 3 L r/8).
# The radius also sizes the visual geom (no collisions: the model has no contacts).
links:
  - {mass: 0.5, com: [0.0, 0.0, 0.1],    inertia: [2.9095e-03, 2.9095e-03, 3.8316e-04], radius: 0.04}   # shoulder column, L = 0.2
  - {mass: 0.5, com: [0.0, 0.0, 0.0],    inertia: [5.0000e-04, 5.0000e-04, 5.0000e-04], radius: 0.05}   # shoulder housing (sphere)
  - {mass: 2.0, com: [0.0, 0.0, 0.15],   inertia: [2.2801e-02, 2.2801e-02, 1.9575e-03], radius: 0.045}  # upper arm, L = 0.3
  - {mass: 0.5, com: [0.0, 0.0, 0.0],    inertia: [3.2000e-04, 3.2000e-04, 3.2000e-04], radius: 0.04}   # elbow (sphere)
  - {mass: 1.5, com: [0.0, 0.0, 0.15],   inertia: [1.5570e-02, 1.5570e-02, 8.9401e-04], radius: 0.035}  # forearm, L = 0.3
  - {mass: 0.3, com: [0.0, 0.0, 0.0],    inertia: [1.4700e-04, 1.4700e-04, 1.4700e-04], radius: 0.035}  # wrist (sphere)
  - {mass: 0.5, com: [0.0775, 0.0, 0.0], inertia: [2.1577e-04, 1.7169e-03, 1.7169e-03], radius: 0.03}   # hand, L = 0.155 along x

# Per joint: range (deg), effort limit (N m) and rotor inertia "armature" (kg m^2).
# No passive damping, stiffness or friction: the law's C0 is the only joint-space
# dissipation, which the energy check dE/dt = -D relies on.
# The armature (a geared motor's reflected rotor inertia) keeps the stiff task-space
# spring stable with the 1 ms explicit torque loop: without it the light wrist links
# (1e-4 kg m^2) make the loop diverge within 0.2 s.
# Ranges are generous (a human arm's, widened) so that they never act in the paper's
# experiments: the Fig. 2 move uses q in [-27, 139] deg. Effort limits are 2x to 33x the
# peaks of the Fig. 2 move with the default gains, (12, 40, 12, 3, 7, 29, 12) N m, and
# more than 3x the largest static gravity torque anywhere (16 N m at joint2, arm stretched).
joints:
  - {range_deg: [-180.0, 180.0], effort_limit: 150.0, armature: 0.05}  # joint1, shoulder yaw
  - {range_deg: [-180.0, 180.0], effort_limit: 150.0, armature: 0.05}  # joint2, shoulder pitch
  - {range_deg: [-180.0, 180.0], effort_limit: 100.0, armature: 0.05}  # joint3, upper-arm roll
  - {range_deg: [-160.0, 160.0], effort_limit: 100.0, armature: 0.05}  # joint4, elbow
  - {range_deg: [-180.0, 180.0], effort_limit: 60.0,  armature: 0.05}  # joint5, forearm roll
  - {range_deg: [-160.0, 160.0], effort_limit: 60.0,  armature: 0.05}  # joint6, wrist
  - {range_deg: [-180.0, 180.0], effort_limit: 60.0,  armature: 0.05}  # joint7, hand

# "home" keyframe (deg): elbow bent, hand in front of the body below the shoulder.
home_deg: [0.0, 30.0, 0.0, 60.0, 0.0, 0.0, 0.0]

gravity: [0.0, 0.0, -9.81]  # m/s^2, base_link z is up
timestep: 0.001             # s, the 1 kHz control and simulation period
integrator: implicitfast    # MuJoCo integrator (stable with the armature above)
