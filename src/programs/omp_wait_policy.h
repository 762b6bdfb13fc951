// Every berm_sim program's first step: OpenMP threads that wait sleep
// instead of spin, unless the user chose (OMP_WAIT_POLICY or GOMP_SPINCOUNT
// set).
//
// A step of the solver has some 120 parallel regions (the stages' loops and
// one per PGS sweep) and a wait per colour in each sweep. libgomp's default
// lets a waiting thread spin for about 300,000 pause instructions
// (milliseconds) before it sleeps. On a busy machine (a build, another run,
// a shared cluster node) a spinning thread never sleeps, so the scheduler
// does not favour it when its work arrives, and the thread it waits for
// shares a core with the other process: each wait then lasts up to a time
// slice. Beside one busy process, a 2-thread run took 58.8 s against 22.1 s
// on one thread; with passive waits it takes 18.7 s
// (bench/README.md, "threads that sleep"). With OMP_WAIT_POLICY=passive a
// waiting thread sleeps at once (futex); on an idle machine the run is as
// fast.
//
// libgomp reads its environment once, in its own constructor, before
// main(); a setenv() before that is undone by the C library's start-up
// (which resets environ), so the only way to give libgomp a setting is its
// environment at exec: passiveOmpWait sets OMP_WAIT_POLICY=passive and
// re-executes the program (/proc/self/exe, the same argv and pid). It does
// nothing when either variable is set (the new image sees it set: no loop),
// under valgrind (the new image would run outside the tool), or when exec
// fails. Results do not depend on it (threads only change the wall time).
#pragma once

namespace berm_sim {

/// Call first in main(), before any thread starts; may not return (exec).
void passiveOmpWait(char** argv);

}  // namespace berm_sim
