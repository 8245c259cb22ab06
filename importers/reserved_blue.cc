#include "importers/reserved_blue.h"

#include <algorithm>
#include <fstream>

namespace vdtm {

bool IsLossyImageFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char magic[3] = {0, 0, 0};
  if (!in.read(reinterpret_cast<char*>(magic), 3)) return false;
  return magic[0] == 0xFF && magic[1] == 0xD8 && magic[2] == 0xFF;
}

std::vector<uint8_t> ReservedBlueMask(const Image8& photo, bool lossy) {
  const int w = photo.width, h = photo.height, channels = photo.channels;
  const size_t count = static_cast<size_t>(w) * h;
  std::vector<uint8_t> near(count, 0);
  bool any = false;
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* rgb = &photo.data[i * channels];
    const bool blue = lossy ? rgb[0] <= kLossyTolerance && rgb[1] <= kLossyTolerance &&
                                  rgb[2] >= 255 - kLossyTolerance
                            : rgb[0] == 0 && rgb[1] == 0 && rgb[2] == 255;
    near[i] = blue;
    any |= blue;
  }
  if (!any) return {};
  if (!lossy) return near;
  // Seeds: tolerant pixels inside a blue area, not lone ones.
  std::vector<uint8_t> seed(count, 0);
  any = false;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!near[static_cast<size_t>(y) * w + x]) continue;
      int neighbours = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if ((dx != 0 || dy != 0) && nx >= 0 && ny >= 0 && nx < w && ny < h) {
            neighbours += near[static_cast<size_t>(ny) * w + nx];
          }
        }
      }
      if (neighbours >= kMinNeighbours) {
        seed[static_cast<size_t>(y) * w + x] = 1;
        any = true;
      }
    }
  }
  if (!any) return {};
  // Square dilation (separable: rows, then columns).
  std::vector<uint8_t> rows(count, 0), out(count, 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!seed[static_cast<size_t>(y) * w + x]) continue;
      for (int nx = std::max(0, x - kLossyDilation); nx <= std::min(w - 1, x + kLossyDilation); ++nx) {
        rows[static_cast<size_t>(y) * w + nx] = 1;
      }
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!rows[static_cast<size_t>(y) * w + x]) continue;
      for (int ny = std::max(0, y - kLossyDilation); ny <= std::min(h - 1, y + kLossyDilation); ++ny) {
        out[static_cast<size_t>(ny) * w + x] = 1;
      }
    }
  }
  return out;
}

}  // namespace vdtm
