#include "importers/mesh/mesh_io.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

using Face = std::array<uint32_t, 3>;

// A seeded mesh with geo-registered-sized coordinates, so that any loss of precision in a
// round trip shows.
TriangleMesh RandomMesh(uint64_t seed, size_t vertex_count, size_t face_count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> coordinate(-50.0, 50.0);
  std::uniform_int_distribution<uint32_t> index(0, static_cast<uint32_t>(vertex_count - 1));
  TriangleMesh mesh;
  const glm::dvec3 offset(512345.678, 5412345.123, 231.5);
  for (size_t i = 0; i < vertex_count; ++i) {
    mesh.vertices.push_back(offset + glm::dvec3(coordinate(rng), coordinate(rng), coordinate(rng)));
  }
  while (mesh.faces.size() < face_count) {
    const Face face{index(rng), index(rng), index(rng)};
    if (!IsDegenerateFace(mesh, face)) mesh.faces.push_back(face);
  }
  return mesh;
}

TriangleMesh ReadPlyText(const std::string& bytes, MeshReadReport* report = nullptr) {
  std::istringstream in(bytes);
  return ReadPly(in, "test.ply", report);
}

TriangleMesh ReadObjText(const std::string& text, MeshReadReport* report = nullptr) {
  std::istringstream in(text);
  return ReadObj(in, "test.obj", report);
}

// The full what() of the InputError that `read` throws, or a note that it threw none.
std::string ErrorOf(const std::function<void()>& read) {
  try {
    read();
  } catch (const InputError& error) {
    return error.what();
  }
  return "(no InputError)";
}

std::string PlyError(const std::string& bytes) {
  return ErrorOf([&] { ReadPlyText(bytes); });
}

std::string ObjError(const std::string& text) {
  return ErrorOf([&] { ReadObjText(text); });
}

// Little helper for hand-built binary bodies.
class Bytes {
 public:
  explicit Bytes(bool big_endian) : big_endian_(big_endian) {}
  template <typename T>
  Bytes& Put(T value) {
    char bytes[sizeof(T)];
    std::memcpy(bytes, &value, sizeof(T));
    if (big_endian_) std::reverse(bytes, bytes + sizeof(T));
    data_.append(bytes, sizeof(T));
    return *this;
  }
  const std::string& data() const { return data_; }

 private:
  bool big_endian_;
  std::string data_;
};

const char kTriangleHeaderAscii[] =
    "ply\n"
    "format ascii 1.0\n"
    "element vertex 3\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "element face 1\n"
    "property list uchar int vertex_indices\n"
    "end_header\n";  // the body starts on line 10

std::string BinaryTriangleHeader(const std::string& format, int64_t vertices = 3,
                                 int64_t faces = 1) {
  return "ply\nformat " + format + " 1.0\nelement vertex " + std::to_string(vertices) +
         "\nproperty double x\nproperty double y\nproperty double z\nelement face " +
         std::to_string(faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
}

void ExpectSameMesh(const TriangleMesh& expected, const TriangleMesh& actual) {
  ASSERT_EQ(expected.vertices.size(), actual.vertices.size());
  ASSERT_EQ(expected.faces.size(), actual.faces.size());
  for (size_t i = 0; i < expected.vertices.size(); ++i) {
    ASSERT_EQ(expected.vertices[i], actual.vertices[i]) << "vertex " << i;
  }
  EXPECT_EQ(expected.faces, actual.faces);
}

// ---- Geometry helpers ----------------------------------------------------------------------

TEST(Mesh, BoundingBox) {
  TriangleMesh mesh;
  EXPECT_TRUE(ComputeBoundingBox(mesh).empty);
  EXPECT_EQ(ComputeBoundingBox(mesh).Diagonal(), 0.0);
  mesh.vertices = {{1, 2, 3}, {-1, 5, 3}, {0, 0, 9}};
  const BoundingBox box = ComputeBoundingBox(mesh);
  EXPECT_FALSE(box.empty);
  EXPECT_EQ(box.min, glm::dvec3(-1, 0, 3));
  EXPECT_EQ(box.max, glm::dvec3(1, 5, 9));
  EXPECT_DOUBLE_EQ(box.Diagonal(), std::sqrt(4.0 + 25.0 + 36.0));
}

TEST(Mesh, DegenerateFacesAreScaleFree) {
  for (double scale : {1e-6, 1.0, 1e6}) {
    TriangleMesh mesh;
    mesh.vertices = {{0, 0, 0},
                     scale * glm::dvec3(1, 0, 0),
                     scale * glm::dvec3(0, 1, 0),
                     scale * glm::dvec3(2, 0, 0),
                     scale * glm::dvec3(1, 1e-13, 0),
                     scale * glm::dvec3(1, 1e-5, 0)};
    EXPECT_FALSE(IsDegenerateFace(mesh, {0, 1, 2})) << scale;
    EXPECT_TRUE(IsDegenerateFace(mesh, {0, 1, 3})) << scale;   // collinear
    EXPECT_TRUE(IsDegenerateFace(mesh, {0, 0, 2})) << scale;   // repeated index
    EXPECT_TRUE(IsDegenerateFace(mesh, {0, 3, 4})) << scale;   // area / edge^2 = 2.5e-14
    EXPECT_FALSE(IsDegenerateFace(mesh, {0, 3, 5})) << scale;  // area / edge^2 = 2.5e-6
  }
}

TEST(Mesh, SmallTrianglesFarFromTheOriginAreKept) {
  TriangleMesh mesh;
  const glm::dvec3 far(512345.5, 5412345.25, 231.0);
  mesh.vertices = {far, far + glm::dvec3(0.01, 0, 0), far + glm::dvec3(0, 0.01, 0)};
  EXPECT_FALSE(IsDegenerateFace(mesh, {0, 1, 2}));
}

// ---- PLY round trips -----------------------------------------------------------------------

class PlyRoundTrip : public testing::TestWithParam<PlyEncoding> {};

TEST_P(PlyRoundTrip, IsExact) {
  const TriangleMesh mesh = RandomMesh(7, 300, 500);
  std::stringstream stream;
  WritePly(stream, mesh, GetParam());
  MeshReadReport report;
  const TriangleMesh read = ReadPly(stream, "round_trip.ply", &report);
  ExpectSameMesh(mesh, read);
  EXPECT_EQ(report.polygons, 500u);
  EXPECT_EQ(report.triangles, 500u);
  EXPECT_EQ(report.degenerate_dropped, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, PlyRoundTrip,
                         testing::Values(PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian,
                                         PlyEncoding::kBinaryBigEndian));

TEST(PlyWrite, AtomicPathOverloadRoundTrips) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("vdtm_mesh_io_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  const std::filesystem::path path = folder / "proxy.PLY";
  const TriangleMesh mesh = RandomMesh(11, 50, 80);
  WritePly(path, mesh);
  // Only the destination remains: the temporary was renamed, not copied.
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) files.push_back(entry.path());
  EXPECT_EQ(files, std::vector<std::filesystem::path>{path});
  ExpectSameMesh(mesh, ReadMesh(path));
  // Overwriting an existing file works the same way.
  const TriangleMesh other = RandomMesh(12, 20, 10);
  WritePly(path, other, PlyEncoding::kAscii);
  ExpectSameMesh(other, ReadMesh(path));
  std::filesystem::remove_all(folder);
}

TEST(ReadMesh, RejectsUnknownExtensionAndMissingFile) {
  EXPECT_EQ(ErrorOf([] { ReadMesh("/nonexistent/proxy.stl"); }),
            "/nonexistent/proxy.stl: unknown mesh format '.stl' (expected .ply or .obj)");
  EXPECT_EQ(ErrorOf([] { ReadMesh("/nonexistent/proxy.obj"); }),
            "/nonexistent/proxy.obj: cannot open mesh file");
}

// ---- PLY layouts ---------------------------------------------------------------------------

// Writes three vertices with properties x (float), y (double), z (short) and nx (uchar) in the
// given order, in each encoding, and checks the coordinates come back in the right slots.
TEST(PlyRead, VertexPropertiesInAnyOrderAndType) {
  std::vector<std::string> order = {"nx", "x", "y", "z"};
  const glm::dvec3 expected[3] = {{0.5, -1.25, 7}, {2.75, 1e10, -3}, {-8, 0.125, 300}};
  int permutations = 0;
  do {
    for (PlyEncoding encoding : {PlyEncoding::kAscii, PlyEncoding::kBinaryLittleEndian,
                                 PlyEncoding::kBinaryBigEndian}) {
      std::string text = "ply\nformat ";
      text += encoding == PlyEncoding::kAscii                ? "ascii"
              : encoding == PlyEncoding::kBinaryLittleEndian ? "binary_little_endian"
                                                             : "binary_big_endian";
      text += " 1.0\ncomment permuted\nobj_info test\nelement vertex 3\n";
      for (const std::string& name : order) {
        const char* type = name == "x" ? "float32" : name == "y" ? "double" : name == "z" ? "short" : "uchar";
        text += "property " + std::string(type) + " " + name + "\n";
      }
      text += "element face 1\nproperty list uint8 uint16 vertex_index\nend_header\n";
      Bytes body(encoding == PlyEncoding::kBinaryBigEndian);
      std::ostringstream ascii;
      ascii.precision(17);
      for (const glm::dvec3& p : expected) {
        for (const std::string& name : order) {
          if (name == "x") {
            body.Put(static_cast<float>(p.x));
            ascii << p.x << " ";
          } else if (name == "y") {
            body.Put(p.y);
            ascii << p.y << " ";
          } else if (name == "z") {
            body.Put(static_cast<int16_t>(p.z));
            ascii << p.z << " ";
          } else {
            body.Put(uint8_t{200});
            ascii << "200 ";
          }
        }
        ascii << "\n";
      }
      if (encoding == PlyEncoding::kAscii) text += ascii.str();
      body.Put(uint8_t{3}).Put(uint16_t{0}).Put(uint16_t{1}).Put(uint16_t{2});
      if (encoding == PlyEncoding::kAscii) {
        text += "3 0 1 2\n";
      } else {
        text += body.data();
      }
      const TriangleMesh mesh = ReadPlyText(text);
      ASSERT_EQ(mesh.vertices.size(), 3u);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(mesh.vertices[i], expected[i]) << text;
      EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}}));
    }
    ++permutations;
  } while (std::next_permutation(order.begin(), order.end()));
  EXPECT_EQ(permutations, 24);
}

TEST(PlyRead, BigEndianFloatWithShortCounts) {
  Bytes body(true);
  const float coordinates[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  for (const auto& p : coordinates) body.Put(p[0]).Put(p[1]).Put(p[2]);
  body.Put(uint16_t{4}).Put(uint32_t{0}).Put(uint32_t{1}).Put(uint32_t{2}).Put(uint32_t{3});
  const std::string text =
      "ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list ushort uint vertex_indices\nend_header\n" +
      body.data();
  MeshReadReport report;
  const TriangleMesh mesh = ReadPlyText(text, &report);
  EXPECT_EQ(mesh.vertices[2], glm::dvec3(1, 1, 0));
  EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}, {0, 2, 3}}));
  EXPECT_EQ(report.polygons, 1u);
  EXPECT_EQ(report.triangles, 2u);
}

// Unknown elements (before, between and after vertex and face, with scalar and list
// properties) and unknown face properties are skipped in every encoding.
TEST(PlyRead, SkipsOtherElementsAndProperties) {
  const std::string header_middle =
      " 1.0\n"
      "element material 2\n"
      "property list uchar float coefficients\n"
      "property int id\n"
      "element vertex 3\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property list int uchar tags\n"
      "element edge 2\n"
      "property int vertex1\n"
      "property int vertex2\n"
      "element face 1\n"
      "property uchar red\n"
      "property list uchar float texcoord\n"
      "property list uchar int vertex_indices\n"
      "property list uchar int more\n"
      "element camera 1\n"
      "property list short double pose\n"
      "end_header\n";
  const std::string ascii_body =
      "3 0.5 0.25 1 7\n"
      "0 9\n"
      "0 0 0 2 5 6\n"
      "1 0 0 0\n"
      "0 1 0 1 9\n"
      "0 1\n"
      "1 2\n"
      "255 6 0 0 1 0 0 1 3 0 1 2 1 7\n"
      "2 1.5 2.5\n";
  for (bool big : {false, true}) {
    Bytes b(big);
    b.Put(uint8_t{3}).Put(0.5f).Put(0.25f).Put(1.0f).Put(int32_t{7});
    b.Put(uint8_t{0}).Put(int32_t{9});
    b.Put(0.0f).Put(0.0f).Put(0.0f).Put(int32_t{2}).Put(uint8_t{5}).Put(uint8_t{6});
    b.Put(1.0f).Put(0.0f).Put(0.0f).Put(int32_t{0});
    b.Put(0.0f).Put(1.0f).Put(0.0f).Put(int32_t{1}).Put(uint8_t{9});
    b.Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{1}).Put(int32_t{2});
    b.Put(uint8_t{255}).Put(uint8_t{6});
    for (float t : {0.f, 0.f, 1.f, 0.f, 0.f, 1.f}) b.Put(t);
    b.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
    b.Put(uint8_t{1}).Put(int32_t{7});
    b.Put(int16_t{2}).Put(1.5).Put(2.5);
    const std::string format = big ? "binary_big_endian" : "binary_little_endian";
    const TriangleMesh mesh = ReadPlyText("ply\nformat " + format + header_middle + b.data());
    EXPECT_EQ(mesh.vertices, (std::vector<glm::dvec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
    EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}}));
  }
  const TriangleMesh mesh = ReadPlyText("ply\nformat ascii" + header_middle + ascii_body);
  EXPECT_EQ(mesh.vertices, (std::vector<glm::dvec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}));
  EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}}));
}

TEST(PlyRead, FaceElementBeforeVertexElement) {
  const TriangleMesh mesh = ReadPlyText(
      "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar uint vertex_indices\n"
      "element vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
      "3 2 1 0\n0 0 0\n1 0 0\n0 1 0\n");
  EXPECT_EQ(mesh.faces, (std::vector<Face>{{2, 1, 0}}));
}

TEST(PlyRead, PolygonsAreFanTriangulatedAndDegeneratesDropped) {
  const std::string text =
      "ply\r\nformat ascii 1.0\r\nelement vertex 6\r\nproperty float x\r\nproperty float y\r\n"
      "property float z\r\nelement face 3\r\nproperty list uchar int vertex_indices\r\n"
      "end_header\r\n"
      "0 0 0\r\n1 0 0\r\n2 1 0\r\n1 2 0\r\n0 1 0\r\n3 0 0\r\n"
      "5 0 1 2 3 4\r\n"
      "3 0 1 5\r\n"  // collinear: dropped
      "4 4 3 2 2\r\n"
      "\r\n";
  MeshReadReport report;
  const TriangleMesh mesh = ReadPlyText(text, &report);
  EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {4, 3, 2}}));
  EXPECT_EQ(report.polygons, 3u);
  EXPECT_EQ(report.triangles, 4u);
  EXPECT_EQ(report.degenerate_dropped, 2u);  // {0,1,5} and {4,2,2}
}

// ---- PLY errors: one test per malformed case ---------------------------------------------

TEST(PlyErrors, NotAPlyFile) {
  EXPECT_EQ(PlyError("OFF\n3 1 0\n"), "test.ply:1: not a PLY file (expected 'ply' on the first line)");
  EXPECT_EQ(PlyError(""), "test.ply:1: not a PLY file (expected 'ply' on the first line)");
}

TEST(PlyErrors, UnknownFormat) {
  EXPECT_EQ(PlyError("ply\nformat binary_middle_endian 1.0\nend_header\n"),
            "test.ply:2: unknown format 'binary_middle_endian' (expected ascii, "
            "binary_little_endian or binary_big_endian)");
}

TEST(PlyErrors, UnknownPropertyType) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                     "property half y\nend_header\n"),
            "test.ply:5: unknown property type 'half' (expected char, uchar, short, ushort, int, "
            "uint, float, double, int8, uint8, int16, uint16, int32, uint32, float32 or float64)");
}

TEST(PlyErrors, UnexpectedHeaderLine) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\ncomment fine\nelemnt vertex 1\n"),
            "test.ply:4: unexpected 'elemnt' in header (expected format, comment, obj_info, "
            "element, property or end_header)");
}

TEST(PlyErrors, HeaderWithoutEnd) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\n"),
            "test.ply:3: file ends before 'end_header'");
}

TEST(PlyErrors, MalformedElementCount) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"),
            "test.ply:3: expected a non-negative element count, found '-3'");
}

TEST(PlyErrors, MissingFormat) {
  EXPECT_EQ(PlyError("ply\nelement vertex 0\nend_header\n"),
            "test.ply:3: missing 'format' line before 'end_header'");
}

TEST(PlyErrors, FloatListCount) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement face 1\n"
                     "property list float int vertex_indices\nend_header\n"),
            "test.ply:4: list count type must be an integer type, found 'float'");
}

TEST(PlyErrors, NegativeListLengthBinary) {
  std::string header = BinaryTriangleHeader("binary_little_endian");
  header.replace(header.find("list uchar"), 10, "list char");
  Bytes body(false);
  for (double v : {0., 0., 0., 1., 0., 0., 0., 1., 0.}) body.Put(v);
  const size_t face = header.size() + body.data().size();
  body.Put(int8_t{-3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
  EXPECT_EQ(PlyError(header + body.data()),
            "test.ply: byte " + std::to_string(face) +
                ": negative length -3 of list 'vertex_indices' in face 0 (expected a length >= 0)");
}

TEST(PlyErrors, MissingCoordinate) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "element face 0\nproperty list uchar int vertex_indices\nend_header\n"),
            "test.ply:3: vertex element has no property 'z' (expected x, y and z)");
}

TEST(PlyErrors, MissingFaceElement) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nend_header\n0 0 0\n"),
            "test.ply:7: missing face element (expected 'element face <count>')");
}

TEST(PlyErrors, MissingVertexIndices) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar int corners\nend_header\n"),
            "test.ply:7: face element has no list property 'vertex_indices' (or 'vertex_index')");
}

TEST(PlyErrors, FloatVertexIndices) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 1\nproperty list uchar float vertex_indices\n"
                     "end_header\n"),
            "test.ply:8: property 'vertex_indices' must list integers, found 'float'");
}

TEST(PlyErrors, TruncatedBinaryVertices) {
  const std::string header = BinaryTriangleHeader("binary_little_endian");
  Bytes body(false);
  for (int i = 0; i < 6; ++i) body.Put(1.0);  // two of three vertices
  const std::string text = header + body.data();
  EXPECT_EQ(PlyError(text), "test.ply: byte " + std::to_string(header.size()) +
                                ": expected 3 vertices, file ends at byte " +
                                std::to_string(text.size()));
}

TEST(PlyErrors, TruncatedBinaryFaces) {
  const std::string header = BinaryTriangleHeader("binary_big_endian", 3, 2);
  Bytes body(true);
  for (double v : {0., 0., 0., 1., 0., 0., 0., 1., 0.}) body.Put(v);
  body.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
  const size_t second_face = header.size() + body.data().size();
  body.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1});
  const std::string text = header + body.data();
  EXPECT_EQ(PlyError(text), "test.ply: byte " + std::to_string(second_face) +
                                ": expected 2 faces, file ends at byte " + std::to_string(text.size()));
}

// A count the file cannot possibly hold fails before anything is allocated for it.
TEST(PlyErrors, CountLargerThanFile) {
  const std::string vertices = BinaryTriangleHeader("binary_little_endian", 4000000000, 1);
  EXPECT_EQ(PlyError(vertices + std::string(100, '\0')),
            "test.ply: byte " + std::to_string(vertices.size()) +
                ": expected 4000000000 vertices, file ends at byte " +
                std::to_string(vertices.size() + 100));
  std::string faces = "ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\n"
                      "property float y\nproperty float z\nelement face 1000000000000000000\n"
                      "property list uchar int vertex_indices\nend_header\n";
  EXPECT_EQ(PlyError(faces + "abc"), "test.ply: byte " + std::to_string(faces.size()) +
                                         ": expected 1000000000000000000 faces, file ends at byte " +
                                         std::to_string(faces.size() + 3));
  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 2000000000\nproperty float x\n"
                            "property float y\nproperty float z\nelement face 1\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n";
  EXPECT_EQ(PlyError(ascii), "test.ply:11: expected 2000000000 vertices, file ends at line 11");
}

TEST(PlyErrors, TooManyVertices) {
  EXPECT_EQ(PlyError("ply\nformat binary_little_endian 1.0\nelement vertex 5000000000\n"
                     "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                     "property list uchar int vertex_indices\nend_header\n"),
            "test.ply:3: too many vertices: 5000000000 (at most 4294967295)");
}

TEST(PlyErrors, OutOfRangeIndexAscii) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
            "test.ply:13: vertex index 3 of face 0 is out of range (the file has 3 vertices)");
}

TEST(PlyErrors, NegativeIndexAscii) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
            "test.ply:13: vertex index -1 of face 0 is out of range (the file has 3 vertices)");
}

TEST(PlyErrors, OutOfRangeIndexBinary) {
  const std::string header = BinaryTriangleHeader("binary_little_endian");
  Bytes body(false);
  for (double v : {0., 0., 0., 1., 0., 0., 0., 1., 0.}) body.Put(v);
  body.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1});
  const size_t bad = header.size() + body.data().size();
  body.Put(int32_t{17});
  EXPECT_EQ(PlyError(header + body.data()),
            "test.ply: byte " + std::to_string(bad) +
                ": vertex index 17 of face 0 is out of range (the file has 3 vertices)");
}

TEST(PlyErrors, NanVertexAscii) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n"),
            "test.ply:11: vertex 1 has a non-finite coordinate (expected finite x, y and z)");
}

TEST(PlyErrors, InfiniteVertexBinary) {
  const std::string header = BinaryTriangleHeader("binary_big_endian");
  Bytes body(true);
  for (double v : {0., 0., 0., 1., 0., 0., 0., 1.}) body.Put(v);
  body.Put(std::numeric_limits<double>::infinity());
  body.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
  EXPECT_EQ(PlyError(header + body.data()),
            "test.ply: byte " + std::to_string(header.size() + 48) +
                ": vertex 2 has a non-finite coordinate (expected finite x, y and z)");
}

TEST(PlyErrors, MalformedNumberAscii) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0x1 0\n0 1 0\n3 0 1 2\n"),
            "test.ply:11: expected a number for property 'y' of vertex 1, found '0x1'");
}

TEST(PlyErrors, FewerLinesThanDeclared) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n0 1 0\n"),
            "test.ply:12: expected 1 face, file ends at line 12");
}

TEST(PlyErrors, MissingValueOnLine) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n"),
            "test.ply:11: expected a value for property 'z' of vertex 1");
}

TEST(PlyErrors, ExtraValueOnLine) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0 9\n0 1 0\n3 0 1 2\n"),
            "test.ply:11: unexpected '9' after the last property of vertex 1 (expected end of line)");
}

TEST(PlyErrors, ExtraRecordsAscii) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 2 1\n"),
            "test.ply:14: expected end of file after 1 face, found '3'");
}

TEST(PlyErrors, ExtraBytesBinary) {
  const std::string header = BinaryTriangleHeader("binary_little_endian");
  Bytes body(false);
  for (double v : {0., 0., 0., 1., 0., 0., 0., 1., 0.}) body.Put(v);
  body.Put(uint8_t{3}).Put(int32_t{0}).Put(int32_t{1}).Put(int32_t{2});
  const size_t end = header.size() + body.data().size();
  body.Put(int32_t{0});
  EXPECT_EQ(PlyError(header + body.data()),
            "test.ply: byte " + std::to_string(end) +
                ": expected end of file after 1 face, found 4 more bytes");
}

TEST(PlyErrors, FaceWithTwoVertices) {
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
            "test.ply:13: face 0 has 2 vertices (expected at least 3)");
}

TEST(PlyErrors, EmptyMesh) {
  EXPECT_EQ(PlyError("ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                     "property float z\nelement face 0\nproperty list uchar int vertex_indices\n"
                     "end_header\n0 0 0\n1 0 0\n0 1 0\n"),
            "test.ply: mesh has no faces");
  EXPECT_EQ(PlyError(std::string(kTriangleHeaderAscii) + "0 0 0\n1 0 0\n2 0 0\n3 0 1 2\n"),
            "test.ply: mesh has no faces (all 1 triangles are degenerate)");
}

// ---- OBJ -----------------------------------------------------------------------------------

TEST(ObjRead, AllFaceFormsNegativeIndicesAndIgnoredStatements) {
  const std::string text =
      "# exported by hand\r\n"
      "mtllib proxy.mtl\r\n"
      "o building\r\n"
      "v 0 0 0\r\n"
      "v 1 0 0 1.0\r\n"
      "v 1 1 0 0.5 0.5 0.5\r\n"
      "v 0 1 0\r\n"
      "vt 0 0\r\nvt 1 0\r\nvt 1 1\r\n"
      "vn 0 0 1\r\n"
      "g wall\r\nusemtl brick\r\ns off\r\n"
      "f 1/1 2/2 3/3\r\n"
      "f 1//1 3//1 4//1  # trailing comment\r\n"
      "f 1/1/1 2/2/1 3/3/1\r\n"
      "v 5 5 5\r\nv 6 5 5\r\nv 5 6 5\r\n"
      "f -3 -2 -1\r\n"
      "l 1 2\r\n"
      "f 4 3 2 1\r\n";
  MeshReadReport report;
  const TriangleMesh mesh = ReadObjText(text, &report);
  ASSERT_EQ(mesh.vertices.size(), 7u);
  EXPECT_EQ(mesh.vertices[2], glm::dvec3(1, 1, 0));
  EXPECT_EQ(mesh.faces, (std::vector<Face>{
                            {0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {4, 5, 6}, {3, 2, 1}, {3, 1, 0}}));
  EXPECT_EQ(report.polygons, 5u);
  EXPECT_EQ(report.triangles, 6u);
  EXPECT_EQ(report.degenerate_dropped, 0u);
}

TEST(ObjRead, ForwardReferencesAndDegenerates) {
  MeshReadReport report;
  const TriangleMesh mesh =
      ReadObjText("f 1 2 3\nf 1 2 4\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\n", &report);
  EXPECT_EQ(mesh.faces, (std::vector<Face>{{0, 1, 2}}));
  EXPECT_EQ(report.degenerate_dropped, 1u);
}

TEST(ObjRead, MatchesPlyOfTheSameMesh) {
  const TriangleMesh mesh = RandomMesh(3, 40, 60);
  std::ostringstream obj;
  obj.precision(17);
  for (const glm::dvec3& p : mesh.vertices) obj << "v " << p.x << " " << p.y << " " << p.z << "\n";
  for (const Face& f : mesh.faces) obj << "f " << f[0] + 1 << " " << f[1] + 1 << " " << f[2] + 1 << "\n";
  ExpectSameMesh(mesh, ReadObjText(obj.str()));
}

TEST(ObjErrors, BadIndex) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n"),
            "test.obj:4: expected a vertex index (v, v/vt, v//vn or v/vt/vn), found 'x'");
}

TEST(ObjErrors, OutOfRangeIndex) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
            "test.obj:4: vertex index 9 is out of range (the file has 3 vertices)");
}

TEST(ObjErrors, RelativeIndexBeforeFirstVertex) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n"),
            "test.obj:4: relative vertex index -4 is out of range (3 vertices defined so far)");
}

TEST(ObjErrors, ZeroIndex) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n"),
            "test.obj:4: vertex index 0 is invalid (OBJ indices start at 1)");
}

TEST(ObjErrors, NanVertex) {
  EXPECT_EQ(ObjError("v 0 0 0\r\nv 1 NaN 0\r\nv 0 1 0\r\nf 1 2 3\r\n"),
            "test.obj:2: vertex 2 has a non-finite coordinate (expected finite x, y and z)");
}

TEST(ObjErrors, MalformedNumber) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0,5 0\n"), "test.obj:2: expected a number after 'v', found '0,5'");
}

TEST(ObjErrors, TooFewCoordinates) {
  EXPECT_EQ(ObjError("v 0 0\n"), "test.obj:1: expected 3 coordinates after 'v', found 2");
}

TEST(ObjErrors, FaceWithTwoVertices) {
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 0 0\nf 1 2\n"),
            "test.obj:3: expected at least 3 vertices after 'f', found 2");
}

TEST(ObjErrors, UnknownStatement) {
  EXPECT_EQ(ObjError("v 0 0 0\nply\n"),
            "test.obj:2: unknown statement 'ply' (expected v, f, or another OBJ statement such as "
            "vt, vn, g, o, usemtl)");
}

TEST(ObjErrors, EmptyMesh) {
  EXPECT_EQ(ObjError("# nothing\nv 0 0 0\n"), "test.obj: mesh has no faces");
  EXPECT_EQ(ObjError("v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n"),
            "test.obj: mesh has no faces (all 1 triangles are degenerate)");
}

}  // namespace
}  // namespace vdtm
