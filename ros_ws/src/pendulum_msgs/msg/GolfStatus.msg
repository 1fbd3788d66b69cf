# The golf experiment's swing, published by the controller on ~/status (/controller/status)
# every status_decimation states while it is armed. SI units (REP 103); the regulation errors
# are the dimensionless quantities of the paper's Fig. 5.
std_msgs/Header header        # stamp: plant time of the state this status describes
string phase                  # idle | accelerate | approach | impact | follow_through | done | aborted
bool armed                    # false: the controller is not commanding the plant
float64 energy                # pendulum energy about its pivot [J]; NaN before the first state
float64 energy_reference      # energy the current phase regulates to [J]
float64 rho1                  # normalised energy error 2 (E - E_ref) / E_unit [1]
float64 rho2                  # normalised base angle error -beta (theta0 - theta0_ref) [1]
float64 rho3                  # normalised base rate error -beta dtheta0 / omega0 [1]
float64 sigma                 # switching function k rho2 + rho3 of the current law [1]
float64 head_speed            # club head speed [m/s]; NaN before the first state
float64 effort                # last commanded arm torque [N*m]
