#include "core/image.h"

#include <png.h>

#include <cctype>
#include <csetjmp>
#include <cstring>

#include "core/error.h"
#include "core/files.h"

namespace socnav {
namespace {

void CheckSize(const std::string& path, long w, long h) {
  if (w <= 0 || h <= 0) throw InputError(path, "image has no pixels");
  if (w > kMaxImageSide || h > kMaxImageSide)
    throw InputError(path, "image is " + std::to_string(w) + "x" + std::to_string(h) +
                               ", larger than the limit of " + std::to_string(kMaxImageSide));
}

// PGM header tokens are separated by whitespace; '#' starts a comment to end of line.
long NextPgmNumber(const std::string& data, size_t* pos, const std::string& path) {
  while (*pos < data.size()) {
    if (data[*pos] == '#') {
      while (*pos < data.size() && data[*pos] != '\n') ++*pos;
    } else if (std::isspace(static_cast<unsigned char>(data[*pos]))) {
      ++*pos;
    } else {
      break;
    }
  }
  size_t start = *pos;
  while (*pos < data.size() && std::isdigit(static_cast<unsigned char>(data[*pos]))) ++*pos;
  if (start == *pos || *pos - start > 9) throw InputError(path, "corrupt PGM header or data");
  return std::stol(data.substr(start, *pos - start));
}

Image ReadPgm(const std::string& data, const std::string& path) {
  const bool ascii = data[1] == '2';
  size_t pos = 2;
  const long w = NextPgmNumber(data, &pos, path);
  const long h = NextPgmNumber(data, &pos, path);
  const long maxval = NextPgmNumber(data, &pos, path);
  CheckSize(path, w, h);
  if (maxval <= 0 || maxval > 65535) throw InputError(path, "PGM maxval out of range");
  Image img;
  img.width = int(w);
  img.height = int(h);
  img.pixels.resize(size_t(w) * h);
  auto scale = [&](long v) -> uint8_t {
    if (v > maxval) throw InputError(path, "PGM pixel value above maxval");
    return uint8_t((v * 255 + maxval / 2) / maxval);
  };
  if (ascii) {
    for (auto& p : img.pixels) p = scale(NextPgmNumber(data, &pos, path));
  } else {
    ++pos;  // exactly one whitespace byte after maxval
    const size_t bpp = maxval > 255 ? 2 : 1;
    if (data.size() < pos + img.pixels.size() * bpp) throw InputError(path, "PGM data truncated");
    for (size_t i = 0; i < img.pixels.size(); ++i) {
      long v = static_cast<unsigned char>(data[pos + i * bpp]);
      if (bpp == 2) v = (v << 8) | static_cast<unsigned char>(data[pos + i * 2 + 1]);
      img.pixels[i] = scale(v);
    }
  }
  return img;
}

struct PngReadState {
  const std::string* data;
  size_t pos;
};

void PngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* s = static_cast<PngReadState*>(png_get_io_ptr(png));
  if (s->pos + n > s->data->size()) png_error(png, "truncated PNG data");
  std::memcpy(out, s->data->data() + s->pos, n);
  s->pos += n;
}

void PngErrorFn(png_structp png, png_const_charp msg) {
  auto* buf = static_cast<std::string*>(png_get_error_ptr(png));
  *buf = msg;
  png_longjmp(png, 1);
}
void PngWarnFn(png_structp, png_const_charp) {}

Image ReadPng(const std::string& data, const std::string& path, std::vector<uint8_t>* alpha) {
  std::string err;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &err, PngErrorFn, PngWarnFn);
  png_infop info = png_create_info_struct(png);
  PngReadState state{&data, 0};
  Image img;
  std::vector<png_bytep> rows;
  std::vector<uint8_t> raw;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(path, "corrupt PNG: " + err);
  }
  png_set_read_fn(png, &state, PngRead);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
  if (w == 0 || h == 0 || w > unsigned(kMaxImageSide) || h > unsigned(kMaxImageSide)) {
    png_destroy_read_struct(&png, &info, nullptr);
    CheckSize(path, long(w), long(h));
  }
  // Normalise everything to 8-bit grey plus alpha.
  png_set_strip_16(png);
  png_set_packing(png);
  const int color = png_get_color_type(png, info);
  if (color == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (color == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8)
    png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (color == PNG_COLOR_TYPE_RGB || color == PNG_COLOR_TYPE_RGB_ALPHA ||
      color == PNG_COLOR_TYPE_PALETTE)
    png_set_rgb_to_gray_fixed(png, 1, -1, -1);
  png_read_update_info(png, info);
  const int channels = png_get_channels(png, info);
  raw.resize(size_t(w) * h * channels);
  rows.resize(h);
  for (png_uint_32 r = 0; r < h; ++r) rows[r] = raw.data() + size_t(r) * w * channels;
  png_read_image(png, rows.data());
  png_destroy_read_struct(&png, &info, nullptr);
  img.width = int(w);
  img.height = int(h);
  img.pixels.resize(size_t(w) * h);
  if (alpha) alpha->clear();
  if (alpha && channels == 2) alpha->resize(img.pixels.size());
  for (size_t i = 0; i < img.pixels.size(); ++i) {
    img.pixels[i] = raw[i * channels];
    if (alpha && channels == 2) (*alpha)[i] = raw[i * 2 + 1];
  }
  return img;
}

void PngWrite(png_structp png, png_bytep in, png_size_t n) {
  static_cast<std::string*>(png_get_io_ptr(png))->append(reinterpret_cast<char*>(in), n);
}
void PngFlush(png_structp) {}

}  // namespace

Image ReadGreyImage(const std::filesystem::path& path, std::vector<uint8_t>* alpha) {
  const std::string data = ReadFile(path);
  const std::string p = path.string();
  if (alpha) alpha->clear();
  if (data.size() >= 8 && png_sig_cmp(reinterpret_cast<png_const_bytep>(data.data()), 0, 8) == 0)
    return ReadPng(data, p, alpha);
  if (data.size() >= 2 && data[0] == 'P' && (data[1] == '2' || data[1] == '5'))
    return ReadPgm(data, p);
  throw InputError(p, "not a PNG or PGM (P2/P5) image");
}

void WritePng(const std::filesystem::path& path, const Image& image) {
  std::string out, err;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &err, PngErrorFn, PngWarnFn);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw InputError(path.string(), "PNG encoding failed: " + err);
  }
  png_set_write_fn(png, &out, PngWrite, PngFlush);
  png_set_IHDR(png, info, image.width, image.height, 8,
               image.channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int r = 0; r < image.height; ++r)
    png_write_row(png, image.pixels.data() + size_t(r) * image.width * image.channels);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  WriteFileAtomic(path, out);
}

}  // namespace socnav
