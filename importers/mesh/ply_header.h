// Private to the PLY reader: the header of a PLY file (Greg Turk, "The PLY Polygon File Format",
// 1994), parsed into its encoding and its elements with their properties, and the places in it
// that a triangle mesh is read from. Errors are InputErrors naming the header line.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "importers/mesh/mesh_io.h"

namespace vdtm::mesh_detail {

enum class PlyType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

// Bytes of one binary value.
inline size_t TypeSize(PlyType type) {
  switch (type) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

inline bool IsIntegerType(PlyType type) {
  return type != PlyType::kFloat32 && type != PlyType::kFloat64;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::kFloat32;  // the item type, for lists
  std::string type_name;             // as spelt in the file, for messages
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
  int64_t line = 0;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
  int64_t line = 0;

  bool HasLists() const {
    for (const PlyProperty& p : properties) {
      if (p.is_list) return true;
    }
    return false;
  }
  // Bytes of one binary record with every list empty: a lower bound for any record.
  size_t MinBinarySize() const {
    size_t size = 0;
    for (const PlyProperty& p : properties) size += TypeSize(p.is_list ? p.count_type : p.type);
    return size;
  }
};

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::kAscii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;       // first byte after the end_header line
  int64_t end_header_line = 0;  // 1-based
};

// Where the body decoder finds what it keeps.
struct PlyLayout {
  size_t vertex_element = 0;
  size_t face_element = 0;
  size_t x = 0, y = 0, z = 0;  // property indices in the vertex element
  size_t indices = 0;          // property index of vertex_indices in the face element
};

// Parses the header at the start of `data` (the whole file), up to and including the
// end_header line. `name` is the file's name in messages.
PlyHeader ParsePlyHeader(std::string_view data, const std::string& name);

// The vertex and face elements, the x, y, z properties and the vertex index list; throws when
// the header lacks one of them, or declares them with unusable types or more than 2^32 - 1
// vertices.
PlyLayout FindPlyLayout(const PlyHeader& header, const std::string& name);

}  // namespace vdtm::mesh_detail
