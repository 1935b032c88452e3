// CharacterStore: a real AnimatedDrawings character round-trips, corrupt
// files are DataLoss naming the file, bad names and bad data store nothing,
// replacement is atomic under concurrent readers and writers, and a writer
// that dies mid-write leaves only a temp directory.
#include "core/store/character_store.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <regex>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/store/file_util.h"
#include "tests/support/shared_data.h"
#include "tests/unit/store/test_util.h"

namespace toonstyle::store {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::ScratchDir;

constexpr char kCharDir[] = "data/animated_drawings/characters/char2";

void ExpectStatus(const absl::Status& st, absl::StatusCode code, const std::string& substring) {
  EXPECT_EQ(st.code(), code) << st;
  EXPECT_THAT(std::string(st.message()), HasSubstr(substring));
}

std::unique_ptr<CharacterStore> OpenOrDie(const fs::path& root, bool sync = false) {
  CharacterStore::Options o;
  o.sync = sync;
  auto store = CharacterStore::Open(root, std::move(o));
  EXPECT_TRUE(store.ok()) << store.status();
  return store.ok() ? *std::move(store) : nullptr;
}

// 17 rest points spread inside a w x h image, shifted by `k` pixels so that
// versions differ.
Eigen::MatrixXd RestPoints(int w, int h, double k = 0) {
  Eigen::MatrixXd rest(17, 2);
  for (int j = 0; j < 17; ++j) {
    rest(j, 0) = w * (0.2 + 0.6 * j / 16.0);
    rest(j, 1) = std::min(h * (0.1 + 0.8 * (j % 5) / 4.0) + k, h - 1.0);
  }
  return rest;
}

// A PNG-looking header only (signature + IHDR), enough for the store's
// size check, which does not decode.
std::string FakePngHeader(uint32_t w, uint32_t h) {
  std::string s("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (uint32_t v : {w, h}) {
    for (int shift = 24; shift >= 0; shift -= 8) s.push_back(static_cast<char>((v >> shift) & 0xff));
  }
  return s + std::string("\x08\x06\0\0\0", 5);
}

void Corrupt(const fs::path& p, size_t at) {
  std::string bytes = *ReadWholeFile(p);
  bytes[at] = static_cast<char>(bytes[at] ^ 0x5a);
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

std::vector<std::string> Leftovers(const fs::path& root) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(root)) {
    const std::string n = e.path().filename().string();
    if (n.starts_with(".")) out.push_back(n);
  }
  return out;
}

class CharacterStoreTest : public ::testing::Test {
 protected:
  // Reads the shared character into `real_`; false (test skipped or failed
  // by TOONSTYLE_SHARED_FILE) when it is missing.
  void LoadReal() {
    const std::string dir = TOONSTYLE_SHARED_FILE(kCharDir);
    real_.name = "char2";
    real_.texture_png = *ReadWholeFile(fs::path(dir) / "texture.png");
    real_.mask_png = *ReadWholeFile(fs::path(dir) / "mask.png");
    auto size = PngSize("texture", real_.texture_png);
    ASSERT_TRUE(size.ok()) << size.status();
    w_ = size->first;
    h_ = size->second;
    real_.rest = RestPoints(w_, h_);
    loaded_ = true;
  }

  ScratchDir dir_;
  CharacterData real_;
  int w_ = 0, h_ = 0;
  bool loaded_ = false;
};

TEST_F(CharacterStoreTest, ARealCharacterRoundTripsWithItsLayoutAndChecksums) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path() / "characters", /*sync=*/true);
  ASSERT_NE(store, nullptr);
  absl::StatusOr<CharacterInfo> put = store->Put(real_, /*replace=*/false);
  ASSERT_TRUE(put.ok()) << put.status();
  EXPECT_EQ(put->width, w_);
  EXPECT_EQ(put->height, h_);
  EXPECT_TRUE(std::regex_match(put->created_at, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ)")))
      << put->created_at;

  const fs::path cdir = dir_.path() / "characters" / "char2";
  EXPECT_EQ(*ReadWholeFile(cdir / "texture.png"), real_.texture_png);
  EXPECT_EQ(*ReadWholeFile(cdir / "mask.png"), real_.mask_png);
  const auto meta = nlohmann::json::parse(*ReadWholeFile(cdir / "character.json"));
  EXPECT_EQ(meta["rest_points"].size(), 17u);
  EXPECT_EQ(meta["files"]["texture.png"]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(meta["files"]["mask.png"]["bytes"].get<size_t>(), real_.mask_png.size());
  EXPECT_EQ(put->bytes, static_cast<int64_t>(real_.texture_png.size() + real_.mask_png.size() +
                                             fs::file_size(cdir / "character.json")));

  absl::StatusOr<StoredCharacter> got = store->Get("char2");
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->data.texture_png, real_.texture_png);
  EXPECT_EQ(got->data.mask_png, real_.mask_png);
  EXPECT_TRUE(got->data.rest.isApprox(real_.rest));
  EXPECT_EQ(got->info.content_hash, put->content_hash);

  absl::StatusOr<std::vector<CharacterInfo>> list = store->List();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].name, "char2");
  EXPECT_EQ((*list)[0].bytes, put->bytes);
  EXPECT_EQ((*list)[0].created_at, put->created_at);
  EXPECT_TRUE(Leftovers(dir_.path() / "characters").empty());
}

TEST_F(CharacterStoreTest, AnExistingNameIsAlreadyExistsUnlessReplaced) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  auto first = store->Put(real_, false);
  ASSERT_TRUE(first.ok()) << first.status();
  CharacterData moved = real_;
  moved.rest = RestPoints(w_, h_, 7);
  ExpectStatus(store->Put(moved, false).status(), absl::StatusCode::kAlreadyExists, "char2");
  EXPECT_TRUE(store->Get("char2")->data.rest.isApprox(real_.rest));  // untouched

  auto second = store->Put(moved, true);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_NE(second->content_hash, first->content_hash);
  EXPECT_TRUE(store->Get("char2")->data.rest.isApprox(moved.rest));
  EXPECT_TRUE(Leftovers(dir_.path()).empty());
}

TEST_F(CharacterStoreTest, ACorruptFileIsDataLossNamingTheFile) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Put(real_, false).ok());
  const fs::path cdir = dir_.path() / "char2";

  Corrupt(cdir / "mask.png", real_.mask_png.size() / 2);
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kDataLoss, "mask.png sha256");

  ASSERT_TRUE(store->Put(real_, true).ok());
  ASSERT_TRUE(store->Get("char2").ok());
  fs::resize_file(cdir / "texture.png", 100);
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kDataLoss, "texture.png has 100");

  ASSERT_TRUE(store->Put(real_, true).ok());
  fs::remove(cdir / "texture.png");
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kDataLoss, "texture.png is missing");

  ASSERT_TRUE(store->Put(real_, true).ok());
  std::ofstream(cdir / "character.json", std::ios::trunc) << "{\"format\": 1, ";
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kDataLoss, "character.json");
  std::vector<std::string> warnings;
  auto list = store->List(&warnings);
  ASSERT_TRUE(list.ok());
  EXPECT_TRUE(list->empty());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("char2"));
}

TEST_F(CharacterStoreTest, BadNamesAreInvalidArgumentAndWriteNothing) {
  LoadReal();
  if (!loaded_) return;
  const fs::path root = dir_.path() / "store";
  auto store = OpenOrDie(root);
  ASSERT_NE(store, nullptr);
  const std::string names[] = {"..", ".", "/abs", "a/b", std::string("a\0b", 3), std::string(200, 'x'),
                               "", ".tmp-1"};
  for (const std::string& name : names) {
    CharacterData c = real_;
    c.name = name;
    ExpectStatus(store->Put(c, true).status(), absl::StatusCode::kInvalidArgument, "character name");
    ExpectStatus(store->Get(name).status(), absl::StatusCode::kInvalidArgument, "character name");
    ExpectStatus(store->Delete(name), absl::StatusCode::kInvalidArgument, "character name");
  }
  EXPECT_TRUE(fs::is_empty(root));
  // Nothing escaped the root either.
  std::vector<std::string> beside;
  for (const auto& e : fs::directory_iterator(dir_.path())) beside.push_back(e.path().filename());
  EXPECT_THAT(beside, ElementsAre("store"));
}

TEST_F(CharacterStoreTest, BadImagesOrRestPointsAreInvalidAndNotStored) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  CharacterData c = real_;
  c.texture_png = "GIF89a not a png";
  ExpectStatus(store->Put(c, false).status(), absl::StatusCode::kInvalidArgument, "texture_png");
  c = real_;
  c.mask_png = FakePngHeader(w_ + 1, h_);
  ExpectStatus(store->Put(c, false).status(), absl::StatusCode::kInvalidArgument, "mask_png is");
  c = real_;
  c.rest = Eigen::MatrixXd::Zero(16, 2);
  ExpectStatus(store->Put(c, false).status(), absl::StatusCode::kInvalidArgument, "17 by 2");
  c = real_;
  c.rest(4, 1) = std::nan("");
  ExpectStatus(store->Put(c, false).status(), absl::StatusCode::kInvalidArgument, "key point 4");
  c = real_;
  c.rest(9, 0) = w_ + 10;
  ExpectStatus(store->Put(c, false).status(), absl::StatusCode::kInvalidArgument, "key point 9");
  EXPECT_TRUE(store->List()->empty());
  EXPECT_TRUE(fs::is_empty(dir_.path()));
}

TEST_F(CharacterStoreTest, DeleteRemovesAndUnknownNamesAreNotFound) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  ASSERT_TRUE(store->Put(real_, false).ok());
  EXPECT_TRUE(store->Delete("char2").ok());
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kNotFound, "char2");
  ExpectStatus(store->Stat("char2").status(), absl::StatusCode::kNotFound, "char2");
  ExpectStatus(store->Delete("char2"), absl::StatusCode::kNotFound, "char2");
  EXPECT_TRUE(fs::is_empty(dir_.path()));
  ASSERT_TRUE(store->Put(real_, false).ok());  // the name is free again
}

// Writers replace one name over and over while readers read it: every read
// is one whole version (its texture's trailing marker matches its rest
// pose's shift), and concurrent first puts of a new name have one winner.
TEST_F(CharacterStoreTest, ConcurrentPutsNeverShowAMixedOrHalfCharacter) {
  LoadReal();
  if (!loaded_) return;
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  auto version = [&](int k) {
    CharacterData c = real_;
    c.texture_png += "marker" + std::to_string(k);  // after IEND: still the same PNG header
    c.rest = RestPoints(w_, h_, k);
    return c;
  };
  ASSERT_TRUE(store->Put(version(0), false).ok());
  constexpr int kWriters = 3, kPutsEach = 15, kReaders = 2;
  std::atomic<bool> done{false};
  std::atomic<int> reads{0}, bad{0}, failed_puts{0};
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      for (int i = 0; i < kPutsEach; ++i) {
        if (!store->Put(version(1 + w * kPutsEach + i), true).ok()) ++failed_puts;
      }
    });
  }
  for (int r = 0; r < kReaders; ++r) {
    threads.emplace_back([&] {
      while (!done) {
        absl::StatusOr<StoredCharacter> got = store->Get("char2");
        if (!got.ok()) {
          ADD_FAILURE() << got.status();
          ++bad;
          continue;
        }
        const std::string& t = got->data.texture_png;
        const int k = std::stoi(t.substr(t.rfind("marker") + 6));
        if (!got->data.rest.isApprox(RestPoints(w_, h_, k))) ++bad;
        ++reads;
      }
    });
  }
  for (int w = 0; w < kWriters; ++w) threads[w].join();
  done = true;
  for (size_t i = kWriters; i < threads.size(); ++i) threads[i].join();
  EXPECT_EQ(failed_puts, 0);
  EXPECT_EQ(bad, 0);
  EXPECT_GT(reads, 0);
  EXPECT_TRUE(Leftovers(dir_.path()).empty());

  // A new name put by several threads at once: one wins, the others see it.
  std::atomic<int> ok{0}, exists{0};
  threads.clear();
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      CharacterData c = version(t);
      c.name = "fresh";
      absl::StatusOr<CharacterInfo> st = store->Put(c, false);
      if (st.ok()) ++ok;
      if (st.status().code() == absl::StatusCode::kAlreadyExists) ++exists;
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(ok, 1);
  EXPECT_EQ(exists, 3);
  EXPECT_THAT(*store->List(), ::testing::SizeIs(2));
}

// A child process dies after writing every file but before the rename: no
// character appears, and RemoveStaleTemp clears the leftover.
TEST_F(CharacterStoreTest, AWriterKilledBeforeTheRenameLeavesNoCharacter) {
  LoadReal();
  if (!loaded_) return;
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    CharacterStore::Options o;
    o.fault_injection = [](std::string_view stage) {
      if (stage == "tmp_written") ::_exit(0);
    };
    auto store = CharacterStore::Open(dir_.path(), std::move(o));
    if (store.ok()) (void)(*store)->Put(real_, false);
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  ASSERT_EQ(WEXITSTATUS(status), 0);
  auto store = OpenOrDie(dir_.path());
  ASSERT_NE(store, nullptr);
  ExpectStatus(store->Get("char2").status(), absl::StatusCode::kNotFound, "char2");
  EXPECT_TRUE(store->List()->empty());
  ASSERT_EQ(Leftovers(dir_.path()).size(), 1u);
  int removed = 0;
  ASSERT_TRUE(store->RemoveStaleTemp(&removed).ok());
  EXPECT_EQ(removed, 1);
  EXPECT_TRUE(fs::is_empty(dir_.path()));
}

}  // namespace
}  // namespace toonstyle::store
