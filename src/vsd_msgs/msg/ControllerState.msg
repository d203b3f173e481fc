# State of the virtual spring-damper controller for one joint state it answered.
# Frames: every vector and pose is expressed in the arm's base frame (header.frame_id,
# "base_link") unless its comment says otherwise. Units: SI (m, rad, s, N m, J, W).
# Quaternion convention of the fields below: geometry_msgs order (x, y, z, w).

std_msgs/Header header            # stamp = stamp of the sensor_msgs/JointState answered (sim time); frame_id = base_link

string ORIENTATION_ERROR_QUATERNION = "quaternion"   # Eq. (14): e_o = 2 eta~ eps~
string ORIENTATION_ERROR_EULER_ZYX = "euler_zyx"     # Sec. 4.2 baseline: ZYX Euler angle error
string orientation_error          # which orientation error drives the torque (one of the constants above)
bool setpoint_active              # false while the controller holds the pose it found at start-up (no set-point yet)

geometry_msgs/Pose pose           # end-effector pose x(q), xi(q) (DH frame 7) in base_link; m, unit quaternion
geometry_msgs/Pose setpoint       # desired pose x_d, xi_d in base_link; m, unit quaternion
geometry_msgs/Twist velocity      # linear: xdot = Jp qdot (m/s); angular: w = Jo qdot (rad/s); base_link

geometry_msgs/Vector3 e_p         # position error e_p = x - x_d, base_link, m (Eq. 16)
float64 eta_tilde                 # scalar part of the quaternion error xi~ = xi_d^* xi, Eq. (10)/(11), unitless
geometry_msgs/Vector3 eps_tilde   # vector part of xi~, expressed in the DESIRED frame, unitless (Eq. 11)
geometry_msgs/Vector3 e_o         # orientation error 2 eta~ eps~ rotated into base_link (R_d e_o), unitless = sin(theta~) u~ (Eq. 14/15)
float64 orientation_error_angle   # theta~ = angle of R_d^T R in [0, pi], rad

geometry_msgs/Vector3 euler_zxy   # current orientation as intrinsic ZXY angles R = Rz(x) Rx(y) Ry(z), rad (the paper's pose notation, Fig. 3)
geometry_msgs/Vector3 euler_zyx   # current orientation as intrinsic ZYX angles R = Rz(x) Ry(y) Rx(z): x = yaw, y = pitch, z = roll, rad (Fig. 4)
geometry_msgs/Vector3 e_phi       # ZYX Euler error wrap(phi - phi_d) as (yaw, pitch, roll), rad (the baseline's error; computed in both modes)
float64 jacobian_condition        # condition number of the analytical Jacobian Ja = T(phi)^-1 Jo (euler_zyx mode; 0 in quaternion mode)

float64 energy                    # E = kinetic + position_potential + orientation_potential, J (corrected Eq. 28)
float64 kinetic_energy            # 1/2 qdot^T H(q) qdot, J
float64 position_potential        # 1/2 kp |e_p|^2, J
float64 orientation_potential     # J: quaternion law 2 ko (1 - eta~^2) (its gradient is Jo^T ko e_o); euler_zyx 1/2 ko |e_phi|^2
float64 orientation_potential_paper  # 1/2 ko (1 - eta~^2), J (as printed in Eq. 28; kept for comparison)
float64 dissipation               # D = qdot^T C0 qdot + cp |xdot|^2 + co |w|^2 = -dE/dt, W (Eq. 25b)

# Joint torques, N m, in joint order joint1..joint7 (tau = sum of the terms, before saturation).
float64[] tau                     # commanded torque after saturation to the effort limits
float64[] tau_position            # -Jp^T (cp xdot + kp e_p)
float64[] tau_orientation         # -Jo^T (co w + ko e_o)   (or the Euler baseline's -Ja^T (co phidot + ko e_phi))
float64[] tau_damping             # -C0 qdot
float64[] tau_gravity             # g(q) (zero when gravity compensation is off)
float64[] tau_posture             # null-space posture term (zero unless enabled)
bool saturated                    # true when any joint torque was clipped to its effort limit
