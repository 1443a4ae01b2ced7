#include "engine/animation.h"

#include <gif_lib.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/error.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

constexpr int kRedLevels = 6, kGreenLevels = 7, kBlueLevels = 6;

int Level(uint8_t v, int levels) { return (int(v) * (levels - 1) + 127) / 255; }

class GifAnimation final : public Animation {
 public:
  GifAnimation(fs::path path, int fps) : path_(std::move(path)), tmp_(path_.string() + ".tmp") {
    delay_cs_ = std::max(1, 100 / std::max(1, fps));
  }
  ~GifAnimation() override {
    if (gif_) {
      int err = 0;
      EGifCloseFile(gif_, &err);
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }

  void AddFrame(const Image& rgb) override {
    if (rgb.channels != 3) throw InputError(path_.string(), "animation frames must be RGB");
    if (!gif_) Start(rgb.width, rgb.height);
    if (rgb.width != width_ || rgb.height != height_)
      throw InputError(path_.string(), "animation frames differ in size");
    // Index the frame, then write only the rectangle that changed since the last one (the
    // rest stays on screen: DISPOSE_DO_NOT); most of a frame is the still map.
    const uint8_t* p = rgb.pixels.data();
    for (size_t i = 0; i < cur_.size(); ++i, p += 3)
      cur_[i] = uint8_t(lut_.r[p[0]] + lut_.g[p[1]] + lut_.b[p[2]]);
    int x0 = 0, y0 = 0, x1 = width_ - 1, y1 = height_ - 1;
    if (frames_ > 0) ChangedBox(&x0, &y0, &x1, &y1);
    GraphicsControlBlock gcb{};
    gcb.DisposalMode = DISPOSE_DO_NOT;
    gcb.DelayTime = delay_cs_;
    gcb.TransparentColor = NO_TRANSPARENT_COLOR;
    GifByteType ext[4];
    EGifGCBToExtension(&gcb, ext);
    Check(EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, 4, ext));
    Check(EGifPutImageDesc(gif_, x0, y0, x1 - x0 + 1, y1 - y0 + 1, false, nullptr));
    for (int row = y0; row <= y1; ++row)
      Check(EGifPutLine(gif_, &cur_[size_t(row) * width_ + x0], x1 - x0 + 1));
    std::swap(cur_, prev_);
    ++frames_;
  }

  void Close() override {
    if (!gif_) throw InputError(path_.string(), "an animation needs at least one frame");
    int err = 0;
    const int rc = EGifCloseFile(gif_, &err);
    gif_ = nullptr;
    if (rc != GIF_OK) throw InputError(path_.string(), std::string("GIF: ") + GifErrorString(err));
    fs::permissions(tmp_, fs::perms(0644));  // giflib creates it owner-only
    fs::rename(tmp_, path_);
  }

 private:
  void Start(int width, int height) {
    width_ = width, height_ = height;
    cur_.assign(size_t(width) * height, 0);
    prev_ = cur_;
    int err = 0;
    gif_ = EGifOpenFileName(tmp_.c_str(), false, &err);
    if (!gif_) throw InputError(path_.string(), std::string("GIF: ") + GifErrorString(err));
    std::vector<GifColorType> colors(256);
    for (int r = 0; r < kRedLevels; ++r)
      for (int g = 0; g < kGreenLevels; ++g)
        for (int b = 0; b < kBlueLevels; ++b)
          colors[size_t((r * kGreenLevels + g) * kBlueLevels + b)] = {
              GifByteType(r * 255 / (kRedLevels - 1)), GifByteType(g * 255 / (kGreenLevels - 1)),
              GifByteType(b * 255 / (kBlueLevels - 1))};
    ColorMapObject* map = GifMakeMapObject(256, colors.data());
    EGifSetGifVersion(gif_, true);
    const int rc = EGifPutScreenDesc(gif_, width, height, 8, 0, map);
    GifFreeMapObject(map);
    Check(rc);
    // Loop for ever (the NETSCAPE2.0 application extension).
    static const GifByteType kApp[] = "NETSCAPE2.0";
    static const GifByteType kLoop[] = {1, 0, 0};
    Check(EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE));
    Check(EGifPutExtensionBlock(gif_, 11, kApp));
    Check(EGifPutExtensionBlock(gif_, 3, kLoop));
    Check(EGifPutExtensionTrailer(gif_));
  }
  // The bounding box of the pixels where cur_ differs from prev_ (one pixel when none does).
  void ChangedBox(int* x0, int* y0, int* x1, int* y1) const {
    int bx0 = width_, by0 = height_, bx1 = -1, by1 = -1;
    for (int row = 0; row < height_; ++row) {
      const uint8_t* a = &cur_[size_t(row) * width_];
      const uint8_t* b = &prev_[size_t(row) * width_];
      if (std::memcmp(a, b, size_t(width_)) == 0) continue;
      int l = 0, r = width_ - 1;
      while (a[l] == b[l]) ++l;
      while (a[r] == b[r]) --r;
      bx0 = std::min(bx0, l), bx1 = std::max(bx1, r);
      by0 = std::min(by0, row), by1 = row;
    }
    if (bx1 < 0) bx0 = bx1 = by0 = by1 = 0;
    *x0 = bx0, *y0 = by0, *x1 = bx1, *y1 = by1;
  }
  void Check(int rc) const {
    if (rc != GIF_OK)
      throw InputError(path_.string(), std::string("GIF: ") + GifErrorString(gif_->Error));
  }

  fs::path path_;
  std::string tmp_;
  GifFileType* gif_ = nullptr;
  int width_ = 0, height_ = 0, delay_cs_ = 10, frames_ = 0;
  std::vector<GifByteType> cur_, prev_;  // this frame's and the last frame's palette indices
  // GifPaletteIndex as three tables: the index is their sum.
  struct Lut {
    uint8_t r[256], g[256], b[256];
    Lut() {
      for (int v = 0; v < 256; ++v) {
        r[v] = uint8_t(Level(uint8_t(v), kRedLevels) * kGreenLevels * kBlueLevels);
        g[v] = uint8_t(Level(uint8_t(v), kGreenLevels) * kBlueLevels);
        b[v] = uint8_t(Level(uint8_t(v), kBlueLevels));
      }
    }
  } lut_;
};

// Raw RGB frames piped into ffmpeg's H.264 encoder (yuv420p, so every player shows it).
class Mp4Animation final : public Animation {
 public:
  Mp4Animation(fs::path path, int fps)
      : path_(std::move(path)), tmp_(path_.string() + ".tmp.mp4"), fps_(fps) {}
  ~Mp4Animation() override {
    if (pipe_) {
      pclose(pipe_);
      std::error_code ec;
      fs::remove(tmp_, ec);
    }
  }

  void AddFrame(const Image& rgb) override {
    if (rgb.channels != 3) throw InputError(path_.string(), "animation frames must be RGB");
    if (!pipe_) Start(rgb.width, rgb.height);
    if (rgb.width != width_ || rgb.height != height_)
      throw InputError(path_.string(), "animation frames differ in size");
    // yuv420p needs even sides: the frame is padded by a row and column of its edge.
    for (int row = 0; row < height_ + pad_h_; ++row) {
      const uint8_t* src = &rgb.pixels[size_t(std::min(row, height_ - 1)) * width_ * 3];
      std::memcpy(line_.data(), src, size_t(width_) * 3);
      if (pad_w_) std::memcpy(&line_[size_t(width_) * 3], src + (width_ - 1) * 3, 3);
      if (std::fwrite(line_.data(), 1, line_.size(), pipe_) != line_.size())
        throw InputError(path_.string(), "ffmpeg stopped reading frames");
    }
  }

  void Close() override {
    if (!pipe_) throw InputError(path_.string(), "an animation needs at least one frame");
    const int rc = pclose(pipe_);
    pipe_ = nullptr;
    if (rc != 0) throw InputError(path_.string(), "ffmpeg failed to encode the animation");
    fs::rename(tmp_, path_);
  }

 private:
  void Start(int width, int height) {
    width_ = width, height_ = height;
    pad_w_ = width % 2, pad_h_ = height % 2;
    line_.resize(size_t(width + pad_w_) * 3);
    const std::string cmd = "ffmpeg -y -loglevel error -f rawvideo -pix_fmt rgb24 -s " +
                            std::to_string(width + pad_w_) + "x" + std::to_string(height + pad_h_) +
                            " -r " + std::to_string(fps_) +
                            " -i - -pix_fmt yuv420p -c:v libx264 -crf 23 '" + tmp_ + "'";
    pipe_ = popen(cmd.c_str(), "w");
    if (!pipe_)
      throw InputError(path_.string(), "cannot start ffmpeg (scripts/setup.sh installs it)");
  }

  fs::path path_;
  std::string tmp_;
  int fps_;
  FILE* pipe_ = nullptr;
  int width_ = 0, height_ = 0, pad_w_ = 0, pad_h_ = 0;
  std::vector<uint8_t> line_;
};

}  // namespace

uint8_t GifPaletteIndex(uint8_t r, uint8_t g, uint8_t b) {
  return uint8_t((Level(r, kRedLevels) * kGreenLevels + Level(g, kGreenLevels)) * kBlueLevels +
                 Level(b, kBlueLevels));
}

std::unique_ptr<Animation> OpenAnimation(const fs::path& path, int fps) {
  const std::string ext = path.extension().string();
  if (ext == ".gif") return std::make_unique<GifAnimation>(path, fps);
  if (ext == ".mp4") return std::make_unique<Mp4Animation>(path, fps);
  throw UsageError("--out " + path.string() + ": an animation is a .gif or .mp4 file");
}

}  // namespace socnav
