// Matrices as flat byte strings of little-endian IEEE-754 doubles.
//
// One encoding for every byte string the store writes: the data section of
// a '<f8' C-order .npy file and the `points` / `confidence` BLOBs of the
// dataset store. Row-major (C order): element (r, c) is at byte 8*(r*cols+c).
// Bit patterns are copied exactly, so NaN (a missing key point) survives.
//
// Thread-safety: pure functions; safe from any thread.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>

namespace toonstyle::store {

// rows*cols*8 bytes, row-major little-endian doubles.
std::string EncodeDoublesLE(const Eigen::MatrixXd& m);

// Inverse of EncodeDoublesLE. Precondition (caller checks, this asserts
// nothing): bytes.size() == rows*cols*8.
Eigen::MatrixXd DecodeDoublesLE(std::string_view bytes, int64_t rows,
                                int64_t cols);

// Little-endian scalar helpers, portable regardless of the host's order.
uint64_t LoadLE64(const char* p);
uint32_t LoadLE32(const char* p);
void StoreLE64(uint64_t v, char* p);

}  // namespace toonstyle::store
