// libFuzzer target: the COLMAP binary readers must either parse or throw InputError on any bytes,
// and never allocate more than the input could describe.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "core/error.h"
#include "importers/colmap/colmap_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const int which = size > 0 ? data[0] % 3 : 0;
  std::istringstream in(size > 0 ? bytes.substr(1) : bytes);
  try {
    if (which == 0) vdtm::ReadCamerasBinary(in, "cameras.bin");
    if (which == 1) vdtm::ReadImagesBinary(in, "images.bin");
    if (which == 2) vdtm::ReadPoints3DBinary(in, "points3D.bin");
  } catch (const vdtm::InputError&) {
  }
  return 0;
}
