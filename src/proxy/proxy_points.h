// What the proxy fitter sees of a reconstruction: weighted sparse points, where each was seen
// from, and the cameras; plus the scene's own units (extent, point spacing, noise), measured from
// the data so that nothing depends on COLMAP's arbitrary scale, position or orientation.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/reconstruction.h"

namespace vdtm {

struct ProxyPoint {
  glm::dvec3 position{0.0};  // world
  // Confidence in [0, 1]: more observations and a smaller reprojection error count more.
  double weight = 1.0;
  // Mean of the unit directions from the point to the cameras that observed it (zero when
  // unknown): tells which side of a surface the photographs saw.
  glm::dvec3 toward_cameras{0.0};
};

struct ProxyCamera {
  glm::dvec3 center{0.0};  // world
  glm::dvec3 up{0.0};      // world direction of the image's "up" (COLMAP camera -y)
};

struct ProxyInput {
  std::vector<ProxyPoint> points;
  std::vector<ProxyCamera> cameras;
  std::string source;  // where the points come from (the model folder), for messages
};

// Weight of a point from its track length n and mean reprojection error e (pixels):
// (1 - 1/n) / (1 + (e / e_median)^2). Two-view points are the least constrained (half weight);
// the error term is a Cauchy weight relative to the model's own median error, so it is free of
// the camera's resolution. e_median <= 0 disables the error term.
double ProxyPointWeight(size_t track_length, double error, double median_error);

// Points (with their weights and observing directions) and registered cameras of a model.
ProxyInput ProxyInputFromReconstruction(const Reconstruction& model);

// The scene's units, all from the data.
struct ProxyScale {
  glm::dvec3 center{0.0};                 // weighted mean of the points
  std::array<glm::dvec3, 3> axes{};       // principal axes of the points, largest spread first
  glm::dvec3 extent{0.0};                 // robust extent (1st..99th percentile) along each axis
  double size = 0.0;                      // |extent|: the scene's unit length
  double spacing = 0.0;                   // median nearest-neighbour distance
  double noise = 0.0;                     // median RMS of local planes through 12 neighbours
  glm::dvec3 camera_up{0.0};              // unit mean of the cameras' up vectors (0 if none)
  double camera_up_agreement = 0.0;       // |mean of unit up vectors| in [0, 1]
};

// Throws InputError naming input.source when fewer than 3 points have a positive weight or the
// points have no spread (they all coincide): both come from the user's model.
ProxyScale MeasureProxyScale(const ProxyInput& input, uint64_t seed);

// Unit normal of the plane through each point's k nearest neighbours (zero where fewer than 3
// neighbours are within reach), for telling a wall's points from a slab of other points that
// happens to cross it. `cell_size`: the neighbour grid's cells, world units.
std::vector<glm::dvec3> EstimateNormals(const std::vector<glm::dvec3>& positions, double cell_size, size_t k);

// Weighted quantile q in [0, 1] of values (by linear interpolation of the weighted CDF, each
// sample at the middle of its weight); several at once share one sort.
double WeightedQuantile(const std::vector<double>& values, const std::vector<double>& weights, double q);
std::vector<double> WeightedQuantiles(const std::vector<double>& values, const std::vector<double>& weights,
                                      const std::vector<double>& qs);

}  // namespace vdtm
