#include "synth/capture.h"

#include <cmath>

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include "synth/random.h"
#include "synth/scene.h"
#include "synth/shading.h"
#include "synth/view_render.h"

namespace vdtm {
namespace {

// A small exact model (8 photos of 160x120) with points, shared by the tests below.
struct Fixture {
  SynthScene scene = BuildSynthScene();
  SynthShader shader{scene};
  Reconstruction model;

  explicit Fixture(CameraModelId camera_model = CameraModelId::kPinhole) {
    model.cameras.push_back(MakeSynthCamera(camera_model, 160, 120));
    const auto poses = SynthPhotoPoses(scene, 8);
    for (size_t i = 0; i < poses.size(); ++i) {
      Image image;
      image.image_id = static_cast<uint32_t>(10 + i);  // ids need not start at 1
      image.camera_id = 1;
      image.name = std::string("p") + static_cast<char>('a' + i) + ".png";
      image.cam_from_world = poses[i];
      model.images.push_back(image);
    }
    SynthPointOptions options;
    options.stride = 8;
    AddSynthPoints(shader, scene, options, &model);
  }
};

TEST(SynthLookAt, TargetAtPrincipalPointAndUpIsUp) {
  const glm::dvec3 eye(3, -20, 1.7), target(1, 0, 3);
  const Rigid3d pose = SynthLookAt(eye, target);
  EXPECT_NEAR(glm::length(pose.Inverse().translation - eye), 0.0, 1e-12);
  const glm::dvec3 t = pose * target;
  EXPECT_NEAR(t.x, 0.0, 1e-12);
  EXPECT_NEAR(t.y, 0.0, 1e-12);
  EXPECT_GT(t.z, 0.0);
  // World up points to image up (-y), and the rotation is proper.
  EXPECT_LT((pose.rotation * glm::dvec3(0, 0, 1)).y, 0.0);
  EXPECT_NEAR(glm::determinant(pose.RotationMatrix()), 1.0, 1e-12);
}

TEST(SynthPhotoPoses, TwoRingsFacingTheBuilding) {
  const SynthScene scene = BuildSynthScene();
  const auto poses = SynthPhotoPoses(scene, 24);
  ASSERT_EQ(poses.size(), 24u);
  const glm::dvec3 target = SynthTarget(scene);
  int low = 0;
  for (const Rigid3d& pose : poses) {
    const glm::dvec3 c = pose.Inverse().translation;
    low += c.z < 0.2 * scene.size;
    EXPECT_GT(glm::length(glm::dvec2(c - target)), 0.7 * scene.size);  // outside the building
    EXPECT_GT((pose * target).z, 0.0);
  }
  EXPECT_EQ(low, 14);
}

TEST(SynthHeldoutPoses, HalfOnTheRingsAndNoneAtAPhoto) {
  const SynthScene scene = BuildSynthScene();
  const auto photos = SynthPhotoPoses(scene, 24);
  const auto views = SynthHeldoutPoses(scene, 24, 8);
  ASSERT_EQ(views.size(), 8u);
  int on_ring = 0;
  for (const auto& v : views) {
    on_ring += v.on_ring;
    const glm::dvec3 c = v.cam_from_world.Inverse().translation;
    for (const Rigid3d& p : photos) {
      EXPECT_GT(glm::length(c - p.Inverse().translation), 0.05 * scene.size);
    }
    EXPECT_GT(glm::length(c - scene.tree_crown_center), scene.tree_crown_radius * 1.5);
  }
  EXPECT_EQ(on_ring, 4);
}

TEST(SynthRayGrid, DistortedGridInvertsTheProjection) {
  for (CameraModelId id : {CameraModelId::kPinhole, CameraModelId::kSimpleRadial,
                           CameraModelId::kOpenCV}) {
    const Camera camera = MakeSynthCamera(id, 64, 48);
    const SynthRayGrid grid = MakeSynthRayGrid(camera);
    for (double y : {0.0, 0.37, 11.5, 47.9}) {
      for (double x : {0.0, 5.25, 31.5, 63.99}) {
        const auto pixel = camera.ImageFromCam(grid.At(x, y));
        ASSERT_TRUE(pixel.has_value());
        // Exact at corners; bilinear interpolation of a mildly distorted field in between.
        EXPECT_NEAR(pixel->x, x, 2e-3) << GetCameraModel(id).name;
        EXPECT_NEAR(pixel->y, y, 2e-3) << GetCameraModel(id).name;
      }
    }
  }
}

TEST(AddSynthPoints, TracksAndObservationsAreConsistent) {
  const Fixture f;
  ASSERT_GT(f.model.points3D.size(), 100u);
  size_t observations = 0;
  for (const Point3D& point : f.model.points3D) {
    ASSERT_GE(point.track.size(), 2u);
    for (const TrackElement& el : point.track) {
      const Image* image = f.model.FindImage(el.image_id);
      ASSERT_NE(image, nullptr);
      ASSERT_LT(el.point2D_idx, image->points2D.size());
      EXPECT_EQ(image->points2D[el.point2D_idx].point3D_id, point.point3D_id);
    }
  }
  for (const Image& image : f.model.images) {
    for (uint32_t i = 0; i < image.points2D.size(); ++i) {
      const Point3D* point = f.model.FindPoint3D(image.points2D[i].point3D_id);
      ASSERT_NE(point, nullptr);
      int found = 0;
      for (const TrackElement& el : point->track) found += el.image_id == image.image_id && el.point2D_idx == i;
      EXPECT_EQ(found, 1);
      ++observations;
    }
  }
  size_t track_total = 0;
  for (const Point3D& point : f.model.points3D) track_total += point.track.size();
  EXPECT_EQ(observations, track_total);
}

TEST(AddSynthPoints, TruePointsProjectOntoTheirObservations) {
  for (CameraModelId id : {CameraModelId::kPinhole, CameraModelId::kOpenCV}) {
    Fixture f(id);
    for (const Point3D& point : f.model.points3D) {
      for (const TrackElement& el : point.track) {
        const Image& image = *f.model.FindImage(el.image_id);
        const auto xy = f.model.CameraOf(image).ImageFromCam(image.cam_from_world * point.xyz);
        ASSERT_TRUE(xy.has_value());
        EXPECT_LT(glm::length(*xy - image.points2D[el.point2D_idx].xy), 1e-6);
      }
    }
    UpdateReprojectionErrors(&f.model);
    for (const Point3D& point : f.model.points3D) EXPECT_LT(point.error, 1e-6);
  }
}

TEST(AddSynthPoints, ObservedPointsAreUnoccluded) {
  const Fixture f;
  int checked = 0;
  for (const Point3D& point : f.model.points3D) {
    for (const Image& image : f.model.images) {
      const glm::dvec3 c = image.CenterInWorld();
      const double distance = glm::length(point.xyz - c);
      const bool clear = !f.shader.Occludes({glm::vec3(c), glm::vec3(point.xyz - c)},
                                            static_cast<float>(1.0 - 0.01 / distance));
      bool observed = false;
      for (const TrackElement& el : point.track) observed |= el.image_id == image.image_id;
      if (observed) {
        EXPECT_TRUE(clear);
      }
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(RenderSynthView, SameSeedSameBytesWhateverTheThreads) {
  const SynthScene scene = BuildSynthScene();
  const SynthShader shader(scene);
  const Camera camera = MakeSynthCamera(CameraModelId::kOpenCV, 48, 36);
  const SynthRayGrid grid = MakeSynthRayGrid(camera);
  const Rigid3d pose = SynthPhotoPoses(scene, 24)[0];
  const SynthViewImages a = RenderSynthView(shader, grid, pose, 2, 7);
  SynthViewImages b;
  tbb::task_arena single(1);
  single.execute([&] { b = RenderSynthView(shader, grid, pose, 2, 7); });
  EXPECT_EQ(a.radiance.data, b.radiance.data);
  EXPECT_EQ(a.occluder.data, b.occluder.data);
  const SynthViewImages c = RenderSynthView(shader, grid, pose, 2, 8);
  EXPECT_NE(a.radiance.data, c.radiance.data);  // the seed moves the jitter
  // Photo 0 looks at the front across the tree.
  float tree = 0.0f;
  for (float v : a.occluder.data) tree += v;
  EXPECT_GT(tree, 0.0f);
}

// The rendered pixels and the model's projection agree: the tree's crown centre projects into
// pixels fully covered by the tree, for distorted cameras too, and the first hit through a
// projected observation is the point itself.
TEST(RenderSynthView, RenderingAgreesWithTheCameraModel) {
  const SynthScene scene = BuildSynthScene();
  const SynthShader shader(scene);
  for (CameraModelId id : {CameraModelId::kPinhole, CameraModelId::kOpenCV}) {
    const Camera camera = MakeSynthCamera(id, 160, 120);
    const SynthRayGrid grid = MakeSynthRayGrid(camera);
    const Rigid3d pose = SynthPhotoPoses(scene, 24)[0];
    const SynthViewImages view = RenderSynthView(shader, grid, pose, 2, 1);
    const auto crown = camera.ImageFromCam(pose * scene.tree_crown_center);
    ASSERT_TRUE(crown.has_value());
    EXPECT_EQ(view.occluder.at(static_cast<int>(crown->x), static_cast<int>(crown->y)), 1.0f);
    // A point just beside the crown's rim (seen from the camera) is not the tree.
    const glm::dvec3 center = pose.Inverse().translation;
    const glm::dvec3 side = glm::normalize(glm::cross(scene.tree_crown_center - center, glm::dvec3(0, 0, 1)));
    const auto beside = camera.ImageFromCam(pose * (scene.tree_crown_center + 2.6 * side));
    ASSERT_TRUE(beside.has_value());
    EXPECT_EQ(view.occluder.at(static_cast<int>(beside->x), static_cast<int>(beside->y)), 0.0f);
  }
  Fixture f(CameraModelId::kOpenCV);
  int checked = 0;
  for (const Point3D& point : f.model.points3D) {
    for (const TrackElement& el : point.track) {
      const Image& image = *f.model.FindImage(el.image_id);
      const auto ray = f.model.CameraOf(image).CamFromImage(image.points2D[el.point2D_idx].xy);
      ASSERT_TRUE(ray.has_value());
      const Rigid3d world_from_cam = image.cam_from_world.Inverse();
      const auto hit = f.shader.Trace({glm::vec3(world_from_cam.translation),
                                       glm::vec3(world_from_cam.rotation * *ray)});
      ASSERT_TRUE(hit.has_value());
      EXPECT_LT(glm::length(glm::dvec3(hit->point) - point.xyz), 2e-3);
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(SynthShader, GlassIsViewDependentAndBrickIsNot) {
  const SynthScene scene = BuildSynthScene();
  const SynthShader shader(scene);
  // A pane centre of the first front window and a brick point beside it (the front is y = -4).
  const SynthOpening& window = scene.openings.front();
  const glm::vec3 pane(window.origin + window.u_axis * (0.25 * window.width) +
                       window.v_axis * (0.3 * window.height));
  const glm::vec3 brick(-4.5f, -4.0f, 3.0f);  // between a window and the string course
  const auto radiance_from = [&](const glm::vec3& point, const glm::vec3& eye) {
    return shader.Radiance({eye, point - eye});
  };
  const glm::vec3 eye_a(pane.x - 6.0f, -16.0f, 2.0f), eye_b(pane.x + 8.0f, -14.0f, 9.0f);
  const glm::vec3 ga = radiance_from(pane, eye_a), gb = radiance_from(pane, eye_b);
  EXPECT_GT(glm::length(ga - gb), 0.02f);
  const glm::vec3 ba = radiance_from(brick, eye_a), bb = radiance_from(brick, eye_b);
  EXPECT_LT(glm::length(ba - bb), 1e-4f);
}

TEST(BuildSynthScene, ProxyIsCoarseAndInsideTheTruth) {
  const SynthScene scene = BuildSynthScene();
  EXPECT_EQ(scene.face_material.size(), scene.mesh.faces.size());
  EXPECT_EQ(scene.face_opening.size(), scene.mesh.faces.size());
  EXPECT_LT(scene.proxy.faces.size(), 30u);
  EXPECT_GT(scene.mesh.faces.size(), 20 * scene.proxy.faces.size());
  for (const auto& f : scene.mesh.faces) {
    const glm::dvec3 a = scene.mesh.vertices[f[0]], b = scene.mesh.vertices[f[1]],
                     c = scene.mesh.vertices[f[2]];
    EXPECT_GT(glm::length(glm::cross(b - a, c - a)), 1e-6);
  }
  int tree = 0;
  for (SynthMaterial m : scene.face_material) tree += IsOccluderMaterial(m);
  EXPECT_GT(tree, 100);
  EXPECT_GT(scene.size, 10.0);
}

}  // namespace
}  // namespace vdtm
