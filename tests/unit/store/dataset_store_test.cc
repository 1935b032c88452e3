// SQLite dataset store: create/add/list/load/delete, all-or-nothing adds,
// exact round trips (NaN included), persistence, and detected corruption.
#include "core/store/dataset_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <bit>
#include <cmath>
#include <limits>
#include <thread>

#include "tests/unit/store/test_util.h"

namespace toonstyle::store {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::ScratchDir;

// A sequence with distinct values, a missing key point (NaN, confidence 0)
// and every metadata field set away from its default.
SkeletonSequence MakeSeq(const std::string& character,
                         const std::string& motion, int frames, double seed) {
  SkeletonSequence s;
  s.character = character;
  s.motion_class = motion;
  s.fps = 24.0 + seed;
  s.space = CoordinateSpace::kImage;
  s.unit = "px";
  s.image_width = 640;
  s.image_height = 480;
  s.points.resize(frames, kFeatureDim);
  s.confidence.resize(frames, kNumJoints);
  for (int f = 0; f < frames; ++f) {
    for (int c = 0; c < kFeatureDim; ++c) s.points(f, c) = seed + f * 0.1 + c;
    for (int j = 0; j < kNumJoints; ++j) s.confidence(f, j) = 0.5 + 0.01 * j;
  }
  if (frames > 1) {
    s.points(1, 6) = s.points(1, 7) = std::numeric_limits<double>::quiet_NaN();
    s.confidence(1, 3) = 0.0;
  }
  return s;
}

bool BitEqual(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::bit_cast<uint64_t>(a.data()[i]) !=
        std::bit_cast<uint64_t>(b.data()[i])) {
      return false;
    }
  }
  return true;
}

void ExpectSameSequence(const SkeletonSequence& a, const SkeletonSequence& b) {
  EXPECT_EQ(a.character, b.character);
  EXPECT_EQ(a.motion_class, b.motion_class);
  EXPECT_EQ(a.fps, b.fps);
  EXPECT_EQ(a.space, b.space);
  EXPECT_EQ(a.unit, b.unit);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  EXPECT_TRUE(BitEqual(a.points, b.points));
  EXPECT_TRUE(BitEqual(a.confidence, b.confidence));
}

std::unique_ptr<DatasetStore> OpenOrDie(const std::filesystem::path& file) {
  auto store = OpenSqliteDatasetStore(file);
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? *std::move(store) : nullptr;
}

TEST(DatasetStore, AddListLoadRoundTripsEveryField) {
  ScratchDir dir;
  auto store = OpenOrDie(dir.path() / "sub" / "datasets.db");
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->CreateDataset("bandai").ok());
  const std::vector<SkeletonSequence> seqs = {
      MakeSeq("wukong", "walk", 5, 1), MakeSeq("nezha", "walk", 3, 2),
      MakeSeq("wukong", "run", 4, 3), MakeSeq("nezha", "jump", 0, 4)};
  auto ids = store->AddSequences("bandai", seqs, false);
  ASSERT_TRUE(ids.ok()) << ids.status();
  ASSERT_EQ(ids->size(), 4u);
  EXPECT_TRUE(std::is_sorted(ids->begin(), ids->end()));

  auto info = store->GetDataset("bandai");
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->num_sequences, 4);
  EXPECT_EQ(info->num_frames, 12);
  EXPECT_THAT(info->characters, ElementsAre("nezha", "wukong"));
  EXPECT_THAT(info->motion_classes, ElementsAre("jump", "run", "walk"));

  auto summaries = store->ListSequences("bandai");
  ASSERT_TRUE(summaries.ok());
  ASSERT_EQ(summaries->size(), 4u);
  EXPECT_EQ((*summaries)[2].id, (*ids)[2]);
  EXPECT_EQ((*summaries)[2].character, "wukong");
  EXPECT_EQ((*summaries)[2].motion_class, "run");
  EXPECT_EQ((*summaries)[2].num_frames, 4);
  EXPECT_EQ((*summaries)[2].fps, 27.0);

  auto loaded = store->LoadSequences("bandai");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->size(), seqs.size());
  for (size_t i = 0; i < seqs.size(); ++i) ExpectSameSequence(seqs[i], (*loaded)[i]);
  EXPECT_TRUE(std::isnan((*loaded)[0].points(1, 6)));
}

TEST(DatasetStore, AddIsAllOrNothing) {
  ScratchDir dir;
  auto store = OpenOrDie(dir.path() / "d.db");
  std::vector<SkeletonSequence> seqs = {MakeSeq("a", "walk", 2, 0),
                                        MakeSeq("b", "walk", 2, 0),
                                        MakeSeq("c", "", 2, 0)};
  auto bad = store->AddSequences("ds", seqs, /*create_if_missing=*/true);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("sequence 2"));
  EXPECT_THAT(bad.status().message(), HasSubstr("motion_class"));
  // Not even the dataset was created.
  EXPECT_EQ(store->GetDataset("ds").status().code(), absl::StatusCode::kNotFound);

  seqs[2] = MakeSeq("", "walk", 2, 0);
  EXPECT_THAT(store->AddSequences("ds", seqs, true).status().message(),
              HasSubstr("character is empty"));
  seqs[2] = MakeSeq("c", "walk", 2, 0);
  seqs[2].points.resize(2, 33);
  EXPECT_THAT(store->AddSequences("ds", seqs, true).status().message(),
              HasSubstr("points is 2 by 33"));
  seqs[2] = MakeSeq("c", "walk", 2, 0);
  seqs[2].fps = 0;
  EXPECT_THAT(store->AddSequences("ds", seqs, true).status().message(),
              HasSubstr("fps"));

  seqs[2] = MakeSeq("c", "walk", 2, 0);
  ASSERT_TRUE(store->AddSequences("ds", seqs, true).ok());
  seqs[0].confidence.resize(1, 17);
  EXPECT_EQ(store->AddSequences("ds", seqs, true).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(store->GetDataset("ds")->num_sequences, 3);
}

TEST(DatasetStore, ErrorsForDuplicatesUnknownsAndBadNames) {
  ScratchDir dir;
  auto store = OpenOrDie(dir.path() / "d.db");
  ASSERT_TRUE(store->CreateDataset("x").ok());
  EXPECT_EQ(store->CreateDataset("x").code(), absl::StatusCode::kAlreadyExists);
  for (auto st : {store->GetDataset("nope").status(),
                  store->ListSequences("nope").status(),
                  store->LoadSequences("nope").status(),
                  store->DeleteDataset("nope"),
                  store->AddSequences("nope", {MakeSeq("a", "b", 1, 0)}, false)
                      .status()}) {
    EXPECT_EQ(st.code(), absl::StatusCode::kNotFound) << st;
    EXPECT_THAT(st.message(), HasSubstr("'nope'"));
  }
  for (const char* bad : {"", ".x", "a b", "x;DROP TABLE datasets"}) {
    EXPECT_EQ(store->CreateDataset(bad).code(),
              absl::StatusCode::kInvalidArgument) << bad;
  }
  EXPECT_EQ(store->ListDatasets()->size(), 1u);
}

TEST(DatasetStore, DeleteRemovesDatasetAndItsSequences) {
  ScratchDir dir;
  auto store = OpenOrDie(dir.path() / "d.db");
  ASSERT_TRUE(store->AddSequences("a", {MakeSeq("c", "m", 3, 0)}, true).ok());
  ASSERT_TRUE(store->AddSequences("b", {MakeSeq("c", "m", 2, 0)}, true).ok());
  ASSERT_TRUE(store->DeleteDataset("a").ok());
  auto all = store->ListDatasets();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 1u);
  EXPECT_EQ((*all)[0].name, "b");
  // Recreating starts empty: the old sequences are gone, not re-attached.
  ASSERT_TRUE(store->CreateDataset("a").ok());
  EXPECT_EQ(store->GetDataset("a")->num_sequences, 0);
  EXPECT_EQ(store->LoadSequences("b")->size(), 1u);
}

TEST(DatasetStore, DataSurvivesReopen) {
  ScratchDir dir;
  const auto file = dir.path() / "d.db";
  const SkeletonSequence seq = MakeSeq("nezha", "wave", 6, 9);
  {
    auto store = OpenOrDie(file);
    ASSERT_TRUE(store->AddSequences("keep", {seq}, true).ok());
  }
  auto store = OpenOrDie(file);
  ASSERT_NE(store, nullptr);
  auto loaded = store->LoadSequences("keep");
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_EQ(loaded->size(), 1u);
  ExpectSameSequence(seq, (*loaded)[0]);
}

TEST(DatasetStore, CorruptBlobIsDataLossNamingTheRow) {
  ScratchDir dir;
  const auto file = dir.path() / "d.db";
  auto store = OpenOrDie(file);
  auto ids = store->AddSequences(
      "x", {MakeSeq("a", "m", 3, 0), MakeSeq("b", "m", 3, 0)}, true);
  ASSERT_TRUE(ids.ok());
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    const std::string sql = "UPDATE sequences SET points = x'0011223344' "
                            "WHERE id = " + std::to_string((*ids)[1]);
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  auto loaded = store->LoadSequences("x");
  EXPECT_EQ(loaded.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(loaded.status().message(),
              HasSubstr("row id " + std::to_string((*ids)[1])));
  EXPECT_THAT(loaded.status().message(), HasSubstr("points blob has 5 bytes"));
}

TEST(DatasetStore, NonDatabaseFileIsRefused) {
  ScratchDir dir;
  const auto file = dir.path() / "junk.db";
  {
    std::FILE* f = std::fopen(file.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    const std::string junk(4096, 'J');
    std::fwrite(junk.data(), 1, junk.size(), f);
    std::fclose(f);
  }
  auto store = OpenSqliteDatasetStore(file);
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(store.status().message(), HasSubstr("junk.db"));
}

TEST(DatasetStore, ConcurrentAddsFromThreadsAllLand) {
  ScratchDir dir;
  auto store = OpenOrDie(dir.path() / "d.db");
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 5; ++i) {
        EXPECT_TRUE(store->AddSequences(
            "shared", {MakeSeq("c" + std::to_string(t), "m", 2, i)}, true).ok());
      }
    });
  }
  for (std::thread& th : threads) th.join();
  auto info = store->GetDataset("shared");
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->num_sequences, 20);
  EXPECT_EQ(info->characters.size(), 4u);
}

}  // namespace
}  // namespace toonstyle::store
