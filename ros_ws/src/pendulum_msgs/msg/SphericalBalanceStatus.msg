# The spherical pendulum balance on the SCARA arm, published by the controller on ~/status
# (/controller/status) every status_decimation states while it is armed. Estimates are the
# observer's (the controller never sees the true pendulum angles). SI units (REP 103).
std_msgs/Header header        # stamp: plant time of the state this status describes
string phase                  # idle | balancing | fallen | stopped
bool armed                    # false: the controller is not commanding the plant
float64 x3                    # estimated pendulum deviation from upright, first direction [rad]
float64 x4                    # estimated pendulum deviation from upright, second direction [rad]
float64 x3_rate               # its estimated rate [rad/s]
float64 x4_rate               # [rad/s]
float64 tip_delay             # plant time between the last applied tip reading and its state [s]; -1: none yet
uint32 tips_applied           # tip readings the observer has applied since arming
float64 energy                # pendulum energy about its pivot, from the estimate [J]
float64 energy_reference      # that energy upright at rest, mp g lp [J]
float64 tip_speed             # estimated speed of the pendulum tip relative to its pivot [m/s]
float64[2] effort             # last commanded torques of the two SCARA joints [N*m]
