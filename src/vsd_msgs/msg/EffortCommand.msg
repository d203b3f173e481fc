# Joint torque command from the controller to the simulator (or to a real arm's effort interface).
# A standard sensor_msgs/JointState could carry the numbers, but the lockstep protocol needs the
# command to name the state it answers; this message makes that contract explicit.

std_msgs/Header header   # stamp = header.stamp of the sensor_msgs/JointState this command answers (sim time); frame_id unused
string[] name            # joint names, same order as effort (joint1..joint7)
float64[] effort         # joint torques, N m, positive about each joint's axis (DH z_{i-1})
