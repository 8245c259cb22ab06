#include "proxy/proxy_points.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"
#include "core/lcg.h"
#include "core/statistics.h"
#include "proxy/point_grid.h"
#include "proxy/proxy_geometry.h"

namespace vdtm {

double ProxyPointWeight(size_t track_length, double error, double median_error) {
  if (track_length < 2) return 0.0;
  double weight = 1.0 - 1.0 / static_cast<double>(track_length);
  if (median_error > 0.0 && error > 0.0) {
    const double r = error / median_error;
    weight /= 1.0 + r * r;
  }
  return weight;
}

ProxyInput ProxyInputFromReconstruction(const Reconstruction& model) {
  ProxyInput input;
  std::unordered_map<uint32_t, glm::dvec3> centers;
  for (const Image& image : model.images) {
    const glm::dvec3 center = image.CenterInWorld();
    centers[image.image_id] = center;
    // COLMAP's camera y axis points down in the image; world up of the photo is -y.
    const glm::dmat3 world_from_cam = glm::transpose(image.cam_from_world.RotationMatrix());
    input.cameras.push_back({center, world_from_cam * glm::dvec3(0.0, -1.0, 0.0)});
  }
  std::vector<double> errors;
  errors.reserve(model.points3D.size());
  for (const Point3D& point : model.points3D) errors.push_back(point.error);
  const double median_error = UpperMedian(std::move(errors));
  input.points.reserve(model.points3D.size());
  for (const Point3D& point : model.points3D) {
    ProxyPoint p;
    p.position = point.xyz;
    p.weight = ProxyPointWeight(point.track.size(), point.error, median_error);
    glm::dvec3 toward(0.0);
    for (const TrackElement& element : point.track) {
      const auto it = centers.find(element.image_id);
      if (it == centers.end()) continue;
      const glm::dvec3 d = it->second - point.xyz;
      const double length = glm::length(d);
      if (length > 0.0) toward += d / length;
    }
    if (!point.track.empty()) p.toward_cameras = toward / static_cast<double>(point.track.size());
    if (p.weight > 0.0) input.points.push_back(p);
  }
  return input;
}

std::vector<glm::dvec3> EstimateNormals(const std::vector<glm::dvec3>& positions, double cell_size, size_t k) {
  const PointGrid grid(positions, cell_size);
  std::vector<glm::dvec3> normals(positions.size(), glm::dvec3(0.0));
  // Independent per point, so the parallel result equals the serial one.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, positions.size(), 1024), [&](const tbb::blocked_range<size_t>& range) {
  std::vector<uint32_t> neighbours;
  for (size_t i = range.begin(); i < range.end(); ++i) {
    // The neighbours of the surrounding cells only: a normal needs a local patch, not the exact k.
    grid.KNearest(positions[i], k, &neighbours, 1);
    if (neighbours.size() < 3) continue;
    glm::dvec3 mean(0.0);
    for (uint32_t n : neighbours) mean += positions[n];
    mean /= static_cast<double>(neighbours.size());
    glm::dmat3 scatter(0.0);
    for (uint32_t n : neighbours) {
      const glm::dvec3 d = positions[n] - mean;
      scatter += glm::outerProduct(d, d);
    }
    normals[i] = EigenSymmetric3(scatter).eigenvectors[0];
  }
  });
  return normals;
}

double WeightedQuantile(const std::vector<double>& values, const std::vector<double>& weights, double q) {
  return WeightedQuantiles(values, weights, {q})[0];
}

std::vector<double> WeightedQuantiles(const std::vector<double>& values, const std::vector<double>& weights,
                                      const std::vector<double>& qs) {
  VDTM_CHECK(values.size() == weights.size() && !values.empty());
  std::vector<size_t> order(values.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return values[a] < values[b]; });
  double total = 0.0;
  for (double w : weights) total += w;
  std::vector<double> result;
  for (double q : qs) {
    if (total <= 0.0) {
      result.push_back(values[order[order.size() / 2]]);
      continue;
    }
    // Each sample sits at the middle of its weight interval of the CDF.
    const double target = q * total;
    double cumulative = 0.0;
    double previous_mid = -1.0, previous_value = values[order[0]];
    double value = values[order.back()];
    for (size_t k : order) {
      const double mid = cumulative + 0.5 * weights[k];
      if (mid >= target) {
        if (previous_mid < 0.0) {
          value = values[k];
        } else {
          const double f = (target - previous_mid) / std::max(mid - previous_mid, 1e-300);
          value = previous_value + f * (values[k] - previous_value);
        }
        break;
      }
      cumulative += weights[k];
      previous_mid = mid;
      previous_value = values[k];
    }
    result.push_back(value);
  }
  return result;
}

ProxyScale MeasureProxyScale(const ProxyInput& input, uint64_t seed) {
  std::vector<glm::dvec3> positions;
  std::vector<double> weights;
  for (const ProxyPoint& p : input.points) {
    if (p.weight <= 0.0) continue;
    positions.push_back(p.position);
    weights.push_back(p.weight);
  }
  const std::string source = input.source.empty() ? "proxy points" : input.source;
  if (positions.size() < 3) {
    throw InputError(source, "only " + std::to_string(positions.size()) +
                                 " 3D points with a positive weight: a proxy needs at least 3");
  }
  ProxyScale scale;
  double total = 0.0;
  for (size_t i = 0; i < positions.size(); ++i) {
    scale.center += weights[i] * positions[i];
    total += weights[i];
  }
  scale.center /= total;
  glm::dmat3 scatter(0.0);
  for (size_t i = 0; i < positions.size(); ++i) {
    const glm::dvec3 d = positions[i] - scale.center;
    scatter += weights[i] * glm::outerProduct(d, d);
  }
  const SymmetricEigen3 eigen = EigenSymmetric3(scatter / total);
  for (int i = 0; i < 3; ++i) scale.axes[i] = eigen.eigenvectors[2 - i];
  for (int i = 0; i < 3; ++i) {
    std::vector<double> coordinates(positions.size());
    for (size_t k = 0; k < positions.size(); ++k)
      coordinates[k] = glm::dot(positions[k] - scale.center, scale.axes[i]);
    const std::vector<double> range = WeightedQuantiles(coordinates, weights, {0.01, 0.99});
    scale.extent[i] = range[1] - range[0];
  }
  scale.size = glm::length(scale.extent);
  if (!(scale.size > 0.0) || !std::isfinite(scale.size)) {
    throw InputError(source, "the " + std::to_string(positions.size()) +
                                 " 3D points have no spread (98% of them coincide): a proxy needs "
                                 "points spread over the scene's surfaces");
  }

  // Spacing and noise from a sample of points and their neighbours.
  // Cells holding several points each, assuming the points lie on surfaces of area ~ size^2.
  const PointGrid grid(positions, scale.size * std::sqrt(8.0 / static_cast<double>(positions.size())));
  const size_t samples = std::min<size_t>(positions.size(), 2000);
  std::vector<double> nn_distances, local_noise;
  Lcg64 random(seed * 0x9E3779B97F4A7C15ull + 1);
  std::vector<uint32_t> neighbours;
  for (size_t s = 0; s < samples; ++s) {
    const uint64_t draw = random.Next();
    const size_t i = samples == positions.size() ? s : (draw >> 17) % positions.size();
    grid.KNearest(positions[i], 13, &neighbours);
    if (neighbours.size() < 4) continue;
    // neighbours[0] is the point itself.
    nn_distances.push_back(glm::length(positions[neighbours[1]] - positions[i]));
    std::vector<glm::dvec3> local;
    for (uint32_t n : neighbours) local.push_back(positions[n]);
    double rms = 0.0;
    FitPlaneLeastSquares(local, std::vector<double>(local.size(), 1.0), &rms);
    local_noise.push_back(rms);
  }
  scale.spacing = UpperMedian(nn_distances);
  scale.noise = UpperMedian(local_noise);

  glm::dvec3 up_sum(0.0);
  for (const ProxyCamera& camera : input.cameras) {
    const double length = glm::length(camera.up);
    if (length > 0.0) up_sum += camera.up / length;
  }
  if (!input.cameras.empty() && glm::length(up_sum) > 0.0) {
    scale.camera_up_agreement = glm::length(up_sum) / static_cast<double>(input.cameras.size());
    scale.camera_up = glm::normalize(up_sum);
  }
  return scale;
}

}  // namespace vdtm
