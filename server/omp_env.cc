// omp_env.cc: see omp_env.h.
#include "server/omp_env.h"

#include <unistd.h>

#include <cstdlib>

namespace server {

void start_with_short_omp_spin(char** argv) {
  if (std::getenv("GOMP_SPINCOUNT") != nullptr || std::getenv("OMP_WAIT_POLICY") != nullptr) return;
  if (setenv("GOMP_SPINCOUNT", kGompSpinCount, 1) != 0) return;
  execv("/proc/self/exe", argv);  // returns only if it failed
}

}  // namespace server
