// Why prepared sources are plain arrays and not OpenImageIO textures (render/source_cache.h):
// bilinear RGBA lookups at random positions of one 2048 x 2048 8-bit image, through
// OpenImageIO's TextureSystem (a tiled, mip-mapped file written by make_texture, as maketx
// does, looked up with a texture handle and per-thread info, bilinear at the finest level) and
// through SampleLevel on the same texels held in memory. Items per second = lookups.
#include <cstdint>
#include <filesystem>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/texture.h>

#include "render/source_view.h"

namespace vdtm {
namespace {

namespace OIIO = OIIO_NAMESPACE;
constexpr int kSize = 2048;
constexpr int kLookups = 1 << 16;

struct Texture {
  TexelLevel level;
  std::filesystem::path file = std::filesystem::temp_directory_path() / "vdtm_texture_bench.tx";
  std::vector<float> s, t;

  Texture() {
    level.width = level.height = kSize;
    level.texels.resize(static_cast<size_t>(kSize) * kSize);
    std::mt19937 random(7);
    for (Rgba8& texel : level.texels) {
      const uint32_t bits = random();
      texel = {static_cast<uint8_t>(bits), static_cast<uint8_t>(bits >> 8),
               static_cast<uint8_t>(bits >> 16), static_cast<uint8_t>(255)};
    }
    OIIO::ImageSpec spec(kSize, kSize, 4, OIIO::TypeDesc::UINT8);
    OIIO::ImageBuf image(spec, level.texels.data());
    OIIO::ImageSpec config;
    config.tile_width = config.tile_height = 64;
    OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, image, file.string(), config);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    for (int i = 0; i < kLookups; ++i) {
      s.push_back(unit(random));
      t.push_back(unit(random));
    }
  }
  ~Texture() { std::filesystem::remove(file); }
};

const Texture& Shared() {
  static const Texture texture;
  return texture;
}

void BM_LookupSampleLevel(benchmark::State& state) {
  const Texture& tex = Shared();
  for (auto _ : state) {
    glm::vec4 sum(0.0f);
    for (int i = 0; i < kLookups; ++i) sum += SampleLevel(tex.level, tex.s[i] * kSize, tex.t[i] * kSize);
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * kLookups);
}
BENCHMARK(BM_LookupSampleLevel);

void BM_LookupOiioTextureSystem(benchmark::State& state) {
  const Texture& tex = Shared();
  OIIO::TextureSystem* system = OIIO::TextureSystem::create(false);
  system->attribute("max_memory_MB", 256.0f);
  OIIO::TextureSystem::TextureHandle* handle = system->get_texture_handle(OIIO::ustring(tex.file.string()));
  OIIO::TextureSystem::Perthread* thread = system->get_perthread_info();
  OIIO::TextureOpt options;
  options.mipmode = OIIO::TextureOpt::MipModeNoMIP;
  options.interpmode = OIIO::TextureOpt::InterpBilinear;
  float result[4];
  for (auto _ : state) {
    float sum = 0.0f;
    for (int i = 0; i < kLookups; ++i) {
      system->texture(handle, thread, options, tex.s[i], tex.t[i], 0, 0, 0, 0, 4, result);
      sum += result[0];
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * kLookups);
  OIIO::TextureSystem::destroy(system);
}
BENCHMARK(BM_LookupOiioTextureSystem);

}  // namespace
}  // namespace vdtm
