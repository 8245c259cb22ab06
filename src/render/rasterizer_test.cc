#include "render/rasterizer.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "geometry/camera.h"
#include "render/coverage.h"
#include "render/render_test_util.h"

namespace vdtm {
namespace {

PinholeIntrinsics MakeK(int w, int h, double f) { return {f, f, w / 2.0, h / 2.0, w, h}; }

TEST(Rasterizer, SquareFacingCameraCoversItsExactArea) {
  // A square [-1,1]^2 at z = 0 seen from distance 4 with f = 40 spans 20 px: pixel-aligned edges.
  TriangleMesh mesh;
  mesh.vertices = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  const LocalFrame frame = LocalFrameFor(mesh);
  const ViewCamera view = ViewCamera::Make(
      MakeK(64, 48, 40.0), LookAt({0, 0, -4}, {0, 0, 0}, {0, -1, 0}), frame);
  const GBuffer g = Rasterize(LocalMesh::Make(mesh, frame), view, GBufferContents::kFull);
  EXPECT_EQ(g.CoveredCount(), 20u * 20u);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const size_t i = g.Index(x, y);
      const bool inside = x >= 22 && x < 42 && y >= 14 && y < 34;
      ASSERT_EQ(g.Covered(i), inside) << x << "," << y;
      if (inside) {
        EXPECT_NEAR(g.depth[i], 4.0f, 1e-5f);
        EXPECT_NEAR(g.position[i].z, 0.0f, 1e-5f);
      }
    }
  }
}

TEST(Rasterizer, FanIsWatertightAndCoversEachPixelOnce) {
  // Seeded random fans: every pixel centre strictly inside the convex hull is covered, and the
  // sum of per-triangle pixel counts equals the union's count (no pixel claimed twice).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    TriangleMesh mesh;
    mesh.vertices.push_back({jitter(rng), jitter(rng), 0.0});
    const int n = 7 + trial % 5;
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * M_PI * (i + 0.5 * jitter(rng)) / n;
      mesh.vertices.push_back({1.3 * std::cos(a), 1.3 * std::sin(a), 0.0});
    }
    for (int i = 0; i < n; ++i) {
      mesh.faces.push_back({0u, static_cast<uint32_t>(1 + i), static_cast<uint32_t>(1 + (i + 1) % n)});
    }
    const LocalFrame frame = LocalFrameFor(mesh);
    const ViewCamera view = ViewCamera::Make(
        MakeK(97, 83, 31.7), LookAt({0.1, 0.05, -4}, {0, 0, 0}, {0, -1, 0}), frame);
    const LocalMesh local = LocalMesh::Make(mesh, frame);
    const GBuffer all = Rasterize(local, view, GBufferContents::kDepthAndFace);
    size_t sum = 0;
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      LocalMesh one = local;
      one.faces = {local.faces[f]};
      one.face_normals = {local.face_normals[f]};
      sum += Rasterize(one, view, GBufferContents::kDepthAndFace).CoveredCount();
    }
    EXPECT_EQ(sum, all.CoveredCount()) << "trial " << trial;
    // Gaps between rim vertices are at most 1.3 * 2 pi / n, so for n >= 7 the hull contains the
    // disc of radius 1.3 cos(0.65 * 2 pi / 7) > 1.08; test radius 1.0.
    for (int y = 0; y < all.height; ++y) {
      for (int x = 0; x < all.width; ++x) {
        const glm::vec3 ray_cam(((x + 0.5) - view.intrinsics.cx) / view.intrinsics.fx,
                                ((y + 0.5) - view.intrinsics.cy) / view.intrinsics.fy, 1.0f);
        const glm::vec3 o = view.center;
        const glm::vec3 d = glm::transpose(view.rotation) * ray_cam;
        const float t = -o.z / d.z;
        const glm::vec3 hit = o + t * d;
        if (glm::length(glm::vec2(hit)) < 1.0f) {
          ASSERT_TRUE(all.Covered(all.Index(x, y))) << "hole at " << x << "," << y;
        }
      }
    }
  }
}

TEST(Rasterizer, PerspectiveCorrectPositionsLieOnTheTiltedPlane) {
  TriangleMesh mesh;
  mesh.vertices = {{-2, -1, -2}, {2, -1, 1}, {2, 1, 2}, {-2, 1, -1}};  // a plane, tilted
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  const LocalFrame frame = LocalFrameFor(mesh);
  const ViewCamera view = ViewCamera::Make(
      MakeK(120, 90, 60.0), LookAt({0.5, -0.3, -6}, {0, 0, 0}, {0, -1, 0}), frame);
  const LocalMesh local = LocalMesh::Make(mesh, frame);
  const GBuffer g = Rasterize(local, view, GBufferContents::kFull);
  ASSERT_GT(g.CoveredCount(), 600u);
  const glm::vec3 n = local.face_normals[0];
  ASSERT_NEAR(glm::dot(n, local.face_normals[1]), 1.0f, 1e-5f);
  const float d = glm::dot(n, local.vertices[0]);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const size_t i = g.Index(x, y);
      if (!g.Covered(i)) continue;
      EXPECT_NEAR(glm::dot(n, g.position[i]), d, 1e-5f);
      // And the point projects back onto the pixel centre.
      const glm::vec3 c = view.CamFromLocal(g.position[i]);
      EXPECT_NEAR(view.intrinsics.fx * c.x / c.z + view.intrinsics.cx, x + 0.5, 1e-3);
      EXPECT_NEAR(view.intrinsics.fy * c.y / c.z + view.intrinsics.cy, y + 0.5, 1e-3);
    }
  }
}

TEST(Rasterizer, GroundPlaneThroughTheCameraIsClippedAtTheNearPlane) {
  // A huge ground plane y = 1 (below the camera, y down) extending behind the camera: pixels
  // below the horizon hit it, pixels above must stay empty (no wrap-around from behind).
  TriangleMesh mesh;
  const double s = 1000.0;
  mesh.vertices = {{-s, 1, -s}, {s, 1, -s}, {s, 1, s}, {-s, 1, s}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  const LocalFrame frame;  // origin 0, the plane's own frame
  const ViewCamera view =
      ViewCamera::Make(MakeK(80, 60, 50.0), LookAt({0, 0, 0}, {0, 0, 1}, {0, -1, 0}), frame);
  const GBuffer g = Rasterize(LocalMesh::Make(mesh, frame), view, GBufferContents::kFull);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const size_t i = g.Index(x, y);
      const double ray_y = ((y + 0.5) - 30.0) / 50.0;
      if (ray_y <= 0.0) {
        EXPECT_FALSE(g.Covered(i)) << x << "," << y;
      } else if (ray_y > 0.002) {  // depth 1/ray_y < 500, inside the plane's extent
        ASSERT_TRUE(g.Covered(i)) << x << "," << y;
        EXPECT_NEAR(g.depth[i], 1.0 / ray_y, 1e-4 / ray_y);
        EXPECT_NEAR(g.position[i].y, 1.0f, 1e-4f);
      }
    }
  }
}

TEST(Rasterizer, NearestSurfaceWinsWhateverTheFaceOrder) {
  TriangleMesh mesh = testing::MakeBox({-1, -1, -1}, {1, 1, 1});
  const LocalFrame frame = LocalFrameFor(mesh);
  const ViewCamera view = ViewCamera::Make(
      MakeK(64, 64, 50.0), LookAt({2.5, -2, -3}, {0, 0, 0}, {0, -1, 0}), frame);
  const GBuffer a = Rasterize(LocalMesh::Make(mesh, frame), view, GBufferContents::kDepthAndFace);
  TriangleMesh reversed = mesh;
  std::reverse(reversed.faces.begin(), reversed.faces.end());
  const GBuffer b =
      Rasterize(LocalMesh::Make(reversed, frame), view, GBufferContents::kDepthAndFace);
  ASSERT_GT(a.CoveredCount(), 500u);
  for (size_t i = 0; i < a.depth.size(); ++i) {
    ASSERT_EQ(a.depth[i], b.depth[i]);
    if (a.Covered(i)) {
      ASSERT_EQ(a.face_id[i], static_cast<int32_t>(mesh.faces.size()) - 1 - b.face_id[i]);
      // The camera sees the faces x = +1 (ids 10, 11), y = -1 (4, 5) and z = -1 (0, 1).
      const int32_t f = a.face_id[i];
      EXPECT_TRUE(f == 0 || f == 1 || f == 4 || f == 5 || f == 10 || f == 11) << f;
    }
  }
}

TEST(Rasterizer, GeoRegisteredCoordinatesStayExact) {
  // The same scene offset by ~1e6 (UTM-like) gives the same image up to float rounding.
  const glm::dvec3 offset(512345.25, 4234567.5, 312.0);
  TriangleMesh near_origin = testing::MakeBox({-1, -1, -1}, {1, 1, 1});
  TriangleMesh far = near_origin;
  for (auto& v : far.vertices) v += offset;
  const Rigid3d pose = LookAt({2.5, -2, -3}, {0, 0, 0}, {0, -1, 0});
  Rigid3d pose_far = pose;
  pose_far.translation = pose.translation - pose.rotation * offset;
  const PinholeIntrinsics k = MakeK(64, 64, 50.0);
  const LocalFrame f0 = LocalFrameFor(near_origin), f1 = LocalFrameFor(far);
  const GBuffer a = Rasterize(LocalMesh::Make(near_origin, f0), ViewCamera::Make(k, pose, f0),
                              GBufferContents::kFull);
  const GBuffer b = Rasterize(LocalMesh::Make(far, f1), ViewCamera::Make(k, pose_far, f1),
                              GBufferContents::kFull);
  size_t differing = 0;
  for (size_t i = 0; i < a.depth.size(); ++i) {
    if (a.face_id[i] != b.face_id[i]) ++differing;
    if (a.Covered(i) && b.Covered(i)) {
      EXPECT_NEAR(a.depth[i], b.depth[i], 1e-5f);
    }
  }
  EXPECT_LE(differing, 2u);  // at most a tie on an edge may flip
}

TEST(Coverage, HalfTheFrame) {
  // A plane covering exactly the left half of the frame.
  TriangleMesh mesh;
  mesh.vertices = {{-10, -10, 5}, {0, -10, 5}, {0, 10, 5}, {-10, 10, 5}};
  mesh.faces = {{0, 1, 2}, {0, 2, 3}};
  Camera camera;
  camera.model = CameraModelId::kPinhole;
  camera.width = 400;
  camera.height = 300;
  camera.params = {200.0, 200.0, 200.0, 150.0};
  const Rigid3d identity;
  EXPECT_NEAR(ProxyCoverageFraction(camera, identity, mesh, 0), 0.5, 1e-9);
  EXPECT_NEAR(ProxyCoverageFraction(camera, identity, mesh, 100), 0.5, 1e-9);
  Rigid3d behind;
  behind.translation = {0, 0, -20};  // the plane is now behind the camera
  EXPECT_EQ(ProxyCoverageFraction(camera, behind, mesh, 100), 0.0);
  EXPECT_EQ(ProxyCoverageFraction(camera, identity, TriangleMesh{}, 100), 0.0);
}

}  // namespace
}  // namespace vdtm
