// COLMAP 3.8 binary model (little endian):
//   cameras.bin   uint64 count; per camera: uint32 id, int32 model_id, uint64 width, uint64 height,
//                 double params[model's count]
//   images.bin    uint64 count; per image: uint32 id, double qw qx qy qz, double tx ty tz,
//                 uint32 camera_id, NUL-terminated name, uint64 num_points2D,
//                 per point: double x, double y, int64 point3D_id (-1 = none)
//   points3D.bin  uint64 count; per point: uint64 id, double x y z, uint8 r g b, double error,
//                 uint64 track_length, per element: uint32 image_id, uint32 point2D_idx
// The whole stream is read into memory once and parsed with bounds checks, so a count field
// can never make us allocate more than the file could hold.
#include <bit>
#include <cmath>
#include <cstring>
#include <iterator>
#include <memory>
#include <unordered_set>

#include "importers/colmap/colmap_io.h"
#include "importers/colmap/colmap_values.h"

namespace vdtm {
namespace {

static_assert(std::endian::native == std::endian::little,
              "COLMAP's binary files are little endian; this reader assumes a little-endian host");

using colmap_detail::CheckCamera;
using colmap_detail::CheckedModelId;
using colmap_detail::CheckedQuaternion;
using colmap_detail::CheckFinite;
using colmap_detail::CheckImageName;
using colmap_detail::CheckUnique;

// The whole stream in one uninitialised buffer (a model file can be hundreds of MB: no zero-fill).
struct Bytes {
  std::unique_ptr<char[]> data;
  size_t size = 0;
};

Bytes Slurp(std::istream& in) {
  Bytes bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  if (size > 0 && in) {
    bytes.data.reset(new char[static_cast<size_t>(size)]);
    in.read(bytes.data.get(), size);
    bytes.size = static_cast<size_t>(in.gcount());
    return bytes;
  }
  in.clear();
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  bytes.data.reset(new char[text.size() + 1]);
  std::memcpy(bytes.data.get(), text.data(), text.size());
  bytes.size = text.size();
  return bytes;
}

class ByteReader {
 public:
  ByteReader(Bytes bytes, std::string name) : bytes_(std::move(bytes)), name_(std::move(name)) {}

  template <typename T>
  T Read(const char* what) {
    Need(sizeof(T), what);
    T value;
    std::memcpy(&value, bytes_.data.get() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return value;
  }

  double ReadFinite(const char* what) {
    const size_t at = offset_;
    const double value = Read<double>(what);
    if (!std::isfinite(value)) colmap_detail::FailNotFinite(value, Where(at), what);
    return value;
  }

  std::string ReadNulTerminated(const char* what) {
    const char* begin = bytes_.data.get() + offset_;
    const void* nul = std::memchr(begin, '\0', bytes_.size - offset_);
    if (nul == nullptr) {
      throw InputError(Where(offset_), std::string("file ends inside ") + what +
                                           "; expected a NUL-terminated string");
    }
    std::string text(begin, static_cast<const char*>(nul));
    offset_ += text.size() + 1;
    return text;
  }

  // A count of records of at least `min_record_bytes` each must fit in what is left.
  uint64_t ReadCount(const char* what, size_t min_record_bytes) {
    const size_t at = offset_;
    const uint64_t count = Read<uint64_t>(what);
    const uint64_t left = bytes_.size - offset_;
    if (min_record_bytes > 0 && count > left / min_record_bytes) {
      throw InputError(Where(at), std::string(what) + " is " + std::to_string(count) +
                                      ", but only " + std::to_string(left) +
                                      " bytes follow (at least " +
                                      std::to_string(min_record_bytes) + " per entry)");
    }
    return count;
  }

  void ExpectEnd() {
    if (offset_ != bytes_.size) {
      throw InputError(Where(offset_), std::to_string(bytes_.size - offset_) +
                                           " unexpected bytes after the last entry");
    }
  }

  size_t offset() const { return offset_; }
  InputLocation Where(size_t at) const {
    return InputLocation{name_, -1, static_cast<int64_t>(at)};
  }

 private:
  void Need(size_t bytes, const char* what) {
    if (bytes_.size - offset_ < bytes) {
      throw InputError(Where(offset_), std::string("file ends inside ") + what + "; expected " +
                                           std::to_string(bytes) + " more bytes, " +
                                           std::to_string(bytes_.size - offset_) + " left");
    }
  }

  Bytes bytes_;
  std::string name_;
  size_t offset_ = 0;
};

class ByteWriter {
 public:
  template <typename T>
  void Write(T value) {
    const char* bytes = reinterpret_cast<const char*>(&value);
    buffer_.append(bytes, sizeof(T));
  }
  void WriteString(const std::string& text) {
    buffer_ += text;
    buffer_ += '\0';
  }
  void FlushIfLarge(std::ostream& out) {
    if (buffer_.size() > (1u << 22)) Flush(out);
  }
  void Flush(std::ostream& out) {
    out.write(buffer_.data(), static_cast<std::streamsize>(buffer_.size()));
    buffer_.clear();
  }

 private:
  std::string buffer_;
};

}  // namespace

std::vector<Camera> ReadCamerasBinary(std::istream& in, const std::string& name,
                                      EntryPositions* positions) {
  ByteReader reader(Slurp(in), name);
  constexpr size_t kMinCameraBytes = 4 + 4 + 8 + 8 + 8 * 3;
  const uint64_t count = reader.ReadCount("camera count", kMinCameraBytes);
  std::vector<Camera> cameras;
  cameras.reserve(count);
  std::unordered_set<uint32_t> seen;
  for (uint64_t i = 0; i < count; ++i) {
    const size_t start = reader.offset();
    Camera camera;
    camera.camera_id = reader.Read<uint32_t>("CAMERA_ID");
    const size_t model_at = reader.offset();
    camera.model = CheckedModelId(reader.Read<int32_t>("MODEL_ID"), reader.Where(model_at));
    camera.width = reader.Read<uint64_t>("WIDTH");
    camera.height = reader.Read<uint64_t>("HEIGHT");
    const int num_params = GetCameraModel(camera.model).num_params;
    camera.params.resize(num_params);
    for (int p = 0; p < num_params; ++p) camera.params[p] = reader.Read<double>("camera parameter");
    CheckCamera(camera, reader.Where(start));
    CheckUnique(seen, camera.camera_id, reader.Where(start), "camera");
    if (positions) positions->push_back(static_cast<int64_t>(start));
    cameras.push_back(std::move(camera));
  }
  reader.ExpectEnd();
  return cameras;
}

std::vector<Image> ReadImagesBinary(std::istream& in, const std::string& name,
                                    EntryPositions* positions) {
  ByteReader reader(Slurp(in), name);
  constexpr size_t kMinImageBytes = 4 + 8 * 7 + 4 + 2 + 8;
  constexpr size_t kPoint2DBytes = 8 + 8 + 8;
  const uint64_t count = reader.ReadCount("image count", kMinImageBytes);
  std::vector<Image> images;
  images.reserve(count);
  std::unordered_set<uint32_t> seen;
  for (uint64_t i = 0; i < count; ++i) {
    const size_t start = reader.offset();
    Image image;
    image.image_id = reader.Read<uint32_t>("IMAGE_ID");
    const size_t q_at = reader.offset();
    const double qw = reader.Read<double>("QW");
    const double qx = reader.Read<double>("QX");
    const double qy = reader.Read<double>("QY");
    const double qz = reader.Read<double>("QZ");
    image.cam_from_world.rotation = CheckedQuaternion(qw, qx, qy, qz, reader.Where(q_at));
    image.cam_from_world.translation.x = reader.ReadFinite("TX");
    image.cam_from_world.translation.y = reader.ReadFinite("TY");
    image.cam_from_world.translation.z = reader.ReadFinite("TZ");
    image.camera_id = reader.Read<uint32_t>("CAMERA_ID");
    const size_t name_at = reader.offset();
    image.name = reader.ReadNulTerminated("NAME");
    CheckImageName(image.name, reader.Where(name_at));
    CheckUnique(seen, image.image_id, reader.Where(start), "image");
    const uint64_t num_points = reader.ReadCount("POINTS2D count", kPoint2DBytes);
    image.points2D.resize(num_points);
    for (Point2D& point : image.points2D) {
      point.xy.x = reader.ReadFinite("POINTS2D x");
      point.xy.y = reader.ReadFinite("POINTS2D y");
      const size_t id_at = reader.offset();
      const int64_t id = reader.Read<int64_t>("POINT3D_ID");
      if (id < -1) {
        throw InputError(reader.Where(id_at), "POINT3D_ID " + std::to_string(id) +
                                                  " is negative; expected -1 or an id");
      }
      point.point3D_id = id == -1 ? kInvalidPoint3DId : static_cast<uint64_t>(id);
    }
    if (positions) positions->push_back(static_cast<int64_t>(start));
    images.push_back(std::move(image));
  }
  reader.ExpectEnd();
  return images;
}

std::vector<Point3D> ReadPoints3DBinary(std::istream& in, const std::string& name,
                                        EntryPositions* positions) {
  ByteReader reader(Slurp(in), name);
  constexpr size_t kMinPointBytes = 8 + 8 * 3 + 3 + 8 + 8;
  constexpr size_t kTrackElementBytes = 4 + 4;
  const uint64_t count = reader.ReadCount("point count", kMinPointBytes);
  std::vector<Point3D> points;
  points.reserve(count);
  std::vector<std::pair<uint64_t, int64_t>> ids;
  ids.reserve(count);
  for (uint64_t i = 0; i < count; ++i) {
    const size_t start = reader.offset();
    Point3D point;
    point.point3D_id = reader.Read<uint64_t>("POINT3D_ID");
    point.xyz.x = reader.ReadFinite("X");
    point.xyz.y = reader.ReadFinite("Y");
    point.xyz.z = reader.ReadFinite("Z");
    point.color[0] = reader.Read<uint8_t>("R");
    point.color[1] = reader.Read<uint8_t>("G");
    point.color[2] = reader.Read<uint8_t>("B");
    point.error = reader.ReadFinite("ERROR");
    const uint64_t track_length = reader.ReadCount("track length", kTrackElementBytes);
    point.track.resize(track_length);
    for (TrackElement& element : point.track) {
      element.image_id = reader.Read<uint32_t>("track IMAGE_ID");
      element.point2D_idx = reader.Read<uint32_t>("track POINT2D_IDX");
    }
    ids.emplace_back(point.point3D_id, static_cast<int64_t>(start));
    if (positions) positions->push_back(static_cast<int64_t>(start));
    points.push_back(std::move(point));
  }
  reader.ExpectEnd();
  if (const auto repeat = colmap_detail::FirstDuplicate(std::move(ids))) {
    throw InputError(reader.Where(static_cast<size_t>(repeat->second)),
                     "duplicate point3D id " + std::to_string(repeat->first));
  }
  return points;
}

void WriteCamerasBinary(std::ostream& out, const std::vector<Camera>& cameras) {
  ByteWriter writer;
  writer.Write<uint64_t>(cameras.size());
  for (const Camera& camera : cameras) {
    writer.Write<uint32_t>(camera.camera_id);
    writer.Write<int32_t>(static_cast<int32_t>(camera.model));
    writer.Write<uint64_t>(camera.width);
    writer.Write<uint64_t>(camera.height);
    for (double param : camera.params) writer.Write<double>(param);
  }
  writer.Flush(out);
}

void WriteImagesBinary(std::ostream& out, const std::vector<Image>& images) {
  ByteWriter writer;
  writer.Write<uint64_t>(images.size());
  for (const Image& image : images) {
    const glm::dquat& q = image.cam_from_world.rotation;
    const glm::dvec3& t = image.cam_from_world.translation;
    writer.Write<uint32_t>(image.image_id);
    for (double v : {q.w, q.x, q.y, q.z, t.x, t.y, t.z}) writer.Write<double>(v);
    writer.Write<uint32_t>(image.camera_id);
    writer.WriteString(image.name);
    writer.Write<uint64_t>(image.points2D.size());
    for (const Point2D& point : image.points2D) {
      writer.Write<double>(point.xy.x);
      writer.Write<double>(point.xy.y);
      writer.Write<int64_t>(point.point3D_id == kInvalidPoint3DId
                                ? int64_t{-1}
                                : static_cast<int64_t>(point.point3D_id));
    }
    writer.FlushIfLarge(out);
  }
  writer.Flush(out);
}

void WritePoints3DBinary(std::ostream& out, const std::vector<Point3D>& points) {
  ByteWriter writer;
  writer.Write<uint64_t>(points.size());
  for (const Point3D& point : points) {
    writer.Write<uint64_t>(point.point3D_id);
    for (double v : {point.xyz.x, point.xyz.y, point.xyz.z}) writer.Write<double>(v);
    for (uint8_t c : point.color) writer.Write<uint8_t>(c);
    writer.Write<double>(point.error);
    writer.Write<uint64_t>(point.track.size());
    for (const TrackElement& element : point.track) {
      writer.Write<uint32_t>(element.image_id);
      writer.Write<uint32_t>(element.point2D_idx);
    }
    writer.FlushIfLarge(out);
  }
  writer.Flush(out);
}

}  // namespace vdtm
