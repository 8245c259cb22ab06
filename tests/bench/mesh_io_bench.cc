// Reading a 1M-triangle proxy mesh (a 500 x 1000 quad grid, 501,501 vertices, double
// coordinates) through ReadMesh, as binary little-endian PLY and as ASCII PLY, plus writing it.
// Target: the binary read under 1 s on a 2-core machine. items_per_second is faces per second.
#include <filesystem>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "importers/mesh/mesh_io.h"

namespace vdtm {
namespace {

TriangleMesh GridMesh() {
  constexpr uint32_t kColumns = 1000, kRows = 500;  // quads; two triangles each
  TriangleMesh mesh;
  // Geo-registered-sized offset, so the double coordinates carry all their digits.
  const glm::dvec3 origin(512345.678, 5412345.123, 231.5);
  for (uint32_t r = 0; r <= kRows; ++r) {
    for (uint32_t c = 0; c <= kColumns; ++c) {
      mesh.vertices.push_back(origin + glm::dvec3(0.1 * c, 0.1 * r, 0.01 * ((r * 7 + c * 3) % 11)));
    }
  }
  const auto at = [](uint32_t r, uint32_t c) { return r * (kColumns + 1) + c; };
  for (uint32_t r = 0; r < kRows; ++r) {
    for (uint32_t c = 0; c < kColumns; ++c) {
      mesh.faces.push_back({at(r, c), at(r, c + 1), at(r + 1, c + 1)});
      mesh.faces.push_back({at(r, c), at(r + 1, c + 1), at(r + 1, c)});
    }
  }
  return mesh;
}

const std::filesystem::path& MeshFile(PlyEncoding encoding) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vdtm_bench_mesh_" + std::to_string(::getpid()));
  struct RemoveAtExit {
    ~RemoveAtExit() { std::filesystem::remove_all(dir); }
  };
  static RemoveAtExit cleanup;
  static const std::filesystem::path binary = dir / "grid_binary.ply";
  static const std::filesystem::path ascii = dir / "grid_ascii.ply";
  static const bool written = [] {
    const TriangleMesh mesh = GridMesh();
    std::filesystem::create_directories(dir);
    WritePly(binary, mesh, PlyEncoding::kBinaryLittleEndian);
    WritePly(ascii, mesh, PlyEncoding::kAscii);
    return true;
  }();
  (void)written;
  return encoding == PlyEncoding::kAscii ? ascii : binary;
}

void BM_ReadMesh(benchmark::State& state, PlyEncoding encoding) {
  const std::filesystem::path& path = MeshFile(encoding);
  size_t faces = 0;
  for (auto _ : state) {
    const TriangleMesh mesh = ReadMesh(path);
    faces = mesh.faces.size();
    benchmark::DoNotOptimize(mesh.faces.data());
  }
  state.counters["faces"] = static_cast<double>(faces);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * faces));
}

void BM_WritePly(benchmark::State& state, PlyEncoding encoding) {
  const TriangleMesh mesh = GridMesh();
  const std::filesystem::path path = MeshFile(encoding).parent_path() / "written.ply";
  for (auto _ : state) WritePly(path, mesh, encoding);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * mesh.faces.size()));
}

BENCHMARK_CAPTURE(BM_ReadMesh, binary_le_1M_faces, PlyEncoding::kBinaryLittleEndian)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_ReadMesh, ascii_1M_faces, PlyEncoding::kAscii)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);
BENCHMARK_CAPTURE(BM_WritePly, binary_le_1M_faces, PlyEncoding::kBinaryLittleEndian)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK_CAPTURE(BM_WritePly, ascii_1M_faces, PlyEncoding::kAscii)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

}  // namespace
}  // namespace vdtm
