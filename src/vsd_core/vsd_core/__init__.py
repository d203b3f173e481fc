"""vsd_core: the ROS-free mathematics of the vsd project.

Modules (import the one you need; nothing heavy is loaded here):
``arm`` (description and MuJoCo model), ``quaternion`` (``[w, x, y, z]``),
``euler`` (ZXY, ZYX), ``kinematics`` (``ArmModel``: pose, Jacobians, g(q), H(q), IK),
``physics`` (``Physics`` stepper), ``dh`` (numpy DH oracle for tests).
"""
