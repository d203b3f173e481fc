# Scenario of the paper's Fig. 4/5 (Sec. 4.2, 2): four set-points switched at 0, 6, 12 and 18 s
# whose ZYX pitch approaches (85 deg) and then crosses 90 deg. Run once as it is (quaternion
# error) and once with controller.orientation_error = euler_zyx, same gains, same set-points.
# On top of vsd.yaml: --params-file config/vsd.yaml --params-file config/fig4_5.yaml
#
# Set-points, ZYX (yaw, pitch, roll) deg = the ZXY (a, b, c) below, since Rz(y) Ry(p) = Rz(y) Rx(0) Ry(p):
#   t =  0 s: (0.35, -0.31, 0.30) m, ZYX (  90,  30, 0)
#   t =  6 s: (0.30, -0.35, 0.25) m, ZYX (  90,  60, 0)
#   t = 12 s: (0.35, -0.30, 0.35) m, ZYX (  90,  85, 0)   next to the singularity
#   t = 18 s: (0.30, -0.32, 0.30) m, ZYX (-160, 120, 0)   = ZYX (20, 60, 180): pitch crosses
#             90 deg on the way, and the hand's rotation from base_link passes 180 deg, so the
#             quaternion's scalar part crosses zero (the paper's Fig. 5(a)).
sim:
  ros__parameters:
    initial_state: pose                              # the Fig. 2 target
    initial_position: [0.35, -0.31, 0.3]
    initial_orientation_zxy_deg: [90.0, 25.0, 0.0]

controller:
  ros__parameters:
    orientation_error: quaternion
    wait_for_setpoint: true

goal:
  ros__parameters:
    sequence_times: [0.0, 6.0, 12.0, 18.0]
    sequence_positions: [0.35, -0.31, 0.30,
                         0.30, -0.35, 0.25,
                         0.35, -0.30, 0.35,
                         0.30, -0.32, 0.30]
    sequence_orientations_zxy_deg: [90.0, 0.0, 30.0,
                                    90.0, 0.0, 60.0,
                                    90.0, 0.0, 85.0,
                                    -160.0, 0.0, 120.0]
