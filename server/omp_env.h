// omp_env.h: the OpenMP wait policy of the dem and demd processes.
//
// libgomp lets a thread that waits (at the end of a parallel region, for the next one) spin for a
// long while before it sleeps. On a quiet machine that costs nothing, but when another process
// holds one of the cores, a two-thread job spends much of its time spinning for a thread that is
// not running. With a busy loop beside it on the 2-core machine, the default d50 = 5 mm job took
// 105 s on two threads with libgomp's default, 61-68 s with GOMP_SPINCOUNT=1000 and 30 s on one
// thread (18 s on two threads on the quiet machine; docs/benchmarks.md, "Threads"). On the quiet
// machine GOMP_SPINCOUNT=1000 changed nothing measurable.
#pragma once

namespace server {

// The spin count the processes run with unless the user chose one [-].
inline constexpr const char* kGompSpinCount = "1000";

// Called first in main(): unless GOMP_SPINCOUNT or OMP_WAIT_POLICY is set, sets GOMP_SPINCOUNT and
// starts the same program again with the same arguments (libgomp reads its settings when it is
// loaded, before main, so a variable set now would come too late). The process keeps its id. If
// the new start fails, the program goes on with libgomp's defaults. To run without the new start
// (under valgrind, whose tools do not follow it by default), set GOMP_SPINCOUNT yourself.
void start_with_short_omp_spin(char** argv);

}  // namespace server
