// PLY header grammar: "ply", one "format" line, then "element", "property", "comment" and
// "obj_info" lines up to "end_header". Every error names the header line it is about.
#include "importers/mesh/ply_header.h"

#include <charconv>
#include <limits>
#include <optional>

#include "importers/mesh/text_scan.h"

namespace vdtm::mesh_detail {
namespace {

struct PlyTypeName {
  std::string_view name;
  PlyType type;
};

// The original names and the sized aliases that newer writers (e.g. VCG, Open3D) emit.
constexpr PlyTypeName kPlyTypeNames[] = {
    {"char", PlyType::kInt8},      {"uchar", PlyType::kUint8},    {"short", PlyType::kInt16},
    {"ushort", PlyType::kUint16},  {"int", PlyType::kInt32},      {"uint", PlyType::kUint32},
    {"float", PlyType::kFloat32},  {"double", PlyType::kFloat64}, {"int8", PlyType::kInt8},
    {"uint8", PlyType::kUint8},    {"int16", PlyType::kInt16},    {"uint16", PlyType::kUint16},
    {"int32", PlyType::kInt32},    {"uint32", PlyType::kUint32},  {"float32", PlyType::kFloat32},
    {"float64", PlyType::kFloat64},
};

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  for (std::string_view token = NextToken(line); !token.empty(); token = NextToken(line)) {
    tokens.push_back(token);
  }
  return tokens;
}

std::optional<PlyType> LookUpType(std::string_view name) {
  for (const PlyTypeName& entry : kPlyTypeNames) {
    if (entry.name == name) return entry.type;
  }
  return std::nullopt;
}

PlyType TypeOrThrow(std::string_view type_name, const std::string& name, int64_t line) {
  if (const std::optional<PlyType> type = LookUpType(type_name)) return *type;
  ThrowAtLine(name, line,
              "unknown property type '" + std::string(type_name) +
                  "' (expected char, uchar, short, ushort, int, uint, float, double, int8, uint8, "
                  "int16, uint16, int32, uint32, float32 or float64)");
}

// "format <encoding> 1.0": the encoding goes to `header`.
void ParseFormatLine(const std::vector<std::string_view>& tokens, const std::string& name,
                     int64_t line_number, PlyHeader* header) {
  if (tokens.size() != 3) {
    ThrowAtLine(name, line_number,
                "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
  }
  if (tokens[1] == "ascii") {
    header->encoding = PlyEncoding::kAscii;
  } else if (tokens[1] == "binary_little_endian") {
    header->encoding = PlyEncoding::kBinaryLittleEndian;
  } else if (tokens[1] == "binary_big_endian") {
    header->encoding = PlyEncoding::kBinaryBigEndian;
  } else {
    ThrowAtLine(name, line_number,
                "unknown format '" + std::string(tokens[1]) +
                    "' (expected ascii, binary_little_endian or binary_big_endian)");
  }
  if (tokens[2] != "1.0") {
    ThrowAtLine(name, line_number,
                "unsupported PLY version '" + std::string(tokens[2]) + "' (expected 1.0)");
  }
}

// "element <name> <count>": a new element, after the others.
void ParseElementLine(const std::vector<std::string_view>& tokens, const std::string& name,
                      int64_t line_number, PlyHeader* header) {
  if (tokens.size() != 3) ThrowAtLine(name, line_number, "expected 'element <name> <count>'");
  PlyElement element;
  element.name = tokens[1];
  element.line = line_number;
  const char* end = tokens[2].data() + tokens[2].size();
  const auto [ptr, ec] = std::from_chars(tokens[2].data(), end, element.count);
  if (ec != std::errc() || ptr != end) {
    ThrowAtLine(name, line_number,
                "expected a non-negative element count, found '" + std::string(tokens[2]) + "'");
  }
  for (const PlyElement& other : header->elements) {
    if (other.name == element.name) {
      ThrowAtLine(name, line_number, "duplicate element '" + element.name + "'");
    }
  }
  header->elements.push_back(std::move(element));
}

// "property <type> <name>" or "property list <count type> <item type> <name>": a property of
// the latest element.
void ParsePropertyLine(const std::vector<std::string_view>& tokens, const std::string& name,
                       int64_t line_number, PlyHeader* header) {
  if (header->elements.empty()) {
    ThrowAtLine(name, line_number, "property before any element (expected 'element <name> <count>' first)");
  }
  PlyProperty property;
  property.line = line_number;
  if (tokens.size() >= 2 && tokens[1] == "list") {
    if (tokens.size() != 5) {
      ThrowAtLine(name, line_number, "expected 'property list <count type> <item type> <name>'");
    }
    property.is_list = true;
    property.count_type = TypeOrThrow(tokens[2], name, line_number);
    if (!IsIntegerType(property.count_type)) {
      ThrowAtLine(name, line_number,
                  "list count type must be an integer type, found '" + std::string(tokens[2]) + "'");
    }
    property.type = TypeOrThrow(tokens[3], name, line_number);
    property.type_name = tokens[3];
    property.name = tokens[4];
  } else {
    if (tokens.size() != 3) ThrowAtLine(name, line_number, "expected 'property <type> <name>'");
    property.type = TypeOrThrow(tokens[1], name, line_number);
    property.type_name = tokens[1];
    property.name = tokens[2];
  }
  PlyElement& element = header->elements.back();
  for (const PlyProperty& other : element.properties) {
    if (other.name == property.name) {
      ThrowAtLine(name, line_number,
                  "duplicate property '" + property.name + "' in element '" + element.name + "'");
    }
  }
  element.properties.push_back(std::move(property));
}

}  // namespace

PlyHeader ParsePlyHeader(std::string_view data, const std::string& name) {
  PlyHeader header;
  size_t pos = 0;
  std::string_view line;
  int64_t line_number = 1;
  if (!NextLine(data, pos, line) || Tokens(line) != std::vector<std::string_view>{"ply"}) {
    ThrowAtLine(name, 1, "not a PLY file (expected 'ply' on the first line)");
  }
  bool has_format = false;
  for (;;) {
    if (!NextLine(data, pos, line)) ThrowAtLine(name, line_number, "file ends before 'end_header'");
    ++line_number;
    const std::vector<std::string_view> tokens = Tokens(line);
    if (tokens.empty()) continue;
    const std::string_view keyword = tokens[0];
    if (keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      if (tokens.size() != 1) ThrowAtLine(name, line_number, "expected 'end_header' alone on its line");
      break;
    }
    if (keyword == "format") {
      if (has_format) ThrowAtLine(name, line_number, "duplicate 'format' line");
      ParseFormatLine(tokens, name, line_number, &header);
      has_format = true;
      continue;
    }
    if (keyword == "element") {
      ParseElementLine(tokens, name, line_number, &header);
      continue;
    }
    if (keyword == "property") {
      ParsePropertyLine(tokens, name, line_number, &header);
      continue;
    }
    ThrowAtLine(name, line_number,
                "unexpected '" + std::string(keyword) +
                    "' in header (expected format, comment, obj_info, element, property or "
                    "end_header)");
  }
  if (!has_format) ThrowAtLine(name, line_number, "missing 'format' line before 'end_header'");
  header.body_offset = pos;
  header.end_header_line = line_number;
  return header;
}

PlyLayout FindPlyLayout(const PlyHeader& header, const std::string& name) {
  PlyLayout layout;
  const auto find_element = [&](const std::string& element_name) {
    for (size_t i = 0; i < header.elements.size(); ++i) {
      if (header.elements[i].name == element_name) return i;
    }
    ThrowAtLine(name, header.end_header_line,
                "missing " + element_name + " element (expected 'element " + element_name +
                    " <count>')");
  };
  layout.vertex_element = find_element("vertex");
  layout.face_element = find_element("face");

  const PlyElement& vertex = header.elements[layout.vertex_element];
  if (vertex.count > std::numeric_limits<uint32_t>::max()) {
    ThrowAtLine(name, vertex.line,
                "too many vertices: " + std::to_string(vertex.count) + " (at most 4294967295)");
  }
  size_t* coordinates[3] = {&layout.x, &layout.y, &layout.z};
  const char* axis_names[3] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    bool found = false;
    for (size_t i = 0; i < vertex.properties.size(); ++i) {
      const PlyProperty& p = vertex.properties[i];
      if (p.name != axis_names[axis]) continue;
      if (p.is_list) ThrowAtLine(name, p.line, "property '" + p.name + "' must be a scalar, not a list");
      *coordinates[axis] = i;
      found = true;
    }
    if (!found) {
      ThrowAtLine(name, vertex.line,
                  std::string("vertex element has no property '") + axis_names[axis] +
                      "' (expected x, y and z)");
    }
  }

  const PlyElement& face = header.elements[layout.face_element];
  for (size_t i = 0; i < face.properties.size(); ++i) {
    const PlyProperty& p = face.properties[i];
    if (p.name != "vertex_indices" && p.name != "vertex_index") continue;
    if (!p.is_list) ThrowAtLine(name, p.line, "property '" + p.name + "' must be a list");
    if (!IsIntegerType(p.type)) {
      ThrowAtLine(name, p.line,
                  "property '" + p.name + "' must list integers, found '" + p.type_name + "'");
    }
    layout.indices = i;
    return layout;
  }
  ThrowAtLine(name, face.line,
              "face element has no list property 'vertex_indices' (or 'vertex_index')");
}

}  // namespace vdtm::mesh_detail
