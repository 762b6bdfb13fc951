# What berm_sim_node is doing (~status, latched): published at every change of
# state and about once a second of wall time while generating or running.
# States (constants: no comment may follow a string constant on its line):
#   idle             no run (before the first one, or after a cancelled start)
#   generating_berm  filling and relaxing a berm (progress; message: the phase)
#   starting         settling and placing the truck on the berm
#   running, paused  a run (paused: ~pause, autostart false)
#   done             the run ended (message: stopped, passed, time_limit, cancelled, ...)
#   error            the run or its berm failed (message: why)
#   shutting_down    a signal, or exit_when_done after the run
string IDLE=idle
string GENERATING_BERM=generating_berm
string STARTING=starting
string RUNNING=running
string PAUSED=paused
string DONE=done
string ERROR=error
string SHUTTING_DOWN=shutting_down
Header header                    # stamp: /clock time
string state                     # one of the above
float64 progress                 # generating_berm: fraction of the sampled particles placed (0..1); else 0
float64 run_time                 # the run's simulated time since the release [s]
string run                       # the run's parameters, e.g. "S2 tri H 2 m 10 km/h coarse"
bool goal                        # the run is a ~run_scenario goal's (or a ~run_scenario service call's)
string message                   # detail: the generation phase, the end reason, the error
