// Scenes built in memory for the render module's tests and benchmarks: a box proxy, pinhole
// cameras around it, and "photographs" rasterised with a procedural texture, so that no test
// needs files.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "core/image.h"
#include "geometry/mesh.h"
#include "render/rasterizer.h"
#include "render/renderer.h"
#include "render/view_geometry.h"
#include "testing/meshes.h"

namespace vdtm::testing {

// A smooth, colourful, view-independent texture in linear light (period ~ `scale`).
inline glm::vec3 ProceduralAlbedo(const glm::dvec3& p, double scale) {
  const glm::dvec3 q = p / scale;
  const double a = std::sin(2.1 * q.x + 0.7 * q.y) * std::cos(1.3 * q.z - 0.4 * q.x);
  const double b = std::sin(1.7 * q.y - 1.1 * q.z + 0.3);
  const double c = std::cos(2.3 * q.z + 0.9 * q.x - 0.5 * q.y);
  return glm::vec3(0.45 + 0.35 * a, 0.45 + 0.35 * b, 0.45 + 0.35 * c);
}

// A "photograph" of the mesh with the procedural texture (RGB, linear), background `background`.
// `shade` adds a view-dependent term so that view dependence matters: + spec * (n . h)^20.
inline FloatImage RenderPhoto(const TriangleMesh& mesh, const PinholeIntrinsics& k,
                              const Rigid3d& cam_from_world, double texture_scale,
                              float specular = 0.0f, glm::vec3 background = glm::vec3(0.0f)) {
  const LocalFrame frame = LocalFrameFor(mesh);
  const LocalMesh local = LocalMesh::Make(mesh, frame);
  const ViewCamera view = ViewCamera::Make(k, cam_from_world, frame);
  const GBuffer g = Rasterize(local, view, GBufferContents::kFull);
  FloatImage photo(k.width, k.height, 3);
  const glm::vec3 light = glm::normalize(glm::vec3(0.3f, -0.8f, 0.5f));
  for (int y = 0; y < k.height; ++y) {
    for (int x = 0; x < k.width; ++x) {
      const size_t i = g.Index(x, y);
      glm::vec3 c = background;
      if (g.Covered(i)) {
        const glm::dvec3 p = glm::dvec3(g.position[i]) + frame.origin;
        c = ProceduralAlbedo(p, texture_scale);
        if (specular > 0.0f) {
          glm::vec3 n = g.normal[i];
          const glm::vec3 to_eye = glm::normalize(view.center - g.position[i]);
          if (glm::dot(n, to_eye) < 0.0f) n = -n;
          const glm::vec3 h = glm::normalize(to_eye + light);
          c += glm::vec3(specular * std::pow(std::max(0.0f, glm::dot(n, h)), 20.0f));
        }
      }
      for (int ch = 0; ch < 3; ++ch) photo.at(x, y, ch) = c[ch];
    }
  }
  return photo;
}

}  // namespace vdtm::testing

namespace vdtm::testing {

// PSNR in dB of the sRGB encodings of two linear RGB(A) images over pixels where `use` is true
// (first three channels; values clamped to [0, 1] as an 8-bit file would be).
template <typename Use>
double PsnrSrgb(const FloatImage& a, const FloatImage& b, const Use& use) {
  double sum = 0.0;
  size_t count = 0;
  for (int y = 0; y < a.height; ++y) {
    for (int x = 0; x < a.width; ++x) {
      if (!use(x, y)) continue;
      for (int c = 0; c < 3; ++c) {
        const double va = LinearToSrgb(std::clamp(a.at(x, y, c), 0.0f, 1.0f));
        const double vb = LinearToSrgb(std::clamp(b.at(x, y, c), 0.0f, 1.0f));
        sum += (va - vb) * (va - vb);
      }
      ++count;
    }
  }
  if (count == 0) return 0.0;
  const double mse = sum / (3.0 * count);
  return mse > 0.0 ? 10.0 * std::log10(1.0 / mse) : 200.0;
}

// `count` cameras on a ring of radius `radius` around the origin at height `height` (y down:
// negative is above), looking at the origin.
inline std::vector<Rigid3d> RingOfCameras(int count, double radius, double height,
                                          double phase = 0.0) {
  std::vector<Rigid3d> poses;
  for (int i = 0; i < count; ++i) {
    const double a = phase + 2.0 * M_PI * i / count;
    poses.push_back(LookAt({radius * std::cos(a), height, radius * std::sin(a)}, {0, 0, 0},
                           {0, -1, 0}));
  }
  return poses;
}

}  // namespace vdtm::testing

namespace vdtm::testing {

inline constexpr int kBoxPhotoW = 160, kBoxPhotoH = 120;
inline constexpr double kBoxTextureScale = 0.35;

// A box proxy photographed from a ring of `count` pinhole cameras (160 x 120): the textures are
// exactly on the proxy, so every deviation from the truth is the renderer's.
struct BoxScene {
  TriangleMesh mesh = MakeBox({-1, -0.7, -0.8}, {1, 0.7, 0.8});
  Camera camera;
  PinholeIntrinsics k;
  std::vector<Rigid3d> poses;
  std::vector<FloatImage> photos;

  explicit BoxScene(int count = 12) : poses(RingOfCameras(count, 5.0, -1.5)) {
    camera.camera_id = 1;
    camera.model = CameraModelId::kPinhole;
    camera.width = kBoxPhotoW;
    camera.height = kBoxPhotoH;
    camera.params = {150.0, 150.0, kBoxPhotoW / 2.0, kBoxPhotoH / 2.0};
    k = IdealPinholeOf(camera);
    for (const Rigid3d& pose : poses) photos.push_back(RenderPhoto(mesh, k, pose, kBoxTextureScale));
  }
  Renderer MakeRenderer(RenderOptions options = {}) const {
    Renderer renderer(mesh, options);
    std::vector<Renderer::SourceInput> inputs;
    for (size_t i = 0; i < poses.size(); ++i) {
      inputs.push_back({"photo" + std::to_string(i), &camera, poses[i], &photos[i], nullptr});
    }
    renderer.AddSources(inputs);
    return renderer;
  }
  // PSNR (render_test_util.h's PsnrSrgb) of `r` against `truth` over the pixels it covers.
  static double CoveredPsnr(const RenderResult& r, const FloatImage& truth) {
    return PsnrSrgb(r.color, truth, [&](int x, int y) { return r.gbuffer.Covered(r.gbuffer.Index(x, y)); });
  }
};

}  // namespace vdtm::testing

namespace vdtm::testing {

// A wall 8 x 4 in z = 0 photographed head-on by `count` pinhole cameras (160 x 120, f = 150)
// 6 in front of it, `spacing` apart along x and centred on it: each sees 6.4 x 4.8 of the plane,
// so frame edges cross the wall and the photos see beyond its outline. Every photo is one flat
// colour, colours[i], so a pixel's colour is its weights' mix.
struct FlatWall {
  TriangleMesh mesh;
  Camera camera;
  std::vector<Rigid3d> poses;
  std::vector<FloatImage> photos;
  std::vector<glm::vec3> colours;

  template <typename ColourOf>
  FlatWall(int count, double spacing, ColourOf colour_of) {
    mesh.vertices = {{-4, -2, 0}, {4, -2, 0}, {4, 2, 0}, {-4, 2, 0}};
    mesh.faces = {{0, 1, 2}, {0, 2, 3}};
    camera.camera_id = 1;
    camera.model = CameraModelId::kPinhole;
    camera.width = 160;
    camera.height = 120;
    camera.params = {150.0, 150.0, 80.0, 60.0};
    for (int i = 0; i < count; ++i) {
      const double x = spacing * (i - 0.5 * (count - 1));
      poses.push_back(LookAt({x, 0, -6}, {x, 0, 0}, {0, -1, 0}));
      colours.push_back(colour_of(i));
      FloatImage photo(160, 120, 3);
      for (size_t p = 0; p < 160 * 120; ++p) {
        for (int c = 0; c < 3; ++c) photo.data[3 * p + c] = colours.back()[c];
      }
      photos.push_back(std::move(photo));
    }
  }
  // `validity` (one per photo, or empty: all usable).
  Renderer MakeRenderer(const RenderOptions& options, const std::vector<FloatImage>& validity = {}) const {
    Renderer renderer(mesh, options);
    for (size_t i = 0; i < poses.size(); ++i) {
      renderer.AddSource("photo" + std::to_string(i), camera, poses[i], photos[i],
                         validity.empty() ? nullptr : &validity[i]);
    }
    return renderer;
  }
};

// The largest change of any colour channel between two renders of the same view size, over the
// pixels blended in both whose surface point lies within |x| <= half_x, |y| <= half_y (e.g. away
// from a FlatWall's outline, a silhouette in every photo, where visibility is a per-texel test).
inline double LargestColourChange(const RenderResult& a, const RenderResult& b, float half_x, float half_y) {
  double largest = 0.0;
  for (size_t i = 0; i < a.state.size(); ++i) {
    if (a.state[i] != PixelState::kColoured || b.state[i] != PixelState::kColoured) continue;
    const glm::vec3 p = a.gbuffer.position[i];
    if (std::abs(p.x) > half_x || std::abs(p.y) > half_y) continue;
    for (int c = 0; c < 3; ++c) {
      largest = std::max(largest, static_cast<double>(std::abs(a.color.data[4 * i + c] - b.color.data[4 * i + c])));
    }
  }
  return largest;
}

}  // namespace vdtm::testing
