#include "render_io/layers.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/format.h"
#include "importers/image_io.h"

namespace vdtm {
namespace {

// Layers are written through WriteImageLinear, which sRGB-encodes PNGs; display colours are
// decoded first so the file holds exactly the chosen sRGB values.
void SetDisplay(FloatImage* image, int x, int y, const glm::vec3& srgb) {
  for (int c = 0; c < 3; ++c) image->at(x, y, c) = SrgbToLinear(srgb[c]);
}

glm::vec3 HsvToRgb(float h, float s, float v) {
  const float i = std::floor(h * 6.0f);
  const float f = h * 6.0f - i;
  const float p = v * (1 - s), q = v * (1 - f * s), t = v * (1 - (1 - f) * s);
  switch (static_cast<int>(i) % 6) {
    case 0: return {v, t, p};
    case 1: return {q, v, p};
    case 2: return {p, v, t};
    case 3: return {p, q, v};
    case 4: return {t, p, v};
    default: return {v, p, q};
  }
}

}  // namespace

glm::vec3 FalseColour(int index) {
  const float hue = std::fmod(0.61803398875f * static_cast<float>(index), 1.0f);
  const float value = (index / 7) % 2 == 0 ? 0.95f : 0.7f;
  return HsvToRgb(hue, 0.85f, value);
}

void WriteRenderLayers(const std::filesystem::path& dir, const RenderResult& result,
                       const std::vector<std::string>& source_names, int k) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw InputError(dir.string(), "cannot create the layers folder: " + error.message());
  const GBuffer& g = result.gbuffer;
  const int w = g.width, h = g.height;

  FloatImage weight(w, h, 1), weight_view(w, h, 1), top(w, h, 3), count(w, h, 1), holes(w, h, 1);
  float max_log = 0.0f;
  for (float t : result.total_weight) max_log = std::max(max_log, std::log1p(t));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = g.Index(x, y);
      weight.at(x, y) = result.total_weight[i];
      weight_view.at(x, y) =
          max_log > 0.0f ? SrgbToLinear(std::log1p(result.total_weight[i]) / max_log) : 0.0f;
      if (result.top_source[i] >= 0) SetDisplay(&top, x, y, FalseColour(result.top_source[i]));
      count.at(x, y) = SrgbToLinear(std::min(1.0f, result.contributors[i] / static_cast<float>(k)));
      const PixelState s = result.state[i];
      holes.at(x, y) = s == PixelState::kFilled ? 1.0f : s == PixelState::kHole ? SrgbToLinear(0.5f) : 0.0f;
    }
  }
  WriteImageLinear(dir / "total_weight.exr", weight);
  WriteImageLinear(dir / "total_weight.png", weight_view);
  WriteImageLinear(dir / "top_photo.png", top);
  WriteImageLinear(dir / "contributors.png", count);
  WriteImageLinear(dir / "holes.png", holes);

  // Legend: a text table and swatches (16 px rows).
  const int rows = std::max<int>(1, static_cast<int>(source_names.size()));
  FloatImage swatches(48, 16 * rows, 3);
  for (int s = 0; s < static_cast<int>(source_names.size()); ++s) {
    for (int y = 16 * s + 2; y < 16 * s + 14; ++y) {
      for (int x = 2; x < 46; ++x) SetDisplay(&swatches, x, y, FalseColour(s));
    }
  }
  WriteImageLinear(dir / "top_photo_legend.png", swatches);
  WriteFileAtomically(dir / "top_photo_legend.txt", [&](std::ostream& out) {
    out << "# index  sRGB colour  photo (row `index` of top_photo_legend.png)\n";
    for (size_t s = 0; s < source_names.size(); ++s) {
      const glm::vec3 c = FalseColour(static_cast<int>(s));
      const std::string hex =
          Format("#%02x%02x%02x", static_cast<int>(std::lround(c.r * 255)),
                 static_cast<int>(std::lround(c.g * 255)), static_cast<int>(std::lround(c.b * 255)));
      out << s << ' ' << hex << ' ' << source_names[s] << '\n';
    }
  });
}

}  // namespace vdtm
