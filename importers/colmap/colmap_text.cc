// COLMAP 3.8 text model: cameras.txt, images.txt (two lines per image), points3D.txt.
// Numbers are parsed and printed with std::from_chars / std::to_chars, which are independent of
// the global locale and round-trip doubles exactly (shortest representation).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <unordered_set>

#include "core/format.h"
#include "importers/colmap/colmap_io.h"
#include "importers/colmap/colmap_values.h"

namespace vdtm {
namespace {

using colmap_detail::CheckCamera;
using colmap_detail::CheckedModelId;
using colmap_detail::CheckedQuaternion;
using colmap_detail::CheckFinite;
using colmap_detail::CheckImageName;
using colmap_detail::CheckUnique;

// Line reader that knows the current line number.
class LineReader {
 public:
  LineReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}

  // Next line that is neither blank nor a '#' comment.
  bool NextDataLine(std::string* line) {
    while (NextRawLine(line)) {
      const size_t first = line->find_first_not_of(" \t");
      if (first == std::string::npos || (*line)[first] == '#') continue;
      return true;
    }
    return false;
  }

  // Next line whatever it holds (an image's points2D line may be empty).
  bool NextRawLine(std::string* line) {
    if (!std::getline(in_, *line)) return false;
    ++line_number_;
    if (!line->empty() && line->back() == '\r') line->pop_back();
    // Editors on Windows may start a file with a UTF-8 byte-order mark; it carries no data.
    if (line_number_ == 1 && line->compare(0, 3, "\xEF\xBB\xBF") == 0) line->erase(0, 3);
    return true;
  }

  InputLocation Here() const { return InputLocation{name_, line_number_, -1}; }
  const std::string& name() const { return name_; }

 private:
  std::istream& in_;
  std::string name_;
  int64_t line_number_ = 0;
};

// Whitespace-separated fields of one line, each parsed with a clear error.
class Fields {
 public:
  Fields(std::string_view text, InputLocation where) : rest_(text), where_(std::move(where)) {}

  bool AtEnd() {
    SkipSpace();
    return rest_.empty();
  }

  std::string_view Token(const char* what) {
    SkipSpace();
    if (rest_.empty()) throw InputError(where_, std::string("line ends before ") + what);
    const size_t end = rest_.find_first_of(" \t");
    const std::string_view token = rest_.substr(0, end);
    rest_ = end == std::string_view::npos ? std::string_view() : rest_.substr(end);
    return token;
  }

  template <typename T>
  T Number(const char* what) {
    const std::string_view token = Token(what);
    T value{};
    const char* begin = token.data();
    const char* end = token.data() + token.size();
    if constexpr (std::is_floating_point_v<T>) {
      // from_chars rejects "inf"/"nan" spelled by some writers differently; accept them so that
      // the finiteness check gives the clearer message.
      const auto [ptr, ec] = std::from_chars(begin, end, value);
      if (ec == std::errc::result_out_of_range) value = std::numeric_limits<T>::infinity();
      else if (ec != std::errc() || ptr != end) Fail(what, token, "a number");
    } else {
      const auto [ptr, ec] = std::from_chars(begin, end, value);
      if (ec != std::errc() || ptr != end) Fail(what, token, "an integer in range");
    }
    return value;
  }

  std::string_view Rest() {
    SkipSpace();
    return rest_;
  }

  void ExpectEnd(const char* after) {
    if (!AtEnd()) {
      throw InputError(where_, std::string("unexpected '") + Visible(Token("")) + "' after " +
                                   after);
    }
  }

  const InputLocation& where() const { return where_; }

 private:
  void SkipSpace() {
    const size_t first = rest_.find_first_not_of(" \t");
    rest_ = first == std::string_view::npos ? std::string_view() : rest_.substr(first);
  }

  [[noreturn]] void Fail(const char* what, std::string_view token, const char* expected) {
    throw InputError(where_, std::string("expected ") + what + " (" + expected + "), got '" +
                                 Visible(token) + "'");
  }

  // Bytes that would print as nothing or garble a terminal, as \xNN.
  static std::string Visible(std::string_view token) {
    std::string text;
    for (const char c : token) {
      const auto byte = static_cast<unsigned char>(c);
      if (byte >= 0x20 && byte < 0x7F) {
        text += c;
      } else {
        text += Format("\\x%02X", byte);
      }
    }
    return text;
  }

  std::string_view rest_;
  InputLocation where_;
};

void AppendNumber(std::string* out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

template <typename Int>
void AppendInt(std::string* out, Int value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

}  // namespace

std::vector<Camera> ReadCamerasText(std::istream& in, const std::string& name,
                                    EntryPositions* positions) {
  LineReader lines(in, name);
  std::vector<Camera> cameras;
  std::unordered_set<uint32_t> seen;
  std::string line;
  while (lines.NextDataLine(&line)) {
    Fields fields(line, lines.Here());
    Camera camera;
    camera.camera_id = fields.Number<uint32_t>("CAMERA_ID");
    const std::string model_name(fields.Token("MODEL"));
    const CameraModelInfo* info = FindCameraModel(model_name);
    if (info == nullptr) {
      int64_t model_id = -1;
      const auto [ptr, ec] =
          std::from_chars(model_name.data(), model_name.data() + model_name.size(), model_id);
      if (ec == std::errc() && ptr == model_name.data() + model_name.size()) {
        CheckedModelId(model_id, lines.Here());  // throws for unknown ids, accepts numeric ones
        info = FindCameraModel(static_cast<int>(model_id));
      } else {
        throw InputError(lines.Here(), "unsupported camera model '" + model_name +
                                           "'; expected one of COLMAP 3.8's models "
                                           "(SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, ...)");
      }
    }
    camera.model = info->id;
    camera.width = fields.Number<uint64_t>("WIDTH");
    camera.height = fields.Number<uint64_t>("HEIGHT");
    while (!fields.AtEnd()) camera.params.push_back(fields.Number<double>("camera parameter"));
    CheckCamera(camera, lines.Here());
    CheckUnique(seen, camera.camera_id, lines.Here(), "camera");
    if (positions) positions->push_back(lines.Here().line);
    cameras.push_back(std::move(camera));
  }
  return cameras;
}

std::vector<Image> ReadImagesText(std::istream& in, const std::string& name,
                                  EntryPositions* positions) {
  LineReader lines(in, name);
  std::vector<Image> images;
  std::unordered_set<uint32_t> seen;
  std::string line;
  while (lines.NextDataLine(&line)) {
    const InputLocation where = lines.Here();
    Fields fields(line, where);
    Image image;
    image.image_id = fields.Number<uint32_t>("IMAGE_ID");
    const double qw = fields.Number<double>("QW");
    const double qx = fields.Number<double>("QX");
    const double qy = fields.Number<double>("QY");
    const double qz = fields.Number<double>("QZ");
    image.cam_from_world.rotation = CheckedQuaternion(qw, qx, qy, qz, where);
    image.cam_from_world.translation.x = fields.Number<double>("TX");
    image.cam_from_world.translation.y = fields.Number<double>("TY");
    image.cam_from_world.translation.z = fields.Number<double>("TZ");
    CheckFinite(image.cam_from_world.translation.x, where, "TX");
    CheckFinite(image.cam_from_world.translation.y, where, "TY");
    CheckFinite(image.cam_from_world.translation.z, where, "TZ");
    image.camera_id = fields.Number<uint32_t>("CAMERA_ID");
    // COLMAP names have no spaces in practice, but take the rest of the line to be safe.
    std::string_view rest = fields.Rest();
    while (!rest.empty() && (rest.back() == ' ' || rest.back() == '\t')) rest.remove_suffix(1);
    if (rest.empty()) throw InputError(where, "line ends before NAME");
    image.name = std::string(rest);
    CheckImageName(image.name, where);
    CheckUnique(seen, image.image_id, where, "image");

    if (!lines.NextRawLine(&line)) {
      throw InputError(lines.Here(), "file ends before the POINTS2D line of image " +
                                         std::to_string(image.image_id));
    }
    Fields points(line, lines.Here());
    while (!points.AtEnd()) {
      Point2D point;
      point.xy.x = points.Number<double>("POINTS2D x");
      point.xy.y = points.Number<double>("POINTS2D y");
      CheckFinite(point.xy.x, points.where(), "POINTS2D x");
      CheckFinite(point.xy.y, points.where(), "POINTS2D y");
      const int64_t id = points.Number<int64_t>("POINT3D_ID");
      if (id < -1) {
        throw InputError(points.where(),
                         "POINT3D_ID " + std::to_string(id) + " is negative; expected -1 or an id");
      }
      point.point3D_id = id == -1 ? kInvalidPoint3DId : static_cast<uint64_t>(id);
      image.points2D.push_back(point);
    }
    if (positions) positions->push_back(where.line);
    images.push_back(std::move(image));
  }
  return images;
}

std::vector<Point3D> ReadPoints3DText(std::istream& in, const std::string& name,
                                      EntryPositions* positions) {
  LineReader lines(in, name);
  std::vector<Point3D> points;
  std::vector<std::pair<uint64_t, int64_t>> ids;
  std::string line;
  while (lines.NextDataLine(&line)) {
    const InputLocation where = lines.Here();
    Fields fields(line, where);
    Point3D point;
    point.point3D_id = fields.Number<uint64_t>("POINT3D_ID");
    point.xyz.x = fields.Number<double>("X");
    point.xyz.y = fields.Number<double>("Y");
    point.xyz.z = fields.Number<double>("Z");
    CheckFinite(point.xyz.x, where, "X");
    CheckFinite(point.xyz.y, where, "Y");
    CheckFinite(point.xyz.z, where, "Z");
    point.color[0] = fields.Number<uint8_t>("R");
    point.color[1] = fields.Number<uint8_t>("G");
    point.color[2] = fields.Number<uint8_t>("B");
    point.error = fields.Number<double>("ERROR");
    CheckFinite(point.error, where, "ERROR");
    while (!fields.AtEnd()) {
      TrackElement element;
      element.image_id = fields.Number<uint32_t>("track IMAGE_ID");
      element.point2D_idx = fields.Number<uint32_t>("track POINT2D_IDX");
      point.track.push_back(element);
    }
    ids.emplace_back(point.point3D_id, where.line);
    if (positions) positions->push_back(where.line);
    points.push_back(std::move(point));
  }
  if (const auto repeat = colmap_detail::FirstDuplicate(std::move(ids))) {
    throw InputError(InputLocation{name, repeat->second, -1},
                     "duplicate point3D id " + std::to_string(repeat->first));
  }
  return points;
}

void WriteCamerasText(std::ostream& out, const std::vector<Camera>& cameras) {
  std::string text;
  text += "# Camera list with one line of data per camera:\n";
  text += "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  text += "# Number of cameras: " + std::to_string(cameras.size()) + "\n";
  for (const Camera& camera : cameras) {
    AppendInt(&text, camera.camera_id);
    text += ' ';
    text += GetCameraModel(camera.model).name;
    text += ' ';
    AppendInt(&text, camera.width);
    text += ' ';
    AppendInt(&text, camera.height);
    for (double param : camera.params) {
      text += ' ';
      AppendNumber(&text, param);
    }
    text += '\n';
  }
  out << text;
}

void WriteImagesText(std::ostream& out, const std::vector<Image>& images) {
  size_t observations = 0;
  for (const Image& image : images) observations += image.points2D.size();
  std::string text;
  text += "# Image list with two lines of data per image:\n";
  text += "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n";
  text += "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  text += "# Number of images: " + std::to_string(images.size()) + ", mean observations per image: ";
  AppendNumber(&text, images.empty() ? 0.0 : static_cast<double>(observations) / images.size());
  text += '\n';
  for (const Image& image : images) {
    const glm::dquat& q = image.cam_from_world.rotation;
    const glm::dvec3& t = image.cam_from_world.translation;
    AppendInt(&text, image.image_id);
    for (double v : {q.w, q.x, q.y, q.z, t.x, t.y, t.z}) {
      text += ' ';
      AppendNumber(&text, v);
    }
    text += ' ';
    AppendInt(&text, image.camera_id);
    text += ' ';
    text += image.name;
    text += '\n';
    bool first = true;
    for (const Point2D& point : image.points2D) {
      if (!first) text += ' ';
      first = false;
      AppendNumber(&text, point.xy.x);
      text += ' ';
      AppendNumber(&text, point.xy.y);
      text += ' ';
      if (point.point3D_id == kInvalidPoint3DId) {
        text += "-1";
      } else {
        AppendInt(&text, point.point3D_id);
      }
    }
    text += '\n';
    if (text.size() > (1u << 20)) {
      out << text;
      text.clear();
    }
  }
  out << text;
}

void WritePoints3DText(std::ostream& out, const std::vector<Point3D>& points) {
  size_t track_total = 0;
  for (const Point3D& point : points) track_total += point.track.size();
  std::string text;
  text += "# 3D point list with one line of data per point:\n";
  text += "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  text += "# Number of points: " + std::to_string(points.size()) + ", mean track length: ";
  AppendNumber(&text, points.empty() ? 0.0 : static_cast<double>(track_total) / points.size());
  text += '\n';
  for (const Point3D& point : points) {
    AppendInt(&text, point.point3D_id);
    for (double v : {point.xyz.x, point.xyz.y, point.xyz.z}) {
      text += ' ';
      AppendNumber(&text, v);
    }
    for (uint8_t c : point.color) {
      text += ' ';
      AppendInt(&text, static_cast<unsigned>(c));
    }
    text += ' ';
    AppendNumber(&text, point.error);
    for (const TrackElement& element : point.track) {
      text += ' ';
      AppendInt(&text, element.image_id);
      text += ' ';
      AppendInt(&text, element.point2D_idx);
    }
    text += '\n';
    if (text.size() > (1u << 20)) {
      out << text;
      text.clear();
    }
  }
  out << text;
}

}  // namespace vdtm
