// The berm_sim commands besides `validate` (berm_sim.cpp).
#pragma once

namespace berm_sim {

/// `berm_sim run ...`: one truck-berm scenario run (run_command.cpp).
int runCommand(int argc, char** argv);

/// `berm_sim sweep ...`: speed sweeps, critical velocities, design charts (sweep_command.cpp).
int sweepCommand(int argc, char** argv);

/// `berm_sim sweep-task LIST [INDEX]`: one array task of a Slurm sweep (sweep_command.cpp).
int sweepTaskCommand(int argc, char** argv);

/// `berm_sim render-bag ...`: frames from a bag the node recorded (render_bag_command.cpp; catkin builds only).
int renderBagCommand(int argc, char** argv);

}  // namespace berm_sim
