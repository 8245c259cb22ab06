// Small in-memory captures for the numerical-stability suite (issue 7): a proxy, pinhole photos
// rendered from it with render_test_util.h's procedural texture, the same capture under a
// similarity of the world (a similarity changes no pinhole photograph), and the figures the
// tests assert on. Everything is small so that the suite also runs quickly under the sanitizers.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/rigid3.h"
#include "render/render_test_util.h"
#include "render/renderer.h"

namespace vdtm::stability {

inline Camera PinholeCamera(int width, int height, double focal, double cx, double cy) {
  Camera camera;
  camera.camera_id = 1;
  camera.model = CameraModelId::kPinhole;
  camera.width = static_cast<uint64_t>(width);
  camera.height = static_cast<uint64_t>(height);
  camera.params = {focal, focal, cx, cy};
  return camera;
}

inline Camera PinholeCamera(int width, int height, double focal) {
  return PinholeCamera(width, height, focal, width / 2.0, height / 2.0);
}

// A proxy photographed by pinhole cameras; the photos show the procedural texture exactly on the
// proxy, so every deviation from the truth is the renderer's.
struct Capture {
  TriangleMesh mesh;
  Camera camera;
  std::vector<Rigid3d> poses;
  std::vector<FloatImage> photos;
  double texture_scale = 0.35;

  PinholeIntrinsics intrinsics() const { return IdealPinholeOf(camera); }
  void Photograph() {
    photos.clear();
    for (const Rigid3d& pose : poses) {
      photos.push_back(testing::RenderPhoto(mesh, intrinsics(), pose, texture_scale));
    }
  }
  // The truth at a novel view of the same intrinsics.
  FloatImage Truth(const Rigid3d& pose) const {
    return testing::RenderPhoto(mesh, intrinsics(), pose, texture_scale);
  }
};

// The box of renderer_test.cc photographed from a ring of `count` cameras, 96 x 72 pixels.
inline Capture BoxCapture(int count = 8) {
  Capture c;
  c.mesh = testing::MakeBox({-1, -0.7, -0.8}, {1, 0.7, 0.8});
  c.camera = PinholeCamera(96, 72, 90.0);
  c.poses = testing::RingOfCameras(count, 5.0, -1.5);
  c.Photograph();
  return c;
}

// A held-out view of BoxCapture: between two ring photos, closer and lower.
inline Rigid3d BoxHeldoutPose() { return testing::RingOfCameras(1, 4.5, -1.0, 0.31)[0]; }

// world' = scale * world + offset, for the mesh and for a cam_from_world pose:
// cam' = scale * cam = R world' + (scale t - R offset), the same pinhole image.
inline TriangleMesh Transformed(const TriangleMesh& mesh, double scale, const glm::dvec3& offset) {
  TriangleMesh out = mesh;
  for (glm::dvec3& v : out.vertices) v = scale * v + offset;
  return out;
}
inline Rigid3d Transformed(const Rigid3d& cam_from_world, double scale, const glm::dvec3& offset) {
  Rigid3d out = cam_from_world;
  out.translation = scale * cam_from_world.translation - (cam_from_world.rotation * offset);
  return out;
}

// A renderer over `mesh` with the capture's photos at `poses` (validity maps optional, one per
// photo).
inline Renderer MakeRenderer(const TriangleMesh& mesh, const Camera& camera,
                             const std::vector<Rigid3d>& poses,
                             const std::vector<FloatImage>& photos, RenderOptions options = {},
                             const std::vector<FloatImage>* validity = nullptr) {
  Renderer renderer(mesh, options);
  std::vector<Renderer::SourceInput> inputs;
  for (size_t i = 0; i < poses.size(); ++i) {
    inputs.push_back({"photo" + std::to_string(i), &camera, poses[i], &photos[i],
                      validity != nullptr ? &(*validity)[i] : nullptr});
  }
  renderer.AddSources(inputs);
  return renderer;
}
inline Renderer MakeRenderer(const Capture& c, RenderOptions options = {}) {
  return MakeRenderer(c.mesh, c.camera, c.poses, c.photos, options);
}

// True when every colour, alpha and weight of the frame is finite.
inline bool AllFinite(const RenderResult& r) {
  for (float v : r.color.data) {
    if (!std::isfinite(v)) return false;
  }
  for (float w : r.total_weight) {
    if (!std::isfinite(w)) return false;
  }
  return true;
}

inline size_t CountState(const RenderResult& r, PixelState state) {
  size_t n = 0;
  for (PixelState s : r.state) n += s == state;
  return n;
}

// PSNR (sRGB, dB) of the render against `truth` over the pixels the render coloured.
inline double ColouredPsnr(const RenderResult& r, const FloatImage& truth) {
  return testing::PsnrSrgb(r.color, truth, [&](int x, int y) {
    return r.state[r.gbuffer.Index(x, y)] == PixelState::kColoured;
  });
}

// PSNR (sRGB, dB) of two renders over the pixels both coloured.
inline double PsnrBetween(const RenderResult& a, const RenderResult& b) {
  return testing::PsnrSrgb(a.color, b.color, [&](int x, int y) {
    const size_t i = a.gbuffer.Index(x, y);
    return a.state[i] == PixelState::kColoured && b.state[i] == PixelState::kColoured;
  });
}

// Hole pixels with coloured pixels on both sides along a row or a column: the speckle a flaky
// visibility or feather test leaves (holes where no photo sees the surface come in regions).
inline size_t CountSpeckle(const RenderResult& r) {
  const int w = r.gbuffer.width, h = r.gbuffer.height;
  const auto coloured = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < w && y < h &&
           r.state[r.gbuffer.Index(x, y)] == PixelState::kColoured;
  };
  size_t n = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (r.state[r.gbuffer.Index(x, y)] != PixelState::kHole) continue;
      n += (coloured(x - 1, y) && coloured(x + 1, y)) || (coloured(x, y - 1) && coloured(x, y + 1));
    }
  }
  return n;
}

// The plane z = 0 over [x0, x1] x [y0, y1] as nx x ny quads (two triangles each), normal +z.
inline TriangleMesh GridPlane(double x0, double x1, double y0, double y1, int nx, int ny) {
  TriangleMesh mesh;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      mesh.vertices.push_back({x0 + (x1 - x0) * i / nx, y0 + (y1 - y0) * j / ny, 0.0});
    }
  }
  const auto v = [&](int i, int j) { return static_cast<uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      mesh.faces.push_back({v(i, j), v(i + 1, j), v(i + 1, j + 1)});
      mesh.faces.push_back({v(i, j), v(i + 1, j + 1), v(i, j + 1)});
    }
  }
  return mesh;
}

}  // namespace vdtm::stability
