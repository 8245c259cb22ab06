#include <cmath>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"
#include "geometry/mesh_subdivide.h"
#include "render/render_test_util.h"
#include "geometry/pinhole.h"
#include "simplify/mesh_simplify.h"
#include "simplify/proxy_detail.h"
#include "simplify/seen_faces.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// Photos of 320x240 (f = 300) on an arc in front of the +z side of the unit box.
Reconstruction FrontCameras(int count = 5) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kPinhole, 320, 240, {300, 300, 160, 120}});
  for (int i = 0; i < count; ++i) {
    const double a = (i - (count - 1) / 2.0) * 0.25;
    Image image;
    image.image_id = static_cast<uint32_t>(i + 1);
    image.camera_id = 1;
    image.name = std::string("p").append(std::to_string(i));  // GCC 12 bug 105329 on "p" + ...
    image.cam_from_world = LookAt({5.0 * std::sin(a), 0.7, 5.0 * std::cos(a)}, {0, 0, 0}, {0, 1, 0});
    model.images.push_back(image);
  }
  model.RebuildIndex();
  return model;
}

// The centroid of face f.
glm::dvec3 Centroid(const TriangleMesh& mesh, size_t f) {
  const auto& [a, b, c] = mesh.faces[f];
  return (mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) / 3.0;
}

TEST(SubdivideMesh, FourTimesTheFacesOnTheSameSurface) {
  const TriangleMesh box = testing::MakeBox({-1, -1, -1}, {1, 1, 1});
  const TriangleMesh fine = SubdivideMesh(box, 3);
  EXPECT_EQ(fine.faces.size(), box.faces.size() * 64);
  // A closed surface: V - E + F = 2 with E = 3F/2, so shared midpoints are shared vertices.
  EXPECT_EQ(static_cast<long>(fine.vertices.size()) - static_cast<long>(fine.faces.size()) * 3 / 2 +
                static_cast<long>(fine.faces.size()),
            2);
  for (const glm::dvec3& v : fine.vertices) {
    EXPECT_NEAR(std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}), 1.0, 1e-12);
  }
}

TEST(SimplifyMesh, FlatFacesCollapseBackWithinTheBound) {
  const TriangleMesh fine = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 5);
  const SimplifiedMesh simplified = SimplifyMesh(fine, 1e-4);
  EXPECT_LE(simplified.mesh.faces.size(), 48u) << "from " << fine.faces.size();
  EXPECT_GE(simplified.mesh.faces.size(), 12u);
  EXPECT_LE(simplified.error, 1e-4);
  for (const glm::dvec3& v : simplified.mesh.vertices) {
    EXPECT_NEAR(std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}), 1.0, 1e-12);
  }
  // A face target without a bound is honoured too.
  EXPECT_LE(SimplifyMesh(fine, std::numeric_limits<double>::infinity(), 100).mesh.faces.size(), 100u);
}

TEST(SimplifyMesh, CurvedSurfaceKeepsMoreFacesForATighterBound) {
  // A unit sphere: the subdivided box pushed onto it.
  TriangleMesh sphere = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 5);
  for (glm::dvec3& v : sphere.vertices) v = glm::normalize(v);
  const SimplifiedMesh loose = SimplifyMesh(sphere, 1e-2);
  const SimplifiedMesh tight = SimplifyMesh(sphere, 1e-3);
  EXPECT_LT(loose.mesh.faces.size(), tight.mesh.faces.size());
  EXPECT_LT(tight.mesh.faces.size(), sphere.faces.size());
  EXPECT_LE(loose.error, 1e-2);
  EXPECT_LE(tight.error, 1e-3);
  // Every face centre of the result stays within the bound of the sphere (a chord's sag).
  for (size_t f = 0; f < tight.mesh.faces.size(); ++f) {
    EXPECT_GT(glm::length(Centroid(tight.mesh, f)), 1.0 - 4e-3) << "face " << f;
  }
}

// A tilted 20 m plane, far from the origin, at 15 cm faces, with a 2 mm bound (1e-4 of its
// extent: below meshoptimizer's single-precision floor for one call, met tile by tile).
TEST(SimplifyMesh, TightBoundOnALargePlaneIsMetTileByTile) {
  const glm::dvec3 origin(512345.6, 5412345.1, 231.5), u(0.8, 0.6, 0.0), v(-0.36, 0.48, 0.8);
  TriangleMesh plane;
  plane.vertices = {origin, origin + 20.0 * u, origin + 20.0 * (u + v), origin + 20.0 * v};
  plane.faces = {{0, 1, 2}, {0, 2, 3}};
  const TriangleMesh fine = SubdivideMesh(plane, 7);
  const SimplifiedMesh simplified = SimplifyMesh(fine, 2e-3);
  EXPECT_LT(simplified.mesh.faces.size(), fine.faces.size() / 20);
  EXPECT_LE(simplified.error, 2e-3);
  const glm::dvec3 normal = glm::normalize(glm::cross(u, v));
  for (const glm::dvec3& p : simplified.mesh.vertices) {
    EXPECT_NEAR(glm::dot(p - origin, normal), 0.0, 1e-6);
  }
}

TEST(SeenFaces, TheBackOfTheBoxAndAHiddenBoxAreUnseen) {
  TriangleMesh mesh = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 4);
  const size_t box_faces = mesh.faces.size();
  // A small box inside the big one: no photo can see it.
  const TriangleMesh inner = testing::MakeBox({-0.3, -0.3, -0.3}, {0.3, 0.3, 0.3});
  const uint32_t offset = static_cast<uint32_t>(mesh.vertices.size());
  mesh.vertices.insert(mesh.vertices.end(), inner.vertices.begin(), inner.vertices.end());
  for (auto face : inner.faces) {
    for (uint32_t& v : face) v += offset;
    mesh.faces.push_back(face);
  }
  const Reconstruction model = FrontCameras();
  const SeenFaces seen = FindSeenFaces(mesh, model);
  size_t front = 0, back = 0;
  for (size_t f = 0; f < box_faces; ++f) {
    const glm::dvec3 c = Centroid(mesh, f);
    if (c.z > 0.999) {
      EXPECT_TRUE(seen.seen[f]) << "front face " << f;
      front += seen.seen[f];
    }
    // The back, away from its edges (a corner on the edge of a seen side is seen).
    if (c.z < -0.999 && std::abs(c.x) < 0.9 && std::abs(c.y) < 0.9) {
      EXPECT_FALSE(seen.seen[f]) << "back face " << f;
      back += seen.seen[f];
    }
  }
  EXPECT_GT(front, 0u);
  EXPECT_EQ(back, 0u);
  for (size_t f = box_faces; f < mesh.faces.size(); ++f) EXPECT_FALSE(seen.seen[f]) << "inner " << f;
  // The nearest surface is the front (z = 1) about 4 units from the cameras, f = 300 pixels.
  EXPECT_GT(seen.pixel_footprint, 3.0 / 300.0);
  EXPECT_LT(seen.pixel_footprint, 4.1 / 300.0);

  const TriangleMesh kept = KeepFaces(mesh, seen.seen);
  EXPECT_EQ(kept.faces.size(), seen.seen_count);
  EXPECT_LT(kept.vertices.size(), mesh.vertices.size());
}

TEST(SeenFaces, FacesSmallerThanAPixelAreSeenWhereTheirSurfaceIs) {
  // 12 * 4^6 = 49152 faces, each far below a pixel of a 32-pixel raster.
  const TriangleMesh mesh = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 6);
  SeenFacesOptions options;
  options.max_dimension = 32;
  const SeenFaces seen = FindSeenFaces(mesh, FrontCameras(), options);
  size_t front = 0, front_seen = 0;
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    if (Centroid(mesh, f).z > 0.999) {
      ++front;
      front_seen += seen.seen[f];
    }
  }
  EXPECT_EQ(front_seen, front);
}

class ProxyDetailTest : public ::testing::Test {
 protected:
  void SetUp() override {
    cache_ = fs::temp_directory_path() / ("vdtm_proxy_detail_" + std::to_string(::getpid()) + "_" +
                                          ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(cache_);
    fs::create_directories(cache_);
  }
  void TearDown() override { fs::remove_all(cache_); }
  fs::path cache_;
};

TEST_F(ProxyDetailTest, AutoReducesABigMeshToWhatThePhotosResolveAndCachesIt) {
  // 12 * 4^6 = 49152 < kAutoMinFaces; 4^7: 196608 faces.
  const TriangleMesh big = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 7);
  ASSERT_GT(big.faces.size(), ProxyDetailOptions::kAutoMinFaces);
  const Reconstruction model = FrontCameras();
  ProxyDetailOptions options;
  TriangleMesh mesh = big;
  const ProxyDetailReport first = ReduceProxy(options, model, cache_, &mesh);
  EXPECT_TRUE(first.reduced);
  EXPECT_FALSE(first.cache_hit);
  EXPECT_EQ(first.faces_before, big.faces.size());
  EXPECT_GT(first.unseen_dropped, big.faces.size() / 3);  // the back, and the sides facing away
  EXPECT_EQ(first.faces_after, mesh.faces.size());
  EXPECT_LE(mesh.faces.size(), 1000u);
  EXPECT_LE(first.error_pixels, options.error_pixels);
  EXPECT_EQ(first.error_bound_pixels, options.error_pixels);
  EXPECT_TRUE(fs::exists(first.cache_file));

  TriangleMesh again = big;
  const ProxyDetailReport second = ReduceProxy(options, model, cache_, &again);
  EXPECT_TRUE(second.cache_hit);
  EXPECT_EQ(second.unseen_dropped, first.unseen_dropped);
  EXPECT_EQ(again.faces, mesh.faces);
  ASSERT_EQ(again.vertices.size(), mesh.vertices.size());

  // Another pose is another key.
  Reconstruction moved = model;
  moved.images[0].cam_from_world.translation.x += 0.1;
  TriangleMesh third = big;
  EXPECT_FALSE(ReduceProxy(options, moved, cache_, &third).cache_hit);

  // A damaged cache entry is made again.
  std::ofstream(first.cache_file, std::ios::trunc) << "ply\n";
  TriangleMesh fourth = big;
  const ProxyDetailReport remade = ReduceProxy(options, model, cache_, &fourth);
  EXPECT_FALSE(remade.cache_hit);
  EXPECT_EQ(fourth.faces, mesh.faces);
}

TEST_F(ProxyDetailTest, SmallMeshesAndAllAreLeftAsLoadedAndNIsATarget) {
  const Reconstruction model = FrontCameras();
  TriangleMesh small = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 2);
  const size_t small_faces = small.faces.size();
  EXPECT_FALSE(ReduceProxy(ProxyDetailOptions{}, model, cache_, &small).reduced);
  EXPECT_EQ(small.faces.size(), small_faces);

  const TriangleMesh big = SubdivideMesh(testing::MakeBox({-1, -1, -1}, {1, 1, 1}), 7);
  ProxyDetailOptions options;
  ParseMeshFaces("all", &options);
  TriangleMesh all = big;
  EXPECT_FALSE(ReduceProxy(options, model, {}, &all).reduced);
  EXPECT_EQ(all.faces.size(), big.faces.size());

  ParseMeshFaces("5000", &options);
  EXPECT_EQ(options.mode, ProxyDetailOptions::Mode::kFaces);
  TriangleMesh target = big;
  const ProxyDetailReport report = ReduceProxy(options, model, {}, &target);
  EXPECT_TRUE(report.reduced);
  EXPECT_LE(target.faces.size(), 5000u);
  EXPECT_TRUE(report.cache_file.empty());
  EXPECT_EQ(report.error_bound_pixels, 0.0);
}

TEST(ParseMeshFaces, RejectsWhatIsNotACountAutoOrAll) {
  ProxyDetailOptions options;
  for (const char* bad : {"", "0", "-3", "12x", "many", "1e6"}) {
    try {
      ParseMeshFaces(bad, &options);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()),
                std::string("--mesh-faces: expected a face count >= 1, auto or all, got '") + bad + "'");
    }
  }
  ParseMeshFaces("auto", &options);
  EXPECT_EQ(options.mode, ProxyDetailOptions::Mode::kAuto);
}

}  // namespace
}  // namespace vdtm
