#include "render/rasterizer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core/error.h"

namespace vdtm {
namespace {

constexpr int kBandRows = 16;
constexpr double kNearFraction = 1e-5;

// A triangle after near-plane clipping: a convex polygon of 3 or 4 vertices in pixel
// coordinates, positively oriented, with the affine form of 1/z over the screen.
struct ScreenPolygon {
  double x[4];
  double y[4];
  int count = 0;
  int32_t face = kNoFace;
  double inv_z_a = 0.0, inv_z_b = 0.0, inv_z_c = 0.0;  // 1/z = a x + b y + c
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;                // inclusive pixel bounds
};

// Top-left rule for a positively oriented polygon (see rasterizer.h): of the two directed copies
// of a shared edge exactly one is included.
bool IncludesEdge(double dx, double dy) { return dy > 0.0 || (dy == 0.0 && dx < 0.0); }

bool SetUpPolygon(const glm::dvec3 cam[3], const glm::dvec3& normal_in_cam, double near,
                  const PinholeIntrinsics& k, int32_t face, ScreenPolygon* out) {
  // The plane n . P = d through the triangle (camera frame).
  const double d = glm::dot(normal_in_cam, cam[0]);
  const double scale = std::max({glm::length(cam[0]), glm::length(cam[1]), glm::length(cam[2])});
  if (!(std::abs(d) > 1e-9 * scale)) return false;  // plane through the centre: seen edge-on

  // Sutherland-Hodgman against z >= near. The intersection on an edge is always computed from
  // its inside end, so neighbouring triangles clip a shared edge to the same point.
  glm::dvec3 clipped[4];
  int n = 0;
  for (int i = 0; i < 3; ++i) {
    const glm::dvec3& a = cam[i];
    const glm::dvec3& b = cam[(i + 1) % 3];
    const bool a_in = a.z >= near;
    const bool b_in = b.z >= near;
    if (a_in) clipped[n++] = a;
    if (a_in != b_in) {
      const glm::dvec3& in = a_in ? a : b;
      const glm::dvec3& outside = a_in ? b : a;
      const double t = (near - in.z) / (outside.z - in.z);
      glm::dvec3 p = in + t * (outside - in);
      p.z = near;
      clipped[n++] = p;
    }
  }
  if (n < 3) return false;

  ScreenPolygon poly;
  poly.count = n;
  poly.face = face;
  double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x;
  double min_y = min_x, max_y = -min_x;
  for (int i = 0; i < n; ++i) {
    poly.x[i] = k.fx * clipped[i].x / clipped[i].z + k.cx;
    poly.y[i] = k.fy * clipped[i].y / clipped[i].z + k.cy;
    min_x = std::min(min_x, poly.x[i]);
    max_x = std::max(max_x, poly.x[i]);
    min_y = std::min(min_y, poly.y[i]);
    max_y = std::max(max_y, poly.y[i]);
  }
  double area2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    area2 += poly.x[i] * poly.y[j] - poly.x[j] * poly.y[i];
  }
  if (!(area2 != 0.0) || !std::isfinite(area2)) return false;
  if (area2 < 0.0) {
    std::reverse(poly.x, poly.x + n);
    std::reverse(poly.y, poly.y + n);
  }
  // Pixel centres x + 0.5 inside [min_x, max_x].
  poly.x0 = static_cast<int>(std::max(0.0, std::ceil(min_x - 0.5)));
  poly.x1 = static_cast<int>(std::min(k.width - 1.0, std::floor(max_x - 0.5)));
  poly.y0 = static_cast<int>(std::max(0.0, std::ceil(min_y - 0.5)));
  poly.y1 = static_cast<int>(std::min(k.height - 1.0, std::floor(max_y - 0.5)));
  if (poly.x0 > poly.x1 || poly.y0 > poly.y1) return false;

  // 1/z = (n . r) / d with r = ((x - cx)/fx, (y - cy)/fy, 1).
  poly.inv_z_a = normal_in_cam.x / (k.fx * d);
  poly.inv_z_b = normal_in_cam.y / (k.fy * d);
  poly.inv_z_c =
      (normal_in_cam.z - normal_in_cam.x * k.cx / k.fx - normal_in_cam.y * k.cy / k.fy) / d;
  *out = poly;
  return true;
}

void ScanPolygon(const ScreenPolygon& poly, int row_begin, int row_end, GBuffer* g) {
  double ea[4], eb[4], ec[4];
  bool include[4];
  for (int i = 0; i < poly.count; ++i) {
    const int j = (i + 1) % poly.count;
    const double dx = poly.x[j] - poly.x[i];
    const double dy = poly.y[j] - poly.y[i];
    // E(p) = dx (p.y - y_i) - dy (p.x - x_i) >= 0 inside a positively oriented polygon.
    ea[i] = -dy;
    eb[i] = dx;
    ec[i] = dy * poly.x[i] - dx * poly.y[i];
    include[i] = IncludesEdge(dx, dy);
  }
  const auto inside = [&](double px, double py) {
    for (int i = 0; i < poly.count; ++i) {
      const double e = ea[i] * px + eb[i] * py + ec[i];
      if (!(e > 0.0 || (e == 0.0 && include[i]))) return false;
    }
    return true;
  };
  const int y_begin = std::max(poly.y0, row_begin);
  const int y_end = std::min(poly.y1 + 1, row_end);
  for (int y = y_begin; y < y_end; ++y) {
    const double py = y + 0.5;
    // The row's span from the edges, widened by a pixel against rounding; its ends are then
    // found with the exact test. Between two inside pixels every pixel is inside (the polygon
    // is convex), so the interior needs no test.
    double lo = poly.x0, hi = poly.x1 + 1.0;
    for (int i = 0; i < poly.count; ++i) {
      const double rest = eb[i] * py + ec[i];
      if (ea[i] > 0.0) lo = std::max(lo, -rest / ea[i]);
      if (ea[i] < 0.0) hi = std::min(hi, -rest / ea[i]);
    }
    int x_first = std::max(poly.x0, static_cast<int>(std::floor(lo - 0.5)) - 1);
    int x_last = std::min(poly.x1, static_cast<int>(std::ceil(hi - 0.5)) + 1);
    while (x_first <= x_last && !inside(x_first + 0.5, py)) ++x_first;
    while (x_last >= x_first && !inside(x_last + 0.5, py)) --x_last;
    float* depth_row = &g->depth[static_cast<size_t>(y) * g->width];
    int32_t* face_row = &g->face_id[static_cast<size_t>(y) * g->width];
    const double inv_z_row = poly.inv_z_b * py + poly.inv_z_c;
    for (int x = x_first; x <= x_last; ++x) {
      const double inv_z = poly.inv_z_a * (x + 0.5) + inv_z_row;
      if (!(inv_z > 0.0)) continue;
      const float z = static_cast<float>(1.0 / inv_z);
      if (z < depth_row[x] || (z == depth_row[x] && poly.face < face_row[x])) {
        depth_row[x] = z;
        face_row[x] = poly.face;
      }
    }
  }
}

}  // namespace

LocalFrame LocalFrameFor(const TriangleMesh& mesh) {
  LocalFrame frame;
  if (mesh.vertices.empty()) return frame;
  glm::dvec3 lo = mesh.vertices[0], hi = mesh.vertices[0];
  for (const glm::dvec3& v : mesh.vertices) {
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  frame.origin = 0.5 * (lo + hi);
  return frame;
}

LocalMesh LocalMesh::Make(const TriangleMesh& mesh, const LocalFrame& frame) {
  LocalMesh local;
  local.vertices.reserve(mesh.vertices.size());
  for (const glm::dvec3& v : mesh.vertices) local.vertices.push_back(frame.ToLocal(v));
  local.faces = mesh.faces;
  local.face_normals.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) {
    glm::vec3 normal(0.0f);
    if (f[0] < mesh.vertices.size() && f[1] < mesh.vertices.size() &&
        f[2] < mesh.vertices.size()) {
      const glm::dvec3 e1 = mesh.vertices[f[1]] - mesh.vertices[f[0]];
      const glm::dvec3 e2 = mesh.vertices[f[2]] - mesh.vertices[f[0]];
      const glm::dvec3 c = glm::cross(e1, e2);
      const double len = glm::length(c);
      if (len > 1e-12 * glm::length(e1) * glm::length(e2)) normal = glm::vec3(c / len);
    }
    local.face_normals.push_back(normal);
  }
  auto planes = std::make_shared<std::vector<glm::vec4>>(mesh.faces.size(), glm::vec4(0.0f));
  for (size_t f = 0; f < mesh.faces.size(); ++f) {
    const glm::vec3 n = local.face_normals[f];
    if (n == glm::vec3(0.0f)) continue;
    (*planes)[f] = glm::vec4(n, glm::dot(n, local.vertices[mesh.faces[f][0]]));
  }
  local.face_planes = std::move(planes);
  return local;
}

size_t GBuffer::CoveredCount() const {
  return static_cast<size_t>(
      std::count_if(face_id.begin(), face_id.end(), [](int32_t f) { return f != kNoFace; }));
}

GBuffer Rasterize(const LocalMesh& mesh, const ViewCamera& camera, GBufferContents contents) {
  GBuffer g;
  Rasterize(mesh, camera, contents, &g);
  return g;
}

void Rasterize(const LocalMesh& mesh, const ViewCamera& camera, GBufferContents contents,
               GBuffer* out) {
  const PinholeIntrinsics& k = camera.intrinsics;
  VDTM_CHECK(k.width > 0 && k.height > 0);
  GBuffer& g = *out;
  g.width = k.width;
  g.height = k.height;
  const size_t pixels = static_cast<size_t>(k.width) * k.height;
  g.depth.assign(pixels, std::numeric_limits<float>::infinity());
  g.face_id.assign(pixels, kNoFace);

  // Camera-frame vertices in double (the float local frame is exact enough for the mesh; the
  // setup maths is cheap and stays robust for huge clipped coordinates in double).
  const glm::dmat3 r(camera.rotation);
  const glm::dvec3 t(camera.translation);
  std::vector<glm::dvec3> cam(mesh.vertices.size());
  double max_z = 0.0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    cam[i] = r * glm::dvec3(mesh.vertices[i]) + t;
    max_z = std::max(max_z, cam[i].z);
  }
  if (max_z > 0.0) {
    const double near = kNearFraction * max_z;
    std::vector<ScreenPolygon> polygons;
    polygons.reserve(mesh.faces.size());
    for (size_t f = 0; f < mesh.faces.size(); ++f) {
      const glm::vec3& n = mesh.face_normals[f];
      if (n == glm::vec3(0.0f)) continue;
      const auto& face = mesh.faces[f];
      const glm::dvec3 tri[3] = {cam[face[0]], cam[face[1]], cam[face[2]]};
      ScreenPolygon poly;
      if (SetUpPolygon(tri, r * glm::dvec3(n), near, k, static_cast<int32_t>(f), &poly)) {
        polygons.push_back(poly);
      }
    }
    // Bin polygons into bands of rows; each band is then scanned by one task, in face order.
    const int bands = (k.height + kBandRows - 1) / kBandRows;
    std::vector<std::vector<uint32_t>> bins(bands);
    for (size_t i = 0; i < polygons.size(); ++i) {
      for (int b = polygons[i].y0 / kBandRows; b <= polygons[i].y1 / kBandRows; ++b) {
        bins[b].push_back(static_cast<uint32_t>(i));
      }
    }
    tbb::parallel_for(tbb::blocked_range<int>(0, bands), [&](const tbb::blocked_range<int>& rb) {
      for (int b = rb.begin(); b != rb.end(); ++b) {
        const int row_begin = b * kBandRows;
        const int row_end = std::min(k.height, row_begin + kBandRows);
        for (uint32_t i : bins[b]) ScanPolygon(polygons[i], row_begin, row_end, &g);
      }
    });
  }

  if (contents == GBufferContents::kFull) {
    g.position.resize(pixels);
    g.normal.resize(pixels);
    const float inv_fx = static_cast<float>(1.0 / k.fx), inv_fy = static_cast<float>(1.0 / k.fy);
    const float cx = static_cast<float>(k.cx), cy = static_cast<float>(k.cy);
    tbb::parallel_for(tbb::blocked_range<int>(0, k.height), [&](const tbb::blocked_range<int>& rr) {
      for (int y = rr.begin(); y != rr.end(); ++y) {
        for (int x = 0; x < k.width; ++x) {
          const size_t i = g.Index(x, y);
          if (g.face_id[i] == kNoFace) {
            g.position[i] = g.normal[i] = glm::vec3(0.0f);
            continue;
          }
          const float z = g.depth[i];
          const glm::vec3 p_cam(((x + 0.5f) - cx) * inv_fx * z, ((y + 0.5f) - cy) * inv_fy * z, z);
          g.position[i] = camera.LocalFromCam(p_cam);
          g.normal[i] = mesh.face_normals[g.face_id[i]];
        }
      }
    });
  }
}

}  // namespace vdtm
