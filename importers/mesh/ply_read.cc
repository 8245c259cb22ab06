// PLY reader (Greg Turk, "The PLY Polygon File Format", 1994): body decoding. The whole file is
// read into memory once; ply_header.cc parses the header, and the body is decoded straight from
// that buffer, so neither encoding pays per-value stream or virtual-call costs. Every element
// count is checked against the bytes left in the file before anything is allocated for it.
// Polygons become triangle fans.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <string_view>
#include <type_traits>
#include <vector>

#include "core/error.h"
#include "importers/mesh/mesh_io.h"
#include "importers/mesh/mesh_io_detail.h"
#include "importers/mesh/ply_header.h"
#include "importers/mesh/text_scan.h"

namespace vdtm {
namespace {

using mesh_detail::IsBlank;
using mesh_detail::NextLine;
using mesh_detail::NextToken;
using mesh_detail::ParseDouble;
using mesh_detail::ParseInt;
using mesh_detail::PlyElement;
using mesh_detail::PlyHeader;
using mesh_detail::PlyLayout;
using mesh_detail::PlyProperty;
using mesh_detail::PlyType;
using mesh_detail::ThrowAtLine;
using mesh_detail::TypeSize;

[[noreturn]] void ThrowAtByte(const std::string& name, size_t offset, const std::string& message) {
  throw InputError(InputLocation{name, -1, static_cast<int64_t>(offset)}, message);
}

// "vertex 3", "face 0", "'edge' element 7": records are 0-based, as PLY face indices are.
std::string RecordName(const PlyElement& element, uint64_t index) {
  const std::string number = std::to_string(index);
  if (element.name == "vertex" || element.name == "face") return element.name + " " + number;
  return "'" + element.name + "' element " + number;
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

// Fan triangulation of a convex (or at least star-shaped from its first corner) polygon.
void AddFan(const std::vector<uint32_t>& polygon, std::vector<std::array<uint32_t, 3>>& faces) {
  for (size_t k = 1; k + 1 < polygon.size(); ++k) {
    faces.push_back({polygon[0], polygon[k], polygon[k + 1]});
  }
}

std::string NonFiniteMessage(const PlyElement& vertex, uint64_t index) {
  return RecordName(vertex, index) + " has a non-finite coordinate (expected finite x, y and z)";
}

std::string TooFewCornersMessage(const PlyElement& face, uint64_t record, uint64_t corners) {
  return RecordName(face, record) + " has " + std::to_string(corners) +
         " vertices (expected at least 3)";
}

std::string IndexRangeMessage(int64_t index, const PlyElement& face, uint64_t record,
                              uint64_t vertex_count) {
  return "vertex index " + std::to_string(index) + " of " + RecordName(face, record) +
         " is out of range (the file has " + std::to_string(vertex_count) + " vertices)";
}

// ---- Binary body ---------------------------------------------------------------------------

// The unsigned integer of a value's size, to byte-swap it in.
template <typename T>
using BitsOf =
    std::conditional_t<sizeof(T) == 1, uint8_t,
                       std::conditional_t<sizeof(T) == 2, uint16_t,
                                          std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;

inline uint8_t ByteSwap(uint8_t v) { return v; }
inline uint16_t ByteSwap(uint16_t v) { return __builtin_bswap16(v); }
inline uint32_t ByteSwap(uint32_t v) { return __builtin_bswap32(v); }
inline uint64_t ByteSwap(uint64_t v) { return __builtin_bswap64(v); }

template <typename T>
inline T Load(const char* p, bool swap) {
  BitsOf<T> bits;
  std::memcpy(&bits, p, sizeof bits);
  if (swap) bits = ByteSwap(bits);
  return std::bit_cast<T>(bits);
}

// Calls visit(value) with the value at p, loaded as the C++ type of its PLY type.
template <typename Visit>
inline auto VisitValue(const char* p, PlyType type, bool swap, Visit&& visit) {
  switch (type) {
    case PlyType::kInt8: return visit(Load<int8_t>(p, swap));
    case PlyType::kUint8: return visit(Load<uint8_t>(p, swap));
    case PlyType::kInt16: return visit(Load<int16_t>(p, swap));
    case PlyType::kUint16: return visit(Load<uint16_t>(p, swap));
    case PlyType::kInt32: return visit(Load<int32_t>(p, swap));
    case PlyType::kUint32: return visit(Load<uint32_t>(p, swap));
    case PlyType::kFloat32: return visit(Load<float>(p, swap));
    case PlyType::kFloat64: return visit(Load<double>(p, swap));
  }
  return decltype(visit(uint8_t{})){};
}

inline double LoadAsDouble(const char* p, PlyType type, bool swap) {
  return VisitValue(p, type, swap, [](auto value) { return static_cast<double>(value); });
}

// Only for integer types (the header check guarantees it for counts and indices).
inline int64_t LoadAsInt(const char* p, PlyType type, bool swap) {
  return VisitValue(p, type, swap, [](auto value) -> int64_t {
    if constexpr (std::is_floating_point_v<decltype(value)>) {
      VDTM_CHECK_MSG(false, "integer load of a floating-point PLY type");
      return 0;
    } else {
      return value;
    }
  });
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
          ThrowAtByte(name_, start, TooFewCornersMessage(element, r, n));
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
          ThrowAtLine(name_, line_, TooFewCornersMessage(element, r, n));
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
  const std::string data = mesh_detail::ReadAll(in);
  const PlyHeader header = mesh_detail::ParsePlyHeader(data, name);
  const PlyLayout layout = mesh_detail::FindPlyLayout(header, name);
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
  mesh_detail::FinishRead(mesh, polygons, name, report);
  return mesh;
}

}  // namespace vdtm
