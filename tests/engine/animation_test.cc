// GIF animations (engine/animation.h), read back with giflib's decoder.
#include "engine/animation.h"

#include <gif_lib.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "core/error.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

Image Solid(int w, int h, uint8_t r, uint8_t g, uint8_t b) {
  Image im;
  im.width = w, im.height = h, im.channels = 3;
  im.pixels.resize(size_t(w) * h * 3);
  for (size_t i = 0; i < im.pixels.size(); i += 3)
    im.pixels[i] = r, im.pixels[i + 1] = g, im.pixels[i + 2] = b;
  return im;
}

TEST(Animation, GifFramesDecodeToTheirColours) {
  const fs::path path = fs::path(testing::TempDir()) / "anim_test.gif";
  fs::remove(path);
  Image a = Solid(7, 5, 255, 255, 255);
  Image b = a;
  b.pixels[(2 * 7 + 3) * 3 + 1] = 0;  // one pixel of frame 2 turns magenta
  b.pixels[(2 * 7 + 3) * 3] = 255, b.pixels[(2 * 7 + 3) * 3 + 2] = 255;
  auto anim = OpenAnimation(path, 10);
  anim->AddFrame(a);
  anim->AddFrame(b);
  anim->AddFrame(b);               // unchanged: a one-pixel frame
  EXPECT_FALSE(fs::exists(path));  // nothing appears before Close
  anim->Close();
  ASSERT_TRUE(fs::exists(path));

  int err = 0;
  GifFileType* gif = DGifOpenFileName(path.c_str(), &err);
  ASSERT_NE(gif, nullptr) << GifErrorString(err);
  ASSERT_EQ(DGifSlurp(gif), GIF_OK);
  EXPECT_EQ(gif->SWidth, 7);
  EXPECT_EQ(gif->SHeight, 5);
  ASSERT_EQ(gif->ImageCount, 3);
  const ColorMapObject* map = gif->SColorMap;
  ASSERT_NE(map, nullptr);
  // Frame 1 covers the screen in white; frame 2 is the changed pixel alone, in magenta.
  const SavedImage& f1 = gif->SavedImages[0];
  EXPECT_EQ(f1.ImageDesc.Width, 7);
  const GifColorType white = map->Colors[f1.RasterBits[0]];
  EXPECT_EQ(white.Red, 255);
  EXPECT_EQ(white.Green, 255);
  const SavedImage& f2 = gif->SavedImages[1];
  EXPECT_EQ(f2.ImageDesc.Left, 3);
  EXPECT_EQ(f2.ImageDesc.Top, 2);
  EXPECT_EQ(f2.ImageDesc.Width, 1);
  EXPECT_EQ(f2.ImageDesc.Height, 1);
  const GifColorType magenta = map->Colors[f2.RasterBits[0]];
  EXPECT_EQ(magenta.Red, 255);
  EXPECT_EQ(magenta.Green, 0);
  EXPECT_EQ(magenta.Blue, 255);
  GraphicsControlBlock gcb;
  ASSERT_EQ(DGifSavedExtensionToGCB(gif, 1, &gcb), GIF_OK);
  EXPECT_EQ(gcb.DelayTime, 10);  // 10 frames per second
  DGifCloseFile(gif, &err);
}

TEST(Animation, RefusesOtherFormatsAndMixedSizes) {
  EXPECT_THROW(OpenAnimation("x.avi", 10), UsageError);
  const fs::path path = fs::path(testing::TempDir()) / "anim_sizes.gif";
  auto anim = OpenAnimation(path, 10);
  anim->AddFrame(Solid(4, 4, 0, 0, 0));
  EXPECT_THROW(anim->AddFrame(Solid(5, 4, 0, 0, 0)), InputError);
  auto empty = OpenAnimation(fs::path(testing::TempDir()) / "anim_empty.gif", 10);
  EXPECT_THROW(empty->Close(), InputError);
}

TEST(Animation, PaletteIndexKeepsPrimaryColours) {
  EXPECT_EQ(GifPaletteIndex(0, 0, 0), 0);
  EXPECT_EQ(GifPaletteIndex(255, 255, 255), 251);
  EXPECT_NE(GifPaletteIndex(205, 20, 150), GifPaletteIndex(250, 214, 165));  // people vs band
}

}  // namespace
}  // namespace socnav
