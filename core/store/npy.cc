// .npy encoding/decoding. The header is a Python dict literal, e.g.
//   {'descr': '<f8', 'fortran_order': False, 'shape': (3, 4), }
// parsed here by a small recursive-descent reader of the literal subset
// numpy writes (strings, True/False/None, integers, tuples and lists), so
// whitespace, key order, quotes and trailing commas do not matter.
#include "core/store/npy.h"

#include <unistd.h>

#include <atomic>
#include <bit>
#include <map>
#include <optional>
#include <variant>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/store/blob.h"
#include "core/store/file_util.h"
#include "core/store/strings.h"

namespace toonstyle::store {
namespace {

constexpr std::string_view kMagic = "\x93NUMPY";

absl::Status NpyError(std::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat("npy: ", Sv(what)));
}

// A parsed literal: int, bool/None (as kind), string, or sequence.
struct PyValue {
  enum class Kind { kInt, kBool, kNone, kString, kSequence } kind = Kind::kNone;
  int64_t i = 0;
  bool b = false;
  std::string s;
  std::vector<PyValue> items;
};

class HeaderParser {
 public:
  explicit HeaderParser(std::string_view text) : t_(text) {}

  absl::StatusOr<std::map<std::string, PyValue>> ParseDict() {
    std::map<std::string, PyValue> dict;
    SkipWs();
    if (!Eat('{')) return Error("expected '{'");
    while (true) {
      SkipWs();
      if (Eat('}')) break;
      absl::StatusOr<PyValue> key = ParseValue(0);
      if (!key.ok()) return key.status();
      if (key->kind != PyValue::Kind::kString) return Error("key not a string");
      SkipWs();
      if (!Eat(':')) return Error("expected ':'");
      absl::StatusOr<PyValue> value = ParseValue(0);
      if (!value.ok()) return value.status();
      if (!dict.emplace(key->s, *std::move(value)).second) {
        return Error(absl::StrCat("duplicate key '", key->s, "'"));
      }
      SkipWs();
      if (Eat(',')) continue;
      SkipWs();
      if (Eat('}')) break;
      return Error("expected ',' or '}'");
    }
    SkipWs();
    if (pos_ != t_.size()) return Error("text after '}'");
    return dict;
  }

 private:
  absl::Status Error(std::string_view what) const {
    return NpyError(absl::StrCat("header parse error at byte ", pos_, ": ",
                                 Sv(what), " in header \"",
                                 absl::CHexEscape(Sv(t_.substr(0, 200))), "\""));
  }
  void SkipWs() {
    while (pos_ < t_.size() && (t_[pos_] == ' ' || t_[pos_] == '\t' ||
                                t_[pos_] == '\n' || t_[pos_] == '\r')) {
      ++pos_;
    }
  }
  bool Eat(char c) {
    if (pos_ < t_.size() && t_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  bool EatWord(std::string_view w) {
    if (t_.substr(pos_, w.size()) == w) {
      pos_ += w.size();
      return true;
    }
    return false;
  }

  absl::StatusOr<PyValue> ParseValue(int depth) {
    if (depth > 8) return Error("nesting too deep");
    SkipWs();
    if (pos_ >= t_.size()) return Error("unexpected end");
    PyValue v;
    const char c = t_[pos_];
    if (c == '\'' || c == '"') {
      ++pos_;
      v.kind = PyValue::Kind::kString;
      while (pos_ < t_.size() && t_[pos_] != c) {
        if (t_[pos_] == '\\') return Error("escapes not supported in strings");
        v.s.push_back(t_[pos_++]);
      }
      if (!Eat(c)) return Error("unterminated string");
      return v;
    }
    if (c >= '0' && c <= '9') {
      v.kind = PyValue::Kind::kInt;
      while (pos_ < t_.size() && t_[pos_] >= '0' && t_[pos_] <= '9') {
        if (v.i > (int64_t{1} << 58)) return Error("integer too large");
        v.i = v.i * 10 + (t_[pos_++] - '0');
      }
      Eat('L');  // Python 2 era writers emitted "3L".
      return v;
    }
    if (c == '(' || c == '[') {
      const char close = c == '(' ? ')' : ']';
      ++pos_;
      v.kind = PyValue::Kind::kSequence;
      while (true) {
        SkipWs();
        if (Eat(close)) break;
        absl::StatusOr<PyValue> item = ParseValue(depth + 1);
        if (!item.ok()) return item.status();
        v.items.push_back(*std::move(item));
        SkipWs();
        if (Eat(',')) continue;
        SkipWs();
        if (Eat(close)) break;
        return Error(absl::StrCat("expected ',' or '", std::string(1, close),
                                  "'"));
      }
      return v;
    }
    if (EatWord("True")) {
      v.kind = PyValue::Kind::kBool;
      v.b = true;
      return v;
    }
    if (EatWord("False")) {
      v.kind = PyValue::Kind::kBool;
      return v;
    }
    if (EatWord("None")) return v;
    if (c == '-') return Error("negative number");
    return Error(absl::StrCat("unexpected character '",
                              absl::CHexEscape(Sv(t_.substr(pos_, 1))), "'"));
  }

  std::string_view t_;
  size_t pos_ = 0;
};

}  // namespace

std::string EncodeNpy(const Eigen::MatrixXd& m) {
  std::string header = absl::StrCat("{'descr': '<f8', 'fortran_order': False, "
                                    "'shape': (",
                                    m.rows(), ", ", m.cols(), "), }");
  // Pad with spaces so magic(6) + version(2) + length(2) + header + '\n'
  // is a multiple of 64, as numpy does for aligned memory mapping.
  const size_t unpadded = 10 + header.size() + 1;
  header.append((64 - unpadded % 64) % 64, ' ');
  header.push_back('\n');
  std::string out;
  out.reserve(10 + header.size() + static_cast<size_t>(m.size()) * 8);
  out.append(kMagic);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(header.size() & 0xff));
  out.push_back(static_cast<char>((header.size() >> 8) & 0xff));
  out.append(header);
  out.append(EncodeDoublesLE(m));
  return out;
}

absl::StatusOr<Eigen::MatrixXd> DecodeNpy(std::string_view bytes) {
  if (bytes.size() < kMagic.size() || bytes.substr(0, 6) != kMagic) {
    return NpyError("bad magic (not a .npy file: expected \\x93NUMPY)");
  }
  if (bytes.size() < 10) return NpyError("truncated header (no version)");
  const int major = static_cast<unsigned char>(bytes[6]);
  const int minor = static_cast<unsigned char>(bytes[7]);
  size_t header_len = 0;
  size_t prefix = 0;
  if (major == 1 && minor == 0) {
    header_len = static_cast<unsigned char>(bytes[8]) |
                 (static_cast<size_t>(static_cast<unsigned char>(bytes[9]))
                  << 8);
    prefix = 10;
  } else if ((major == 2 || major == 3) && minor == 0) {
    if (bytes.size() < 12) return NpyError("truncated header (no length)");
    header_len = LoadLE32(bytes.data() + 8);
    prefix = 12;
  } else {
    return NpyError(absl::StrCat("unsupported version ", major, ".", minor));
  }
  if (header_len > kMaxNpyHeaderBytes) {
    return NpyError(absl::StrCat("absurd header length ", header_len));
  }
  if (bytes.size() - prefix < header_len) {
    return NpyError(absl::StrCat("truncated header: says ", header_len,
                                 " bytes, file has ", bytes.size() - prefix));
  }
  absl::StatusOr<std::map<std::string, PyValue>> dict =
      HeaderParser(bytes.substr(prefix, header_len)).ParseDict();
  if (!dict.ok()) return dict.status();
  for (const char* key : {"descr", "fortran_order", "shape"}) {
    if (!dict->count(key)) {
      return NpyError(absl::StrCat("missing key '", key, "' in header"));
    }
  }
  const PyValue& descr = dict->at("descr");
  const PyValue& fortran = dict->at("fortran_order");
  const PyValue& shape = dict->at("shape");
  if (descr.kind != PyValue::Kind::kString) {
    return NpyError("unsupported dtype (structured or not a string); "
                    "expected '<f8' or '<f4'");
  }
  size_t item = 0;
  if (descr.s == "<f8") {
    item = 8;
  } else if (descr.s == "<f4") {
    item = 4;
  } else {
    return NpyError(absl::StrCat("unsupported dtype '", descr.s,
                                 "'; expected '<f8' or '<f4'"));
  }
  if (fortran.kind != PyValue::Kind::kBool) {
    return NpyError("header 'fortran_order' is not True/False");
  }
  if (shape.kind != PyValue::Kind::kSequence) {
    return NpyError("header 'shape' is not a tuple");
  }
  std::vector<int64_t> dims;
  for (const PyValue& d : shape.items) {
    if (d.kind != PyValue::Kind::kInt) {
      return NpyError("header 'shape' holds a non-integer");
    }
    dims.push_back(d.i);
  }
  if (dims.size() != 1 && dims.size() != 2) {
    return NpyError(absl::StrCat("unsupported number of dimensions ",
                                 dims.size(), " (shape (",
                                 absl::StrJoin(dims, ", "),
                                 ")); expected 1-D or 2-D"));
  }
  const int64_t rows = dims[0];
  const int64_t cols = dims.size() == 2 ? dims[1] : 1;
  if (rows > kMaxNpyDim || cols > kMaxNpyDim) {
    return NpyError(absl::StrCat("absurd shape (", absl::StrJoin(dims, ", "),
                                 "): a dimension exceeds ", kMaxNpyDim));
  }
  // Both are <= 2^31, so the product fits in int64 without overflow.
  const uint64_t count = static_cast<uint64_t>(rows) * cols;
  const std::string_view data = bytes.substr(prefix + header_len);
  if (count > data.size() / item) {
    return NpyError(absl::StrCat("truncated data: shape (",
                                 absl::StrJoin(dims, ", "), ") needs ",
                                 count * item, " bytes, file has ",
                                 data.size()));
  }
  if (data.size() != count * item) {
    return NpyError(absl::StrCat("trailing bytes: ", data.size() - count * item,
                                 " bytes after the data"));
  }
  // Element k of the stream is (k / cols, k % cols) in C order and
  // (k % rows, k / rows) in Fortran order; 1-D arrays are the same in both.
  Eigen::MatrixXd m(rows, cols);
  const bool f_order = fortran.b;
  for (uint64_t k = 0; k < count; ++k) {
    const char* p = data.data() + k * item;
    const double v = item == 8
                         ? std::bit_cast<double>(LoadLE64(p))
                         : static_cast<double>(std::bit_cast<float>(LoadLE32(p)));
    if (f_order) {
      m(static_cast<Eigen::Index>(k % rows), static_cast<Eigen::Index>(k / rows)) = v;
    } else {
      m(static_cast<Eigen::Index>(k / cols), static_cast<Eigen::Index>(k % cols)) = v;
    }
  }
  return m;
}

absl::Status WriteNpyFile(const std::filesystem::path& path,
                          const Eigen::MatrixXd& m) {
  std::filesystem::path tmp = path;
  // pid + counter: concurrent writers of one path never share a temp file.
  static std::atomic<uint64_t> counter{0};
  tmp += absl::StrCat(".tmp-", ::getpid(), "-", counter.fetch_add(1));
  absl::Status st = WriteFileSynced(tmp, EncodeNpy(m));
  if (!st.ok()) return st;
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return absl::InternalError(absl::StrCat("cannot rename to '", path.string(),
                                            "': ", ec.message()));
  }
  return absl::OkStatus();
}

absl::StatusOr<Eigen::MatrixXd> ReadNpyFile(const std::filesystem::path& path) {
  absl::StatusOr<std::string> bytes = ReadWholeFile(path);
  if (!bytes.ok()) return bytes.status();
  absl::StatusOr<Eigen::MatrixXd> m = DecodeNpy(*bytes);
  if (!m.ok()) {
    return absl::Status(m.status().code(),
                        absl::StrCat(path.string(), ": ", m.status().message()));
  }
  return m;
}

}  // namespace toonstyle::store
