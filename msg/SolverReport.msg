# Solver statistics of the last step (berm_sim_node ~solver_stats).
Header header
uint64 step
uint32 particles
uint32 sphere_contacts
uint32 body_contacts
int32 iterations                 # PGS sweeps of the last solve
float64 residual                 # largest PGS update of the last sweep [m/s]
float64 max_penetration          # [m]
float64 wall_per_step            # wall time of the last step [s]
float64 real_time_factor         # simulated time / wall time since the start
