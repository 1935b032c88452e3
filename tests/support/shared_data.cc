#include "tests/support/shared_data.h"

#include <cstdlib>
#include <string_view>

namespace toonstyle::testing {

std::filesystem::path SharedDir() {
  if (const char* env = std::getenv("TOONSTYLE_SHARED_DIR"); env && *env) {
    return std::filesystem::path(env);
  }
  return std::filesystem::path(TOONSTYLE_DEFAULT_SHARED_DIR);
}

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string_view(ci) == "true";
}

}  // namespace toonstyle::testing
