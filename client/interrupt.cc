#include "client/interrupt.h"

#include <pthread.h>

#include <ctime>

namespace toonstyle::cli {

InterruptWatcher::InterruptWatcher(CancelHandle* handle) : handle_(handle) {
  sigemptyset(&set_);
  sigaddset(&set_, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set_, &old_);
  thread_ = std::thread([this] {
    const timespec tick{0, 100'000'000};  // re-check stop_ every 100 ms
    while (!stop_.load()) {
      if (sigtimedwait(&set_, nullptr, &tick) == SIGINT) {
        interrupted_.store(true);
        handle_->Cancel();
        return;
      }
    }
  });
}

InterruptWatcher::~InterruptWatcher() {
  stop_.store(true);
  thread_.join();
  pthread_sigmask(SIG_SETMASK, &old_, nullptr);
}

}  // namespace toonstyle::cli
