// Private to the mesh readers: the step they all end with, defined in mesh_io.cc.
#pragma once

#include <cstddef>
#include <string>

#include "geometry/mesh.h"
#include "importers/mesh/mesh_io.h"

namespace vdtm::mesh_detail {

// Drops the degenerate faces of a freshly read mesh, throws InputError naming `name` when none
// is left, and fills `report` (when not null) with `polygons`, the kept and the dropped triangles.
void FinishRead(TriangleMesh& mesh, size_t polygons, const std::string& name,
                MeshReadReport* report);

}  // namespace vdtm::mesh_detail
