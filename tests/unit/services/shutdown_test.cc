// The process-wide shutdown flag (services/common/deadline.h): once
// BeginShutdown ran, every CheckAlive says UNAVAILABLE "server shutting
// down" and CancelledFn stops core loops. The flag cannot be reset, so each
// check runs in a forked child (a death test).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "services/common/deadline.h"

namespace toonstyle::service {
namespace {

// Exits 0 when the flag behaves, else with the number of the failed check.
[[noreturn]] void CheckAfterShutdown() {
  if (ShuttingDown()) std::_Exit(1);
  if (!CheckAlive(nullptr, "rendering").ok()) std::_Exit(2);
  BeginShutdown();
  if (!ShuttingDown()) std::_Exit(3);
  const absl::Status st = CheckAlive(nullptr, "rendering");
  if (st.code() != absl::StatusCode::kUnavailable) std::_Exit(4);
  if (std::string(st.message()) != "server shutting down: stopped while rendering") {
    std::_Exit(5);
  }
  if (!CancelledFn(nullptr)()) std::_Exit(6);
  if (ShutdownStatus("").message() != "server shutting down") std::_Exit(7);
  std::_Exit(0);
}

TEST(Shutdown, CheckAliveIsUnavailableOnceShutdownBegan) {
  EXPECT_EXIT(CheckAfterShutdown(), ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace toonstyle::service
