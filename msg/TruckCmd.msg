# Scripted truck command (berm_sim_node ~truck_cmd); it holds until the next one.
float64 drive_torque             # at the engine shaft [N m]; not 0: the gear box is engaged, 0: neutral
float64 brake_torque             # total over the six wheels [N m], >= 0
float64 steering_angle           # front wheels [rad], + left (not yet steered: refused unless 0)
