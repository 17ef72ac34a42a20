// side_by_side.h: runs a few independent tasks (a frame's analyses, its files' texts) at once on
// the job's threads, with the exceptions of the serial code.
#pragma once
#include <functional>
#include <initializer_list>

namespace api {

// Runs the tasks side by side on up to `threads` OpenMP threads and returns when all are done.
// An exception in a task is caught there and rethrown here, the first task's first (one
// escaping an OpenMP region would end the whole process, the daemon with it), so a bad frame
// fails its job as it did serially. Each task must touch only its own results.
void side_by_side(int threads, std::initializer_list<std::function<void()>> tasks);

}  // namespace api
