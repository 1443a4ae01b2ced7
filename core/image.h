#pragma once
// 8-bit image I/O: PNG (via libpng) and PGM (P2 and P5). Errors name the file and the problem.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace socnav {

// An image in row-major order, row 0 at the top (as stored in the file).
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;             // 1 grey, 3 RGB
  std::vector<uint8_t> pixels;  // height * width * channels
  uint8_t& at(int row, int col, int ch = 0) {
    return pixels[(size_t(row) * width + col) * channels + ch];
  }
  uint8_t at(int row, int col, int ch = 0) const {
    return pixels[(size_t(row) * width + col) * channels + ch];
  }
};

// Largest side accepted when reading; bigger files are refused rather than exhausting memory.
inline constexpr int kMaxImageSide = 16384;

// Reads a PNG or PGM (chosen by content) as 8-bit grey; colour and alpha are converted to grey
// (alpha kept separately in `alpha` when present, empty otherwise).
Image ReadGreyImage(const std::filesystem::path& path, std::vector<uint8_t>* alpha = nullptr);

// Writes an 8-bit grey or RGB PNG atomically.
void WritePng(const std::filesystem::path& path, const Image& image);

}  // namespace socnav
