// The reserved colour of thesis §6.5.2: photo pixels painted pure blue (0, 0, 255) are not
// used, a mask drawn into the photograph itself.
//
// In a lossless file (PNG, TIFF) the test is exact. JPEG, what cameras write, does not keep the
// colour: a flat (0, 0, 255) decodes as (0, 0, 254) or nearby at any quality, and chroma
// subsampling (4:2:0) smears the blue over a 2-pixel fringe of its neighbours. In a JPEG file a
// pixel is therefore reserved when it is within kLossyTolerance of pure blue in every 8-bit
// channel, and the reserved region is dilated by kLossyDilation pixels to take in the fringe.
// Isolated pixels that pass the tolerance (noise on a saturated blue object) do not count: only
// pixels with at least kMinNeighbours of their 8 neighbours also within tolerance seed the
// region. Blue sky and blue paint are far from saturated primary blue (sRGB sky ~(90, 150, 220),
// ultramarine paint ~(30, 50, 150)): the test keeps them (reserved_blue_test.cc).
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/image.h"

namespace vdtm {

inline constexpr int kLossyTolerance = 40;
inline constexpr int kLossyDilation = 2;
inline constexpr int kMinNeighbours = 4;

// Whether the file's bytes are a lossy encoding (JPEG: starts with FF D8 FF). False when it
// cannot be read (the decoder reports that).
bool IsLossyImageFile(const std::filesystem::path& path);

// 1 where `photo` (8-bit sRGB, >= 3 channels) is reserved blue, 0 elsewhere; empty when no pixel
// is. `lossy`: the tolerant test for JPEG-decoded pixels described above.
std::vector<uint8_t> ReservedBlueMask(const Image8& photo, bool lossy);

}  // namespace vdtm
