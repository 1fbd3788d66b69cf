# Health and timing of the plant (the hardware role), published a few times a second.
std_msgs/Header header
string model                 # furuta | double_furuta | spherical_scara
string clock_mode            # realtime | lockstep
string lifecycle_state       # unconfigured | inactive | active | finalized
bool fault                   # true until /plant/reset clears it
string fault_reason          # empty when there is no fault
bool estop                   # latched by /plant/estop until /plant/reset
bool watchdog_armed          # armed after the first accepted command
uint64 ticks                 # integration steps taken
uint64 overruns              # realtime ticks that started later than one period after their deadline
uint64 commands_received
uint64 commands_applied
uint64 commands_rejected     # non-finite, wrong length, or from the wrong time
uint64 commands_dropped      # dropped on purpose by the imperfection model
uint64 watchdog_trips
uint64 held_back            # lockstep: states that waited for a slow subscriber to acknowledge (none lost)
float64 period_mean_s        # measured tick period statistics since activation [s]
float64 period_p99_s
float64 period_max_s
float64[] applied_effort     # effort applied in the last tick [N*m]
