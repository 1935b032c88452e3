// .npy encode/decode: bit-exact round trips, interop with real numpy in
// both directions, and a rejection message for each kind of malformed file.
#include "core/store/npy.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>

#include "core/store/file_util.h"
#include "tests/unit/store/test_util.h"

namespace toonstyle::store {
namespace {

using ::testing::HasSubstr;
using testing::HaveNumpy;
using testing::RunPython;
using testing::ScratchDir;

#define REQUIRE_NUMPY()                                                 \
  if (!HaveNumpy()) {                                                   \
    if (std::getenv("CI") && std::string(std::getenv("CI")) == "true") { \
      FAIL() << "numpy missing under CI (/usr/bin/python3)";            \
    }                                                                   \
    GTEST_SKIP() << "numpy not importable by /usr/bin/python3";         \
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

// A v1.0 file with the given header text (padded) and raw data bytes.
std::string MakeNpy(std::string header, std::string_view data) {
  header.append((64 - (10 + header.size() + 1) % 64) % 64, ' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>(header.size() >> 8));
  return out + header + std::string(data);
}

// 3 by 4 with distinct entries, a NaN, an infinity and a negative zero.
Eigen::MatrixXd Sample() {
  Eigen::MatrixXd m(3, 4);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = r * 10 + c + 0.25;
  }
  m(0, 1) = std::numeric_limits<double>::quiet_NaN();
  m(2, 3) = -std::numeric_limits<double>::infinity();
  m(1, 0) = -0.0;
  return m;
}

TEST(Npy, EncodeDecodeIsBitExactForAllShapes) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  for (auto [r, c] : {std::pair{0, 0}, {0, 34}, {1, 1}, {5, 3}, {17, 34}}) {
    Eigen::MatrixXd m(r, c);
    for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = g(rng);
    absl::StatusOr<Eigen::MatrixXd> back = DecodeNpy(EncodeNpy(m));
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_TRUE(BitEqual(m, *back)) << r << "x" << c;
  }
  absl::StatusOr<Eigen::MatrixXd> back = DecodeNpy(EncodeNpy(Sample()));
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(BitEqual(Sample(), *back));
}

TEST(Npy, EncodedHeaderIsVersion1AlignedTo64) {
  const std::string bytes = EncodeNpy(Sample());
  ASSERT_GE(bytes.size(), 10u);
  EXPECT_EQ(bytes[6], 1);
  EXPECT_EQ(bytes[7], 0);
  const size_t hlen = static_cast<unsigned char>(bytes[8]) |
                      (static_cast<unsigned char>(bytes[9]) << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_EQ(bytes[10 + hlen - 1], '\n');
  EXPECT_EQ(bytes.size(), 10 + hlen + 12 * 8);
  EXPECT_THAT(bytes.substr(10, hlen), HasSubstr("'descr': '<f8'"));
  EXPECT_THAT(bytes.substr(10, hlen), HasSubstr("'shape': (3, 4)"));
}

TEST(Npy, NumpyReadsOurFileAndWeReadItsDoubled) {
  REQUIRE_NUMPY();
  ScratchDir dir;
  const auto in = dir.path() / "in.npy";
  const auto out = dir.path() / "out.npy";
  ASSERT_TRUE(WriteNpyFile(in, Sample()).ok());
  int rc = 0;
  const std::string printed = RunPython(
      "import numpy\n"
      "a = numpy.load('" + in.string() + "')\n"
      "print(a.shape, a.dtype.str, a.flags['C_CONTIGUOUS'], repr(a[1, 2]),"
      " bool(numpy.isnan(a[0, 1])), a[2, 3])\n"
      "numpy.save('" + out.string() + "', a * 2)\n",
      &rc);
  ASSERT_EQ(rc, 0) << printed;
  EXPECT_EQ(printed, "(3, 4) <f8 True 12.25 True -inf\n");
  absl::StatusOr<Eigen::MatrixXd> doubled = ReadNpyFile(out);
  ASSERT_TRUE(doubled.ok()) << doubled.status();
  EXPECT_TRUE(BitEqual(*doubled, Sample() * 2));
}

TEST(Npy, ReadsNumpyWrittenOrdersAndDtypes) {
  REQUIRE_NUMPY();
  ScratchDir dir;
  const std::string d = dir.path().string();
  int rc = 0;
  const std::string printed = RunPython(
      "import numpy\n"
      "a = numpy.arange(12, dtype=numpy.float64).reshape(3, 4) * 1.5\n"
      "numpy.save('" + d + "/c.npy', a)\n"
      "numpy.save('" + d + "/f.npy', numpy.asfortranarray(a))\n"
      "numpy.save('" + d + "/f4.npy', a.astype(numpy.float32))\n"
      "numpy.save('" + d + "/f4f.npy', numpy.asfortranarray(a.astype('<f4')))\n"
      "numpy.save('" + d + "/v.npy', numpy.arange(5, dtype=numpy.float64))\n"
      "numpy.save('" + d + "/i8.npy', numpy.arange(5))\n",
      &rc);
  ASSERT_EQ(rc, 0) << printed;
  Eigen::MatrixXd want(3, 4);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) want(r, c) = (r * 4 + c) * 1.5;
  }
  for (const char* name : {"c.npy", "f.npy", "f4.npy", "f4f.npy"}) {
    absl::StatusOr<Eigen::MatrixXd> m = ReadNpyFile(dir.path() / name);
    ASSERT_TRUE(m.ok()) << name << ": " << m.status();
    EXPECT_TRUE(BitEqual(*m, want)) << name << "\n" << *m;
  }
  absl::StatusOr<Eigen::MatrixXd> v = ReadNpyFile(dir.path() / "v.npy");
  ASSERT_TRUE(v.ok()) << v.status();
  EXPECT_TRUE(BitEqual(*v, Eigen::VectorXd::LinSpaced(5, 0, 4)));
  absl::StatusOr<Eigen::MatrixXd> ints = ReadNpyFile(dir.path() / "i8.npy");
  EXPECT_EQ(ints.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(ints.status().message(), HasSubstr("unsupported dtype '<i8'"));
  EXPECT_THAT(ints.status().message(), HasSubstr("i8.npy"));
}

TEST(Npy, HeaderParserAcceptsNumpyVariants) {
  const std::string data(2 * 8, '\0');  // two zeros
  for (const char* header :
       {"{'shape': (1, 2), 'fortran_order': False, 'descr': '<f8'}",
        "{\"descr\": \"<f8\", \"fortran_order\": True, \"shape\": (2L,),}",
        "  { 'descr' :'<f8' ,'fortran_order':False,'shape':( 2 , ) }  ",
        "{'descr': '<f8', 'fortran_order': False, 'shape': [2, 1], }"}) {
    absl::StatusOr<Eigen::MatrixXd> m = DecodeNpy(MakeNpy(header, data));
    ASSERT_TRUE(m.ok()) << header << ": " << m.status();
    EXPECT_EQ(m->size(), 2) << header;
    EXPECT_EQ(m->sum(), 0.0);
  }
}

TEST(Npy, MalformedFilesAreRejectedWithTheReason) {
  const std::string ok_header =
      "{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }";
  const std::string data(4 * 8, '\0');
  const std::string good = MakeNpy(ok_header, data);
  std::string v9 = good;
  v9[6] = 9;
  struct Case {
    std::string bytes;
    std::string want;
  };
  const std::vector<Case> cases = {
      {"", "bad magic"},
      {"PK\x03\x04 zip file", "bad magic"},
      {good.substr(0, 8), "truncated header"},
      {good.substr(0, 40), "truncated header"},
      {v9, "unsupported version 9.0"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 2)", data),
       "header parse error"},
      {MakeNpy("descr=<f8", data), "header parse error at byte 0"},
      {MakeNpy("{'descr': '<f8', 'shape': (2, 2)}", data),
       "missing key 'fortran_order'"},
      {MakeNpy("{'descr': '>f8', 'fortran_order': False, 'shape': (2, 2)}", data),
       "unsupported dtype '>f8'"},
      {MakeNpy("{'descr': [('x', '<f8')], 'fortran_order': False, "
               "'shape': (2,)}", data),
       "unsupported dtype (structured"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2, 2)}",
               data),
       "unsupported number of dimensions 3"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': ()}", data),
       "unsupported number of dimensions 0"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (-2, 2)}",
               data),
       "negative"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, "
               "'shape': (99999999999, 99999999999)}", data),
       "absurd shape"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': False, "
               "'shape': (2000000000, 2000000000)}", data),
       "truncated data"},
      {good.substr(0, good.size() - 1), "truncated data"},
      {good + "xx", "trailing bytes"},
      {MakeNpy("{'descr': '<f8', 'fortran_order': 0, 'shape': (2, 2)}", data),
       "'fortran_order' is not True/False"},
  };
  for (const Case& c : cases) {
    absl::StatusOr<Eigen::MatrixXd> m = DecodeNpy(c.bytes);
    ASSERT_FALSE(m.ok()) << "accepted, expected: " << c.want;
    EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(m.status().message(), HasSubstr(c.want));
  }
}

TEST(Npy, RandomDamageNeverCrashesAndNeverMisreadsShape) {
  const std::string good = EncodeNpy(Sample());
  std::mt19937 rng(12345);
  int rejected = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string b = good;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      switch (rng() % 3) {
        case 0:
          b[rng() % b.size()] = static_cast<char>(rng());
          break;
        case 1:
          b.resize(rng() % b.size());
          break;
        default:
          b.insert(rng() % (b.size() + 1), 1, static_cast<char>(rng()));
      }
      if (b.empty()) break;
    }
    absl::StatusOr<Eigen::MatrixXd> m = DecodeNpy(b);
    if (!m.ok()) {
      ++rejected;
      continue;
    }
    // Whatever is accepted must account for every data byte.
    EXPECT_LE(static_cast<size_t>(m->size()) * 4, b.size());
  }
  EXPECT_GT(rejected, 1000);
}

TEST(Npy, ReadMissingFileIsNotFoundAndErrorsNameThePath) {
  ScratchDir dir;
  absl::StatusOr<Eigen::MatrixXd> m = ReadNpyFile(dir.path() / "nope.npy");
  EXPECT_EQ(m.status().code(), absl::StatusCode::kNotFound);
  ASSERT_TRUE(WriteFileSynced(dir.path() / "bad.npy", "hello").ok());
  m = ReadNpyFile(dir.path() / "bad.npy");
  EXPECT_THAT(m.status().message(), HasSubstr("bad.npy: npy: bad magic"));
  EXPECT_TRUE(WriteNpyFile(dir.path() / "no_dir" / "x.npy", Sample()).code() ==
              absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace toonstyle::store
