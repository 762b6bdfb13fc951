# berm_sim_node parameters without a launch arg (README.md "ROS node"),
# loaded by launch/scenario.launch into the node's private namespace (its
# `params` arg picks another file). The launch args set the rest; a key given
# both here and as a launch arg takes the launch arg's value.
h: 0.001              # solver time step [s] (the coarse S2 default of berm_sim run)
iterations: 50        # most PGS sweeps per step
active_set: 0.0001    # active-set sweeps [m/s] (0: every contact every sweep)
seed: 1               # berm sampling seed
render_width: 960     # rendered frame size [px] (render:=true)
render_height: 540
# record_topics: [/tf, /berm_sim_node/wheel_states]   # recorded topics; absent: all
# Bounds on every run, those a ~run_scenario request starts included
# (docs/security.md); a request beyond one is refused naming it.
max_sim_time_s: 600.0   # ~max_time and a request's max_time at most [s] (at most 600)
max_particles: 1000000  # a berm file's particle count, or a generated berm's estimate, at most
