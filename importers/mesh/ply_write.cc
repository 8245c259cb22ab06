// PLY writer. Coordinates are written as double so that geo-registered scenes survive a round
// trip bit for bit; ASCII uses the shortest representation that parses back to the same double.
#include <bit>
#include <charconv>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <utility>

#include "core/atomic_file.h"
#include "core/error.h"
#include "importers/mesh/mesh_io.h"

namespace vdtm {
namespace {

// Bytes are collected in a buffer and handed to the stream in large blocks.
class BlockWriter {
 public:
  explicit BlockWriter(std::ostream& out) : out_(out) { buffer_.reserve(kBlock + 64); }
  ~BlockWriter() { Flush(); }

  void Append(const char* bytes, size_t n) {
    buffer_.append(bytes, n);
    if (buffer_.size() >= kBlock) Flush();
  }
  void Append(std::string_view text) { Append(text.data(), text.size()); }
  void Flush() {
    out_.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  static constexpr size_t kBlock = 1 << 20;
  std::ostream& out_;
  std::string buffer_;
};

template <typename T>
void AppendBinary(BlockWriter& writer, T value, bool swap) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (swap) {
    for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  }
  writer.Append(bytes, sizeof(T));
}

void AppendNumber(BlockWriter& writer, double value) {
  char text[64];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  VDTM_CHECK(ec == std::errc());
  writer.Append(text, static_cast<size_t>(end - text));
}

void AppendNumber(BlockWriter& writer, uint32_t value) {
  char text[16];
  const auto [end, ec] = std::to_chars(text, text + sizeof text, value);
  VDTM_CHECK(ec == std::errc());
  writer.Append(text, static_cast<size_t>(end - text));
}

}  // namespace

void WritePly(std::ostream& out, const TriangleMesh& mesh, PlyEncoding encoding) {
  const size_t vertex_count = mesh.vertices.size();
  for (const std::array<uint32_t, 3>& face : mesh.faces) {
    VDTM_CHECK_MSG(face[0] < vertex_count && face[1] < vertex_count && face[2] < vertex_count,
                   "WritePly: face index out of range");
  }
  // `int` indices are what most tools expect; only meshes beyond 2^31 vertices need `uint`.
  const bool signed_indices = vertex_count <= static_cast<size_t>(std::numeric_limits<int32_t>::max());
  BlockWriter writer(out);
  writer.Append("ply\nformat ");
  writer.Append(encoding == PlyEncoding::kAscii                ? "ascii"
                : encoding == PlyEncoding::kBinaryLittleEndian ? "binary_little_endian"
                                                               : "binary_big_endian");
  writer.Append(" 1.0\ncomment written by vdtm\nelement vertex ");
  writer.Append(std::to_string(vertex_count));
  writer.Append("\nproperty double x\nproperty double y\nproperty double z\nelement face ");
  writer.Append(std::to_string(mesh.faces.size()));
  writer.Append(signed_indices ? "\nproperty list uchar int vertex_indices\nend_header\n"
                               : "\nproperty list uchar uint vertex_indices\nend_header\n");

  if (encoding == PlyEncoding::kAscii) {
    for (const glm::dvec3& p : mesh.vertices) {
      AppendNumber(writer, p.x);
      writer.Append(" ");
      AppendNumber(writer, p.y);
      writer.Append(" ");
      AppendNumber(writer, p.z);
      writer.Append("\n");
    }
    for (const std::array<uint32_t, 3>& face : mesh.faces) {
      writer.Append("3 ");
      AppendNumber(writer, face[0]);
      writer.Append(" ");
      AppendNumber(writer, face[1]);
      writer.Append(" ");
      AppendNumber(writer, face[2]);
      writer.Append("\n");
    }
    return;
  }

  const bool file_little = encoding == PlyEncoding::kBinaryLittleEndian;
  const bool swap = file_little != (std::endian::native == std::endian::little);
  for (const glm::dvec3& p : mesh.vertices) {
    AppendBinary(writer, p.x, swap);
    AppendBinary(writer, p.y, swap);
    AppendBinary(writer, p.z, swap);
  }
  for (const std::array<uint32_t, 3>& face : mesh.faces) {
    AppendBinary(writer, uint8_t{3}, swap);
    for (uint32_t index : face) AppendBinary(writer, index, swap);
  }
}

void WritePly(const std::filesystem::path& path, const TriangleMesh& mesh, PlyEncoding encoding) {
  WriteFileAtomically(path, [&](std::ostream& out) { WritePly(out, mesh, encoding); });
}

}  // namespace vdtm
