# Sourced by the bench scripts that time two threads (bench/thread_choice.sh,
# bench/triaxial_compare.sh, bench/step3d_compare.sh) from the repository root. two_cores prints
# the machine's own two-thread figure of the moment, from dem_bench_thread_cost (built in build/):
# each of two threads' busy time for half of a fixed arithmetic loop over half of one thread's
# time for all of it. About 1 where the two cores run independently; towards 2 where they share
# one (on this machine's virtual cores it has been seen at 1.04 and at 1.5-2.25 on the same day),
# so that a two-thread figure can be read against the state the machine was in.
two_cores() {
  cmake --build build -j2 --target dem_bench_thread_cost > /dev/null
  build/bench/dem_bench_thread_cost 20000 5000 |
    sed -n 's/.*busy \/ (one thread.s \/ 2): \([0-9.]*\).*/machine: two threads \1 (1 = independent cores)/p'
}
