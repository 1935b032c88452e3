// Little-endian double encoding; byte-by-byte so the host order never leaks
// into a file.
#include "core/store/blob.h"

#include <bit>

namespace toonstyle::store {

uint64_t LoadLE64(const char* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) {
    v = (v << 8) | static_cast<unsigned char>(p[i]);
  }
  return v;
}

uint32_t LoadLE32(const char* p) {
  uint32_t v = 0;
  for (int i = 3; i >= 0; --i) {
    v = (v << 8) | static_cast<unsigned char>(p[i]);
  }
  return v;
}

void StoreLE64(uint64_t v, char* p) {
  for (int i = 0; i < 8; ++i) {
    p[i] = static_cast<char>(v & 0xff);
    v >>= 8;
  }
}

std::string EncodeDoublesLE(const Eigen::MatrixXd& m) {
  std::string out(static_cast<size_t>(m.size()) * 8, '\0');
  char* p = out.data();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      StoreLE64(std::bit_cast<uint64_t>(m(r, c)), p);
      p += 8;
    }
  }
  return out;
}

Eigen::MatrixXd DecodeDoublesLE(std::string_view bytes, int64_t rows,
                                int64_t cols) {
  Eigen::MatrixXd m(rows, cols);
  const char* p = bytes.data();
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t c = 0; c < cols; ++c) {
      m(r, c) = std::bit_cast<double>(LoadLE64(p));
      p += 8;
    }
  }
  return m;
}

}  // namespace toonstyle::store
