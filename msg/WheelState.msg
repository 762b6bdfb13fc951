# One tyre of the truck (berm_sim_node ~wheel_states). Berm frame = the
# world frame: the berm along y, its cross section centred on x = 0, the
# terrain z = 0, the truck coming from x < 0.
string name                      # URDF link, e.g. tyre_front_left
geometry_msgs/Point centre       # wheel centre [m], world frame
geometry_msgs/Vector3 velocity   # wheel centre velocity [m/s], world frame
float64 angular_speed            # spin about the axle [rad/s]
float64 contact_force            # total contact force on the tyre from rock and terrain [N]
bool berm_contact                # touching a particle in the last step
float64 climb                    # rise of the wheel centre since its first berm contact [m] (0 before)
bool crossed_c1                  # the wheel centre has reached the C1 line
bool crossed_c2                  # ... the C2 line (never in S1)
