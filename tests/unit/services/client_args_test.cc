// client/args.h: the command-line parser of the toonstyle client.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/args.h"

namespace toonstyle::cli {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

ArgSpec Spec() {
  ArgSpec s;
  s.value_flags = {"out", "title", "rank", "alpha"};
  s.bool_flags = {"create"};
  return s;
}

TEST(ClientArgs, PositionalsValuesRepeatsAndAlias) {
  auto a = Args::Parse({"a.json", "--title", "one", "b.json", "--title=two",
                        "-o", "out.mp4", "--create"},
                       Spec());
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_THAT(a->positional(), ElementsAre("a.json", "b.json"));
  EXPECT_THAT(a->GetAll("title"), ElementsAre("one", "two"));
  EXPECT_EQ(*a->Get("out"), "out.mp4");
  EXPECT_TRUE(a->Has("create"));
  EXPECT_FALSE(a->Has("rank"));
  EXPECT_FALSE(a->help());
}

TEST(ClientArgs, NumbersAreCheckedNamingTheFlag) {
  auto a = Args::Parse({"--rank", "8", "--alpha", "x1"}, Spec());
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(*a->GetInt("rank", 0), 8);
  EXPECT_EQ(*a->GetInt("missing", 5), 5);
  EXPECT_THAT(std::string(a->GetDouble("alpha", 0).status().message()),
              HasSubstr("--alpha"));
}

TEST(ClientArgs, UnknownFlagsAndMissingValuesFail) {
  EXPECT_THAT(std::string(Args::Parse({"--bogus"}, Spec()).status().message()),
              HasSubstr("--bogus"));
  EXPECT_THAT(std::string(Args::Parse({"--out"}, Spec()).status().message()),
              HasSubstr("needs a value"));
  EXPECT_FALSE(Args::Parse({"--create=yes"}, Spec()).ok());
  auto help = Args::Parse({"x", "--help"}, Spec());
  ASSERT_TRUE(help.ok());
  EXPECT_TRUE(help->help());
}

}  // namespace
}  // namespace toonstyle::cli
