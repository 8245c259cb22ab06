// libFuzzer target: the COLMAP text readers must either parse or throw InputError on any bytes.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "core/error.h"
#include "importers/colmap/colmap_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  // The first byte picks the reader so one corpus covers all three files.
  const int which = size > 0 ? data[0] % 3 : 0;
  std::istringstream in(size > 0 ? bytes.substr(1) : bytes);
  try {
    if (which == 0) vdtm::ReadCamerasText(in, "cameras.txt");
    if (which == 1) vdtm::ReadImagesText(in, "images.txt");
    if (which == 2) vdtm::ReadPoints3DText(in, "points3D.txt");
  } catch (const vdtm::InputError&) {
  }
  return 0;
}
