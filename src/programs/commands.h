// The berm_sim commands besides `validate` (berm_sim.cpp).
#pragma once

namespace berm_sim {

/// `berm_sim run ...`: one truck-berm scenario run (run_command.cpp).
int runCommand(int argc, char** argv);

/// Reads run's options (--file, then the command line) and checks them as
/// runCommand does before any work, and returns; false for --help. A bad
/// option is a usage error (cli.h). For the fuzz target of the --file YAML.
bool checkRunOptions(int argc, char** argv);

/// The same for sweep's options: parsed, checked and expanded into the
/// sweep's runs (the sweep folder is not looked at).
bool checkSweepOptions(int argc, char** argv);

/// `berm_sim sweep ...`: speed sweeps, critical velocities, design charts (sweep_command.cpp).
int sweepCommand(int argc, char** argv);

/// `berm_sim sweep-task LIST [INDEX]`: one array task of a Slurm sweep (sweep_command.cpp).
int sweepTaskCommand(int argc, char** argv);

/// `berm_sim help-params ...`: the run parameters' table for the docs (help_params_command.cpp).
int helpParamsCommand(int argc, char** argv);

/// `berm_sim render-bag ...`: frames from a bag the node recorded (render_bag_command.cpp; catkin builds only).
int renderBagCommand(int argc, char** argv);

}  // namespace berm_sim
