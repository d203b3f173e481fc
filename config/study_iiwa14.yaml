# Gain study of the iiwa14 (vsd_study): the paper's Fig. 2 move by the demo's rule for the shipped
# arms (vsd_bringup/arm_runs.py: from the arm's home pose, +0.1 m x, +0.2 m z, the hand turned
# -55 deg about the base y axis), the same six dimensions as config/study_fig2.yaml. The committed
# result: docs/study/iiwa14/; its recommended gains are config/arms/iiwa14.yaml's `controller`.
name: iiwa14
arm: iiwa14                       # config/arms/iiwa14.yaml (its URDF, links, armature, home)
scenarios:
  - name: iiwa14_fig2
    start: {position: [0.61, 0.0, 0.59773067], orientation_zxy_deg: [0.0, 0.0, 180.0]}   # home
    setpoints:
      - {t: 0.0, position: [0.71, 0.0, 0.79773067], orientation_zxy_deg: [0.0, 0.0, 125.0]}
duration: 3.0
base: vsd.yaml
# Stated here (not taken from the arm file) so that new recommended gains there keep this
# table's trial keys; every one of them is varied below anyway.
gains: {kp: 400.0, cp: 40.0, ko: 40.0, co: 4.0, c0: 0.5}
parameters:
  omega_p: {range: [3.0, 30.0], scale: log}      # rad/s, sqrt(kp / m_p)
  omega_o: {range: [3.0, 30.0], scale: log}      # rad/s, sqrt(ko / I_o)
  zeta_p: {range: [0.05, 2.0], scale: log}
  zeta_o: {range: [0.05, 2.0], scale: log}
  c0: {range: [0.05, 2.0], scale: log}           # N m s per joint
  self_motion_deg: {range: [-60.0, 90.0]}     # deg: the elbow about the shoulder-wrist line (S-R-S); the joint ranges stop it near 98
sampler: {kind: lhs, trials: 150, seed: 13}
metrics: [settling_time, overshoot, final_error, peak_torque, saturation, energy]
analysis:
  threshold_pct: 1.0
