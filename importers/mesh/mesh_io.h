// Proxy meshes: PLY (ASCII, binary little and big endian; any vertex property order; polygons
// triangulated as fans) and Wavefront OBJ (polygons triangulated; texture/normal indices allowed
// and ignored). Readers throw InputError naming the file and the line (text) or byte offset
// (binary). Degenerate faces (repeated indices, zero area) are dropped and counted.
#pragma once

#include <cstddef>
#include <filesystem>
#include <istream>
#include <string>

#include "geometry/mesh.h"

namespace vdtm {

struct MeshReadReport {
  size_t polygons = 0;            // faces as stored in the file
  size_t triangles = 0;           // triangles kept
  size_t degenerate_dropped = 0;  // triangles dropped as degenerate
};

TriangleMesh ReadPly(std::istream& in, const std::string& name, MeshReadReport* report = nullptr);
TriangleMesh ReadObj(std::istream& in, const std::string& name, MeshReadReport* report = nullptr);
// By extension (.ply / .obj, case-insensitive).
TriangleMesh ReadMesh(const std::filesystem::path& path, MeshReadReport* report = nullptr);

enum class PlyEncoding { kAscii, kBinaryLittleEndian, kBinaryBigEndian };
void WritePly(std::ostream& out, const TriangleMesh& mesh, PlyEncoding encoding);
// Atomic (temporary file, then rename).
void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh,
              PlyEncoding encoding = PlyEncoding::kBinaryLittleEndian);

// Removes the faces for which IsDegenerateFace holds, keeping the order of the others; returns
// how many were removed. The readers call it; proxy builders may too.
size_t DropDegenerateFaces(TriangleMesh& mesh);

}  // namespace vdtm
