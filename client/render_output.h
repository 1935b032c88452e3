// Writing a Render stream to disk, shared by `render` and `demo`: MP4
// chunks appended into one file (written atomically at the end), or PNG
// frames into <dir>/frame_00000.png...; progress on stderr.
//
// Thread-safety: call from one thread.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "client/clients.h"

namespace toonstyle::cli {

struct RenderSummary {
  int frames = 0;
  long long bytes = 0;  // MP4 size, or the sum of the PNGs
  int files = 0;        // 1 for MP4, one per frame for PNG
};

// Fills a Character message from an AnimatedDrawings character folder
// (texture.png, mask.png, char_cfg.yaml, sent as they are: the renderer
// decodes and validates them); the name defaults to the folder's.
// "--depth FIRST:LAST:part,part,..." (LAST may be "end") -> a depth order
// range; InvalidArgument naming the flag's text. Part names are checked by
// the renderer.
absl::StatusOr<v1::DepthOrderRange> ParseDepthRange(const std::string& text);

// "--bend FRAME:LIMB:W1,W2" -> a limb bend key; InvalidArgument naming the
// flag's text. Limb names and ranges are checked by the renderer.
absl::StatusOr<v1::LimbBendKey> ParseBendKey(const std::string& text);

absl::Status LoadCharacterFolder(const std::string& dir, v1::Character* out);

// Runs `request` and writes to `out` (a file for MP4, a directory for PNG).
absl::StatusOr<RenderSummary> RenderToPath(RendererClient& renderer,
                                           const v1::RenderRequest& request,
                                           const std::string& out,
                                           bool quiet = false);

}  // namespace toonstyle::cli
