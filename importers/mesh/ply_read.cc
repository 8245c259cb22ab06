// PLY reader (Greg Turk, "The PLY Polygon File Format", 1994). The whole file is read into
// memory once; the header is parsed line by line and the body is decoded straight from that
// buffer, so neither encoding pays per-value stream or virtual-call costs. Every element count is
// checked against the bytes left in the file before anything is allocated for it.
#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

#include "core/error.h"
#include "importers/mesh/mesh_io.h"

namespace vdtm {
namespace {

enum class PlyType : uint8_t { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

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

size_t TypeSize(PlyType type) {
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

bool IsIntegerType(PlyType type) { return type != PlyType::kFloat32 && type != PlyType::kFloat64; }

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

// Where the decoder finds what it keeps.
struct PlyLayout {
  size_t vertex_element = 0;
  size_t face_element = 0;
  size_t x = 0, y = 0, z = 0;  // property indices in the vertex element
  size_t indices = 0;          // property index of vertex_indices in the face element
};

[[noreturn]] void ThrowAtLine(const std::string& name, int64_t line, const std::string& message) {
  throw InputError(InputLocation{name, line, -1}, message);
}

[[noreturn]] void ThrowAtByte(const std::string& name, size_t offset, const std::string& message) {
  throw InputError(InputLocation{name, -1, static_cast<int64_t>(offset)}, message);
}

// "vertex 3", "face 0", "'edge' element 7": records are 0-based, as PLY face indices are.
std::string RecordName(const PlyElement& element, uint64_t index) {
  const std::string number = " " + std::to_string(index);
  if (element.name == "vertex" || element.name == "face") return element.name + number;
  return "'" + element.name + "' element" + number;
}

// "12 vertices", "1 face", "3 'edge' elements".
std::string CountOf(const PlyElement& element) {
  const uint64_t n = element.count;
  std::string noun;
  if (element.name == "vertex") {
    noun = n == 1 ? "vertex" : "vertices";
  } else if (element.name == "face") {
    noun = n == 1 ? "face" : "faces";
  } else {
    noun = "'" + element.name + "' element" + (n == 1 ? "" : "s");
  }
  return std::to_string(n) + " " + noun;
}

std::string ReadAll(std::istream& in) {
  std::string data;
  std::streambuf* buffer = in.rdbuf();
  if (buffer == nullptr) return data;
  // Size the buffer once when the stream can tell its length (files, string streams).
  const std::streampos start = buffer->pubseekoff(0, std::ios::cur, std::ios::in);
  const std::streampos end = buffer->pubseekoff(0, std::ios::end, std::ios::in);
  if (start != std::streampos(-1) && end != std::streampos(-1) && end >= start) {
    buffer->pubseekpos(start, std::ios::in);
    data.resize(static_cast<size_t>(end - start));
    data.resize(static_cast<size_t>(buffer->sgetn(data.data(), static_cast<std::streamsize>(data.size()))));
  }
  char chunk[1 << 16];
  for (std::streamsize n; (n = buffer->sgetn(chunk, sizeof chunk)) > 0;) data.append(chunk, n);
  return data;
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The next line of `data` from `pos` without its '\n' (a trailing '\r' stays: blanks are
// skipped by the tokeniser); false at the end of the data.
bool NextLine(std::string_view data, size_t& pos, std::string_view& line) {
  if (pos >= data.size()) return false;
  const size_t end = data.find('\n', pos);
  if (end == std::string_view::npos) {
    line = data.substr(pos);
    pos = data.size();
  } else {
    line = data.substr(pos, end - pos);
    pos = end + 1;
  }
  return true;
}

std::string_view NextToken(std::string_view& rest) {
  size_t begin = 0;
  while (begin < rest.size() && IsBlank(rest[begin])) ++begin;
  size_t end = begin;
  while (end < rest.size() && !IsBlank(rest[end])) ++end;
  const std::string_view token = rest.substr(begin, end - begin);
  rest.remove_prefix(end);
  return token;
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  for (std::string_view token = NextToken(line); !token.empty(); token = NextToken(line)) {
    tokens.push_back(token);
  }
  return tokens;
}

bool ParseDouble(std::string_view token, double* value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  if (ptr != end) return false;
  if (ec == std::errc::result_out_of_range) {
    // Overflow becomes ±inf (rejected later as non-finite), underflow a denormal or zero.
    *value = std::strtod(std::string(token).c_str(), nullptr);
    return true;
  }
  return ec == std::errc();
}

bool ParseInt(std::string_view token, int64_t* value) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end;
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

PlyHeader ParseHeader(std::string_view data, const std::string& name) {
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
      if (tokens.size() != 3) {
        ThrowAtLine(name, line_number,
                    "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      }
      if (tokens[1] == "ascii") {
        header.encoding = PlyEncoding::kAscii;
      } else if (tokens[1] == "binary_little_endian") {
        header.encoding = PlyEncoding::kBinaryLittleEndian;
      } else if (tokens[1] == "binary_big_endian") {
        header.encoding = PlyEncoding::kBinaryBigEndian;
      } else {
        ThrowAtLine(name, line_number,
                    "unknown format '" + std::string(tokens[1]) +
                        "' (expected ascii, binary_little_endian or binary_big_endian)");
      }
      if (tokens[2] != "1.0") {
        ThrowAtLine(name, line_number,
                    "unsupported PLY version '" + std::string(tokens[2]) + "' (expected 1.0)");
      }
      has_format = true;
      continue;
    }
    if (keyword == "element") {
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
      for (const PlyElement& other : header.elements) {
        if (other.name == element.name) {
          ThrowAtLine(name, line_number, "duplicate element '" + element.name + "'");
        }
      }
      header.elements.push_back(std::move(element));
      continue;
    }
    if (keyword == "property") {
      if (header.elements.empty()) {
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
      PlyElement& element = header.elements.back();
      for (const PlyProperty& other : element.properties) {
        if (other.name == property.name) {
          ThrowAtLine(name, line_number,
                      "duplicate property '" + property.name + "' in element '" + element.name + "'");
        }
      }
      element.properties.push_back(std::move(property));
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

PlyLayout FindLayout(const PlyHeader& header, const std::string& name) {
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

// Fan triangulation of a convex (or at least star-shaped from its first corner) polygon.
void AddFan(const std::vector<uint32_t>& polygon, std::vector<std::array<uint32_t, 3>>& faces) {
  for (size_t k = 1; k + 1 < polygon.size(); ++k) {
    faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
  }
}

std::string NonFiniteMessage(const PlyElement& vertex, uint64_t index) {
  return RecordName(vertex, index) + " has a non-finite coordinate (expected finite x, y and z)";
}

std::string IndexRangeMessage(int64_t index, const PlyElement& face, uint64_t record,
                              uint64_t vertex_count) {
  return "vertex index " + std::to_string(index) + " of " + RecordName(face, record) +
         " is out of range (the file has " + std::to_string(vertex_count) + " vertices)";
}

// ---- Binary body ---------------------------------------------------------------------------

template <size_t kBytes>
struct UintOfSize;
template <>
struct UintOfSize<1> {
  using Type = uint8_t;
};
template <>
struct UintOfSize<2> {
  using Type = uint16_t;
};
template <>
struct UintOfSize<4> {
  using Type = uint32_t;
};
template <>
struct UintOfSize<8> {
  using Type = uint64_t;
};

inline uint8_t ByteSwap(uint8_t v) { return v; }
inline uint16_t ByteSwap(uint16_t v) { return __builtin_bswap16(v); }
inline uint32_t ByteSwap(uint32_t v) { return __builtin_bswap32(v); }
inline uint64_t ByteSwap(uint64_t v) { return __builtin_bswap64(v); }

template <typename T>
inline T Load(const char* p, bool swap) {
  typename UintOfSize<sizeof(T)>::Type bits;
  std::memcpy(&bits, p, sizeof bits);
  if (swap) bits = ByteSwap(bits);
  return std::bit_cast<T>(bits);
}

inline double LoadAsDouble(const char* p, PlyType type, bool swap) {
  switch (type) {
    case PlyType::kInt8: return Load<int8_t>(p, swap);
    case PlyType::kUint8: return Load<uint8_t>(p, swap);
    case PlyType::kInt16: return Load<int16_t>(p, swap);
    case PlyType::kUint16: return Load<uint16_t>(p, swap);
    case PlyType::kInt32: return Load<int32_t>(p, swap);
    case PlyType::kUint32: return Load<uint32_t>(p, swap);
    case PlyType::kFloat32: return Load<float>(p, swap);
    case PlyType::kFloat64: return Load<double>(p, swap);
  }
  return 0.0;
}

// Only for integer types (the header check guarantees it for counts and indices).
inline int64_t LoadAsInt(const char* p, PlyType type, bool swap) {
  switch (type) {
    case PlyType::kInt8: return Load<int8_t>(p, swap);
    case PlyType::kUint8: return Load<uint8_t>(p, swap);
    case PlyType::kInt16: return Load<int16_t>(p, swap);
    case PlyType::kUint16: return Load<uint16_t>(p, swap);
    case PlyType::kInt32: return Load<int32_t>(p, swap);
    case PlyType::kUint32: return Load<uint32_t>(p, swap);
    case PlyType::kFloat32:
    case PlyType::kFloat64: break;
  }
  VDTM_CHECK_MSG(false, "integer load of a floating-point PLY type");
  return 0;
}

class BinaryBody {
 public:
  BinaryBody(std::string_view data, size_t offset, bool swap, const std::string& name)
      : data_(data.data()), size_(data.size()), pos_(offset), swap_(swap), name_(name) {}

  void Skip(const PlyElement& element) {
    CheckRoom(element);
    if (!element.HasLists()) {
      pos_ += element.count * element.MinBinarySize();  // bounded by CheckRoom
      return;
    }
    for (uint64_t r = 0; r < element.count; ++r) {
      const size_t start = pos_;
      for (const PlyProperty& p : element.properties) {
        if (!p.is_list) {
          Advance(TypeSize(p.type), element, start);
          continue;
        }
        const uint64_t n = ListLength(p, element, r, start);
        AdvanceItems(n, TypeSize(p.type), element, start);
      }
    }
  }

  void ReadVertices(const PlyElement& element, const PlyLayout& layout, TriangleMesh& mesh) {
    CheckRoom(element);
    mesh.vertices.resize(element.count);  // bounded by the file size through CheckRoom
    const PlyType tx = element.properties[layout.x].type;
    const PlyType ty = element.properties[layout.y].type;
    const PlyType tz = element.properties[layout.z].type;
    if (!element.HasLists()) {
      // Fixed-size records: the common case, read with precomputed offsets.
      size_t offsets[3] = {0, 0, 0};
      size_t offset = 0;
      for (size_t i = 0; i < element.properties.size(); ++i) {
        if (i == layout.x) offsets[0] = offset;
        if (i == layout.y) offsets[1] = offset;
        if (i == layout.z) offsets[2] = offset;
        offset += TypeSize(element.properties[i].type);
      }
      const size_t stride = offset;
      for (uint64_t i = 0; i < element.count; ++i) {
        const char* record = data_ + pos_ + i * stride;
        const glm::dvec3 p(LoadAsDouble(record + offsets[0], tx, swap_),
                           LoadAsDouble(record + offsets[1], ty, swap_),
                           LoadAsDouble(record + offsets[2], tz, swap_));
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
          ThrowAtByte(name_, pos_ + i * stride, NonFiniteMessage(element, i));
        }
        mesh.vertices[i] = p;
      }
      pos_ += element.count * stride;
      return;
    }
    for (uint64_t r = 0; r < element.count; ++r) {
      const size_t start = pos_;
      glm::dvec3 p(0.0);
      for (size_t i = 0; i < element.properties.size(); ++i) {
        const PlyProperty& property = element.properties[i];
        if (property.is_list) {
          const uint64_t n = ListLength(property, element, r, start);
          AdvanceItems(n, TypeSize(property.type), element, start);
          continue;
        }
        const size_t size = TypeSize(property.type);
        if (size_ - pos_ < size) ThrowTruncated(element, start);
        if (i == layout.x) p.x = LoadAsDouble(data_ + pos_, property.type, swap_);
        if (i == layout.y) p.y = LoadAsDouble(data_ + pos_, property.type, swap_);
        if (i == layout.z) p.z = LoadAsDouble(data_ + pos_, property.type, swap_);
        pos_ += size;
      }
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        ThrowAtByte(name_, start, NonFiniteMessage(element, r));
      }
      mesh.vertices[r] = p;
    }
  }

  void ReadFaces(const PlyElement& element, const PlyLayout& layout, uint64_t vertex_count,
                 TriangleMesh& mesh, size_t* polygons) {
    CheckRoom(element);
    const PlyProperty& index_property = element.properties[layout.indices];
    const size_t index_size = TypeSize(index_property.type);
    // Reserve only when the file can hold that many valid (>= 3 corner) faces.
    const size_t min_valid = element.MinBinarySize() + 3 * index_size;
    if (element.count <= (size_ - pos_) / min_valid) mesh.faces.reserve(element.count);
    std::vector<uint32_t> polygon;
    for (uint64_t r = 0; r < element.count; ++r) {
      const size_t start = pos_;
      for (size_t i = 0; i < element.properties.size(); ++i) {
        const PlyProperty& p = element.properties[i];
        if (!p.is_list) {
          Advance(TypeSize(p.type), element, start);
          continue;
        }
        const uint64_t n = ListLength(p, element, r, start);
        if (i != layout.indices) {
          AdvanceItems(n, TypeSize(p.type), element, start);
          continue;
        }
        if (n > (size_ - pos_) / index_size) ThrowTruncated(element, start);
        if (n < 3) {
          ThrowAtByte(name_, start,
                      RecordName(element, r) + " has " + std::to_string(n) +
                          " vertices (expected at least 3)");
        }
        polygon.clear();
        for (uint64_t k = 0; k < n; ++k) {
          const int64_t index = LoadAsInt(data_ + pos_, index_property.type, swap_);
          if (index < 0 || static_cast<uint64_t>(index) >= vertex_count) {
            ThrowAtByte(name_, pos_, IndexRangeMessage(index, element, r, vertex_count));
          }
          polygon.push_back(static_cast<uint32_t>(index));
          pos_ += index_size;
        }
        AddFan(polygon, mesh.faces);
      }
      ++*polygons;
    }
  }

  void ExpectEnd(const PlyElement& last) const {
    if (pos_ == size_) return;
    ThrowAtByte(name_, pos_,
                "expected end of file after " + CountOf(last) + ", found " +
                    std::to_string(size_ - pos_) + " more bytes");
  }

 private:
  [[noreturn]] void ThrowTruncated(const PlyElement& element, size_t record_start) const {
    ThrowAtByte(name_, record_start,
                "expected " + CountOf(element) + ", file ends at byte " + std::to_string(size_));
  }

  // Counts that claim more records than the remaining bytes can hold fail here, before any
  // allocation sized by them.
  void CheckRoom(const PlyElement& element) const {
    const size_t min_size = element.MinBinarySize();
    if (min_size > 0 && element.count > (size_ - pos_) / min_size) ThrowTruncated(element, pos_);
  }

  void Advance(size_t bytes, const PlyElement& element, size_t record_start) {
    if (size_ - pos_ < bytes) ThrowTruncated(element, record_start);
    pos_ += bytes;
  }

  void AdvanceItems(uint64_t n, size_t item_size, const PlyElement& element, size_t record_start) {
    if (n > (size_ - pos_) / item_size) ThrowTruncated(element, record_start);
    pos_ += n * item_size;
  }

  uint64_t ListLength(const PlyProperty& p, const PlyElement& element, uint64_t record,
                      size_t record_start) {
    const size_t count_size = TypeSize(p.count_type);
    if (size_ - pos_ < count_size) ThrowTruncated(element, record_start);
    const int64_t n = LoadAsInt(data_ + pos_, p.count_type, swap_);
    if (n < 0) {
      ThrowAtByte(name_, pos_,
                  "negative length " + std::to_string(n) + " of list '" + p.name + "' in " +
                      RecordName(element, record) + " (expected a length >= 0)");
    }
    pos_ += count_size;
    return static_cast<uint64_t>(n);
  }

  const char* data_;
  size_t size_;
  size_t pos_;
  bool swap_;
  const std::string& name_;
};

// ---- ASCII body: one record per line -------------------------------------------------------

class AsciiBody {
 public:
  AsciiBody(std::string_view data, size_t offset, int64_t line, const std::string& name)
      : data_(data), pos_(offset), line_(line), name_(name) {}

  void Skip(const PlyElement& element) {
    ForEachRecord(element, [&](uint64_t r, std::string_view rest) {
      for (const PlyProperty& p : element.properties) {
        if (!p.is_list) {
          Value(rest, p, element, r);
          continue;
        }
        SkipItems(ListLength(rest, p, element, r), rest, p, element, r);
      }
      return rest;
    });
  }

  void ReadVertices(const PlyElement& element, const PlyLayout& layout, TriangleMesh& mesh) {
    CheckRoom(element);
    mesh.vertices.resize(element.count);  // bounded by the file size through CheckRoom
    ForEachRecord(element, [&](uint64_t r, std::string_view rest) {
      glm::dvec3 p(0.0);
      for (size_t i = 0; i < element.properties.size(); ++i) {
        const PlyProperty& property = element.properties[i];
        if (property.is_list) {
          SkipItems(ListLength(rest, property, element, r), rest, property, element, r);
          continue;
        }
        const std::string_view token = Value(rest, property, element, r);
        if (i != layout.x && i != layout.y && i != layout.z) continue;
        double value = 0.0;
        if (!ParseDouble(token, &value)) {
          ThrowAtLine(name_, line_,
                      "expected a number for property '" + property.name + "' of " +
                          RecordName(element, r) + ", found '" + std::string(token) + "'");
        }
        (i == layout.x ? p.x : i == layout.y ? p.y : p.z) = value;
      }
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        ThrowAtLine(name_, line_, NonFiniteMessage(element, r));
      }
      mesh.vertices[r] = p;
      return rest;
    });
  }

  void ReadFaces(const PlyElement& element, const PlyLayout& layout, uint64_t vertex_count,
                 TriangleMesh& mesh, size_t* polygons) {
    std::vector<uint32_t> polygon;
    ForEachRecord(element, [&](uint64_t r, std::string_view rest) {
      for (size_t i = 0; i < element.properties.size(); ++i) {
        const PlyProperty& p = element.properties[i];
        if (!p.is_list) {
          Value(rest, p, element, r);
          continue;
        }
        const uint64_t n = ListLength(rest, p, element, r);
        if (i != layout.indices) {
          SkipItems(n, rest, p, element, r);
          continue;
        }
        if (n < 3) {
          ThrowAtLine(name_, line_,
                      RecordName(element, r) + " has " + std::to_string(n) +
                          " vertices (expected at least 3)");
        }
        polygon.clear();
        for (uint64_t k = 0; k < n; ++k) {
          const std::string_view token = NextToken(rest);
          if (token.empty()) {
            ThrowAtLine(name_, line_,
                        "expected " + std::to_string(n) + " vertex indices for " +
                            RecordName(element, r) + ", found " + std::to_string(k));
          }
          int64_t index = 0;
          if (!ParseInt(token, &index)) {
            ThrowAtLine(name_, line_,
                        "expected an integer vertex index for " + RecordName(element, r) +
                            ", found '" + std::string(token) + "'");
          }
          if (index < 0 || static_cast<uint64_t>(index) >= vertex_count) {
            ThrowAtLine(name_, line_, IndexRangeMessage(index, element, r, vertex_count));
          }
          polygon.push_back(static_cast<uint32_t>(index));
        }
        AddFan(polygon, mesh.faces);
      }
      ++*polygons;
      return rest;
    });
  }

  void ExpectEnd(const PlyElement& last) {
    std::string_view line;
    if (!NextRecordLine(line)) return;
    ThrowAtLine(name_, line_,
                "expected end of file after " + CountOf(last) + ", found '" +
                    std::string(NextToken(line)) + "'");
  }

 private:
  // Calls parse(record index, line) for each record line; parse returns what it left unread.
  template <typename Parse>
  void ForEachRecord(const PlyElement& element, Parse&& parse) {
    // An element without properties has empty records; they occupy no line.
    if (element.properties.empty()) return;
    CheckRoom(element);
    for (uint64_t r = 0; r < element.count; ++r) {
      std::string_view line;
      if (!NextRecordLine(line)) ThrowTruncated(element, line_);
      std::string_view rest = parse(r, line);
      const std::string_view extra = NextToken(rest);
      if (!extra.empty()) {
        ThrowAtLine(name_, line_,
                    "unexpected '" + std::string(extra) + "' after the last property of " +
                        RecordName(element, r) + " (expected end of line)");
      }
    }
  }

  bool NextRecordLine(std::string_view& line) {
    while (NextLine(data_, pos_, line)) {
      ++line_;
      for (char c : line) {
        if (!IsBlank(c)) return true;
      }
    }
    return false;
  }

  [[noreturn]] void ThrowTruncated(const PlyElement& element, int64_t last_line) const {
    ThrowAtLine(name_, last_line,
                "expected " + CountOf(element) + ", file ends at line " + std::to_string(last_line));
  }

  // Each of a record's P properties takes at least one character and one separator, so P
  // properties need 2P bytes per record (the last line may lack its newline).
  void CheckRoom(const PlyElement& element) const {
    const uint64_t min_size = 2 * static_cast<uint64_t>(element.properties.size());
    if (min_size == 0 || element.count <= (data_.size() - pos_ + 1) / min_size) return;
    const std::string_view rest = data_.substr(pos_);
    int64_t lines = line_ + static_cast<int64_t>(std::count(rest.begin(), rest.end(), '\n'));
    if (!rest.empty() && rest.back() != '\n') ++lines;
    ThrowTruncated(element, lines);
  }

  std::string_view Value(std::string_view& rest, const PlyProperty& p, const PlyElement& element,
                         uint64_t record) const {
    const std::string_view token = NextToken(rest);
    if (token.empty()) {
      ThrowAtLine(name_, line_,
                  "expected a value for property '" + p.name + "' of " + RecordName(element, record));
    }
    return token;
  }

  uint64_t ListLength(std::string_view& rest, const PlyProperty& p, const PlyElement& element,
                      uint64_t record) const {
    const std::string_view token = NextToken(rest);
    int64_t n = 0;
    if (token.empty() || !ParseInt(token, &n) || n < 0) {
      ThrowAtLine(name_, line_,
                  "expected a list length >= 0 for property '" + p.name + "' of " +
                      RecordName(element, record) +
                      (token.empty() ? std::string(", line ends") : ", found '" + std::string(token) + "'"));
    }
    return static_cast<uint64_t>(n);
  }

  void SkipItems(uint64_t n, std::string_view& rest, const PlyProperty& p,
                 const PlyElement& element, uint64_t record) const {
    for (uint64_t k = 0; k < n; ++k) {
      if (NextToken(rest).empty()) {
        ThrowAtLine(name_, line_,
                    "expected " + std::to_string(n) + " values in list '" + p.name + "' of " +
                        RecordName(element, record) + ", found " + std::to_string(k));
      }
    }
  }

  std::string_view data_;
  size_t pos_;
  int64_t line_;  // number of the line last returned by NextRecordLine
  const std::string& name_;
};

template <typename Body>
void DecodeBody(Body& body, const PlyHeader& header, const PlyLayout& layout, TriangleMesh& mesh,
                size_t* polygons) {
  const uint64_t vertex_count = header.elements[layout.vertex_element].count;
  for (size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    if (e == layout.vertex_element) {
      body.ReadVertices(element, layout, mesh);
    } else if (e == layout.face_element) {
      body.ReadFaces(element, layout, vertex_count, mesh, polygons);
    } else {
      body.Skip(element);
    }
  }
  body.ExpectEnd(header.elements.back());
}

}  // namespace

TriangleMesh ReadPly(std::istream& in, const std::string& name, MeshReadReport* report) {
  const std::string data = ReadAll(in);
  const PlyHeader header = ParseHeader(data, name);
  const PlyLayout layout = FindLayout(header, name);
  TriangleMesh mesh;
  size_t polygons = 0;
  if (header.encoding == PlyEncoding::kAscii) {
    AsciiBody body(data, header.body_offset, header.end_header_line, name);
    DecodeBody(body, header, layout, mesh, &polygons);
  } else {
    const bool file_little = header.encoding == PlyEncoding::kBinaryLittleEndian;
    const bool host_little = std::endian::native == std::endian::little;
    BinaryBody body(data, header.body_offset, file_little != host_little, name);
    DecodeBody(body, header, layout, mesh, &polygons);
  }
  const size_t dropped = DropDegenerateFaces(mesh);
  if (mesh.faces.empty()) {
    throw InputError(name, dropped == 0 ? std::string("mesh has no faces")
                                        : "mesh has no faces (all " + std::to_string(dropped) +
                                              " triangles are degenerate)");
  }
  if (report != nullptr) {
    report->polygons = polygons;
    report->triangles = mesh.faces.size();
    report->degenerate_dropped = dropped;
  }
  return mesh;
}

}  // namespace vdtm
