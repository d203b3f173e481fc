# Gain study of the gen3 (vsd_study): the paper's Fig. 2 move by the demo's rule for the shipped
# arms (vsd_bringup/arm_runs.py: from the arm's home pose, +0.1 m x, +0.2 m z, the hand turned
# -55 deg about the base y axis), the same six dimensions as config/study_fig2.yaml. The committed
# result: docs/study/gen3/; its recommended gains are config/arms/gen3.yaml's `controller`.
name: gen3
arm: gen3                       # config/arms/gen3.yaml (its URDF, links, armature, home)
scenarios:
  - name: gen3_fig2
    start: {position: [0.45666519, 0.0013501, 0.433724314], orientation_zxy_deg: [90.0, 90.0, 0.0]}   # home
    setpoints:
      - {t: 0.0, position: [0.55666519, 0.0013501, 0.633724314], orientation_zxy_deg: [90.0, 35.0, 0.0]}
duration: 4.0
base: vsd.yaml
# Stated here (not taken from the arm file) so that new recommended gains there keep this
# table's trial keys; every one of them is varied below anyway.
gains: {kp: 100.0, cp: 20.0, ko: 4.0, co: 1.0, c0: 0.5}
parameters:
  omega_p: {range: [2.0, 10.0], scale: log}      # rad/s, sqrt(kp / m_p)
  omega_o: {range: [2.0, 10.0], scale: log}      # rad/s, sqrt(ko / I_o)
  zeta_p: {range: [0.05, 2.0], scale: log}
  zeta_o: {range: [0.05, 2.0], scale: log}
  c0: {range: [0.05, 2.0], scale: log}           # N m s per joint
  self_motion_deg: {range: [-90.0, 90.0]}     # deg of joint-space arc along the null space of J (not S-R-S: vsd_study/start.py)
sampler: {kind: lhs, trials: 120, seed: 13}
metrics: [settling_time, overshoot, final_error, peak_torque, saturation, energy]
analysis:
  threshold_pct: 1.0
