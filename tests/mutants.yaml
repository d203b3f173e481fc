# Planted bugs for `make mutants` (scripts/mutants.py). Each entry: the bug in one line (what),
# the file, a piece of its text that occurs exactly once (find) and what replaces it (replace),
# and the tests that should catch it (files or node ids: keep them few, each runs per mutant).
# `harmless: <reason>` marks a mutant the suite is not meant to catch, with the reason.
# When code moves, move the entry with it: `make test` checks that every `find` still fits.

# ---- the control law (vsd_controller/law.py) --------------------------------------------------
- id: law-posture-sign
  what: the null-space posture spring pushes away from home instead of pulling toward it
  file: src/vsd_controller/vsd_controller/law.py
  find: "return N @ (-K * (q - q0) - Dn * (N @ qdot))"
  replace: "return N @ (K * (q - q0) - Dn * (N @ qdot))"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-posture-projector
  what: the posture torque projected into the range of J^T instead of its null space
  file: src/vsd_controller/vsd_controller/law.py
  find: "N = self._eye - np.linalg.pinv(J) @ J"
  replace: "N = np.linalg.pinv(J) @ J"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-eo-desired-frame
  what: e_o rotated with R_d^T (or left in the desired frame) before it meets Jo^T
  file: src/vsd_controller/vsd_controller/law.py
  find: "e_o = R_d.dot(quaternion.orientation_error(xi_tilde))"
  replace: "e_o = R_d.T.dot(quaternion.orientation_error(xi_tilde))"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-position-damping-sign
  what: the task-space damping cp xdot enters with the wrong sign
  file: src/vsd_controller/vsd_controller/law.py
  find: "tau_position = -(cp * xdot + kp * e_p_spring).dot(Jp)"
  replace: "tau_position = -(kp * e_p_spring - cp * xdot).dot(Jp)"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-joint-damping-sign
  what: the joint damping -C0 qdot pushes instead of damping
  file: src/vsd_controller/vsd_controller/law.py
  find: "tau_damping = -self._C0 * qdot"
  replace: "tau_damping = self._C0 * qdot"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-saturated-flag-one-sided
  what: saturation detected only for positive torques beyond the limit
  file: src/vsd_controller/vsd_controller/law.py
  find: "saturated = any(abs(t) > lim for t, lim in zip(tau.tolist(), self._limits))"
  replace: "saturated = any(t > lim for t, lim in zip(tau.tolist(), self._limits))"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-clip-one-sided
  what: the torque clipped at +limit only, never at -limit
  file: src/vsd_controller/vsd_controller/law.py
  find: "tau = np.minimum(np.maximum(tau, -limits), limits)"
  replace: "tau = np.minimum(tau, limits)"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-orientation-potential-as-printed
  what: E uses the printed 1/2 ko (1 - eta~^2) of Eq. (28), 4x too small for this e_o
  file: src/vsd_controller/vsd_controller/law.py
  find: "orientation_potential = 2.0 * ko * one_minus_eta2"
  replace: "orientation_potential = 0.5 * ko * one_minus_eta2"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-dissipation-no-cp
  what: D leaves out the task-space damping cp |xdot|^2
  file: src/vsd_controller/vsd_controller/law.py
  find: "D = (float(self._C0.dot(qdot * qdot)) + cp * float(xdot.dot(xdot))"
  replace: "D = (float(self._C0.dot(qdot * qdot)) + 0.0 * float(xdot.dot(xdot))"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-euler-no-wrap
  what: the Euler baseline's e_phi = phi - phi_d not wrapped to (-pi, pi]
  file: src/vsd_controller/vsd_controller/law.py
  find: "e_phi = np.array([euler.wrap(a - b) for a, b in zip(euler_zyx.tolist(), zyx_d)])"
  replace: "e_phi = np.array([a - b for a, b in zip(euler_zyx.tolist(), zyx_d)])"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-euler-analytical-jacobian
  what: the analytical Jacobian built with T(phi)^-T instead of T(phi)^-1
  file: src/vsd_controller/vsd_controller/law.py
  find: "Ja = T_inv.dot(Jo)"
  replace: "Ja = T_inv.T.dot(Jo)"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-setpoint-cache-stale
  what: R_d of the first set-point kept after the set-point changes
  file: src/vsd_controller/vsd_controller/law.py
  find: "if key != self._setpoint_key:"
  replace: "if self._setpoint_key is None:"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-normalise-by-norm-squared
  what: a non-unit set-point quaternion divided by |xi|^2 instead of |xi|
  file: src/vsd_controller/vsd_controller/law.py
  find: "xi_d = xi_d / math.sqrt(n2)"
  replace: "xi_d = xi_d / n2"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-effort-limits-not-passed
  what: the effort_limits parameter never reaches the law (the model's limits stay)
  file: src/vsd_controller/vsd_controller/law.py
  find: '_NAMES = {s.name for s in PARAMETERS}'
  replace: '_NAMES = {s.name for s in PARAMETERS if s.name != "effort_limits"}'
  tests: [src/vsd_controller/test/test_law.py, tests/test_boundaries.py::test_runtime_gains_are_the_ones_the_law_uses]

- id: law-gravity-always-on
  what: g(q) added even with gravity_compensation off
  file: src/vsd_controller/vsd_controller/law.py
  find: "tau_gravity = terms.g.copy() if options.gravity_compensation else self._zeros.copy()"
  replace: "tau_gravity = terms.g.copy()"
  tests: [src/vsd_controller/test/test_law.py]

- id: law-table-validation-skipped
  what: the law's dataclasses take any value (the parameter table's checks skipped)
  file: src/vsd_controller/vsd_controller/law.py
  find: "        if reason:\n            raise ValueError(reason)"
  replace: "        if False:\n            raise ValueError(reason)"
  tests: [src/vsd_controller/test/test_law.py, tests/test_param_tables.py]

# ---- the controller node ----------------------------------------------------------------------
- id: ctl-setpoint-xy-swap
  what: the controller reads the set-point quaternion with x and y swapped
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "xi_d = quaternion.normalize(quaternion.from_xyzw((o.x, o.y, o.z, o.w)))"
  replace: "xi_d = quaternion.normalize(quaternion.from_xyzw((o.y, o.x, o.z, o.w)))"
  tests: [tests/test_boundaries.py::test_controller_reads_the_setpoint_and_publishes_its_errors]

- id: ctl-runtime-law-not-replaced
  what: a runtime parameter change updates the parameter but not the law in use
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "old, self.p, self.law = self.p, new, law"
  replace: "old, self.p = self.p, new"
  tests: [tests/test_faults_params.py::test_valid_runtime_value_takes_effect, tests/test_boundaries.py::test_runtime_gains_are_the_ones_the_law_uses]

- id: ctl-setpoint-one-step-late
  what: a set-point stamped t becomes active one state after t
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "while self._pending and self._pending[0][0] <= ns:"
  replace: "while self._pending and self._pending[0][0] < ns:"
  tests: [tests/test_boundaries.py::test_a_timed_setpoint_takes_effect_at_the_state_of_its_stamp]

- id: ctl-duplicate-state-answered
  what: a state with the stamp of the last answered one is answered again
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "if ns <= self._last_ns:"
  replace: "if ns < self._last_ns:"
  tests: [tests/test_faults_states.py::test_bad_state_is_rejected_and_the_next_good_one_answered]

- id: ctl-state-wire-quaternion-order
  what: controller/state bytes carry the pose quaternion as w, x, y, z
  file: src/vsd_controller/vsd_controller/state_wire.py
  find: "            if term == 'xi':"
  replace: "            if term == 'w, x, y, z':"
  tests: [tests/test_wire.py::test_controller_state_encoder_matches_the_message_object]

- id: ctl-setpoint-any-frame
  what: a set-point in another frame than base_link taken as if it were in base_link
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "if msg.header.frame_id != BASE_FRAME:"
  replace: "if not msg.header.frame_id:"
  tests: [tests/test_faults_states.py::test_bad_setpoint_on_the_setpoint_topic_is_rejected]

# ---- the compiled law (vsd_controller/_fastlaw.c, fast_law.py; issue 21) -----------------------
- id: fast-eps-tilde-sign
  what: the compiled xi~ = xi_d^* xi with the cross term's sign flipped (xi_d xi^*'s)
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "eps[0] = -qw * xd + wd * qx - (yd * qz - zd * qy);"
  replace: "eps[0] = -qw * xd + wd * qx + (yd * qz - zd * qy);"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-eo-desired-frame
  what: the compiled e_o rotated with R_d^T instead of R_d
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "e_o[i] = self->R_d[3 * i] * l[0] + self->R_d[3 * i + 1] * l[1] + self->R_d[3 * i + 2] * l[2];"
  replace: "e_o[i] = self->R_d[i] * l[0] + self->R_d[3 + i] * l[1] + self->R_d[6 + i] * l[2];"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-setpoint-cache-stale
  what: the compiled law keeps the first set-point's R_d and ZYX angles
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "if (!self->have_key || memcmp(self->key, xi_d, sizeof self->key) != 0) {"
  replace: "if (!self->have_key) {"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-xid-not-normalised
  what: the compiled law uses xi_d as given, not normalised
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "for (int i = 0; i < 4; i++) xi_d[i] = xi_d[i] / s;"
  replace: "(void)s;"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-hemisphere
  what: the compiled from_matrix drops the w >= 0 hemisphere
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "if (c[0] < 0.0) nrm = -nrm;   /* the hemisphere w >= 0 */"
  replace: "(void)0;"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-orientation-damping-sign
  what: the compiled orientation damping co w enters with the wrong sign
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "fo[i] = co * w[i] + ko * eo_s[i];"
  replace: "fo[i] = ko * eo_s[i] - co * w[i];"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-gravity-always
  what: the compiled law adds g(q) with gravity_compensation off
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "tau_g[j] = self->gravity ? self->g[j] : 0.0;"
  replace: "tau_g[j] = self->g[j];"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-saturation-one-sided
  what: the compiled saturation clips the upper limit only
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "double lim = self->limits[j], t = tau[j] > -lim ? tau[j] : -lim;"
  replace: "double lim = self->limits[j], t = tau[j];"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-kinetic-no-half
  what: the compiled kinetic energy without the 1/2 of Eq. (28)
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "kinetic = 0.5 * kinetic;"
  replace: "kinetic = 1.0 * kinetic;"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-dissipation-no-w
  what: the compiled D without the orientation damping's co |w|^2
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "+ co * (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);      /* Eq. (25b) */"
  replace: ";"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-nan-not-refused
  what: the compiled law takes a NaN joint velocity
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "if (!finite_vector(qdot, n)) return PyLong_FromLong(BAD_QDOT);"
  replace: ""
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: fast-euler-compiled
  what: the Euler baseline sent to the kernel, which evaluates the quaternion law
  file: src/vsd_controller/vsd_controller/fast_law.py
  find: "return options.orientation_error == 'quaternion'"
  replace: "return True"
  tests: [src/vsd_controller/test/test_fast_law.py]

- id: wire-setpoint-never-written
  what: controller/state bytes keep the first set-point after it changed
  file: src/vsd_controller/vsd_controller/state_wire.py
  find: "if last is None or last[0] is not x_d or last[1] is not xi_d:"
  replace: "if last is None:"
  tests: [tests/test_wire.py]

- id: ctl-nan-state-answered
  what: the controller's one-sum finiteness check of a joint state never refuses
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "if not math.isfinite(sum(q) + sum(qdot)) and not all(map(math.isfinite, [*q, *qdot])):"
  replace: "if False:"
  tests: [tests/test_faults_states.py]

# ---- issue 21 item 5: runner.run's fast path for a FastLaw (the gain study's loop) -------------
- id: runner-fast-path-not-taken
  what: runner.run never takes the fast path (a FastLaw runs through compute, field by field)
  file: src/vsd_controller/vsd_controller/runner.py
  find: "(_fast_steps if _is_fast(law) else _reference_steps)"
  replace: "(_fast_steps if False else _reference_steps)"
  tests: [src/vsd_controller/test/test_runner_fast.py]

- id: runner-fast-bool-column
  what: the fast path's saturated column read from the buffer's neighbouring bool (ill_conditioned)
  file: src/vsd_controller/vsd_controller/runner.py
  find: 'arrays["saturated"][:] = log[:, parts["saturated"].start] != 0.0'
  replace: 'arrays["saturated"][:] = log[:, parts["ill_conditioned"].start] != 0.0'
  tests: [src/vsd_controller/test/test_runner_fast.py]

- id: runner-fast-scalar-off-by-one
  what: the fast path's scalar columns split one column off (each takes its left neighbour)
  file: src/vsd_controller/vsd_controller/runner.py
  find: "arrays[name][:] = log[:, parts[name].start]\n"
  replace: "arrays[name][:] = log[:, parts[name].start - 1]\n"
  tests: [src/vsd_controller/test/test_runner_fast.py]

# ---- the goal node ----------------------------------------------------------------------------
- id: goal-world-rotation-transposed
  what: a world-frame goal position rotated with R instead of R^T
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "x = R_wb.T @ (x - t)"
  replace: "x = R_wb @ (x - t)"
  tests: [tests/test_boundaries.py::test_world_goal_rotated_90_deg_about_z_and_moved_by_hand]

- id: goal-world-quaternion-order
  what: a world-frame goal orientation composed as xi xi_wb^* instead of xi_wb^* xi
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "xi = quaternion.multiply(quaternion.conjugate(xi_wb), xi)"
  replace: "xi = quaternion.multiply(xi, quaternion.conjugate(xi_wb))"
  tests: [tests/test_boundaries.py::test_world_goal_rotated_90_deg_about_z_and_moved_by_hand, tests/test_boundaries.py::test_world_goal_in_a_general_frame_set_at_runtime]

- id: goal-quaternion-zw-swap
  what: the goal node reads goal_pose's quaternion with z and w swapped
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "q_xyzw = np.array([o.x, o.y, o.z, o.w])"
  replace: "q_xyzw = np.array([o.x, o.y, o.w, o.z])"
  tests: [tests/test_boundaries.py::test_goal_orientation_reaches_the_setpoint_component_by_component]

- id: goal-settle-time-ignored
  what: a goal counts as reached the moment it enters the tolerance (settle_time ignored)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "if held >= self.p['settle_time'] and"
  replace: "if held >= 0.0 and"
  tests: [tests/test_goal_status.py]

- id: goal-tolerance-or
  what: reached when either error is within its tolerance (or instead of and)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "inside = pos_err < self.p['position_tolerance'] and ori_err < self.p['orientation_tolerance']"
  replace: "inside = pos_err < self.p['position_tolerance'] or ori_err < self.p['orientation_tolerance']"
  tests: [tests/test_goal_status.py]

- id: goal-new-goal-not-rearmed
  what: a new goal inherits the time-in-tolerance of the previous one (reached at once)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "self.counts['accepted'] += 1\n        self._within_since = None"
  replace: "self.counts['accepted'] += 1"
  tests: [tests/test_goal_status.py]

- id: goal-reached-sticks
  what: a reached goal stays reached after the arm leaves the tolerance
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "            if self._status.status == GoalStatus.STATUS_REACHED:"
  replace: "            if False:"
  tests: [tests/test_goal_status.py]

- id: goal-status-position-error-2d
  what: the status's position error ignores z
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "pos_err = math.dist(x, (sp.x, sp.y, sp.z))"
  replace: "pos_err = math.dist(x[:2], (sp.x, sp.y))"
  tests: [tests/test_goal_status.py]

- id: goal-nan-position-as-reach
  what: a NaN position is not checked as such and ends up rejected as out of reach
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "if not np.all(np.isfinite(x)):"
  replace: "if False:"
  tests: [tests/test_nodes.py::test_goal_validation_keeps_the_setpoint]

- id: goal-not-normalised
  what: a non-unit goal quaternion passed on without normalising
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "xi = quaternion.from_xyzw(q_xyzw / norm)"
  replace: "xi = quaternion.from_xyzw(q_xyzw)"
  tests: [tests/test_nodes.py::test_goal_normalises_and_transforms]

- id: goal-reach-margin-ignored
  what: the reach check ignores reach_margin
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "why_not(x, margin=self.p['reach_margin'])"
  replace: "why_not(x)"
  tests: [tests/test_nodes.py::test_goal_reach_margin_keeps_goals_off_the_reach_sphere]

- id: goal-world-parameter-not-applied
  what: a runtime change of world_to_base is stored but the old transform stays in use
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "        old, self.p = self.p, new\n        self._world = self._world_transform(new)"
  replace: "        old, self.p = self.p, new"
  tests: [tests/test_boundaries.py::test_world_goal_in_a_general_frame_set_at_runtime]

- id: goal-sequence-no-lookahead
  what: a timed set-point published at its switch time instead of sequence_lookahead before
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "lookahead = 0.0 if self.p['interpolation'] == 'min_jerk' else self.p['sequence_lookahead']"
  replace: "lookahead = 0.0"
  tests: [tests/test_nodes.py::test_timed_sequence_switches_at_its_exact_sim_times]

- id: goal-sequence-floods-history
  what: every timed set-point within the lookahead published at once (the active one falls out of setpoint's history)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "and (self._next_in_sequence == 0 or times[self._next_in_sequence - 1] <= now)):"
  replace: "):"
  tests: [tests/test_nodes.py::test_timed_sequence_switches_at_its_exact_sim_times]

# ---- the sim's command checks and reset -------------------------------------------------------
- id: sim-clamp-passes-unclamped
  what: the sim counts a command as clamped but passes the unclamped torque to the physics
  file: src/vsd_sim/vsd_sim/commands.py
  find: "return clipped, bool((clipped != tau).any())"
  replace: "return tau, bool((clipped != tau).any())"
  tests: [src/vsd_sim/test/test_commands.py, tests/test_faults_commands.py::test_partly_oversized_command_clamps_only_those_joints]

- id: sim-clamp-one-sided
  what: the sim clamps at +limit only
  file: src/vsd_sim/vsd_sim/commands.py
  find: "clipped = np.minimum(np.maximum(tau, -limits), limits)"
  replace: "clipped = np.minimum(tau, limits)"
  tests: [src/vsd_sim/test/test_commands.py]

- id: sim-command-names-ignored
  what: a command's joint names ignored (taken in joint order whatever they say)
  file: src/vsd_sim/vsd_sim/commands.py
  find: "            tau = tau[index]"
  replace: "            tau = tau"
  tests: [src/vsd_sim/test/test_commands.py]

- id: sim-nan-passes
  what: a command with NaN passed on to the physics
  file: src/vsd_sim/vsd_sim/commands.py
  find: "if not np.isfinite(tau).all():"
  replace: "if False:"
  tests: [src/vsd_sim/test/test_commands.py]

- id: sim-reset-pose-xy-swap
  what: the sim's reset by pose reads the quaternion with x and y swapped
  file: src/vsd_sim/vsd_sim/services.py
  find: "R = quaternion.to_matrix(quaternion.normalize(quaternion.from_xyzw((o.x, o.y, o.z, o.w))))"
  replace: "R = quaternion.to_matrix(quaternion.normalize(quaternion.from_xyzw((o.y, o.x, o.z, o.w))))"
  tests: [tests/test_boundaries.py::test_sim_reset_by_pose_puts_the_end_effector_at_that_pose]

- id: sim-lockstep-never-paced
  what: lockstep ignores real_time_factor (never sleeps; a live all_in_one runs as fast as it goes)
  file: src/vsd_sim/vsd_sim/stepping.py
  find: "self.pacer.wait(sim.physics.timestep)"
  replace: "None"
  tests: [tests/test_realtime.py::test_lockstep_sleeps_only_when_paced]

# ---- quaternions and frames (vsd_core) --------------------------------------------------------
- id: core-from-xyzw-xy-swap
  what: geometry_msgs (x, y, z, w) read with x and y swapped (one pose and the analysis' columns)
  file: src/vsd_core/vsd_core/quaternion.py
  find: "ops, (x, y, z, w) = (SCALAR, q.tolist())"
  replace: "ops, (y, x, z, w) = (SCALAR, q.tolist())"
  tests: [src/vsd_core/test/test_quaternion.py, src/vsd_bag/test/test_metrics.py::test_from_xyzw_maps_each_geometry_msgs_component, src/vsd_bag/test/test_analyze.py::test_asymmetric_orientations_reach_the_analysis_unchanged]

- id: core-to-xyzw-zw-swap
  what: geometry_msgs order written as x, y, w, z
  file: src/vsd_core/vsd_core/quaternion.py
  find: "xyzw = (x, y, z, w)"
  replace: "xyzw = (x, y, w, z)"
  tests: [src/vsd_core/test/test_quaternion.py]

- id: core-error-cross-sign
  what: the cross term of Eq. (11) with the wrong sign
  file: src/vsd_core/vsd_core/quaternion.py
  find: "-w * xd + wd * x - (yd * z - zd * y),"
  replace: "-w * xd + wd * x + (yd * z - zd * y),"
  tests: [src/vsd_core/test/test_quaternion.py]

- id: core-angle-hemisphere
  what: the rotation angle of a quaternion with w < 0 reported above 180 deg (one pose and the analysis' rows)
  file: src/vsd_core/vsd_core/quaternion.py
  find: "return 2.0 * ops.atan2(ops.sqrt(x * x + y * y + z * z), abs(w))"
  replace: "return 2.0 * ops.atan2(ops.sqrt(x * x + y * y + z * z), w)"
  tests: [src/vsd_core/test/test_quaternion.py, src/vsd_bag/test/test_metrics.py]

- id: core-error-rows-reversed
  what: the rows' quaternion error (the analysis') taken as xi^* xi_d instead of xi_d^* xi
  file: src/vsd_core/vsd_core/quaternion.py
  find: "return multiply(conjugate(q_d), q)"
  replace: "return multiply(conjugate(q), q_d)"
  tests: [src/vsd_core/test/test_quaternion.py]

- id: core-from-matrix-rows-hemisphere
  what: rows of from_matrix keep w < 0 where the one-pose path flips to w >= 0
  file: src/vsd_core/vsd_core/quaternion.py
  find: "n = np.copysign(np.sqrt(w * w + x * x + y * y + z * z), w)"
  replace: "n = np.sqrt(w * w + x * x + y * y + z * z)"
  tests: [src/vsd_core/test/test_quaternion.py]

- id: euler-zxy-singular-c
  what: rows at ZXY's singularity (b = +/-90 deg) give c the atan2 of two round-off zeros instead of 0
  file: src/vsd_core/vsd_core/euler.py
  find: "c = np.where(regular, np.arctan2(-r20, r22), 0.0)"
  replace: "c = np.arctan2(-r20, r22)"
  tests: [src/vsd_core/test/test_euler.py]

- id: core-ik-position-only
  what: the IK stops when the position converges, whatever the orientation
  file: src/vsd_core/vsd_core/kinematics.py
  find: "if err_p < tol_p and err_o < tol_o:"
  replace: "if err_p < tol_p:"
  tests: [src/vsd_core/test/test_kinematics.py::test_ik_reaches_poses_with_zyx_pitch_near_90]

# ---- robot descriptions (vsd_core.description) -------------------------------------------------
- id: description-no-armature
  what: the loader ignores joint_armature (a URDF arm gets no rotor inertia)
  file: src/vsd_core/vsd_core/description.py
  find: "joint.armature = float(armature[i])"
  replace: "joint.armature = 0.0"
  tests: [src/vsd_core/test/test_description.py, src/vsd_controller/test/test_arms_closed_loop.py]

- id: description-no-reroot
  what: the model's world stays the description's world (base_link not at the origin)
  file: src/vsd_core/vsd_core/description.py
  find: "top.pos = T_new[:3, 3].tolist()"
  replace: "top.pos = T_top[:3, 3].tolist()"
  tests: [src/vsd_core/test/test_description.py::test_a_fixed_world_joint_is_world_to_base_and_base_is_the_model_frame]

- id: description-gravity-world-frame
  what: gravity left in the description's world frame, not turned into base_link
  file: src/vsd_core/vsd_core/description.py
  find: "spec.option.gravity = (T_wb[:3, :3].T @ gravity).tolist()"
  replace: "spec.option.gravity = gravity.tolist()"
  tests: [src/vsd_core/test/test_description.py::test_a_fixed_world_joint_is_world_to_base_and_base_is_the_model_frame]

- id: description-world-to-base-last-offset
  what: world_to_base is the base's offset in its parent only, not composed through every link above it (issue 26)
  file: src/vsd_core/vsd_core/description.py
  find: "T_wb = _pose(d0.xpos[base], d0.xquat[base])"
  replace: "T_wb = _pose(m0.body_pos[base], m0.body_quat[base])"
  tests: [src/vsd_core/test/test_description.py::test_a_base_below_offset_links_composes_every_offset]

- id: frames-fixed-link-unrotated
  what: a fixed link below the base goes on /tf_static with its offset but without its rotation (issue 26)
  file: src/vsd_core/vsd_core/frames.py
  find: "model.body_pos[b].copy(), model.body_quat[b].copy()))"
  replace: "model.body_pos[b].copy(), np.array((1.0, 0.0, 0.0, 0.0))))"
  tests: [src/vsd_core/test/test_description.py::test_a_base_below_offset_links_composes_every_offset]

- id: description-keeps-damping
  what: the description's joint damping kept (dissipation outside the law's energy balance)
  file: src/vsd_core/vsd_core/description.py
  find: "joint.damping = [0.0, 0.0, 0.0]"
  replace: "joint.damping = joint.damping"
  tests: [src/vsd_core/test/test_description.py::test_mjcf_actuators_damping_and_home_are_replaced_by_the_contract]

- id: description-mimic-accepted
  what: a URDF mimic joint in the chain is accepted (it would move on its own in the model)
  file: src/vsd_core/vsd_core/description.py
  find: "    if el.find(\"mimic\") is not None:"
  replace: "    if False:"
  tests: [src/vsd_core/test/test_description.py]

- id: description-reach-from-first-anchor
  what: the reach sphere is centred on the first joint's anchor, ignoring where the shoulder axes meet
  file: src/vsd_core/vsd_core/description.py
  find: "            centre, last = p, 1"
  replace: "            last = 0"
  tests: [src/vsd_core/test/test_description.py]

# ---- recording (vsd_bag.record) and parameters (vsd_ros.params): issue 26 ----------------------
- id: record-gap-of-one-missed
  what: the recorder's stamp-gap rule misses a gap of exactly one message (two periods between stamps)
  file: src/vsd_bag/vsd_bag/record.py
  find: "if period and d > 1.5 * period:"
  replace: "if period and d > 2 * period:"
  tests: [src/vsd_bag/test/test_record_play.py::test_stamp_gaps_learns_the_period_and_ignores_irregular_topics]

- id: record-parameter-batch-lost
  what: a get_parameters batch answered with nothing (one name without a value) is zipped against the names, so the node's whole record is lost
  file: src/vsd_bag/vsd_bag/record.py
  find: "        if len(values) == len(names):\n            self.destroy_client(client)"
  replace: "        if True:\n            self.destroy_client(client)"
  tests: [tests/test_faults_bags.py::test_a_parameter_without_a_value_is_recorded_as_unanswered_not_the_whole_node_lost]

- id: record-before-clock-at-zero
  what: the messages received before the first /clock are logged at 0, so the bag starts at log time 0
  file: src/vsd_bag/vsd_bag/record.py
  find: "            self._write_before_clock(ns)"
  replace: "            self._write_before_clock(0)"
  tests: [tests/test_bag_live.py::test_the_bag_starts_at_its_data_not_at_log_time_zero]

- id: params-empty-list-from-file-unset
  what: a params file's [] for a list whose default is [] leaves the parameter without a value
  file: src/vsd_ros/vsd_ros/params.py
  find: "empty = kind is list and not s.default and given is not None and given.value is None"
  replace: "empty = False"
  tests: [tests/test_bag_live.py::test_the_bag_holds_every_nodes_parameters_with_their_values]

# ---- bag analysis (vsd_bag) -------------------------------------------------------------------
- id: metrics-settling-one-sample-early
  what: the settling time ends at the last sample outside the band, not the first inside
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "return float(t[outside[-1] + 1] - t[0])"
  replace: "return float(t[outside[-1]] - t[0])"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: metrics-band-min
  what: the settling band is the smaller of 2 % of the step and the floor
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "tol_p = max(band * step_p, pos_floor)"
  replace: "tol_p = min(band * step_p, pos_floor)"
  tests: [src/vsd_bag/test/test_analyze.py::test_known_settling_time_and_overshoot]

- id: metrics-overshoot-negative
  what: a motion that never passes the target reports a negative overshoot
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "past = float(max((e_pos @ u).max(), 0.0))"
  replace: "past = float((e_pos @ u).max())"
  tests: [src/vsd_bag/test/test_analyze.py::test_known_settling_time_and_overshoot]

- id: metrics-balance-ratio-inverted
  what: the energy balance ratio given as drop / integral of D instead of integral / drop
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "out['balance_ratio'] = integral / out['drop_J'] if out['drop_J'] > 0 else None"
  replace: "out['balance_ratio'] = out['drop_J'] / integral if out['drop_J'] > 0 else None"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: metrics-largest-rise-is-smallest
  what: the energy check reports the largest drop as the largest rise
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "k = int(np.argmax(dE))"
  replace: "k = int(np.argmin(dE))"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: metrics-gap-two-periods
  what: a joint_states gap counted only when it spans more than 2.5 periods
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "at = np.nonzero(dt > 1.5 * period)[0]"
  replace: "at = np.nonzero(dt > 2.5 * period)[0]"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: metrics-segment-ignores-activation
  what: a set-point that becomes active without changing value starts no segment
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "change[1:] = moved[1:] | (active[1:] != active[:-1])"
  replace: "change[1:] = moved[1:]"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: analyze-every-state-answered
  what: every joint state counted as answered by the controller
  file: src/vsd_bag/vsd_bag/analyze.py
  find: "answered = np.isin(stamps, _stamp(cs))"
  replace: "answered = np.ones(len(stamps), dtype=bool)"
  tests: [src/vsd_bag/test/test_analyze.py::test_joint_states_nobody_answered_are_counted]

- id: analyze-rtf-includes-start-up
  what: the real-time factor statistics include the start-up window
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "rtf_valid = rtf[1:] if len(rtf) > 1 else rtf"
  replace: "rtf_valid = rtf"
  tests: [src/vsd_bag/test/test_analyze.py::test_known_realtime_statistics]

- id: bag-columns-no-crc
  what: the columnar read (analyze) decompresses a chunk without checking its CRC
  file: src/vsd_bag/vsd_bag/chunks.py
  find: "stream, size = get_chunk_data_stream(chunk, validate_crc=True)"
  replace: "stream, size = get_chunk_data_stream(chunk, validate_crc=False)"
  tests: [src/vsd_bag/test/test_chunk_crc.py::test_columns_and_messages_raise_the_crc_error]

- id: bag-records-no-crc
  what: the record-by-record read (play, recover) breaks a chunk up without checking its CRC
  file: src/vsd_bag/vsd_bag/chunks.py
  find: "return breakup_chunk(chunk, validate_crc=True)"
  replace: "return breakup_chunk(chunk, validate_crc=False)"
  tests: [src/vsd_bag/test/test_chunk_crc.py::test_play_stops_at_the_damaged_chunk_with_the_crc_error, src/vsd_bag/test/test_chunk_crc.py::test_recover_keeps_the_chunks_before_and_names_the_crc_error]

# ---- CDR layouts (vsd_ros.cdr) ----------------------------------------------------------------
- id: cdr-alignment-from-byte-0
  what: CDR alignment counted from the start of the buffer instead of after the 4-byte encapsulation header
  file: src/vsd_ros/vsd_ros/cdr.py
  find: "return ORIGIN + ((pos - ORIGIN + size - 1) // size) * size"
  replace: "return ((pos + size - 1) // size) * size"
  tests: [tests/test_wire.py]

- id: cdr-match-by-size-only
  what: a decoder reuses the last layout for any message of the same size (other names read as the old ones)
  file: src/vsd_ros/vsd_ros/cdr.py
  find: "return len(data) == self.size and self._fixed_struct.unpack_from(data) == self._fixed_values"
  replace: "return len(data) == self.size"
  tests: [tests/test_wire.py::test_joint_state_decoder_reads_what_rclpy_writes]

# ---- recorder and bag writer counts -----------------------------------------------------------
- id: writer-total-count
  what: metadata.yaml's message_count is the number of topics
  file: src/vsd_bag/vsd_bag/writer.py
  find: "total = sum(t['count'] for t in topics)"
  replace: "total = len(topics)"
  tests: [src/vsd_bag/test/test_bag_io.py::test_metadata_yaml_is_rosbag2_v9]

- id: writer-chunk-closing-message-uncounted
  what: the message that closes a full chunk is not counted in the topic's count
  file: src/vsd_bag/vsd_bag/writer.py
  find: "        self.counts[channel_id] += 1"
  replace: "        self.counts[channel_id] += int(self._stream.position == before)"
  tests: [src/vsd_bag/test/test_bag_io.py::test_counts_hold_every_message_when_chunks_fill_up]

- id: recorder-trusts-any-stamp
  what: the recorder's log time takes any header stamp, even one far from /clock
  file: src/vsd_bag/vsd_bag/record.py
  find: "if stamp > 0 and (clock is None or abs(stamp - clock) <= STAMP_TRUST_NS):"
  replace: "if stamp > 0:"
  tests: [src/vsd_bag/test/test_record_play.py::test_log_time_is_the_header_stamp_unless_it_is_far_from_clock]

- id: recorder-reliable-if-any
  what: the recorder subscribes reliably when any publisher is reliable (a best-effort one is then not received)
  file: src/vsd_ros/vsd_ros/qos.py
  find: "reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)"
  replace: "reliable = any(q.reliability == ReliabilityPolicy.RELIABLE for q in publisher_qos)"
  tests: [src/vsd_bag/test/test_record_play.py::test_reader_qos_receives_every_publisher]

- id: recorder-never-latched
  what: the recorder subscribes volatile to transient-local topics (the set-point published before it started is lost)
  file: src/vsd_ros/vsd_ros/qos.py
  find: "latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in publisher_qos)"
  replace: "latched = False"
  tests: [src/vsd_bag/test/test_record_play.py::test_reader_qos_receives_every_publisher]

# ---- runtime parameters take effect (tests/test_params_runtime.py) ------------------------------
- id: sim-status-period-not-applied
  what: a runtime status_period is stored, the sim's status timer keeps the old period
  file: src/vsd_sim/vsd_sim/sim_node.py
  find: "            params.apply_period(self._status_timer, new['status_period'])"
  replace: "            pass"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: sim-watchdog-period-not-applied
  what: a runtime republish_period / command_timeout keeps the lockstep watchdog's old period
  file: src/vsd_sim/vsd_sim/stepping.py
  find: "            params.apply_period(self._watchdog, self._watchdog_period(new))"
  replace: "            pass"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: ctl-status-period-not-applied
  what: a runtime status_period is stored, the controller's status timer keeps the old period
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "            params.apply_period(self._status_timer, new['status_period'])"
  replace: "            pass"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: goal-new-sequence-not-played
  what: a sequence set at runtime is stored but not played from its due entry
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "            self._next_in_sequence = max(0, bisect.bisect_right(new['sequence_times'], self._sim_time) - 1)\n            self._play_sequence(self._sim_time)"
  replace: "            pass"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: ctl-extra-joints-refused
  what: the controller refuses a joint_states with more joints than the arm's (a gripper's fingers) instead of picking the arm's by name
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "self._order = JointOrder(self.joint_names, extra=True)"
  replace: "self._order = JointOrder(self.joint_names)"
  tests: [tests/test_faults_arms.py]

- id: order-extra-joints-by-position
  what: the arm's joints taken from the first n entries of a joint_states with extra joints, not by name
  file: src/vsd_core/vsd_core/arm.py
  find: "        index = [order[name] for name in self.names]"
  replace: "        index = list(range(len(self.names)))"
  tests: [tests/test_faults_arms.py]

- id: goal-world-to-base-not-from-description
  what: the goal node ignores the description's fixed world joint (world_to_base unset = identity)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "pose = p['world_to_base'] or self.arm.world_to_base or"
  replace: "pose = p['world_to_base'] or"
  tests: [tests/test_arms_nodes.py]

- id: arm-runs-turn-sign
  what: the demo's fig2 rule turns the hand +55 deg about the base y axis instead of -55 deg
  file: src/vsd_bringup/vsd_bringup/arm_runs.py
  find: "FIG2_TURN_DEG = -55.0"
  replace: "FIG2_TURN_DEG = 55.0"
  tests: [tests/test_arms_nodes.py]

- id: ctl-description-not-compared
  what: the controller does not compare the sim's robot_description with its own arm (a sim of another arm with the same joint names goes unsaid)
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "self.description_differences = description.differences(msg.data, self.arm)"
  replace: "self.description_differences = []"
  tests: [tests/test_faults_arms.py]

# ---- issue 17: the demo's runs side by side, the per-step audit ---------------------------------
- id: goal-judges-between-due-states
  what: the goal node judges "reached" on every state whatever judge_period says
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "if self._next_judge_ns is not None and self._judged_ns <= ns < self._next_judge_ns:"
  replace: "if False:"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: ctl-state-decimation-ignored
  what: controller/state published for every answered state whatever state_decimation says
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "if (self.counts['answered'] - 1) % self.p['state_decimation'] == 0:"
  replace: "if True:"
  tests: [tests/test_params_runtime.py::test_a_runtime_change_takes_effect]

- id: demo-crashed-run-taken-as-stopped
  what: a run's process that died by a signal is counted as stopped, the demo goes on without it
  file: src/vsd_bringup/vsd_bringup/parallel.py
  find: "elif code == worker.EXIT_STOPPED or (failure is not None and code in (-signal.SIGKILL, 130)):"
  replace: "elif True:"
  tests: [tests/test_demo.py::test_a_crashed_run_is_reported_as_failed_and_the_others_stopped]

- id: demo-run-decimated-state
  what: a demo run takes state_decimation from the parameter files, its bag lacks controller states the analysis needs
  file: src/vsd_bringup/vsd_bringup/runs.py
  find: "overrides.setdefault('controller', []).append(Parameter('state_decimation', value=1))"
  replace: "pass"
  tests: [tests/test_demo.py::test_a_demo_run_records_every_controller_state_whatever_the_decimation]

# ---- issue 25: the gain study on every arm, on a Ray cluster --------------------------------------
- id: study-ratio-sets-ko-wrong-way
  what: with omega_p and ratio given, ko from omega_p * ratio instead of omega_p / ratio (issue 26 item 2)
  file: src/vsd_study/vsd_study/trial.py
  find: "ko = I_o * (math.sqrt(kp / m_p) / point['ratio']) ** 2"
  replace: "ko = I_o * (math.sqrt(kp / m_p) * point['ratio']) ** 2"
  tests: [src/vsd_study/test/test_spec.py]

- id: study-zeta-o-with-the-mass
  what: co from zeta_o through the effective mass m_p instead of the inertia I_o
  file: src/vsd_study/vsd_study/trial.py
  find: "2.0 * point['zeta_o'] * math.sqrt(ko * I_o)"
  replace: "2.0 * point['zeta_o'] * math.sqrt(ko * m_p)"
  tests: [src/vsd_study/test/test_spec.py]

- id: study-null-space-sign-not-continuous
  what: the null-space direction keeps SVD's arbitrary sign at every step (the walk can turn back)
  file: src/vsd_study/vsd_study/start.py
  find: "return n if float(n.dot(ref)) >= 0.0 else -n"
  replace: "return n"
  tests: [src/vsd_study/test/test_study_arms.py]

- id: study-iiwa-elbow-from-body-frames
  what: the elbow circle uses the bodies' origins even where they are not at S, E, W (the iiwa's URDF)
  file: src/vsd_study/vsd_study/start.py
  find: "model._srs_bodies = not (np.ptp(lengths, axis=0).max() > 1e-9 or lengths.min() < 1e-6)"
  replace: "model._srs_bodies = True"
  tests: [src/vsd_study/test/test_study_arms.py]

- id: study-trials-not-retried-on-node-death
  what: a trial whose node dies is not run again elsewhere (lost, the study ends short)
  file: src/vsd_study/vsd_study/execute.py
  find: "self._remote = ray.remote(num_cpus=1, max_retries=TRIAL_RETRIES)(_remote_trial)"
  replace: "self._remote = ray.remote(num_cpus=1, max_retries=0)(_remote_trial)"
  tests: [tests/test_study_cluster.py::test_a_node_killed_mid_study_loses_no_trial]

- id: study-code-not-shipped
  what: the workspace's packages are not sent with the job (a node started by `ray start` cannot import vsd_study)
  file: src/vsd_study/vsd_study/execute.py
  find: "return {'py_modules': modules,"
  replace: "return {'py_modules': [],"
  tests: [tests/test_study_cluster.py::test_trials_spread_over_two_nodes_and_equal_the_serial_run]

- id: study-accuracy-interval-too-narrow
  what: answer.md's 95 % interval of an accuracy computed without its width (no caveat in the numbers)
  file: src/vsd_study/vsd_study/analysis.py
  find: "return (max(0.0, centre - half), min(1.0, centre + half))"
  replace: "return (max(0.0, centre), min(1.0, centre))"
  tests: [src/vsd_study/test/test_analysis.py]

- id: study-local-ray-token-notice
  what: Ray's token-authentication notice printed for the study's private local instance
  file: src/vsd_study/vsd_study/execute.py
  find: "with _quiet('ray._private.authentication.authentication_token_setup'):"
  replace: "with contextlib.nullcontext():"
  tests: [src/vsd_study/test/test_study_run.py::test_ctrl_c_keeps_finished_trials_and_the_rerun_completes]

# ---- issue 21b: the compiled codecs and the sim's compiled step, against their references -------
- id: fast-command-nonfinite
  what: the sim's compiled path applies a command that is not finite instead of leaving it to the reference check
  file: src/vsd_sim/vsd_sim/fast.py
  find: "        if verdict < 0:\n            return None"
  replace: "        if verdict < -1:\n            return None"
  tests: [tests/test_fast_sim.py]

- id: fast-command-age-late
  what: "the compiled command age counts a command as late only from two periods (the reference: one)"
  file: src/vsd_sim/vsd_sim/fast.py
  find: "super().__init__(int(dt_ns), int(max_age_ns), np.zeros(n), np.zeros(n))"
  replace: "super().__init__(2 * int(dt_ns), int(max_age_ns), np.zeros(n), np.zeros(n))"
  tests: [tests/test_fast_sim.py]

- id: fast-command-stamp
  what: the compiled path's stamp drops the nanoseconds (a command answers the wrong state)
  file: src/vsd_sim/vsd_sim/fast.py
  find: "return stamp[0] * 1_000_000_000 + stamp[1], "
  replace: "return stamp[0] * 1_000_000_000, "
  tests: [tests/test_fast_sim.py]

- id: sim-fast-no-reference-path
  what: a command the compiled path does not take (other names order, not finite) is dropped instead of judged the reference way
  file: src/vsd_sim/vsd_sim/sim_node.py
  find: "        if got is None:\n            self._on_command(self._decode_command(data))"
  replace: "        if got is None:\n            return"
  tests: [tests/test_faults_commands.py::test_without_the_compiled_sim_step_the_sim_warns_once_and_steps_the_same]

- id: wire-compiled-no-layout-check
  what: the compiled decoder accepts any message of the right size (another joint's name, another order)
  file: src/vsd_ros/vsd_ros/wire.py
  find: "return _wire.Codec(template, [(off, len(raw)) for off, raw in lay.fixed], arrays)"
  replace: "return _wire.Codec(template, [(0, 2)], arrays)"
  tests: [tests/test_fast_wire.py]

- id: wire-decode-into-stamp
  what: the reference decode_into returns the stamp's fields swapped
  file: src/vsd_ros/vsd_ros/wire.py
  find: "        return values[0], values[1]\n"
  replace: "        return values[1], values[0]\n"
  tests: [tests/test_fast_wire.py]

# ---- issue 23: the torque safety layer (law.py, _fastlaw.c, the controller, the energy claim) ---
- id: law-rate-limit-one-sided
  what: the torque rate limit bounds increases only, a torque may drop at once
  file: src/vsd_controller/vsd_controller/law.py
  find: "limited = np.minimum(np.maximum(tau, tau_previous - step), tau_previous + step)"
  replace: "limited = np.minimum(tau, tau_previous + step)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-rate-first-from-zero
  what: the first command after start rate-limited from zero torque, not from g(q)
  file: src/vsd_controller/vsd_controller/law.py
  find: "previous = memory[1:] if memory[0] else tau_gravity"
  replace: "previous = memory[1:] if memory[0] else self._zeros"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-rate-gap-jumps
  what: a torque held across a gap of states may change by rate x gap at once
  file: src/vsd_controller/vsd_controller/law.py
  find: "return min(dt, timestep)"
  replace: "return dt"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-clip-position-scale
  what: the clipped position error scaled by |e_p| / m instead of m / |e_p|
  file: src/vsd_controller/vsd_controller/law.py
  find: "return e * (limit / r)"
  replace: "return e * (r / limit)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-saturated-potential-quadratic
  what: E keeps the quadratic spring's potential beyond the clip (not the saturated spring's)
  file: src/vsd_controller/vsd_controller/law.py
  find: "return k * limit * (math.sqrt(r2) - 0.5 * limit)"
  replace: "return 0.5 * k * r2"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-clip-orientation-long-arc
  what: the clipped orientation error ignores the sign of eta~ (turns the long way for eta~ < 0)
  file: src/vsd_controller/vsd_controller/law.py
  find: "sign = -1.0 if eta < 0.0 else 1.0"
  replace: "sign = 1.0"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-orientation-potential-slope
  what: the saturated orientation potential continues with slope ko, not ko sin(m)
  file: src/vsd_controller/vsd_controller/law.py
  find: "ko * math.sin(limit) * (theta - limit)"
  replace: "ko * (theta - limit)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-joint-limit-sign
  what: the joint-limit spring pulls toward the limit instead of pushing away
  file: src/vsd_controller/vsd_controller/law.py
  find: "return -gain * (inside_low + inside_high)"
  replace: "return gain * (inside_low + inside_high)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-joint-limit-not-in-energy
  what: the joint-limit springs' potential left out of E
  file: src/vsd_controller/vsd_controller/law.py
  find: "E=kinetic + position_potential + orientation_potential + joint_potential,"
  replace: "E=kinetic + position_potential + orientation_potential,"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-posture-negative-damping
  what: the posture damping pushes (negative damping, CRISP's default bug)
  file: src/vsd_controller/vsd_controller/law.py
  find: "- Dn * (N @ qdot))"
  replace: "+ Dn * (N @ qdot))"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-posture-cap-per-joint
  what: the posture cap clips each joint (leaving the null space) instead of scaling the norm
  file: src/vsd_controller/vsd_controller/law.py
  find: "return tau * (cap / r)"
  replace: "return np.clip(tau, -cap, cap)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-margin-check-whole-range
  what: a joint-limit margin up to the whole joint range accepted (the two zones overlap)
  file: src/vsd_controller/vsd_controller/law.py
  find: "np.flatnonzero(o.joint_limit_margin >= half)"
  replace: "np.flatnonzero(o.joint_limit_margin >= 2 * half)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-rate-limit-one-sided
  what: the compiled rate limit bounds increases only
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "double t = tau[j] > lo ? tau[j] : lo;"
  replace: "double t = tau[j];"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-rate-first-from-zero
  what: the compiled rate limit starts from the zeroed memory, not from g(q)
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "const double *previous = memory[0] != 0.0 ? memory + 1 : tau_g;"
  replace: "const double *previous = memory + 1;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-rate-forgets
  what: the compiled law never marks its command as the previous one
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "memory[0] = 1.0;"
  replace: "memory[0] = 0.0;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-rate-gap-jumps
  what: the compiled rate limit lets a gap of states through as one large step
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "dt = given < self->timestep ? given : self->timestep;"
  replace: "dt = given;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-clip-position-scale
  what: the compiled clipped position error scaled the wrong way
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "ep_s[i] = e_p[i] * (mpe / r);"
  replace: "ep_s[i] = e_p[i] * (r / mpe);"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-clip-orientation-long-arc
  what: the compiled clipped orientation error ignores the sign of eta~
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "double f = (eta < 0.0 ? -1.0 : 1.0) * sin(moe) / sqrt(s2);"
  replace: "double f = sin(moe) / sqrt(s2);"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-saturated-potential-quadratic
  what: the compiled E keeps the quadratic potential beyond the position clip
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "? kp * mpe * (sqrt(r2) - 0.5 * mpe)"
  replace: "? 0.5 * kp * r2"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-posture-dropped
  what: the kernel leaves out the posture torque handed to it
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "tau_n[j] = have_posture ? posture[j] : 0.0;"
  replace: "tau_n[j] = 0.0;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-joint-limit-sign
  what: the compiled joint-limit spring pulls toward the limit
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "tau_jl[j] = -self->jl_gain * d;"
  replace: "tau_jl[j] = self->jl_gain * d;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-joint-limit-not-in-energy
  what: the compiled E leaves out the joint-limit springs' potential
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "o[at[ENERGY]] = kinetic + pp + op + jl_potential;"
  replace: "o[at[ENERGY]] = kinetic + pp + op;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: controller-rate-not-carried-over
  what: a runtime parameter change starts the rate limit again from g(q) (a torque jump)
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "law.continue_from(self.law)"
  replace: "pass"
  tests: [tests/test_faults_safety.py]

- id: controller-rate-starts-from-the-check
  what: the first command rate-limited from the state-encoder check's torque, not from g(q)
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "self.law.reset()                 # the check's command"
  replace: "pass  # "
  tests: [tests/test_faults_safety.py]

- id: claims-judges-a-rate-limited-run
  what: the energy claim judges a run with the rate limit on as if it ran the paper's law
  file: src/vsd_bringup/vsd_bringup/claims.py
  find: "if any(v > 0 for v in params.get('max_torque_rate') or []):"
  replace: "if False:"
  tests: [tests/test_demo.py::test_the_energy_claim_leaves_out_a_run_with_an_option_that_changes_dE_dt]

- id: study-key-takes-the-layer-off
  what: the safety layer at its defaults enters the trial keys (every committed study's keys change)
  file: src/vsd_study/vsd_study/spec.py
  find: "base = {k: v for k, v in base.items() if not law.safety_layer_off(k, v)}"
  replace: "base = dict(base)"
  tests: [src/vsd_study/test/test_spec.py]

- id: fast-dt-ignored-with-posture
  what: the kernel ignores dt when the posture torque is handed to it (a full step at dt = 0)
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "if (nargs >= 6 && args[5] != Py_None) {"
  replace: "if (nargs == 6 && args[5] != Py_None) {"
  tests: [src/vsd_controller/test/test_safety.py]
# ---- issue 23: set-point motion (vsd_core/trajectory.py), the goal node's streams and frames ------
- id: traj-min-jerk-coefficient
  what: the minimum-jerk polynomial with 5 tau^5 instead of 6 tau^5 (s(1) != 1, no rest at the end)
  file: src/vsd_core/vsd_core/trajectory.py
  find: "return tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau * tau)"
  replace: "return tau ** 3 * (10.0 - 15.0 * tau + 5.0 * tau * tau)"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: traj-peak-factor
  what: the duration from a speed limit with the peak of a cubic (1.5) instead of min-jerk's 1.875
  file: src/vsd_core/vsd_core/trajectory.py
  find: "PEAK = 1.875"
  replace: "PEAK = 1.5"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: traj-duration-angle-only
  what: the angular limit overrides the linear one instead of the longer of the two
  file: src/vsd_core/vsd_core/trajectory.py
  find: "T = max(T, PEAK * angle / max_angular_speed)"
  replace: "T = PEAK * angle / max_angular_speed"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: traj-long-arc
  what: the slerp's log taken as the quaternion is, the long way round when it is in the other hemisphere
  file: src/vsd_core/vsd_core/trajectory.py
  find: "return quaternion.multiply(xi0, exp_map(s * quaternion.rotation_vector(rel)))"
  replace: "return quaternion.multiply(xi0, exp_map(s * 2.0 * math.acos(max(-1.0, min(1.0, rel[0]))) * np.asarray(rel[1:]) / max(quaternion.norm(rel[1:]), 1e-300)))"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: traj-body-twist-on-the-left
  what: a twist in the hand's frame turns the set-point on the base's side
  file: src/vsd_core/vsd_core/trajectory.py
  find: "xi = quaternion.multiply(xi, turn)                              # xi = xi exp(w dt): body"
  replace: "xi = quaternion.multiply(turn, xi)"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: traj-body-twist-unrotated
  what: a linear velocity in the hand's frame added as if in base_link
  file: src/vsd_core/vsd_core/trajectory.py
  find: "x = x + quaternion.to_matrix(xi) @ v * dt"
  replace: "x = x + v * dt"
  tests: [src/vsd_core/test/test_trajectory.py]

- id: frames-poses-unrotated
  what: frame poses in base_link subtract the base's origin but do not rotate into it
  file: src/vsd_core/vsd_core/frames.py
  find: "return {f: (R_rT @ (t - t_r), quaternion.multiply(xi_rc, xi))"
  replace: "return {f: ((t - t_r), quaternion.multiply(xi_rc, xi))"
  tests: [src/vsd_core/test/test_node_arm.py]

- id: goal-frame-offset-unrotated
  what: a goal in a link frame (ee_link) offset along base_link's axes instead of the link's
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "x = t + quaternion.to_matrix(xi_f) @ x                   # frame -> base_link"
  replace: "x = t + x"
  tests: [tests/test_goal_motion.py::test_goal_in_ee_link_is_relative_to_the_hand_when_it_arrives]

- id: goal-move-from-old-setpoint
  what: a min_jerk move starts from the last set-point instead of the hand (with none yet, a step)
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "            return self._current\n        return self._hand()\n"
  replace: "            return self._current\n        return self._current\n"
  tests: [tests/test_goal_motion.py::test_min_jerk_goal_moves_the_setpoint_from_the_hand_at_the_speed_limit]

- id: goal-move-sample-stamped-now
  what: each min_jerk set-point is stamped with the state's time, not the time it was sampled for
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "self._publish(_pose_msg(x, xi, ahead), x, xi)"
  replace: "self._publish(_pose_msg(x, xi, t), x, xi)"
  tests: [tests/test_goal_motion.py::test_min_jerk_goal_moves_the_setpoint_from_the_hand_at_the_speed_limit]

- id: goal-target-jump-angle-unchecked
  what: a streamed target's turn is not limited, only its distance
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "if d > self.p['max_target_jump_linear'] or a > self.p['max_target_jump_angular']:"
  replace: "if d > self.p['max_target_jump_linear']:"
  tests: ["tests/test_faults_goals.py::test_bad_streamed_target_or_twist_is_rejected[target-jump-angular]"]

- id: goal-twist-never-times-out
  what: a twist goes on moving the set-point after its stream stopped
  file: src/vsd_controller/vsd_controller/goal_node.py
  find: "if t - received > self.p['twist_timeout'] + 1e-9:"
  replace: "if False:"
  tests: [tests/test_goal_motion.py::test_twist_is_integrated_into_the_setpoint_until_twist_timeout]

- id: metrics-move-not-merged
  what: a moving set-point (min_jerk) split into a segment per sample
  file: src/vsd_bag/vsd_bag/metrics.py
  find: "change[r[1:]] = False"
  replace: "pass"
  tests: [src/vsd_bag/test/test_metrics.py]

- id: sim-no-startup-hold
  what: before the first command a realtime step goes with timeout_policy (with zero, the arm falls)
  file: src/vsd_sim/vsd_sim/sim_node.py
  find: "tau = self.startup_hold.torque() if hold else self._fallback()"
  replace: "tau = self._fallback()"
  tests: ["tests/test_sim_modes.py::test_realtime_sim_holds_the_start_pose_until_the_first_command"]
# ---- ros2_control's effort topics (issue 24: vsd_ros/ros2_control.py, vsd_controller) ----------
- id: r2c-command-order
  what: the command's values go out in the description's order, not in command_joints' order
  file: src/vsd_ros/vsd_ros/ros2_control.py
  find: "self.index = np.array([arm_joints.index(n) for n in command_joints], dtype=np.intp)"
  replace: "self.index = np.arange(len(command_joints), dtype=np.intp)"
  tests: [src/vsd_controller/test/test_ros2_control.py]

- id: r2c-decode-order
  what: the sim reads a command's values in the description's order, not in command_joints' order
  file: src/vsd_ros/vsd_ros/ros2_control.py
  find: "tau[self.index] = values"
  replace: "tau[:] = values"
  tests: [src/vsd_controller/test/test_ros2_control.py]

- id: r2c-command-joints-missing
  what: command_joints missing a joint of the chain (or naming one twice) are accepted
  file: src/vsd_ros/vsd_ros/ros2_control.py
  find: "if unknown or missing or repeated:"
  replace: "if unknown:"
  tests: [src/vsd_controller/test/test_ros2_control.py]

- id: r2c-gravity-default
  what: in ros2_control mode gravity_compensation ignores the arm file's robot side (g(q) twice on a Panda)
  file: src/vsd_controller/vsd_controller/ros2_control.py
  find: "return default if compensates is None else not compensates"
  replace: "return default"
  tests: [src/vsd_controller/test/test_ros2_control.py]

- id: r2c-hold-always-gravity
  what: the hold is g(q) even where the robot compensates gravity itself (it then applies g twice)
  file: src/vsd_controller/vsd_controller/ros2_control.py
  find: "return g.copy() if gravity_compensation else np.zeros_like(g)   # hold: tau = g(q) or 0"
  replace: "return g.copy()"
  tests: [src/vsd_controller/test/test_ros2_control.py]

- id: r2c-no-hold-on-stop
  what: the controller stops (SIGINT, SIGTERM, an exception) without sending the hold (the effort controller keeps its last torque)
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "        self.output.stop('controller stopping')\n"
  replace: "        pass\n"
  tests: ["tests/test_ros2_control.py::test_the_last_command_is_the_hold[paper-SIGINT]"]

- id: r2c-no-hold-when-stale
  what: the controller stops commanding on stale states without sending the hold
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "            self.output.stop('joint_states stale')"
  replace: "            pass"
  tests: ["tests/test_ros2_control.py::test_the_last_command_is_the_hold[paper-stale]"]

- id: r2c-sim-no-robot-gravity
  what: the sim of a robot that compensates gravity itself (the Panda) applies the command without adding g(q)
  file: src/vsd_sim/vsd_sim/ros2_control.py
  find: "self.adds_gravity = bool(compensates) if choice == 'arm_file' else choice == 'on'"
  replace: "self.adds_gravity = choice == 'on'"
  tests: ["tests/test_ros2_control.py::test_the_sim_adds_gravity_where_the_robot_does"]

- id: law-rate-first-from-gravity-always
  what: "the first rate-limited command starts from g(q) even when the robot adds g(q) (gravity_compensation false, its hold zero)"
  file: src/vsd_controller/vsd_controller/law.py
  find: "previous = memory[1:] if memory[0] else tau_gravity"
  replace: "previous = memory[1:] if memory[0] else terms.g"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-rate-first-from-gravity-always
  what: the compiled first rate-limited command starts from g(q) even with gravity_compensation false
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "const double *previous = memory[0] != 0.0 ? memory + 1 : tau_g;"
  replace: "const double *previous = memory[0] != 0.0 ? memory + 1 : self->g;"
  tests: [src/vsd_controller/test/test_safety.py]

- id: law-rate-ramp-too-few-steps
  what: the ramp to the hold takes one step fewer than the rate allows (each step above rate dt)
  file: src/vsd_controller/vsd_controller/law.py
  find: "k = int(min(max(math.ceil(steps.max()) if steps.size else 1, 1), max(int(max_steps), 1)))"
  replace: "k = int(min(max(math.ceil(steps.max()) - 1 if steps.size else 1, 1), max(int(max_steps), 1)))"
  tests: [src/vsd_controller/test/test_safety.py, tests/test_ros2_control.py::test_the_stop_and_the_restart_keep_the_torque_rate_limit]

- id: command-output-hold-a-step
  what: the stop's hold sent as one torque step with max_torque_rate on
  file: src/vsd_controller/vsd_controller/command_output.py
  find: "ramp = self._ramp(tau)"
  replace: "ramp = [tau]"
  tests: [tests/test_ros2_control.py::test_the_stop_and_the_restart_keep_the_torque_rate_limit]

- id: command-output-hold-not-remembered
  what: after the hold the rate limit goes on from the command before it (a step from what the robot applies)
  file: src/vsd_controller/vsd_controller/command_output.py
  find: "self.node.law.commanded(tau)"
  replace: "pass"
  tests: [tests/test_ros2_control.py::test_the_stop_and_the_restart_keep_the_torque_rate_limit]

- id: law-memory-only-with-limit
  what: the previous command kept only while the rate limit is on (turned on at run time, it starts from g(q), a torque step)
  file: src/vsd_controller/vsd_controller/law.py
  find: "self.commanded(tau)"
  replace: "if options.max_torque_rate: self.commanded(tau)"
  tests: [src/vsd_controller/test/test_safety.py]

- id: fast-memory-only-with-limit
  what: the compiled law keeps the previous command only while the rate limit is on
  file: src/vsd_controller/vsd_controller/_fastlaw.c
  find: "for (int j = 0; j < n; j++) memory[j + 1] = tau[j];"
  replace: "if (self->rate_on) for (int j = 0; j < n; j++) memory[j + 1] = tau[j];"
  tests: [src/vsd_controller/test/test_safety.py]
- id: r2c-slow-states-not-said
  what: ros2_control mode answers a /joint_states 30x slower than the robot's update rate without a word (franka_ros2's joint_state_publisher merge)
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "slow = gap > SLOW_STATES_PERIODS * self._dt_ns"
  replace: "slow = False"
  tests: ["tests/test_faults_ros2_control.py::test_joint_states_slower_than_the_robot_are_warned"]

- id: r2c-no-hold-when-the-law-refuses
  what: fresh states the law refuses (not stale) leave the effort controller applying the last torque, no hold
  file: src/vsd_controller/vsd_controller/controller_node.py
  find: "                self.output.stop('the law refused a state')"
  replace: "                pass"
  tests: ["tests/test_ros2_control.py::test_states_the_law_refuses_get_the_hold_once"]

- id: r2c-sim-newer-arrival-not-replacing
  what: the sim refuses a second Float64MultiArray within the same step (not newer by its arrival stamp) and keeps applying the first
  file: src/vsd_sim/vsd_sim/ros2_control.py
  find: "                sim.command_age.clear(floor_ns=ns)   # a newer one within the same step replaces it"
  replace: "                pass"
  tests: ["tests/test_ros2_control.py::test_the_sim_ages_a_command_from_its_arrival"]

- id: r2c-publishers-counted-unresolved
  what: the controller counts the command topic's publishers on the parameter's name, not the remapped topic it publishes (no warning of a second sender)
  file: src/vsd_controller/vsd_controller/command_output.py
  find: "        self.topic = self.pub.topic_name    # as resolved (-r remappings, namespace): what the graph counts\n"
  replace: "\n"
  tests: ["tests/test_faults_ros2_control.py::test_two_publishers_on_a_remapped_command_topic_are_warned"]

- id: r2c-topic-name-unchecked
  what: a command_topic that is not a topic name passes the parameter check (rclpy's InvalidTopicNameException and a traceback at start-up)
  file: src/vsd_ros/vsd_ros/ros2_control.py
  find: "        validate_full_topic_name(expand_topic_name(name, 'node', '/'))\n"
  replace: "        pass\n"
  tests: ["tests/test_faults_ros2_control.py::test_bad_ros2_control_setup_stops_at_start"]

- id: r2c-sim-arrival-age
  what: the sim dates a Float64MultiArray a few steps before its arrival (expired on arrival, never applied)
  file: src/vsd_sim/vsd_sim/ros2_control.py
  find: "            ns = sim.awaiting_ns      # the arrival: the command answers the last published state"
  replace: "            ns = sim.awaiting_ns - 6 * sim._dt_ns"
  tests: ["tests/test_ros2_control.py::test_the_sim_ages_a_command_from_its_arrival"]

- id: record-start-state-at-first-clock
  what: a state stamped t = 0 before any /clock logged at the first /clock (out of stamp order in the bag)
  file: src/vsd_bag/vsd_bag/record.py
  find: "0 if zero_stamp and channel in self._stamped_before_clock else log,"
  replace: "log,"
  tests: [src/vsd_bag/test/test_record_play.py]

- id: setpoint-tf-every-moving-sample
  what: the setpoint TF frame sent with every sample of a moving set-point (/tf at 1 kHz, tf_period ignored)
  file: src/vsd_controller/vsd_controller/setpoint_tf.py
  find: "or (setpoint is not self._sent and not moving))"
  replace: "or setpoint is not self._sent)"
  tests: [tests/test_goal_motion.py]

# ---- the main loops on spin_until_future_complete (issue 21) ----------------------------------
- id: spin-forever-ignores-stop
  what: a process of several nodes (all_in_one) never ends on SIGINT / SIGTERM (its stop check never completes the future)
  file: src/vsd_ros/vsd_ros/run.py
  find: "if (stop or not rclpy.ok(context=context)) and not done.done():"
  replace: "if False and not done.done():"
  tests: ["tests/test_signals.py::test_all_in_one_and_play_end_cleanly"]

- id: run-until-ends-at-a-wall-check
  what: System.run_until ends at its 50 ms wall-clock check instead of right after the state at t_end
  file: src/vsd_bringup/vsd_bringup/system.py
  find: "if reached() and not done.done():"
  replace: "if False and not done.done():"
  tests: ["tests/test_nodes.py::test_fig2_converges_in_one_process_with_production_yaml"]

- id: foxglove-time-not-flushed
  what: the Foxglove view never sends the sim time its 20 Hz throttle held back, so the app's clock stops short of the sim's after a fast run or a pause
  file: src/vsd_viz/vsd_viz/foxglove_view.py
  find: "if (self._clock_ns is not None and self._clock_ns != self._broadcast_ns"
  replace: "if (False and self._clock_ns != self._broadcast_ns"
  tests: ["tests/test_foxglove.py::test_client_gets_server_info_and_the_advertised_schemas"]
