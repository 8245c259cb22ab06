// Reading a 1M-point points3D.bin (track length 6, like a mid-size COLMAP model) and the same
// points as points3D.txt. Target: the binary read under 1 s on a 2-core machine.
#include <filesystem>
#include <fstream>
#include <random>

#include <benchmark/benchmark.h>
#include <unistd.h>

#include "importers/colmap/colmap_io.h"

namespace vdtm {
namespace {

const std::filesystem::path& PointsFile(ColmapFormat format) {
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("vdtm_bench_points_" + std::to_string(::getpid()));
  struct RemoveAtExit {
    ~RemoveAtExit() { std::filesystem::remove_all(dir); }
  };
  static RemoveAtExit cleanup;
  static const bool written = [] {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> unit(-100.0, 100.0);
    std::vector<Point3D> points(1000000);
    for (size_t i = 0; i < points.size(); ++i) {
      points[i].point3D_id = i + 1;
      points[i].xyz = {unit(rng), unit(rng), unit(rng)};
      points[i].color = {10, 20, 30};
      points[i].error = 0.5;
      for (uint32_t t = 0; t < 6; ++t) points[i].track.push_back({t + 1, static_cast<uint32_t>(i)});
    }
    std::filesystem::create_directories(dir);
    std::ofstream bin(dir / "points3D.bin", std::ios::binary);
    WritePoints3DBinary(bin, points);
    std::ofstream txt(dir / "points3D.txt", std::ios::binary);
    WritePoints3DText(txt, points);
    return true;
  }();
  (void)written;
  static const std::filesystem::path bin = dir / "points3D.bin";
  static const std::filesystem::path txt = dir / "points3D.txt";
  return format == ColmapFormat::kBinary ? bin : txt;
}

void BM_ReadPoints3D(benchmark::State& state, ColmapFormat format) {
  const std::filesystem::path& path = PointsFile(format);
  size_t count = 0;
  for (auto _ : state) {
    std::ifstream in(path, std::ios::binary);
    const auto points = format == ColmapFormat::kBinary ? ReadPoints3DBinary(in, path.string())
                                                        : ReadPoints3DText(in, path.string());
    count = points.size();
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["points"] = static_cast<double>(count);
  state.counters["MB"] = std::filesystem::file_size(path) / 1e6;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * count));
}

BENCHMARK_CAPTURE(BM_ReadPoints3D, binary_1M, ColmapFormat::kBinary)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_ReadPoints3D, text_1M, ColmapFormat::kText)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace vdtm
