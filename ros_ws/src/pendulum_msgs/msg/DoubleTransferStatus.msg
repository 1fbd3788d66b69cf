# The double pendulum state transfer, published by the controller on ~/status
# (/controller/status) every status_decimation states while it is armed. SI units (REP 103).
std_msgs/Header header        # stamp: plant time of the state this status describes
string phase                  # idle | swing_up | stabilize_UD | pump_link2 | stabilize_UU | ... | aborted
string target                 # the chain's last equilibrium (or LC)
string equilibrium            # DD | UD | UU | DU | LC the state is at, empty in between
string path                   # the chain being run, e.g. DD-UD-UU
uint32 leg                    # index of the current leg of the chain (0: the first)
bool armed                    # false: the controller is not commanding the plant
float64 link1_energy          # link-1 energy E1, link 2 lumped at joint 2, zero hanging at rest [J]
float64 link1_energy_ud       # E1 at the Up-Down equilibrium, the swing-up target [J]
float64 link2_energy          # link-2 energy U2, zero hanging at rest [J]
float64 theta1_reference      # link-1 angle reference of the current law [rad]
float64 hold_time             # time the current target has been held [s]
float64 effort                # last commanded arm torque [N*m]
