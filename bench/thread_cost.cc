// thread_cost.cc: does a thread run slower when a second thread of the same process works beside
// it? A compute loop (a square root and a few flops per element, no shared writes) over n
// doubles, split between T OpenMP threads of one process, with the busy time of each thread
// measured inside the region; and the same loop with one thread, for comparison. On an ideal
// machine each of two threads is busy for half the one-thread time.
//
//   dem_bench_thread_cost [N=20000] [ITERATIONS=20000]
//   dem_bench_thread_cost sync [ITERATIONS=200000]
// sync: the cost of meeting on two threads, per use [us]: an empty OpenMP region (its fork and
// join, as a step per region paid) and a spinning barrier inside one region (as core/simulation.cc
// meets three times a step).
// Prints, per thread count, the wall time per iteration and each thread's busy time [us], and
// the ratio busy(2 threads) / (busy(1 thread) / 2). Run two copies pinned to different cores
// (taskset) to see the same loop in separate processes.
#include <omp.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

// a reusable spinning barrier of the kind core/simulation.cc uses (without its yield)
struct Barrier {
  std::atomic<int> count{0}, gen{0};
  void wait(int n) {
    const int g = gen.load(std::memory_order_relaxed);
    if (count.fetch_add(1, std::memory_order_acq_rel) + 1 == n) {
      count.store(0, std::memory_order_relaxed);
      gen.store(g + 1, std::memory_order_release);
      return;
    }
    while (gen.load(std::memory_order_acquire) == g) {
#if defined(__x86_64__) || defined(__i386__)
      __builtin_ia32_pause();
#endif
    }
  }
};

int sync_cost(int iters) {
  for (int round = 0; round < 3; ++round) {
    const double t0 = omp_get_wtime();
    for (int i = 0; i < iters; ++i) {
#pragma omp parallel num_threads(2)
      { asm volatile(""); }
    }
    const double t1 = omp_get_wtime();
    Barrier b;
#pragma omp parallel num_threads(2)
    for (int i = 0; i < iters; ++i) b.wait(omp_get_num_threads());
    const double t2 = omp_get_wtime();
    std::printf("round %d: empty OpenMP region (fork and join) %.3f us, spinning barrier %.3f us\n",
                round + 1, 1e6 * (t1 - t0) / iters, 1e6 * (t2 - t1) / iters);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "sync") {
    const int iters = argc > 2 ? std::atoi(argv[2]) : 200000;
    if (iters <= 0) {
      std::fprintf(stderr, "usage: dem_bench_thread_cost sync [ITERATIONS>0]\n");
      return 2;
    }
    return sync_cost(iters);
  }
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
