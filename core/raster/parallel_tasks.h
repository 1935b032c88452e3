// Internal to core/raster: runs numbered tasks on a bounded set of threads
// started for one call (the calling thread is one of them), in phases that
// follow each other. Tasks are taken in turn from an atomic counter, so
// which thread runs a task varies, never what the task computes.
//
// Thread-safety: reentrant; the task functions must be safe to run
// concurrently for different task numbers of the same phase.
#pragma once

#include <algorithm>
#include <atomic>
#include <functional>
#include <thread>
#include <vector>

namespace toonstyle::raster::internal {

struct TaskPhase {
  int num_tasks = 0;
  std::function<void(int task)> run;
};

// Runs phases[0]'s tasks, then (once all of them are done) phases[1]'s, and
// so on, on min(num_threads, most tasks of a phase) threads; num_threads <= 1
// runs everything on the calling thread, in task order. A thread waits for
// tasks others have taken to finish, never for another thread to arrive, so
// a helper that the OS schedules late (a busy machine) delays nothing: the
// threads that run take its share.
inline void RunTaskPhases(int num_threads, const std::vector<TaskPhase>& phases) {
  int most = 0;
  for (const TaskPhase& p : phases) most = std::max(most, p.num_tasks);
  const int threads = std::max(1, std::min(num_threads, most));
  if (threads == 1) {
    for (const TaskPhase& p : phases) {
      for (int i = 0; i < p.num_tasks; ++i) p.run(i);
    }
    return;
  }
  std::vector<std::atomic<int>> next(phases.size()), done(phases.size());
  for (size_t k = 0; k < phases.size(); ++k) {
    next[k].store(0, std::memory_order_relaxed);
    done[k].store(0, std::memory_order_relaxed);
  }
  auto work = [&] {
    for (size_t k = 0; k < phases.size(); ++k) {
      const int n = phases[k].num_tasks;
      for (int i; (i = next[k].fetch_add(1, std::memory_order_relaxed)) < n;) {
        phases[k].run(i);
        done[k].fetch_add(1, std::memory_order_acq_rel);
      }
      // The next phase reads what this one wrote: wait for the tasks still running.
      while (done[k].load(std::memory_order_acquire) < n) std::this_thread::yield();
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& th : pool) th.join();
}

}  // namespace toonstyle::raster::internal
