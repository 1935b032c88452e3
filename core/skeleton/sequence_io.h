// Reading and writing SkeletonSequence as JSON or CSV
// (core/skeleton/FORMATS.md).
//
// Both formats round-trip exactly: doubles are written with 17 significant
// digits, missing points (NaN, confidence 0) are written as JSON null / empty
// CSV cells and read back as NaN with confidence 0. Readers never throw and
// never trust sizes: malformed input gets InvalidArgument naming the line
// (CSV), frame, joint and field; every sequence read is checked with
// ValidateSequence. Writers of text assume a valid sequence (invalid values
// are written as they are); WriteSequenceFile validates first.
//
// Thread-safety: free functions without shared state; safe from any thread.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/skeleton/sequence.h"

namespace toonstyle {

// The "format" tag and version the JSON and CSV formats carry.
inline constexpr std::string_view kSequenceFormatName = "toonstyle.sequence";
inline constexpr int kSequenceFormatVersion = 1;

// The JSON document (FORMATS.md): metadata, "joints" (17 names in order) and
// "frames" (#frames arrays of 17 [x, y, conf] triples or null).
nlohmann::json SequenceToJson(const SkeletonSequence& seq);
absl::StatusOr<SkeletonSequence> SequenceFromJson(const nlohmann::json& j);

// The same document as text, and parsing it (syntax errors name the byte).
std::string WriteSequenceJson(const SkeletonSequence& seq);
absl::StatusOr<SkeletonSequence> ReadSequenceJson(std::string_view text);

// CSV: "# key: value" metadata lines, a header row
// "frame,pelvis_x,pelvis_y,pelvis_c,...", one row per frame.
std::string WriteSequenceCsv(const SkeletonSequence& seq);
absl::StatusOr<SkeletonSequence> ReadSequenceCsv(std::string_view text);

// By extension (.json or .csv, case-insensitive). Errors are prefixed with the
// path. Writing validates the sequence and replaces the file atomically
// (writes <path>.tmp, then renames).
absl::StatusOr<SkeletonSequence> ReadSequenceFile(
    const std::filesystem::path& path);
absl::Status WriteSequenceFile(const std::filesystem::path& path,
                               const SkeletonSequence& seq);

}  // namespace toonstyle
