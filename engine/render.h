#pragma once
// Pictures of maps, paths and episodes as RGB images (PNG through core/image.h).
