# Scenario of the paper's Fig. 2/3 (Sec. 4.2, 1): one set-point, quaternion error. Used on top of
# vsd.yaml: --params-file config/vsd.yaml --params-file config/fig2.yaml
# Poses in base_link; orientations as the paper's ZXY angles R = Rz(a) Rx(b) Ry(c), deg.
sim:
  ros__parameters:
    initial_state: pose
    initial_position: [0.25, -0.31, 0.1]          # m
    initial_orientation_zxy_deg: [90.0, -30.0, 0.0]

controller:
  ros__parameters:
    orientation_error: quaternion
    wait_for_setpoint: true     # the sim starts with the set-point in place: deterministic runs

goal:
  ros__parameters:
    sequence_times: [0.0]                         # s, sim time
    sequence_positions: [0.35, -0.31, 0.3]        # m
    sequence_orientations_zxy_deg: [90.0, 25.0, 0.0]
