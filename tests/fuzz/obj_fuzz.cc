// libFuzzer target: the OBJ reader must either parse or throw InputError on any bytes.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "core/error.h"
#include "importers/mesh/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    vdtm::ReadObj(in, "fuzz.obj");
  } catch (const vdtm::InputError&) {
  }
  return 0;
}
