// Helpers for the store tests: a per-test scratch directory and a way to
// run numpy (/usr/bin/python3; the python3 on PATH may lack numpy).
//
// Thread-safety: test-only; use from the test's main thread.
#pragma once

#include <filesystem>
#include <string>

namespace toonstyle::store::testing {

// A fresh, empty directory unique to this process and call; removed by the
// destructor.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline constexpr const char* kSystemPython = "/usr/bin/python3";

// Runs `/usr/bin/python3 -c <code>` and returns its stdout; `*exit_code`
// gets the exit status (-1 when it could not be started).
std::string RunPython(const std::string& code, int* exit_code);

// True when /usr/bin/python3 can import numpy.
bool HaveNumpy();

}  // namespace toonstyle::store::testing
