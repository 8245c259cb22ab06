#include "importers/image_io.h"

#include <array>
#include <cerrno>
#include <cmath>
#include <memory>
#include <string>

#include <Imath/half.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/text.h"

namespace vdtm {
namespace {

namespace OIIO = OIIO_NAMESPACE;

std::unique_ptr<OIIO::ImageInput> OpenInput(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    throw InputError(path.string(), error && error != std::errc::no_such_file_or_directory
                                        ? "cannot access: " + error.message()
                                        : std::string("image file not found"));
  }
  if (::access(path.c_str(), R_OK) != 0) {
    throw InputError(path.string(), "cannot read: " + SystemReason(errno));
  }
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) {
    std::string why = OIIO::geterror();
    if (why.empty()) why = "unknown format";
    throw InputError(path.string(), "cannot read as an image: " + why);
  }
  return input;
}

const std::array<float, 256>& Srgb8Table() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int i = 0; i < 256; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 255.0f);
    return t;
  }();
  return table;
}

const std::vector<float>& Srgb16Table() {
  static const std::vector<float> table = [] {
    std::vector<float> t(65536);
    for (int i = 0; i < 65536; ++i) t[i] = SrgbToLinear(static_cast<float>(i) / 65535.0f);
    return t;
  }();
  return table;
}

// Reads the whole first subimage as `type`, `nchannels` channels from channel 0.
template <typename T>
std::vector<T> ReadPixels(OIIO::ImageInput& input, const std::filesystem::path& path,
                          OIIO::TypeDesc type, int nchannels) {
  const OIIO::ImageSpec& spec = input.spec();
  std::vector<T> pixels(static_cast<size_t>(spec.width) * spec.height * nchannels);
  const bool read = input.read_image(0, 0, 0, nchannels, type, pixels.data());
  // A decoder's complaint is an error even when it returned rows: a truncated or corrupt file
  // decodes to grey or shifted pixels that would otherwise render as if they were photographed.
  const std::string complaint = OneLine(input.geterror());
  if (!read || !complaint.empty()) {
    throw InputError(path.string(),
                     "cannot decode image: " + (complaint.empty() ? "unknown decoder error" : complaint));
  }
  return pixels;
}

}  // namespace

namespace {

// More than 8 bits per channel (16-bit integers, half, float): ImageHeader::wide.
bool IsWide(const OIIO::ImageSpec& spec) {
  return spec.format.basetype != OIIO::TypeDesc::UINT8 && spec.format.basetype != OIIO::TypeDesc::INT8;
}

}  // namespace

ImageHeader ReadImageHeader(const std::filesystem::path& path) {
  auto input = OpenInput(path);
  const OIIO::ImageSpec& spec = input->spec();
  return ImageHeader{spec.width, spec.height, spec.nchannels, IsWide(spec)};
}

namespace {

// The first subimage of `input` in linear light: put(o, value) for each of its pixels' three
// channels (o = 3 * pixel + channel; grey, 1-2 channels, expanded to RGB; alpha and further
// channels dropped). Integer formats are sRGB-decoded, float ones taken as they are.
template <class Put>
void DecodeLinearRgb(OIIO::ImageInput& input, const std::filesystem::path& path, Put&& put) {
  const OIIO::ImageSpec& spec = input.spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    throw InputError(path.string(), "image has no pixels");
  }
  const int source_channels = spec.nchannels >= 3 ? 3 : 1;
  const size_t count = static_cast<size_t>(spec.width) * spec.height;
  const auto store = [&](auto&& value_of) {
    tbb::parallel_for(size_t{0}, count, size_t{4096}, [&](size_t begin) {
      const size_t end = std::min(count, begin + 4096);
      for (size_t i = begin; i < end; ++i) {
        for (int c = 0; c < 3; ++c) {
          put(i * 3 + c, value_of(i * source_channels + (source_channels == 3 ? c : 0)));
        }
      }
    });
  };
  const OIIO::TypeDesc format = spec.format;
  if (format == OIIO::TypeDesc::UINT8) {
    const auto pixels = ReadPixels<uint8_t>(input, path, OIIO::TypeDesc::UINT8, source_channels);
    const auto& table = Srgb8Table();
    store([&](size_t i) { return table[pixels[i]]; });
  } else if (format == OIIO::TypeDesc::UINT16) {
    const auto pixels = ReadPixels<uint16_t>(input, path, OIIO::TypeDesc::UINT16, source_channels);
    const auto& table = Srgb16Table();
    store([&](size_t i) { return table[pixels[i]]; });
  } else {
    const auto pixels = ReadPixels<float>(input, path, OIIO::TypeDesc::FLOAT, source_channels);
    const bool is_float = format.basetype == OIIO::TypeDesc::FLOAT ||
                          format.basetype == OIIO::TypeDesc::HALF ||
                          format.basetype == OIIO::TypeDesc::DOUBLE;
    if (is_float) {
      store([&](size_t i) { return pixels[i]; });
    } else {
      store([&](size_t i) { return SrgbToLinear(pixels[i]); });
    }
  }
}

}  // namespace

FloatImage ReadImageLinear(const std::filesystem::path& path, bool* wide) {
  auto input = OpenInput(path);
  const OIIO::ImageSpec& spec = input->spec();
  if (wide != nullptr) *wide = IsWide(spec);
  FloatImage image(std::max(0, spec.width), std::max(0, spec.height), 3);
  DecodeLinearRgb(*input, path, [&](size_t o, float value) { image.data[o] = value; });
  return image;
}

HalfImage ReadImageHalfLinear(const std::filesystem::path& path) {
  auto input = OpenInput(path);
  const OIIO::ImageSpec& spec = input->spec();
  HalfImage image(std::max(0, spec.width), std::max(0, spec.height), 3);
  DecodeLinearRgb(*input, path, [&](size_t o, float value) {
    // A half float holds [0, 65504]: negative and NaN values (no light) become 0.
    image.data[o] = imath_float_to_half(value > 0.0f ? std::min(value, 65504.0f) : 0.0f);
  });
  return image;
}

Image8 ReadImageSrgb8(const std::filesystem::path& path) {
  auto input = OpenInput(path);
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    throw InputError(path.string(), "image has no pixels");
  }
  const int source_channels = spec.nchannels >= 3 ? 3 : 1;
  const size_t count = static_cast<size_t>(spec.width) * spec.height;
  Image8 image(spec.width, spec.height, 3);
  const OIIO::TypeDesc format = spec.format;
  const bool is_float = format.basetype == OIIO::TypeDesc::FLOAT ||
                        format.basetype == OIIO::TypeDesc::HALF ||
                        format.basetype == OIIO::TypeDesc::DOUBLE;
  const auto expand = [&](auto&& code_of) {
    tbb::parallel_for(size_t{0}, count, size_t{4096}, [&](size_t begin) {
      const size_t end = std::min(count, begin + 4096);
      for (size_t i = begin; i < end; ++i) {
        for (int c = 0; c < 3; ++c) {
          image.data[i * 3 + c] = code_of(i * source_channels + (source_channels == 3 ? c : 0));
        }
      }
    });
  };
  if (!is_float) {
    // OIIO scales integer formats to 8 bits (a 16-bit code c becomes round(c / 257)), which keeps
    // the sRGB encoding.
    if (source_channels == 3) {
      image.data = ReadPixels<uint8_t>(*input, path, OIIO::TypeDesc::UINT8, 3);
    } else {
      const auto pixels = ReadPixels<uint8_t>(*input, path, OIIO::TypeDesc::UINT8, 1);
      expand([&](size_t i) { return pixels[i]; });
    }
  } else {
    const auto pixels = ReadPixels<float>(*input, path, OIIO::TypeDesc::FLOAT, source_channels);
    expand([&](size_t i) { return EncodeSrgb8(pixels[i]); });
  }
  return image;
}

FloatImage ReadImageRaw1(const std::filesystem::path& path) {
  auto input = OpenInput(path);
  const OIIO::ImageSpec& spec = input->spec();
  FloatImage image(spec.width, spec.height, 1);
  image.data = ReadPixels<float>(*input, path, OIIO::TypeDesc::FLOAT, 1);
  return image;
}

void WriteImageLinear(const std::filesystem::path& path, const FloatImage& linear) {
  VDTM_CHECK(linear.channels >= 1 && linear.channels <= 4 && !linear.empty());
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool is_float_format = extension == ".exr" || extension == ".hdr";

  AtomicOutput output(path);
  auto out = OIIO::ImageOutput::create(output.temp_path().string());
  if (!out) {
    throw InputError(path.string(), "cannot write this image format: " + OIIO::geterror());
  }
  OIIO::ImageSpec spec(linear.width, linear.height, linear.channels,
                       is_float_format ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::UINT8);
  if (linear.channels == 4) spec.alpha_channel = 3;
  // Encoded in memory where the format allows, so that every byte reaches the disk through the
  // checked writes of AtomicOutput (OpenImageIO's own file writes do not report a full disk).
  std::vector<unsigned char> encoded_file;
  OIIO::Filesystem::IOVecOutput memory(encoded_file);
  const bool in_memory = out->supports("ioproxy") && out->set_ioproxy(&memory);
  bool ok = out->open(output.temp_path().string(), spec);
  if (ok && is_float_format) {
    ok = out->write_image(OIIO::TypeDesc::FLOAT, linear.data.data());
  } else if (ok) {
    std::vector<uint8_t> encoded(linear.data.size());
    const int channels = linear.channels;
    tbb::parallel_for(0, linear.height, [&](int y) {
      const size_t row = static_cast<size_t>(y) * linear.width * channels;
      for (size_t i = row; i < row + static_cast<size_t>(linear.width) * channels; ++i) {
        float v = linear.data[i];
        const bool is_alpha = channels == 4 && (i % 4) == 3;
        if (!is_alpha) v = LinearToSrgb(v);
        v = std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f;
        encoded[i] = static_cast<uint8_t>(std::lround(v * 255.0f));
      }
    });
    ok = out->write_image(OIIO::TypeDesc::UINT8, encoded.data());
  }
  const bool closed = out->close();
  if (!ok || !closed) {
    throw InputError(path.string(), "cannot write image: " + out->geterror());
  }
  out.reset();
  if (in_memory) output.Write(encoded_file.data(), encoded_file.size());
  output.Commit();
}

std::vector<unsigned char> EncodeImage8(const Image8& image, const std::string& extension,
                                        int quality, const std::string& what) {
  VDTM_CHECK(!image.data.empty() && (image.channels == 1 || image.channels == 3));
  const std::string name = "memory" + extension;
  auto out = OIIO::ImageOutput::create(name);
  if (!out) throw InputError(what, "cannot encode " + extension + ": " + OIIO::geterror());
  OIIO::ImageSpec spec(image.width, image.height, image.channels, OIIO::TypeDesc::UINT8);
  if (quality > 0) spec.attribute("CompressionQuality", quality);
  std::vector<unsigned char> encoded;
  OIIO::Filesystem::IOVecOutput memory(encoded);
  if (!out->supports("ioproxy") || !out->set_ioproxy(&memory)) {
    throw InputError(what, "cannot encode " + extension + " in memory");
  }
  const bool ok = out->open(name, spec) && out->write_image(OIIO::TypeDesc::UINT8, image.data.data());
  if (!out->close() || !ok) throw InputError(what, "cannot encode image: " + out->geterror());
  return encoded;
}

}  // namespace vdtm
