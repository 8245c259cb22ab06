// libFuzzer target: the PLY reader must either parse or throw InputError on any bytes, and never
// allocate more than the input could describe (element counts are checked against its size).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "core/error.h"
#include "importers/mesh/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    vdtm::ReadPly(in, "fuzz.ply");
  } catch (const vdtm::InputError&) {
  }
  return 0;
}
