// Photographs and masks through OpenImageIO (8/16-bit and float; JPEG, PNG, TIFF, EXR, ...).
// Integer formats are sRGB-encoded and decoded to linear light on load; float formats (EXR, HDR)
// are taken as linear. Output: PNG/JPEG/TIFF as 8-bit sRGB, EXR as linear half/float.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"

namespace vdtm {

struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
  bool wide = false;  // more than 8 bits per channel (16-bit, float): ReadImageHalfLinear keeps them
};

// Throws InputError naming the file when it is missing or not a readable image.
ImageHeader ReadImageHeader(const std::filesystem::path& path);

// RGB in linear light (grey images are expanded to RGB, alpha dropped); `wide`, when given, is
// set as ImageHeader::wide.
FloatImage ReadImageLinear(const std::filesystem::path& path, bool* wide = nullptr);

// RGB as 8-bit sRGB codes (grey expanded, alpha dropped): 8-bit files as stored, 16-bit ones
// rounded to 8 bits, float formats (linear) encoded. Photos are kept so for rendering
// (render/source_view.h): 3 bytes per pixel where ReadImageLinear takes 12.
Image8 ReadImageSrgb8(const std::filesystem::path& path);

// RGB in linear light as half floats (grey expanded, alpha dropped), 6 bytes per pixel: what a
// photo of more than 8 bits (ImageHeader::wide) is rendered from, its low bits and (float
// formats) values above 1 kept; negative values become 0.
HalfImage ReadImageHalfLinear(const std::filesystem::path& path);

// Raw channel values in [0, 1] without colour conversion (first channel only), for masks.
FloatImage ReadImageRaw1(const std::filesystem::path& path);

// Writes a linear-light image atomically; the extension picks the format. 8-bit formats get
// the sRGB encoding; EXR keeps linear values. A 4th channel, if present, is written as alpha.
void WriteImageLinear(const std::filesystem::path& path, const FloatImage& linear);

// An 8-bit image (1 or 3 channels, codes written as they are) encoded in memory in the format of
// `extension` (".jpg" at `quality` 1..100, ".png"); `what` names it in the InputError thrown
// when the format cannot be written.
std::vector<unsigned char> EncodeImage8(const Image8& image, const std::string& extension,
                                        int quality, const std::string& what);

}  // namespace vdtm
