#pragma once
// A 5 x 7 pixel bitmap font for the labels of rendered frames (step counter, outcome, scene):
// digits, A-Z (lower case is drawn as upper case) and " .:/=-+_%()". Other characters draw as
// a hollow box, so a missing glyph is visible rather than silently dropped.
#include <cstdint>

namespace socnav {

inline constexpr int kGlyphWidth = 5, kGlyphHeight = 7;

// Row r of character c's glyph: bit 4 is the leftmost pixel.
uint8_t GlyphRow(char c, int r);

}  // namespace socnav
