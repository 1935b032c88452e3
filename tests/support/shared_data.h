// Locating the read-only ../shared folder from tests.
//
// The folder comes from $TOONSTYLE_SHARED_DIR, else the build's default
// (<source>/../shared). When a file a test needs is missing the test fails
// if $CI is "true" and is skipped (with the reason) otherwise:
//
//   const std::string path = TOONSTYLE_SHARED_FILE("data/bandai1");
//
// Thread-safety: the functions only read the environment; safe anywhere.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace toonstyle::testing {

// The shared/ folder in use (may not exist).
std::filesystem::path SharedDir();

// True when the CI environment variable is "true".
bool InCi();

}  // namespace toonstyle::testing

// Expands to the absolute path of shared/<rel>; if it does not exist, fails
// the current test under CI and skips it elsewhere, returning from the test.
#define TOONSTYLE_SHARED_FILE(rel)                                          \
  ([&]() -> std::string {                                                   \
    const auto p = ::toonstyle::testing::SharedDir() / (rel);               \
    return std::filesystem::exists(p) ? p.string() : std::string();         \
  }());                                                                     \
  if (!std::filesystem::exists(::toonstyle::testing::SharedDir() / (rel))) {\
    if (::toonstyle::testing::InCi()) {                                     \
      FAIL() << "shared file missing under CI: "                            \
             << (::toonstyle::testing::SharedDir() / (rel)).string();       \
    } else {                                                                \
      GTEST_SKIP() << "shared file not found: "                             \
                   << (::toonstyle::testing::SharedDir() / (rel)).string()  \
                   << " (set TOONSTYLE_SHARED_DIR)";                        \
    }                                                                       \
  }
