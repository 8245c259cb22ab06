#include "render/hole_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace vdtm {
namespace {

// Calls visit(n) for each 8-neighbour index n of pixel i inside the w x h image.
template <typename Visit>
void ForNeighbours(int w, int h, size_t i, Visit&& visit) {
  const int x = static_cast<int>(i % w), y = static_cast<int>(i / w);
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) {
      const int nx = x + dx, ny = y + dy;
      if ((dx == 0 && dy == 0) || nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      visit(static_cast<size_t>(ny) * w + nx);
    }
  }
}

bool IsColour(PixelState s) { return s == PixelState::kColoured || s == PixelState::kFilled; }

// One phase of ring passes. `front` holds the holes that may have a qualifying coloured
// neighbour (`same_face`: on the hole's own face). A pass computes the new colour of every hole
// in the front from the state before the pass, then applies them all; a hole that none of its
// neighbours' changes can reach keeps its outcome, so the next front is the holes beside the
// pixels just filled. Each hole is looked at O(1) times per phase: linear in the holes, where a
// rescan of all holes per ring costs their count times the hole's radius.
void FillPhase(const std::vector<int32_t>& face_id, const std::vector<int32_t>* face_region,
               bool same_face, FloatImage* color, std::vector<PixelState>* state,
               std::vector<size_t> front) {
  const auto face_of = [&](size_t pixel) {
    const int32_t f = face_id[pixel];
    return face_region != nullptr ? (*face_region)[static_cast<size_t>(f)] : f;
  };
  const int w = color->width, h = color->height, channels = color->channels;
  struct Update {
    size_t index;
    float rgb[3];
  };
  std::vector<Update> updates;
  std::vector<uint8_t> queued(static_cast<size_t>(w) * h, 0);
  const auto for_neighbours = [&](size_t i, auto&& visit) { ForNeighbours(w, h, i, visit); };
  while (!front.empty()) {
    // Increasing pixel order: the passes, and so the floating-point sums, are the same
    // whichever way the front was found.
    std::sort(front.begin(), front.end());
    updates.clear();
    for (size_t i : front) {
      queued[i] = 0;
      float sum[3] = {0.0f, 0.0f, 0.0f};
      int count = 0;
      for_neighbours(i, [&](size_t n) {
        if (!IsColour((*state)[n]) || (same_face && face_of(n) != face_of(i))) return;
        const float* c = &color->data[n * channels];
        sum[0] += c[0];
        sum[1] += c[1];
        sum[2] += c[2];
        ++count;
      });
      if (count > 0) updates.push_back({i, {sum[0] / count, sum[1] / count, sum[2] / count}});
    }
    for (const Update& u : updates) {
      float* c = &color->data[u.index * channels];
      c[0] = u.rgb[0];
      c[1] = u.rgb[1];
      c[2] = u.rgb[2];
      (*state)[u.index] = PixelState::kFilled;
    }
    front.clear();
    for (const Update& u : updates) {
      for_neighbours(u.index, [&](size_t n) {
        if ((*state)[n] != PixelState::kHole || queued[n]) return;
        if (same_face && face_of(n) != face_of(u.index)) return;
        queued[n] = 1;
        front.push_back(n);
      });
    }
  }
}

// Marks (kEmpty, for the fill to pass over) every hole deeper than `max_depth`; returns them.
// `holes`: every hole pixel, in increasing order.
std::vector<size_t> SetAsideDeepHoles(int w, int h, int max_depth, const std::vector<size_t>& holes,
                                      std::vector<PixelState>* state) {
  const size_t pixels = static_cast<size_t>(w) * h;
  constexpr int kUnreached = std::numeric_limits<int>::max();
  std::vector<int> depth(pixels, kUnreached);
  std::vector<size_t> queue;
  const auto visit_neighbours = [&](size_t i, auto&& visit) { ForNeighbours(w, h, i, visit); };
  // Breadth-first from the coloured pixels through the holes: chessboard distance. Only
  // coloured pixels beside a hole start it (the others reach no hole in one step, and every
  // start is at distance 0, so the distances are the same as from all of them).
  for (size_t i : holes) {
    visit_neighbours(i, [&](size_t n) {
      if ((*state)[n] != PixelState::kColoured || depth[n] == 0) return;
      depth[n] = 0;
      queue.push_back(n);
    });
  }
  for (size_t head = 0; head < queue.size(); ++head) {
    const size_t i = queue[head];
    visit_neighbours(i, [&](size_t n) {
      if ((*state)[n] != PixelState::kHole || depth[n] != kUnreached) return;
      depth[n] = depth[i] + 1;
      queue.push_back(n);
    });
  }
  // Each hole's deepest pixel decides for the whole hole.
  std::vector<uint8_t> labelled(pixels, 0);
  std::vector<size_t> deep, component;
  for (size_t seed : holes) {
    if (labelled[seed]) continue;
    component.assign(1, seed);
    labelled[seed] = 1;
    int deepest = 0;
    for (size_t head = 0; head < component.size(); ++head) {
      const size_t i = component[head];
      deepest = std::max(deepest, depth[i]);
      visit_neighbours(i, [&](size_t n) {
        if ((*state)[n] != PixelState::kHole || labelled[n]) return;
        labelled[n] = 1;
        component.push_back(n);
      });
    }
    if (deepest > max_depth) deep.insert(deep.end(), component.begin(), component.end());
  }
  for (size_t i : deep) (*state)[i] = PixelState::kEmpty;
  return deep;
}

}  // namespace

int FillDepthLimit(int width, int height, double fraction) {
  if (!(fraction >= 0.0) || !std::isfinite(fraction)) return -1;
  const double diagonal = std::hypot(static_cast<double>(width), static_cast<double>(height));
  return static_cast<int>(std::min(std::ceil(fraction * diagonal), 1e9));
}

void FillHoles(const std::vector<int32_t>& face_id, FloatImage* color,
               std::vector<PixelState>* state, int max_depth,
               const std::vector<int32_t>* face_region) {
  const size_t pixels = static_cast<size_t>(color->width) * color->height;
  VDTM_CHECK(color->channels >= 3 && face_id.size() == pixels && state->size() == pixels);
  const auto holes_now = [&] {
    std::vector<size_t> holes;
    for (size_t i = 0; i < pixels; ++i) {
      if ((*state)[i] == PixelState::kHole) holes.push_back(i);
    }
    return holes;
  };
  std::vector<size_t> holes = holes_now();
  if (holes.empty()) return;
  std::vector<size_t> deep;
  if (max_depth >= 0) {
    deep = SetAsideDeepHoles(color->width, color->height, max_depth, holes, state);
  }
  struct Restore {
    std::vector<PixelState>* state;
    const std::vector<size_t>& deep;
    ~Restore() {
      for (size_t i : deep) (*state)[i] = PixelState::kHole;
    }
  } restore{state, deep};
  for (const bool same_face : {true, false}) {
    holes = holes_now();
    if (holes.empty()) return;
    FillPhase(face_id, face_region, same_face, color, state, std::move(holes));
  }
}

}  // namespace vdtm
