#include "render/hole_fill.h"

#include "core/error.h"

namespace vdtm {
namespace {

// One pass over the remaining holes; returns whether any was filled. `same_face`: only
// neighbours on the hole's own face count.
bool FillRing(const std::vector<int32_t>& face_id, bool same_face, FloatImage* color,
              std::vector<PixelState>* state, std::vector<size_t>* holes) {
  const int w = color->width, h = color->height, channels = color->channels;
  struct Update {
    size_t index;
    float rgb[3];
  };
  std::vector<Update> updates;
  std::vector<size_t> remaining;
  for (size_t i : *holes) {
    const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
    float sum[3] = {0.0f, 0.0f, 0.0f};
    int count = 0;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = x + dx, ny = y + dy;
        if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
        const size_t n = static_cast<size_t>(ny) * w + nx;
        const PixelState s = (*state)[n];
        if (s != PixelState::kColoured && s != PixelState::kFilled) continue;
        if (same_face && face_id[n] != face_id[i]) continue;
        const float* c = &color->data[n * channels];
        sum[0] += c[0];
        sum[1] += c[1];
        sum[2] += c[2];
        ++count;
      }
    }
    if (count == 0) {
      remaining.push_back(i);
      continue;
    }
    updates.push_back({i, {sum[0] / count, sum[1] / count, sum[2] / count}});
  }
  for (const Update& u : updates) {
    float* c = &color->data[u.index * channels];
    c[0] = u.rgb[0];
    c[1] = u.rgb[1];
    c[2] = u.rgb[2];
    (*state)[u.index] = PixelState::kFilled;
  }
  holes->swap(remaining);
  return !updates.empty();
}

}  // namespace

void FillHoles(const std::vector<int32_t>& face_id, FloatImage* color,
               std::vector<PixelState>* state) {
  const size_t pixels = static_cast<size_t>(color->width) * color->height;
  VDTM_CHECK(color->channels >= 3 && face_id.size() == pixels && state->size() == pixels);
  std::vector<size_t> holes;
  for (size_t i = 0; i < pixels; ++i) {
    if ((*state)[i] == PixelState::kHole) holes.push_back(i);
  }
  while (!holes.empty() && FillRing(face_id, true, color, state, &holes)) {
  }
  while (!holes.empty() && FillRing(face_id, false, color, state, &holes)) {
  }
}

}  // namespace vdtm
