# The six tyres every output step (berm_sim_node ~wheel_states).
Header header                    # stamp: /clock time; frame_id: world
float64 run_time                 # the scenario's time since the release [s] (restarts at ~reset)
float64 c1_x                     # the C1 line [m], world x
float64 c2_x                     # the C2 line [m], world x (NaN when C2 does not apply: S1)
berm_sim/WheelState[] wheels
