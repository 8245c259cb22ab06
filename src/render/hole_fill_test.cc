#include "render/hole_fill.h"

#include <cstring>
#include <random>

#include <glm/glm.hpp>
#include <gtest/gtest.h>

namespace vdtm {
namespace {

// The thesis' procedure written the plain way: every pass rescans all remaining holes.
void ReferenceFill(const std::vector<int32_t>& face_id, FloatImage* color,
                   std::vector<PixelState>* state) {
  const int w = color->width, h = color->height, ch = color->channels;
  for (const bool same_face : {true, false}) {
    while (true) {
      std::vector<std::pair<size_t, glm::vec3>> updates;
      for (size_t i = 0; i < state->size(); ++i) {
        if ((*state)[i] != PixelState::kHole) continue;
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
            for (int c = 0; c < 3; ++c) sum[c] += color->data[n * ch + c];
            ++count;
          }
        }
        if (count > 0) updates.push_back({i, glm::vec3(sum[0] / count, sum[1] / count, sum[2] / count)});
      }
      if (updates.empty()) break;
      for (const auto& [i, rgb] : updates) {
        for (int c = 0; c < 3; ++c) color->data[i * ch + c] = rgb[c];
        (*state)[i] = PixelState::kFilled;
      }
    }
  }
}

struct Frame {
  FloatImage color;
  std::vector<int32_t> face;
  std::vector<PixelState> state;
};

// Three faces in vertical bands, random colours, big and small holes, some background, and a
// strip of a fourth face without any colour.
Frame RandomFrame(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(0.0f, 1.0f);
  Frame f;
  f.color = FloatImage(w, h, 4);
  f.face.resize(static_cast<size_t>(w) * h);
  f.state.resize(f.face.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      f.face[i] = x * 3 / w;
      const float r = unit(rng);
      const bool big_hole = (x - w / 3) * (x - w / 3) + (y - h / 2) * (y - h / 2) < (h / 3) * (h / 3);
      if (y < 5) {  // a face no photo saw: fills only from other faces
        f.face[i] = 7;
        f.state[i] = PixelState::kHole;
      } else if (r < 0.05f) {
        f.state[i] = PixelState::kEmpty;
      } else if (big_hole || r < 0.35f) {
        f.state[i] = PixelState::kHole;
      } else {
        f.state[i] = PixelState::kColoured;
        for (int c = 0; c < 3; ++c) f.color.data[i * 4 + c] = unit(rng);
        f.color.data[i * 4 + 3] = 1.0f;
      }
    }
  }
  return f;
}

TEST(FillHoles, SameResultAsRescanningEveryPass) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    Frame fast = RandomFrame(97, 61, seed);
    Frame reference = fast;
    FillHoles(fast.face, &fast.color, &fast.state);
    ReferenceFill(reference.face, &reference.color, &reference.state);
    EXPECT_EQ(fast.state[0], PixelState::kFilled);  // the colourless face was reached
    ASSERT_EQ(fast.state, reference.state) << "seed " << seed;
    ASSERT_EQ(0, std::memcmp(fast.color.data.data(), reference.color.data.data(),
                             fast.color.data.size() * sizeof(float)))
        << "seed " << seed;
  }
}

TEST(FillHoles, FillsFromTheHolesOwnFaceFirst) {
  // Face 0 (left half) is red, face 1 (right half) blue; face 1 has a hole at its left edge,
  // touching red pixels: it must fill blue.
  const int w = 20, h = 10;
  Frame f;
  f.color = FloatImage(w, h, 4);
  f.face.resize(w * h);
  f.state.assign(w * h, PixelState::kColoured);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      f.face[i] = x < w / 2 ? 0 : 1;
      f.color.data[i * 4 + (x < w / 2 ? 0 : 2)] = 1.0f;
      if (x >= w / 2 && x < w / 2 + 4) f.state[i] = PixelState::kHole;
    }
  }
  FillHoles(f.face, &f.color, &f.state);
  for (int y = 0; y < h; ++y) {
    const size_t i = static_cast<size_t>(y) * w + w / 2;
    EXPECT_EQ(f.state[i], PixelState::kFilled);
    EXPECT_FLOAT_EQ(f.color.data[i * 4 + 0], 0.0f);
    EXPECT_FLOAT_EQ(f.color.data[i * 4 + 2], 1.0f);
  }
}

TEST(FillHoles, UnreachableHolesStayHoles) {
  Frame f;
  f.color = FloatImage(8, 8, 3);
  f.face.assign(64, 0);
  f.state.assign(64, PixelState::kHole);
  FillHoles(f.face, &f.color, &f.state);
  for (PixelState s : f.state) EXPECT_EQ(s, PixelState::kHole);
}

}  // namespace
}  // namespace vdtm
