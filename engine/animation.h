#pragma once
// Animations of RGB frames: GIF through Debian's giflib, MP4 through an ffmpeg process (the
// set-up script installs both). Frames must all have the first frame's size. The file appears
// only when Close succeeds (written to a temporary name, then renamed).
//
//   auto anim = OpenAnimation("ep.gif", 10);   // .gif or .mp4, frames per second
//   for (...) anim->AddFrame(canvas.image());
//   anim->Close();
#include <filesystem>
#include <memory>

#include "core/image.h"

namespace socnav {

class Animation {
 public:
  virtual ~Animation() = default;
  virtual void AddFrame(const Image& rgb) = 0;
  // Finishes the file; InputError naming it when encoding failed.
  virtual void Close() = 0;
};

// By the extension: .gif or .mp4; UsageError for any other.
std::unique_ptr<Animation> OpenAnimation(const std::filesystem::path& path, int fps);

// The GIF palette index of a colour: a 6 x 7 x 6 colour cube (252 entries), so frames need no
// per-frame quantisation pass.
uint8_t GifPaletteIndex(uint8_t r, uint8_t g, uint8_t b);

}  // namespace socnav
