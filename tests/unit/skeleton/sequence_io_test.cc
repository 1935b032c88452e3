// JSON and CSV round trips and the rejection of each kind of malformed input.
#include "core/skeleton/sequence_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "tests/unit/skeleton/test_util.h"

namespace toonstyle {
namespace {

using ::testing::HasSubstr;

// Values that stress the text form: tiny, huge, negative, non-short decimals.
SkeletonSequence Tricky() {
  std::mt19937 rng(7);
  SkeletonSequence s =
      testing::RandomPoses(&rng, testing::RandomProportion(&rng, 37.3), 12,
                           CoordinateSpace::kImage, 0.15);
  s.character = "Nezha, \"the\" kid\nline2 \\ end";
  s.motion_class = "walk";
  s.fps = 29.97;
  s.image_width = 640;
  s.image_height = 480;
  s.set(0, 0, {1e-300, -1.7976931348623157e308});
  s.confidence(0, 0) = 1;
  s.set(1, 3, {0.1 + 0.2, 1.0 / 3.0});
  s.confidence(1, 3) = 4.9406564584124654e-324;
  return s;
}

// Bitwise equality, NaN matching NaN.
void ExpectSame(const SkeletonSequence& a, const SkeletonSequence& b) {
  EXPECT_EQ(a.character, b.character);
  EXPECT_EQ(a.motion_class, b.motion_class);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.space, b.space);
  EXPECT_EQ(a.unit, b.unit);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  ASSERT_EQ(a.points.rows(), b.points.rows());
  ASSERT_EQ(b.points.cols(), kFeatureDim);
  for (int f = 0; f < a.num_frames(); ++f) {
    for (int c = 0; c < kFeatureDim; ++c) {
      const double x = a.points(f, c), y = b.points(f, c);
      EXPECT_TRUE((std::isnan(x) && std::isnan(y)) || x == y)
          << "frame " << f << " col " << c << ": " << x << " vs " << y;
    }
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_EQ(a.confidence(f, j), b.confidence(f, j));
    }
  }
}

std::string JsonError(const std::string& text) {
  auto r = ReadSequenceJson(text);
  return r.ok() ? "OK" : std::string(r.status().message());
}

std::string CsvError(const std::string& text) {
  auto r = ReadSequenceCsv(text);
  return r.ok() ? "OK" : std::string(r.status().message());
}

// Replaces the first occurrence of `from` (which must exist) by `to`.
std::string Replace(std::string s, const std::string& from,
                    const std::string& to) {
  const size_t pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

TEST(SequenceIo, JsonRoundTripIsExactIncludingMissingPoints) {
  const SkeletonSequence s = Tricky();
  ASSERT_TRUE(ValidateSequence(s).ok());
  const std::string text = WriteSequenceJson(s);
  EXPECT_THAT(text, HasSubstr("\"format\":\"toonstyle.sequence\""));
  EXPECT_THAT(text, HasSubstr("null"));
  auto back = ReadSequenceJson(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSame(s, *back);
}

TEST(SequenceIo, CsvRoundTripIsExactIncludingMissingPoints) {
  const SkeletonSequence s = Tricky();
  const std::string text = WriteSequenceCsv(s);
  EXPECT_THAT(text, HasSubstr("frame,pelvis_x,pelvis_y,pelvis_c,r_hip_x"));
  EXPECT_THAT(text, HasSubstr(",,,"));
  auto back = ReadSequenceCsv(text);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSame(s, *back);
}

TEST(SequenceIo, EmptySequenceRoundTrips) {
  SkeletonSequence s;
  s.Resize(0);
  auto j = ReadSequenceJson(WriteSequenceJson(s));
  auto c = ReadSequenceCsv(WriteSequenceCsv(s));
  ASSERT_TRUE(j.ok() && c.ok());
  EXPECT_EQ(j->num_frames(), 0);
  EXPECT_EQ(c->num_frames(), 0);
}

TEST(SequenceIo, FileDispatchByExtensionRoundTrips) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("toonstyle_skel_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const SkeletonSequence s = Tricky();
  for (const char* name : {"a.json", "b.CSV"}) {
    ASSERT_TRUE(WriteSequenceFile(dir / name, s).ok()) << name;
    auto back = ReadSequenceFile(dir / name);
    ASSERT_TRUE(back.ok()) << back.status();
    ExpectSame(s, *back);
  }
  EXPECT_THAT(std::string(ReadSequenceFile(dir / "c.txt").status().message()),
              HasSubstr("unknown extension"));
  EXPECT_THAT(
      std::string(ReadSequenceFile(dir / "none.json").status().message()),
      HasSubstr("none.json"));
  SkeletonSequence bad = s;
  bad.fps = -1;
  EXPECT_FALSE(WriteSequenceFile(dir / "bad.json", bad).ok());
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.json"));
  std::filesystem::remove_all(dir);
}

TEST(SequenceIo, JsonRejectsEachMalformedInputWithItsLocation) {
  SkeletonSequence s = Tricky();
  s.set(2, 1, {5, 6});  // make frame 2, r_hip a known present point
  s.confidence(2, 1) = 0.5;
  const std::string good = WriteSequenceJson(s);
  ASSERT_EQ(JsonError(good), "OK");
  EXPECT_THAT(JsonError("{\"format\": "), HasSubstr("invalid JSON"));
  EXPECT_THAT(JsonError("[1,2]"), HasSubstr("must be an object"));
  EXPECT_THAT(JsonError(Replace(good, "toonstyle.sequence", "other")),
              HasSubstr("field \"format\""));
  EXPECT_THAT(JsonError(Replace(good, "\"version\":1", "\"version\":2")),
              HasSubstr("unsupported version 2"));
  EXPECT_THAT(
      JsonError(Replace(good, "\"space\":\"image\"", "\"space\":\"screen\"")),
      HasSubstr("field \"space\""));
  EXPECT_THAT(JsonError(Replace(good, "\"fps\":29.97", "\"fps\":\"fast\"")),
              HasSubstr("field \"fps\": must be a number"));
  EXPECT_THAT(JsonError(Replace(good, "\"fps\":29.97", "\"fps\":1e400")),
              ::testing::AnyOf(HasSubstr("invalid JSON"), HasSubstr("fps")));
  EXPECT_THAT(JsonError(Replace(good, "\"r_knee\",", "\"knee\",")),
              HasSubstr("entry 2 must be \"r_knee\""));
  EXPECT_THAT(JsonError(Replace(good, ",\"r_wrist\"]", "]")),
              HasSubstr("must list the 17 joints"));
  EXPECT_THAT(JsonError(Replace(good, "[5.0,6.0,0.5]", "[5.0,\"6\",0.5]")),
              HasSubstr("frame 2, joint r_hip: y is not a number"));
  EXPECT_THAT(JsonError(Replace(good, "[5.0,6.0,0.5]", "[5.0,NaN,0.5]")),
              HasSubstr("invalid JSON"));
  EXPECT_THAT(JsonError(Replace(good, "[5.0,6.0,0.5]", "[5.0,6.0]")),
              HasSubstr("frame 2, joint r_hip: must be null or [x, y, conf]"));
  EXPECT_THAT(JsonError(Replace(good, "[5.0,6.0,0.5]", "[5.0,6.0,1.5]")),
              HasSubstr("frame 2, joint r_hip: confidence 1.5"));
  EXPECT_THAT(JsonError(Replace(good, "[5.0,6.0,0.5],", "")),
              HasSubstr("frame 2: must be an array of 17 points"));
  EXPECT_THAT(
      JsonError(Replace(good, "\"image_width\":640", "\"image_width\":-3")),
      HasSubstr("field \"image_width\": -3 outside"));
  EXPECT_THAT(JsonError(Replace(good, "\"frames\":", "\"frames_\":")),
              HasSubstr("field \"frames\": missing"));
}

TEST(SequenceIo, CsvRejectsEachMalformedInputWithItsLine) {
  SkeletonSequence s = Tricky();
  s.set(2, 1, {5, 6});
  s.confidence(2, 1) = 0.5;
  s.fps = 25;  // written as "25", easy to edit in place
  const std::string good = WriteSequenceCsv(s);
  ASSERT_EQ(CsvError(good), "OK");
  // Metadata is lines 1-9, the header row line 10, frame f on line 11 + f.
  EXPECT_THAT(CsvError(Replace(good, "# fps: 25", "# fps: nan")),
              HasSubstr("line 5: fps \"nan\" is not a finite number"));
  EXPECT_THAT(CsvError(Replace(good, "# fps: 25\n", "")),
              HasSubstr("missing \"# fps:\" line"));
  EXPECT_THAT(CsvError(Replace(good, "# space: image", "# space: screen")),
              HasSubstr("line 6: unknown coordinate space"));
  EXPECT_THAT(CsvError(Replace(good, "# version: 1", "# version: 9")),
              HasSubstr("line 2: unsupported version"));
  EXPECT_THAT(CsvError(Replace(good, "# unit: px", "# unit px")),
              HasSubstr("line 7: metadata line"));
  EXPECT_THAT(CsvError(Replace(good, "r_knee_x", "knee_x")),
              HasSubstr("line 10: header row"));
  EXPECT_THAT(CsvError(Replace(good, "\n2,", "\n7,")),
              HasSubstr("line 13: field frame: \"7\", expected 2"));
  EXPECT_THAT(
      CsvError(Replace(good, ",5,6,0.5,", ",5,abc,0.5,")),
      HasSubstr(
          "line 13: frame 2, joint r_hip, field r_hip_y: \"abc\" is not"));
  EXPECT_THAT(CsvError(Replace(good, ",5,6,0.5,", ",5,inf,0.5,")),
              HasSubstr("field r_hip_y: \"inf\" is not a finite number"));
  EXPECT_THAT(CsvError(Replace(good, ",5,6,0.5,", ",5,1e999,0.5,")),
              HasSubstr("field r_hip_y: \"1e999\""));
  EXPECT_THAT(CsvError(Replace(good, ",5,6,0.5,", ",5,6,,")),
              HasSubstr("field r_hip_c: \"\" is empty"));
  EXPECT_THAT(CsvError(Replace(good, ",5,6,0.5,", ",5,6,2,")),
              HasSubstr("frame 2, joint r_hip: confidence 2"));
  // Truncated: the last row loses its tail.
  const std::string truncated = good.substr(0, good.size() - 40);
  EXPECT_THAT(CsvError(truncated), HasSubstr("frame 11: expected 52 cells"));
  EXPECT_THAT(
      CsvError(Replace(good, "# image_width: 640", "# image_width: 99999999")),
      HasSubstr("line 8: image_width"));
}

TEST(SequenceIo, CsvAcceptsCrlfLineEndings) {
  const SkeletonSequence s = Tricky();
  std::string text = WriteSequenceCsv(s), crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  auto back = ReadSequenceCsv(crlf);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->num_frames(), s.num_frames());
}

}  // namespace
}  // namespace toonstyle
