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

namespace vdtm {
namespace {

// A coloured frame with two square holes on one face: a small one (half-width 3, depth 3) and a
// large one (half-width 10, depth 10).
struct TwoHoles {
  static constexpr int kW = 64, kH = 32;
  FloatImage color{kW, kH, 4};
  std::vector<PixelState> state = std::vector<PixelState>(kW * kH, PixelState::kColoured);
  std::vector<int32_t> face = std::vector<int32_t>(kW * kH, 0);
  TwoHoles() {
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const bool small = std::abs(x - 10) <= 2 && std::abs(y - 16) <= 2;
        const bool large = std::abs(x - 40) <= 9 && std::abs(y - 16) <= 9;
        // The compositor leaves holes without colour.
        color.at(x, y, 0) = small || large ? 0.0f : 0.25f;
        if (small || large) state[static_cast<size_t>(y) * kW + x] = PixelState::kHole;
      }
    }
  }
  PixelState At(int x, int y) const { return state[static_cast<size_t>(y) * kW + x]; }
};

TEST(HoleFill, DepthLimitLeavesDeepHolesAlone) {
  TwoHoles limited;
  FillHoles(limited.face, &limited.color, &limited.state, /*max_depth=*/5);
  // The small hole (depth 3) is filled, every pixel of the large one (depth 10) stays a hole,
  // its rim included: no ring of smeared colour around a black middle.
  EXPECT_EQ(limited.At(10, 16), PixelState::kFilled);
  EXPECT_NEAR(limited.color.at(10, 16, 0), 0.25f, 1e-6f);
  EXPECT_EQ(limited.At(40, 16), PixelState::kHole);
  EXPECT_EQ(limited.At(31, 16), PixelState::kHole);
  EXPECT_EQ(limited.At(40, 7), PixelState::kHole);
  EXPECT_EQ(limited.color.at(31, 16, 0), 0.0f);
  // The boundary: a hole exactly as deep as the limit is filled.
  TwoHoles exact;
  FillHoles(exact.face, &exact.color, &exact.state, /*max_depth=*/10);
  EXPECT_EQ(exact.At(40, 16), PixelState::kFilled);
  TwoHoles unlimited;
  FillHoles(unlimited.face, &unlimited.color, &unlimited.state);
  EXPECT_EQ(unlimited.At(40, 16), PixelState::kFilled);
}

TEST(HoleFill, DepthLimitIsAFractionOfTheDiagonal) {
  EXPECT_EQ(FillDepthLimit(1280, 720, 0.02), 30);  // 0.02 * 1468.6 = 29.4, rounded up
  EXPECT_EQ(FillDepthLimit(2560, 1440, 0.02), 59);  // scale-free: twice the pixels, twice the depth
  EXPECT_EQ(FillDepthLimit(1280, 720, 0.0), 0);
  EXPECT_EQ(FillDepthLimit(1280, 720, -1.0), -1);
}

}  // namespace
}  // namespace vdtm

namespace vdtm {
namespace {

// A quad (faces 0 and 1) beside another face (2) across a crease: face 0 red, face 2 blue, face 1
// unseen. Filled by planar region, the unseen triangle takes its quad's red; by triangle, it
// waits for the second phase and mixes red and blue across the crease.
TEST(HoleFill, UnseenTriangleFillsFromItsQuad) {
  const int w = 30, h = 6;
  for (const bool regions : {true, false}) {
    FloatImage color(w, h, 4);
    std::vector<PixelState> state(w * h, PixelState::kColoured);
    std::vector<int32_t> face(w * h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        face[i] = x < 10 ? 0 : x < 20 ? 1 : 2;
        if (face[i] == 1) state[i] = PixelState::kHole;
        if (face[i] == 0) color.at(x, y, 0) = 1.0f;
        if (face[i] == 2) color.at(x, y, 2) = 1.0f;
      }
    }
    const std::vector<int32_t> face_region = {0, 0, 1};
    FillHoles(face, &color, &state, -1, regions ? &face_region : nullptr);
    const float red = color.at(18, 3, 0), blue = color.at(18, 3, 2);
    if (regions) {
      EXPECT_FLOAT_EQ(red, 1.0f);
      EXPECT_FLOAT_EQ(blue, 0.0f);
    } else {
      EXPECT_GT(blue, 0.5f);  // smeared in from across the crease
    }
  }
}

}  // namespace
}  // namespace vdtm
