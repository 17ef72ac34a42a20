// thread_cost.cc: does a thread run slower when a second thread of the same process works beside
// it? A compute loop (a square root and a few flops per element, no shared writes) over n
// doubles, split between T OpenMP threads of one process, with the busy time of each thread
// measured inside the region; and the same loop with one thread, for comparison. On an ideal
// machine each of two threads is busy for half the one-thread time.
//
//   dem_bench_thread_cost [N=20000] [ITERATIONS=20000]
// Prints, per thread count, the wall time per iteration and each thread's busy time [us], and
// the ratio busy(2 threads) / (busy(1 thread) / 2). Run two copies pinned to different cores
// (taskset) to see the same loop in separate processes.
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 20000;
  const int iters = argc > 2 ? std::atoi(argv[2]) : 20000;
  if (n <= 0 || iters <= 0) {
    std::fprintf(stderr, "usage: dem_bench_thread_cost [N>0] [ITERATIONS>0]\n");
    return 2;
  }
  double busy1 = 0;
  for (int T : {1, 2}) {
    std::vector<double> a(n, 1.0), b(n, 0.5), c(n, 0.0);
    std::vector<double> busy(T, 0.0);
    const double t0 = omp_get_wtime();
    for (int it = 0; it < iters; ++it) {
#pragma omp parallel num_threads(T)
      {
        const int t = omp_get_thread_num(), nt = omp_get_num_threads();
        const int lo = static_cast<int>(static_cast<long>(n) * t / nt);
        const int hi = static_cast<int>(static_cast<long>(n) * (t + 1) / nt);
        const double s = omp_get_wtime();
        for (int r = 0; r < 4; ++r) {
#pragma omp simd
          for (int i = lo; i < hi; ++i) {
            c[i] = std::sqrt(a[i] * 1.0000001 + b[i]) + c[i] * 0.5;
            a[i] = c[i] * 0.999;
          }
        }
        busy[t] += omp_get_wtime() - s;
      }
    }
    const double wall = omp_get_wtime() - t0;
    double check = 0;
    for (double v : c) check += v;
    std::printf("threads %d: wall %.2f us/iteration, busy", T, 1e6 * wall / iters);
    for (double v : busy) std::printf(" %.2f", 1e6 * v / iters);
    if (T == 1) busy1 = busy[0];
    else std::printf(" us; busy / (one thread's / 2): %.2f", (busy[0] + busy[1]) / 2 / (busy1 / 2));
    std::printf(" (checksum %.6g)\n", check);
  }
  return 0;
}
