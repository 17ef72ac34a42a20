# Sourced by the bench scripts that time two threads (bench/thread_choice.sh,
# bench/triaxial_compare.sh, bench/step3d_compare.sh) from the repository root. two_cores prints
# the machine's own two-thread figure of the moment, from dem_bench_thread_cost (built in build/):
# each of two threads' busy time for half of a fixed arithmetic loop over half of one thread's
# time for all of it. About 1 where the two cores run independently; towards 2 where they share
# one (on this machine's virtual cores it has been seen at 1.04 and at 1.5-2.25 on the same day),
# so that a two-thread figure can be read against the state the machine was in.
# A failed build or run, or an output it cannot read, prints "machine: two threads ?" with why.
two_cores() {
  if ! cmake --build build -j2 --target dem_bench_thread_cost > /dev/null 2>&1; then
    echo "machine: two threads ? (dem_bench_thread_cost did not build)"
    return 0
  fi
  build/bench/dem_bench_thread_cost 20000 5000 2>&1 |
    awk '/busy \/ \(one thread.s \/ 2\):/ { v = $0; sub(/.*\/ 2\): /, "", v); sub(/ .*/, "", v); f = 1 }
         END { if (f) print "machine: two threads " v " (1 = independent cores)";
               else print "machine: two threads ? (dem_bench_thread_cost gave no figure)" }'
}
