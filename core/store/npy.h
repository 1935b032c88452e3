// NumPy .npy files for matrices, so trained models can be inspected and
// produced with numpy (numpy.load / numpy.save) without custom tooling.
//
// Writing: format version 1.0, dtype '<f8' (little-endian float64), C order
// (row-major), always 2-D: an r by c matrix is an array of shape (r, c).
// Reading: versions 1.0, 2.0 and 3.0; dtype '<f8' or '<f4' (widened to
// double); C or Fortran order; 1-D arrays of shape (n,) become n by 1.
// Anything else (big-endian, integers, structured dtypes, 0-D or 3-D
// arrays, object arrays) is rejected with InvalidArgument saying what was
// found. The data section must be exactly as long as the shape says.
//
// Spec: https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html
//
// Thread-safety: pure functions (file functions touch only their own path);
// safe from any thread.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace toonstyle::store {

// Largest accepted header (v2/v3 allow 4 GiB; real headers are < 200 bytes).
inline constexpr size_t kMaxNpyHeaderBytes = 1 << 20;
// Largest accepted extent of one dimension.
inline constexpr int64_t kMaxNpyDim = int64_t{1} << 31;

// The bytes of a v1.0 '<f8' C-order .npy file holding `m`, shape (r, c).
std::string EncodeNpy(const Eigen::MatrixXd& m);

// Parses .npy bytes. Errors (InvalidArgument) start with "npy:" and name the
// problem: "bad magic", "truncated header", "unsupported version",
// "header parse error at byte N", "missing key", "unsupported dtype",
// "unsupported number of dimensions", "absurd shape", "truncated data",
// "trailing bytes".
absl::StatusOr<Eigen::MatrixXd> DecodeNpy(std::string_view bytes);

// EncodeNpy to `path`, written to <path>.tmp-<pid>, fsynced, then renamed
// so that a reader never sees half a file.
absl::Status WriteNpyFile(const std::filesystem::path& path,
                          const Eigen::MatrixXd& m);

// Reads and decodes `path`; errors are prefixed with the path. NotFound if
// the file does not exist.
absl::StatusOr<Eigen::MatrixXd> ReadNpyFile(const std::filesystem::path& path);

}  // namespace toonstyle::store
