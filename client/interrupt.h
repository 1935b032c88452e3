// Ctrl-C while watching a stream: SIGINT is blocked for the process and a
// watcher thread waits for it (sigtimedwait), then cancels the bound call.
// No work happens in a signal handler.
//
// Thread-safety: construct and destroy on the main thread, before/after the
// call; the watcher thread only touches the CancelHandle (thread-safe).
#pragma once

#include <atomic>
#include <csignal>
#include <thread>

#include "client/clients.h"

namespace toonstyle::cli {

class InterruptWatcher {
 public:
  explicit InterruptWatcher(CancelHandle* handle);
  ~InterruptWatcher();
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;

  bool interrupted() const { return interrupted_.load(); }

 private:
  CancelHandle* handle_;
  sigset_t set_;
  sigset_t old_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> interrupted_{false};
  std::thread thread_;
};

}  // namespace toonstyle::cli
