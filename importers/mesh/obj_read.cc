// Wavefront OBJ reader: geometry only. `v` and `f` build the mesh; texture coordinates, normals,
// groups, materials and the free-form statements are accepted and ignored. Indices are 1-based;
// negative ones count back from the latest vertex.
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "importers/mesh/mesh_io.h"
#include "importers/mesh/mesh_io_detail.h"
#include "importers/mesh/text_scan.h"

namespace vdtm {
namespace {

using mesh_detail::NextLine;
using mesh_detail::NextToken;
using mesh_detail::ParseDouble;
using mesh_detail::ThrowAtLine;

// Statements of the OBJ specification (and common extensions) that carry nothing for a proxy.
constexpr std::string_view kIgnoredStatements[] = {
    "vt",   "vn",    "vp",   "g",     "o",     "s",     "usemtl", "mtllib", "l",
    "p",    "mg",    "cstype", "deg", "bmat",  "step",  "curv",   "curv2",  "surf",
    "parm", "trim",  "hole", "scrv",  "sp",    "end",   "con",    "lod",    "usemap",
    "maplib", "shadow_obj", "trace_obj", "ctech", "stech", "bevel", "c_interp", "d_interp",
};

// Splits the data into lines (without '\n'; a '\r' before it is a blank to the tokeniser) and
// calls visit(line number, line) for each.
template <typename Visit>
void ForEachLine(std::string_view data, Visit&& visit) {
  int64_t line_number = 0;
  size_t pos = 0;
  for (std::string_view line; NextLine(data, pos, line);) visit(++line_number, line);
}

std::string_view StripComment(std::string_view line) {
  const size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

// A 'v' statement (after its keyword): the vertex, appended to the mesh.
void ReadVertex(std::string_view rest, const std::string& name, int64_t line_number,
                TriangleMesh* mesh) {
  double xyzw[4] = {0.0, 0.0, 0.0, 1.0};
  int count = 0;
  for (std::string_view token = NextToken(rest); !token.empty(); token = NextToken(rest)) {
    double value = 0.0;
    if (!ParseDouble(token, &value)) {
      ThrowAtLine(name, line_number, "expected a number after 'v', found '" + std::string(token) + "'");
    }
    // x y z [w], or x y z r g b as some scanners write: only x y z matter here.
    if (count < 4) xyzw[count] = value;
    ++count;
  }
  if (count < 3) {
    ThrowAtLine(name, line_number,
                "expected 3 coordinates after 'v', found " + std::to_string(count));
  }
  const glm::dvec3 p(xyzw[0], xyzw[1], xyzw[2]);
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
    ThrowAtLine(name, line_number,
                "vertex " + std::to_string(mesh->vertices.size() + 1) +
                    " has a non-finite coordinate (expected finite x, y and z)");
  }
  mesh->vertices.push_back(p);
}

// An 'f' statement (after its keyword): its vertex indices, 0-based, into *polygon. Relative
// indices count back from the vertices defined so far; positive ones may reach any of the
// file's `total_vertices`.
void ReadFace(std::string_view rest, const std::string& name, int64_t line_number,
              uint64_t total_vertices, const TriangleMesh& mesh, std::vector<uint32_t>* polygon) {
  polygon->clear();
  for (std::string_view token = NextToken(rest); !token.empty(); token = NextToken(rest)) {
    // v, v/vt, v//vn or v/vt/vn: only the position index is used.
    int64_t index = 0;
    const char* end = token.data() + token.size();
    const auto [ptr, ec] = std::from_chars(token.data(), end, index);
    if (ec != std::errc() || (ptr != end && *ptr != '/')) {
      ThrowAtLine(name, line_number,
                  "expected a vertex index (v, v/vt, v//vn or v/vt/vn), found '" +
                      std::string(token) + "'");
    }
    const uint64_t defined = mesh.vertices.size();
    if (index == 0) {
      ThrowAtLine(name, line_number, "vertex index 0 is invalid (OBJ indices start at 1)");
    }
    if (index < 0) {
      if (static_cast<uint64_t>(-(index + 1)) >= defined) {
        ThrowAtLine(name, line_number,
                    "relative vertex index " + std::to_string(index) +
                        " is out of range (" + std::to_string(defined) +
                        " vertices defined so far)");
      }
      polygon->push_back(static_cast<uint32_t>(static_cast<int64_t>(defined) + index));
    } else {
      if (static_cast<uint64_t>(index) > total_vertices) {
        ThrowAtLine(name, line_number,
                    "vertex index " + std::to_string(index) + " is out of range (the file has " +
                        std::to_string(total_vertices) + " vertices)");
      }
      polygon->push_back(static_cast<uint32_t>(index - 1));
    }
  }
  if (polygon->size() < 3) {
    ThrowAtLine(name, line_number,
                "expected at least 3 vertices after 'f', found " + std::to_string(polygon->size()));
  }
}

}  // namespace

TriangleMesh ReadObj(std::istream& in, const std::string& name, MeshReadReport* report) {
  const std::string data = mesh_detail::ReadAll(in);

  // Positive indices may name vertices defined further down, so count them all first.
  uint64_t total_vertices = 0;
  ForEachLine(data, [&](int64_t, std::string_view line) {
    std::string_view rest = line;
    if (NextToken(rest) == "v") ++total_vertices;
  });
  if (total_vertices > std::numeric_limits<uint32_t>::max()) {
    throw InputError(name, "too many vertices: " + std::to_string(total_vertices) +
                               " (at most 4294967295)");
  }

  TriangleMesh mesh;
  mesh.vertices.reserve(total_vertices);  // one per 'v' line actually present in the data
  size_t polygons = 0;
  std::vector<uint32_t> polygon;
  ForEachLine(data, [&](int64_t line_number, std::string_view line) {
    std::string_view rest = StripComment(line);
    const std::string_view keyword = NextToken(rest);
    if (keyword.empty()) return;
    if (keyword == "v") {
      ReadVertex(rest, name, line_number, &mesh);
      return;
    }
    if (keyword == "f") {
      ReadFace(rest, name, line_number, total_vertices, mesh, &polygon);
      for (size_t k = 1; k + 1 < polygon.size(); ++k) {
        mesh.faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
      }
      ++polygons;
      return;
    }
    if (std::find(std::begin(kIgnoredStatements), std::end(kIgnoredStatements), keyword) ==
        std::end(kIgnoredStatements)) {
      ThrowAtLine(name, line_number,
                  "unknown statement '" + std::string(keyword) +
                      "' (expected v, f, or another OBJ statement such as vt, vn, g, o, usemtl)");
    }
  });

  mesh_detail::FinishRead(mesh, polygons, name, report);
  return mesh;
}

}  // namespace vdtm
