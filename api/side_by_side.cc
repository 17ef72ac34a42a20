// side_by_side.cc: see side_by_side.h.
#include "api/side_by_side.h"

#include <algorithm>
#include <exception>
#include <vector>

namespace api {

void side_by_side(int threads, std::initializer_list<std::function<void()>> tasks) {
  const std::vector<std::function<void()>> v(tasks);
  std::vector<std::exception_ptr> err(v.size());
  const int n = static_cast<int>(v.size());
#pragma omp parallel for num_threads(std::max(1, threads)) schedule(dynamic, 1) if (threads > 1)
  for (int k = 0; k < n; ++k) {
    try {
      v[k]();
    } catch (...) {
      err[k] = std::current_exception();
    }
  }
  for (const std::exception_ptr& e : err)
    if (e) std::rethrow_exception(e);
}

}  // namespace api
