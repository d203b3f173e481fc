# Timing statistics of the simulator, published about once per second of wall time.

string MODE_LOCKSTEP = "lockstep"
string MODE_REALTIME = "realtime"

std_msgs/Header header            # stamp = sim time
string mode                       # one of the constants above
bool paused                       # stepping paused by the pause service
uint64 steps                      # physics steps since start (or last reset)
float64 sim_time                  # s
float64 real_time_factor          # sim time advanced / wall time elapsed over the last window
float64 period_jitter_p50         # realtime: |actual - nominal| step period, median over the window, s
float64 period_jitter_p99         # realtime: 99th percentile over the window, s
float64 period_jitter_max         # realtime: maximum over the window, s
uint64 missed_cycles              # realtime: cumulative cycles that started more than one period late
uint64 command_timeouts           # lockstep: cumulative steps taken without a fresh command (timeout policy applied)
uint64 rejected_commands          # cumulative effort commands rejected (NaN/Inf, wrong length or names)
uint64 clamped_commands           # cumulative effort commands clamped to the effort limits
