// Photographs and masks through OpenImageIO (8/16-bit and float; JPEG, PNG, TIFF, EXR, ...).
// Integer formats are sRGB-encoded and decoded to linear light on load; float formats (EXR, HDR)
// are taken as linear. Output: PNG/JPEG/TIFF as 8-bit sRGB, EXR as linear half/float.
#pragma once

#include <filesystem>

#include "core/image.h"

namespace vdtm {

struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
};

// Throws InputError naming the file when it is missing or not a readable image.
ImageHeader ReadImageHeader(const std::filesystem::path& path);

// RGB in linear light (grey images are expanded to RGB, alpha dropped).
FloatImage ReadImageLinear(const std::filesystem::path& path);

// Raw channel values in [0, 1] without colour conversion (first channel only), for masks.
FloatImage ReadImageRaw1(const std::filesystem::path& path);

// Writes a linear-light image atomically; the extension picks the format. 8-bit formats get
// the sRGB encoding; EXR keeps linear values. A 4th channel, if present, is written as alpha.
void WriteImageLinear(const std::filesystem::path& path, const FloatImage& linear);

}  // namespace vdtm
