// Tests of PNG / MP4 / PNG-sequence encoding.
#include "core/raster/video.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace toonstyle::raster {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// Frame i: white with a dark square that moves with i (so frames differ).
cv::Mat MovingSquare(int i, int w = 96, int h = 64) {
  cv::Mat m(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::rectangle(m, cv::Rect((2 * i) % (w - 16), 20, 16, 16),
                cv::Scalar(40, 60, 200), cv::FILLED);
  return m;
}

// A private directory for one test, removed at the end.
struct ScratchDir {
  fs::path path;
  ScratchDir() {
    path = fs::path(::testing::TempDir()) /
           ("toonstyle_raster_" +
            std::string(::testing::UnitTest::GetInstance()
                            ->current_test_info()->name()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchDir() { fs::remove_all(path); }
};

void WriteBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(Mp4, ThirtyFramesReadBackWithCountAndSize) {
  ScratchDir dir;
  int calls = 0, last_done = 0;
  auto result = EncodeMp4Video(
      30, [](int i) { return MovingSquare(i); }, 30.0,
      [&](int done, int total) {
        ++calls;
        EXPECT_EQ(total, 30);
        EXPECT_EQ(done, last_done + 1);
        last_done = done;
        return true;
      });
  ASSERT_TRUE(result.ok()) << result.status();
  std::cout << "[ INFO     ] MP4 codec used: " << result->codec << ", "
            << result->bytes.size() << " bytes\n";
  ::testing::Test::RecordProperty("mp4_codec", result->codec);
  EXPECT_THAT(result->codec, ::testing::AnyOf("avc1", "mp4v"));
  EXPECT_EQ(calls, 30);
  EXPECT_EQ(result->num_frames, 30);

  const fs::path file = dir.path / "out.mp4";
  WriteBytes(file, result->bytes);
  cv::VideoCapture cap(file.string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (cap.read(frame)) {
    EXPECT_EQ(frame.cols, 96);
    EXPECT_EQ(frame.rows, 64);
    ++frames;
  }
  EXPECT_EQ(frames, 30);

  // ffprobe, when installed, must agree on container, codec and count.
  if (std::system("command -v ffprobe >/dev/null 2>&1") == 0) {
    const std::string cmd =
        "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
        "stream=codec_name,nb_read_frames -of csv=p=0 '" + file.string() + "'";
    FILE* pipe = popen(cmd.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    char buf[256] = {0};
    const std::string out(buf, fread(buf, 1, sizeof(buf) - 1, pipe));
    pclose(pipe);
    EXPECT_THAT(out, HasSubstr(",30"));
    EXPECT_THAT(out, HasSubstr(result->codec == "avc1" ? "h264" : "mpeg4"));
  }
}

TEST(Mp4, LeavesNoTemporaryFilesBehind) {
  ScratchDir dir;
  const char* old = std::getenv("TMPDIR");
  const std::string saved = old ? old : "";
  setenv("TMPDIR", dir.path.c_str(), 1);
  auto ok = EncodeMp4(4, [](int i) { return MovingSquare(i); }, 24.0);
  auto bad = EncodeMp4(4, [](int i) {
    return i == 2 ? cv::Mat() : MovingSquare(i);
  }, 24.0);
  if (old) setenv("TMPDIR", saved.c_str(), 1); else unsetenv("TMPDIR");
  EXPECT_TRUE(ok.ok()) << ok.status();
  EXPECT_FALSE(bad.ok());
  EXPECT_TRUE(fs::is_empty(dir.path));
}

TEST(Mp4, RejectsBadInputWithMessages) {
  auto src = [](int i) { return MovingSquare(i); };
  for (double fps : {0.0, -5.0, 241.0, std::nan("")}) {
    auto st = EncodeMp4(3, src, fps).status();
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(st.message(), HasSubstr("fps"));
  }
  EXPECT_TRUE(ValidateFps(240).ok());
  EXPECT_THAT(EncodeMp4(0, src, 30).status().message(),
              HasSubstr("num_frames"));
  EXPECT_THAT(EncodeMp4(2, [](int) { return MovingSquare(0, 95, 64); }, 30)
                  .status().message(),
              HasSubstr("even"));
  EXPECT_THAT(EncodeMp4(5, [](int i) {
                return i == 3 ? cv::Mat() : MovingSquare(i);
              }, 30).status().message(),
              HasSubstr("frame 3"));
  EXPECT_THAT(EncodeMp4(5, [](int i) {
                return i == 2 ? MovingSquare(i, 64, 64) : MovingSquare(i);
              }, 30).status().message(),
              HasSubstr("frame 2"));
  EXPECT_THAT(EncodeMp4(2, [](int) { return cv::Mat(8, 8, CV_32FC3); }, 30)
                  .status().message(),
              HasSubstr("8-bit"));
}

TEST(Mp4, ProgressReturningFalseCancels) {
  int calls = 0;
  auto st = EncodeMp4(20, [](int i) { return MovingSquare(i); }, 30,
                      [&](int done, int) { ++calls; return done < 5; })
                .status();
  EXPECT_EQ(st.code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(calls, 5);
}

TEST(Png, RoundTripsExactlyThroughImdecode) {
  cv::Mat img(23, 37, CV_8UC3);
  cv::randu(img, 0, 256);
  auto png = EncodePng(img);
  ASSERT_TRUE(png.ok()) << png.status();
  const std::vector<uchar> buf(png->begin(), png->end());
  const cv::Mat back = cv::imdecode(buf, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(img, back, cv::NORM_INF), 0);

  cv::Mat rgba(5, 6, CV_8UC4, cv::Scalar(1, 2, 3, 128));
  auto png4 = EncodePng(rgba);
  ASSERT_TRUE(png4.ok());
  const cv::Mat back4 = cv::imdecode(
      std::vector<uchar>(png4->begin(), png4->end()), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(back4.channels(), 4);

  EXPECT_FALSE(EncodePng(cv::Mat()).ok());
  EXPECT_FALSE(EncodePng(cv::Mat(4, 4, CV_16UC2)).ok());
}

TEST(PngSequence, WritesNumberedFilesThatDecodeToTheFrames) {
  ScratchDir dir;
  const fs::path out = dir.path / "nested" / "frames";
  auto n = WritePngSequence(out.string(), 3,
                            [](int i) { return MovingSquare(i * 10); });
  ASSERT_TRUE(n.ok()) << n.status();
  EXPECT_EQ(*n, 3);
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%05d.png", i);
    const cv::Mat back = cv::imread((out / name).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(back.empty()) << name;
    EXPECT_EQ(cv::norm(back, MovingSquare(i * 10), cv::NORM_INF), 0) << name;
  }
  EXPECT_FALSE(fs::exists(out / "frame_00003.png"));
  EXPECT_THAT(WritePngSequence(out.string(), 2, [](int i) {
                return i == 1 ? cv::Mat() : MovingSquare(i);
              }).status().message(),
              HasSubstr("frame 1"));
}

TEST(Mp4, DecodedFramesMatchTheSourceAndPresetsChangeTheEncoder) {
  ScratchDir dir;
  std::vector<size_t> sizes;
  std::string codec;
  for (const char* preset : {"ultrafast", "veryfast"}) {
    VideoEncodeOptions options;
    options.preset = preset;
    auto result = EncodeMp4Video(12, [](int i) { return MovingSquare(i); }, 24.0, {}, options);
    ASSERT_TRUE(result.ok()) << result.status();
    sizes.push_back(result->bytes.size());
    codec = result->codec;
    const fs::path file = dir.path / (std::string(preset) + ".mp4");
    WriteBytes(file, result->bytes);
    cv::VideoCapture cap(file.string(), cv::CAP_FFMPEG);
    ASSERT_TRUE(cap.isOpened());
    cv::Mat frame;
    for (int i = 0; i < 12; ++i) {
      ASSERT_TRUE(cap.read(frame)) << preset << " frame " << i;
      cv::Mat diff;
      cv::absdiff(frame, MovingSquare(i), diff);
      // Lossy, but the picture is the one given (colour conversion + CRF 23).
      EXPECT_LT(cv::mean(diff)[0] + cv::mean(diff)[1] + cv::mean(diff)[2], 3 * 6.0) << preset << " frame " << i;
    }
  }
  if (codec == "avc1") {
    EXPECT_NE(sizes[0], sizes[1]) << "presets must reach x264";
  }
}

TEST(Mp4, BadEncoderOptionsAreRefusedByName) {
  VideoEncodeOptions options;
  options.preset = "turbo";
  EXPECT_THAT(EncodeMp4(2, [](int i) { return MovingSquare(i); }, 30, {}, options).status().message(),
              HasSubstr("preset"));
  options = {};
  options.crf = 60;
  EXPECT_THAT(EncodeMp4(2, [](int i) { return MovingSquare(i); }, 30, {}, options).status().message(),
              HasSubstr("crf"));
}

TEST(Gif, FramesReadBackWithTheirColours) {
  ScratchDir dir;
  int calls = 0;
  auto gif = EncodeGif(10, [&](int i) { ++calls; return MovingSquare(i, 97, 63); }, 10.0);  // odd sizes are fine
  ASSERT_TRUE(gif.ok()) << gif.status();
  ASSERT_GE(gif->size(), 6u);
  EXPECT_EQ(gif->substr(0, 6), "GIF89a");
  EXPECT_GE(calls, 10);
  const fs::path file = dir.path / "out.gif";
  WriteBytes(file, *gif);
  cv::VideoCapture cap(file.string(), cv::CAP_FFMPEG);
  ASSERT_TRUE(cap.isOpened());
  cv::Mat frame;
  int frames = 0;
  while (cap.read(frame)) {
    ASSERT_EQ(frame.cols, 97);
    ASSERT_EQ(frame.rows, 63);
    cv::Mat diff;
    cv::absdiff(frame, MovingSquare(frames, 97, 63), diff);
    double worst = 0;
    cv::minMaxLoc(diff.reshape(1), nullptr, &worst);
    EXPECT_LE(worst, 8) << "frame " << frames;  // two colours: exact up to 5-bit cells
    ++frames;
  }
  EXPECT_EQ(frames, 10);
}

TEST(Gif, BadArgumentsAreErrors) {
  EXPECT_THAT(EncodeGif(0, [](int i) { return MovingSquare(i); }, 10).status().message(), HasSubstr("num_frames"));
  EXPECT_THAT(EncodeGif(2, [](int i) { return MovingSquare(i); }, 0).status().message(), HasSubstr("fps"));
  EXPECT_THAT(EncodeGif(3, [](int i) { return i == 1 ? cv::Mat() : MovingSquare(i); }, 10).status().message(),
              HasSubstr("frame 1"));
}

TEST(Palette, FewColoursAreKeptAndManyAreApproximated) {
  cv::Mat few(20, 20, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::rectangle(few, cv::Rect(0, 0, 10, 10), cv::Scalar(250, 250, 250), cv::FILLED);
  const Palette p = Palette::MedianCut({few});
  EXPECT_EQ(p.colors().size(), 2u);
  const cv::Mat index = p.Index(few);
  EXPECT_NE(index.at<uint8_t>(0, 0), index.at<uint8_t>(19, 19));

  cv::Mat ramp(64, 256, CV_8UC3);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) ramp.at<cv::Vec3b>(y, x) = cv::Vec3b(x, (x * 7 + y * 3) % 256, y * 4);
  const Palette q = Palette::MedianCut({ramp}, 64);
  EXPECT_EQ(q.colors().size(), 64u);
  const cv::Mat qi = q.Index(ramp);
  double err = 0;
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x) {
      const uint32_t c = q.colors()[qi.at<uint8_t>(y, x)];
      const cv::Vec3b v = ramp.at<cv::Vec3b>(y, x);
      err += std::abs(int(c & 255) - v[0]) + std::abs(int((c >> 8) & 255) - v[1]) + std::abs(int(c >> 16) - v[2]);
    }
  EXPECT_LT(err / (ramp.rows * ramp.cols * 3), 20.0);  // 64 colours for 16k: coarse but near
}

}  // namespace
}  // namespace toonstyle::raster
