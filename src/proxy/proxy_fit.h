// `vdtm proxy`: the simplest proxy that explains a reconstruction's sparse points, in the spirit
// of Façade (Debevec, Taylor, Malik 1996, "Modeling and Rendering Architecture from Photographs":
// a few parameterised blocks, not a dense mesh). The algorithm, one stage per file:
//   1. proxy_points   weighted points (track length, reprojection error); the scene's own units
//                     (robust extent, spacing, local-plane noise) and the cameras' up direction
//   2. plane_detection dominant planes by sequential RANSAC + weighted least squares
//   3. proxy_fit      bounded rectangles (robust percentiles of the inliers, gravity-aligned),
//                     the ground (horizontal w.r.t. the cameras' up, below the cameras), an
//                     oriented box fitted to the walls
//   4. model_selection how many primitives the points pay for (mixture likelihood + BIC), for
//                     free planes and for box + planes; the lowest score wins
//   5. proxy_join     walls snapped to each other and to the ground; the ground extended under
//                     the cameras
//   6. proxy_mesh     subdivided quads with their fronts towards the cameras
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "geometry/mesh.h"
#include "proxy/model_selection.h"
#include "proxy/primitive.h"
#include "proxy/proxy_points.h"

namespace vdtm {

struct ProxyOptions {
  // Modelling tolerance as a fraction of the scene size: relief shallower than about this (window
  // recesses, brick texture) is left to view-dependent texturing, not modelled. The residual scale
  // is σ = max(measured noise, detail · size).
  double detail = 0.005;
  double inlier_sigmas = 2.5;      // RANSAC inlier threshold, in σ
  int max_planes = 12;             // candidates proposed by RANSAC
  double min_support = 0.002;      // smallest candidate, as a fraction of the total point weight
  bool allow_box = true;           // also try an oriented box
  bool allow_ground = true;
  double ground_margin = 0.15;     // ground beyond cameras and primitives, fraction of the size
  double snap_gap = 0.2;           // walls join when they stop short by this fraction of their size
  // Angles that classify planes against up, degrees. Level: the ground, roofs, and the planes whose
  // rectangles follow the dominant wall direction (normal within this of up). With a ground, a plane
  // within `snap_tolerance_deg` of vertical or level is made exactly so (Façade's blocks, Debevec
  // 1996 §5.1). Vertical: the walls that define the dominant direction and the box (normal within
  // this of horizontal). A wall joins the box when its direction is within `box_wall_tolerance_deg`
  // of the box's axes (modulo 90°); it places a box face when its normal is within
  // `box_face_tolerance_deg` of that face's axis.
  double level_tolerance_deg = 25.0;
  double snap_tolerance_deg = 5.0;
  double vertical_tolerance_deg = 15.0;
  double box_wall_tolerance_deg = 12.0;
  double box_face_tolerance_deg = 15.0;
  double cell_size = 1.0 / 32.0;   // mesh triangle legs, fraction of the size
  int max_points_for_selection = 20000;  // points scored by model selection (a seeded subset)
  uint64_t seed = 1;

  bool Validate(std::string* why) const;
};

struct ProxyFit {
  ProxyScale scale;
  glm::dvec3 up{0.0};       // the up direction used (ground normal, else the cameras' up)
  std::string up_source;    // "ground", "cameras" or "principal axis"
  double sigma = 0.0;       // residual scale, world units
  double threshold = 0.0;   // RANSAC inlier distance, world units
  std::vector<ProxyPrimitive> candidates;
  std::vector<ModelScore> models;  // every model considered, in the order considered
  int winner = -1;                 // index into models; -1 when no model beats the background
  std::string reason;              // why the winner won, in words
  std::vector<std::string> refusals;  // the best refused addition of each family, in words
  std::vector<ProxyPrimitive> primitives;  // the winner's members after joining, world frame
  TriangleMesh mesh;
  std::vector<std::string> warnings;
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> stage_seconds;  // wall time of each stage
};

// VDTM_CHECKs options.Validate(). An empty mesh (winner -1) when no primitive pays for itself.
ProxyFit FitProxy(const ProxyInput& input, const ProxyOptions& options);

}  // namespace vdtm
