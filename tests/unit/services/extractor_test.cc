// services/extractor: clip protocol (frames), format inference. The trackers
// are tested in tests/unit/tracking, video upload in extract_clip_test.cc.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <opencv2/imgcodecs.hpp>

#include "services/extractor/clip_extraction.h"
#include "services/extractor/motion_import.h"
#include "tests/support/shared_data.h"

namespace toonstyle::service {
namespace {

using ::testing::HasSubstr;

v1::ClipChunk HeaderChunk(const std::string& tracker = "") {
  v1::ClipChunk c;
  c.mutable_header()->set_character("nezha");
  c.mutable_header()->set_motion_class("run");
  c.mutable_header()->set_fps(12);
  c.mutable_header()->set_tracker(tracker);
  return c;
}

v1::ClipChunk FrameChunk(int w, int h) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(200, 100, 50));
  std::vector<uchar> png;
  cv::imencode(".png", img, png);
  v1::ClipChunk c;
  c.set_frame(std::string(png.begin(), png.end()));
  return c;
}

v1::ClipChunk KeyChunk(int index, double v) {
  v1::ClipChunk c;
  c.mutable_keyframe()->set_frame_index(index);
  for (int i = 0; i < kFeatureDim; ++i) c.mutable_keyframe()->add_points(v);
  return c;
}

TEST(ClipExtraction, FullStreamYieldsLabelledImageSequence) {
  ClipExtraction x;
  ASSERT_TRUE(x.Accept(HeaderChunk()).ok());
  ASSERT_TRUE(x.Accept(KeyChunk(0, 4.0)).ok());
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(x.Accept(FrameChunk(32, 24)).ok());
  ASSERT_TRUE(x.Accept(KeyChunk(4, 8.0)).ok());
  int progress_calls = 0;
  auto result = x.Finish([&](int, int, std::string_view stage) {
    EXPECT_EQ(stage, "interpolate");
    return ++progress_calls > 0;
  });
  ASSERT_TRUE(result.ok()) << result.status();
  const SkeletonSequence* seq = &result->sequence;
  EXPECT_EQ(progress_calls, 5);
  EXPECT_EQ(seq->num_frames(), 5);
  EXPECT_EQ(seq->character, "nezha");
  EXPECT_EQ(seq->motion_class, "run");
  EXPECT_EQ(seq->fps, 12);
  EXPECT_EQ(seq->image_width, 32);
  EXPECT_EQ(seq->image_height, 24);
  EXPECT_DOUBLE_EQ(seq->points(2, 9), 6.0);
  EXPECT_EQ(x.header().tracker(), "interpolate");
}

TEST(ClipExtraction, ProtocolViolationsAreInvalidArgument) {
  ClipExtraction no_header;
  EXPECT_THAT(std::string(no_header.Accept(FrameChunk(8, 8)).message()),
              HasSubstr("header"));

  ClipExtraction bad_tracker;
  const auto st = bad_tracker.Accept(HeaderChunk("optical"));
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(st.message()), HasSubstr("header.tracker"));
  EXPECT_THAT(std::string(st.message()), HasSubstr("interpolate, lk"));

  ClipExtraction frames;
  ASSERT_TRUE(frames.Accept(HeaderChunk()).ok());
  ASSERT_TRUE(frames.Accept(FrameChunk(16, 16)).ok());
  v1::ClipChunk garbage;
  garbage.set_frame("not an image");
  EXPECT_THAT(std::string(frames.Accept(garbage).message()), HasSubstr("frame 1"));
  EXPECT_THAT(std::string(frames.Accept(FrameChunk(16, 20)).message()),
              HasSubstr("16 x 20"));
  v1::ClipChunk short_key = KeyChunk(0, 1.0);
  short_key.mutable_keyframe()->mutable_points()->RemoveLast();
  EXPECT_THAT(std::string(frames.Accept(short_key).message()), HasSubstr("34"));
  ASSERT_TRUE(frames.Accept(KeyChunk(9, 1.0)).ok());  // range checked at end
  EXPECT_THAT(std::string(frames.Finish(nullptr).status().message()),
              HasSubstr("keyframes[0].frame: 9 is outside the clip's frames [0, 1)"));
}

TEST(ClipExtraction, AnnotationsComeOnceAndOneWay) {
  ClipExtraction twice;
  ASSERT_TRUE(twice.Accept(HeaderChunk()).ok());
  ASSERT_TRUE(twice.Accept(KeyChunk(3, 1.0)).ok());
  EXPECT_THAT(std::string(twice.Accept(KeyChunk(3, 2.0)).message()),
              HasSubstr("keyframe 3 is annotated twice"));
  v1::ClipChunk json;
  json.set_annotations_json(R"({"keyframes": []})");
  EXPECT_THAT(std::string(twice.Accept(json).message()), HasSubstr("not both"));

  ClipExtraction doc;
  ASSERT_TRUE(doc.Accept(HeaderChunk()).ok());
  EXPECT_THAT(std::string(doc.Accept(json).message()),
              HasSubstr("annotations_json: keyframes: empty"));
  tracking::Annotations a;
  a.keyframes.push_back({});
  a.keyframes[0].frame = 1;
  a.keyframes[0].points = Eigen::MatrixXd::Constant(kNumJoints, 2, 4.0);
  json.set_annotations_json(tracking::AnnotationsToJson(a));
  ASSERT_TRUE(doc.Accept(json).ok());
  EXPECT_THAT(std::string(doc.Accept(json).message()), HasSubstr("not both"));
  EXPECT_THAT(std::string(doc.Accept(KeyChunk(0, 1.0)).message()),
              HasSubstr("already came as annotations_json"));
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(doc.Accept(FrameChunk(8, 8)).ok());
  auto r = doc.Finish(nullptr);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_DOUBLE_EQ(r->sequence.points(2, 5), 4.0);
}

TEST(ClipExtraction, HeaderSizeMustMatchFrames) {
  ClipExtraction x;
  v1::ClipChunk h = HeaderChunk();
  h.mutable_header()->set_width(64);
  h.mutable_header()->set_height(48);
  ASSERT_TRUE(x.Accept(h).ok());
  EXPECT_FALSE(x.Accept(FrameChunk(32, 48)).ok());
  EXPECT_TRUE(x.Accept(FrameChunk(64, 48)).ok());
}

TEST(MotionImport, InfersFormatFromExtensionAndContent) {
  EXPECT_EQ(*InferMotionFormat("a/walk.BVH", ""), v1::MOTION_FORMAT_BVH);
  EXPECT_EQ(*InferMotionFormat("x.csv", ""), v1::MOTION_FORMAT_SEQUENCE_CSV);
  EXPECT_EQ(*InferMotionFormat("char_cfg.yaml", ""), v1::MOTION_FORMAT_CHAR_CFG);
  EXPECT_EQ(*InferMotionFormat("s.json", R"({"format":"toonstyle.sequence"})"),
            v1::MOTION_FORMAT_SEQUENCE_JSON);
  EXPECT_EQ(*InferMotionFormat("k.json", R"({"annotations":[]})"),
            v1::MOTION_FORMAT_COCO);
  EXPECT_EQ(*InferMotionFormat("k.json", R"({"people":[]})"),
            v1::MOTION_FORMAT_OPENPOSE);
  EXPECT_THAT(std::string(InferMotionFormat("clip.mov", "").status().message()),
              HasSubstr("clip.mov"));
  EXPECT_FALSE(InferMotionFormat("x.json", "{oops").ok());
}

TEST(MotionImport, ImporterErrorsAreInvalidArgumentWithFileName) {
  v1::ImportMotionRequest r;
  r.set_file_name("broken.bvh");
  r.set_content("HIERARCHY\nROOT Hips {\n");
  auto out = ImportMotion(r);
  ASSERT_EQ(out.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(out.status().message()), HasSubstr("broken.bvh"));
  r.set_format(v1::MOTION_FORMAT_SEQUENCE_JSON);
  r.set_content("[1, 2]");
  EXPECT_EQ(ImportMotion(r).status().code(), absl::StatusCode::kInvalidArgument);
}

std::string FirstBandaiBvh(const std::string& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ".bvh") return e.path().string();
  }
  return "";
}

TEST(MotionImport, BvhLabelsComeFromTheFileNameWhenNotGiven) {
  const std::string dir = TOONSTYLE_SHARED_FILE("data/bandai1");
  const std::string path = FirstBandaiBvh(dir);
  ASSERT_FALSE(path.empty());
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  v1::ImportMotionRequest r;
  r.set_file_name("dataset-1_walk_happy_002.bvh");  // labels from this name
  r.set_content(text.str());
  auto out = ImportMotion(r);
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_EQ(out->sequence().character(), "happy");
  EXPECT_EQ(out->sequence().motion_class(), "walk");
  EXPECT_GT(out->sequence().num_frames(), 0);
  EXPECT_EQ(out->sequence().points_size(),
            out->sequence().num_frames() * kFeatureDim);
  // A BVH brings its key points' depth (for the renderer's part order).
  EXPECT_EQ(out->sequence().depth_size(), out->sequence().num_frames() * kNumJoints);
  r.set_character("sad");
  r.set_motion_class("run");
  auto labelled = ImportMotion(r);
  ASSERT_TRUE(labelled.ok());
  EXPECT_EQ(labelled->sequence().character(), "sad");
  EXPECT_EQ(labelled->sequence().motion_class(), "run");
}

}  // namespace
}  // namespace toonstyle::service
