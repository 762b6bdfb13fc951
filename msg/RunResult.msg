# The result of a scenario run (berm_sim_node ~result, latched; ~run_scenario).
# The same figures as `berm_sim run --json` (README "berm_sim run").
string scenario                  # S1 ... S4, back-analysis
string berm                      # Tri, Tra1, Tra2, BackAnalysis
float64 height_m
float64 top_width_m
float64 length_m
float64 speed_kmh
float64 angle_deg
string resolution                # coarse, full
uint32 particles
bool stopped                     # the berm arrested the truck
string end_reason                # stopped, passed, berm_end (the truck reached an end of the berm), time_limit
bool passed_c1
bool passed_c2                   # false in S1 (C2 does not apply)
float64 c1_x_m
float64 c2_x_m
float64 max_wheel_x_m            # largest wheel displacement past first contact [m]
float64 max_wheel_pos_m          # stopping position: largest wheel x reached [m]
float64 max_climb_m
float64 stop_time_s
float64 stopping_distance_m
float64 wall_s
string json                      # the whole result as berm_sim run writes it
