#include "importers/colmap/colmap_io.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <locale>
#include <random>
#include <sstream>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/error.h"

namespace vdtm {
namespace {

// A seeded synthetic model that exercises every camera model, invalid and valid 2D points and
// consistent tracks.
Reconstruction SyntheticModel(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Reconstruction model;
  for (const CameraModelInfo& info : AllCameraModels()) {
    Camera camera;
    camera.camera_id = static_cast<uint32_t>(model.cameras.size() + 1);
    camera.model = info.id;
    camera.width = 640 + static_cast<uint64_t>(rng() % 1000);
    camera.height = 480 + static_cast<uint64_t>(rng() % 1000);
    for (int i = 0; i < info.num_params; ++i) camera.params.push_back(0.01 * unit(rng));
    for (int idx : info.focal_idxs) camera.params[idx] = 500.0 + 1000.0 * std::abs(unit(rng));
    camera.params[info.pp_idxs[0]] = camera.width / 2.0 + unit(rng);
    camera.params[info.pp_idxs[1]] = camera.height / 2.0 + unit(rng);
    model.cameras.push_back(camera);
  }
  for (uint32_t i = 0; i < 15; ++i) {
    Image image;
    image.image_id = 100 + i * 3;
    image.camera_id = model.cameras[i % model.cameras.size()].camera_id;
    image.name = "sub/photo_" + std::to_string(i) + ".jpg";
    image.cam_from_world.rotation =
        glm::normalize(glm::dquat(1.0 + unit(rng), unit(rng), unit(rng), unit(rng)));
    image.cam_from_world.translation = glm::dvec3(unit(rng), unit(rng), unit(rng)) * 1e3;
    const int num_points = (i == 4) ? 0 : 20 + static_cast<int>(rng() % 20);
    for (int p = 0; p < num_points; ++p) {
      image.points2D.push_back(Point2D{glm::dvec2(1000.0 * std::abs(unit(rng)), 800.0 * std::abs(unit(rng))),
                                       kInvalidPoint3DId});
    }
    model.images.push_back(image);
  }
  uint64_t next_id = 7;
  for (Image& image : model.images) {
    for (uint32_t p = 0; p < image.points2D.size(); p += 2) {
      Point3D point;
      point.point3D_id = next_id;
      next_id += 1 + rng() % 5;
      point.xyz = glm::dvec3(unit(rng), unit(rng), unit(rng)) * 1e6;  // geo-registered range
      point.color = {static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng())};
      point.error = std::abs(unit(rng));
      point.track.push_back(TrackElement{image.image_id, p});
      image.points2D[p].point3D_id = point.point3D_id;
      model.points3D.push_back(point);
    }
  }
  model.RebuildIndex();
  return model;
}

void ExpectSameModel(const Reconstruction& a, const Reconstruction& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    EXPECT_EQ(a.cameras[i].camera_id, b.cameras[i].camera_id);
    EXPECT_EQ(a.cameras[i].model, b.cameras[i].model);
    EXPECT_EQ(a.cameras[i].width, b.cameras[i].width);
    EXPECT_EQ(a.cameras[i].height, b.cameras[i].height);
    EXPECT_EQ(a.cameras[i].params, b.cameras[i].params);
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (size_t i = 0; i < a.images.size(); ++i) {
    const Image& x = a.images[i];
    const Image& y = b.images[i];
    EXPECT_EQ(x.image_id, y.image_id);
    EXPECT_EQ(x.camera_id, y.camera_id);
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.cam_from_world.rotation, y.cam_from_world.rotation);
    EXPECT_EQ(x.cam_from_world.translation, y.cam_from_world.translation);
    ASSERT_EQ(x.points2D.size(), y.points2D.size());
    for (size_t p = 0; p < x.points2D.size(); ++p) {
      EXPECT_EQ(x.points2D[p].xy, y.points2D[p].xy);
      EXPECT_EQ(x.points2D[p].point3D_id, y.points2D[p].point3D_id);
    }
  }
  ASSERT_EQ(a.points3D.size(), b.points3D.size());
  for (size_t i = 0; i < a.points3D.size(); ++i) {
    EXPECT_EQ(a.points3D[i].point3D_id, b.points3D[i].point3D_id);
    EXPECT_EQ(a.points3D[i].xyz, b.points3D[i].xyz);
    EXPECT_EQ(a.points3D[i].color, b.points3D[i].color);
    EXPECT_EQ(a.points3D[i].error, b.points3D[i].error);
    ASSERT_EQ(a.points3D[i].track.size(), b.points3D[i].track.size());
    for (size_t t = 0; t < a.points3D[i].track.size(); ++t) {
      EXPECT_EQ(a.points3D[i].track[t].image_id, b.points3D[i].track[t].image_id);
      EXPECT_EQ(a.points3D[i].track[t].point2D_idx, b.points3D[i].track[t].point2D_idx);
    }
  }
}

struct Serialized {
  std::string cameras, images, points;
};

Serialized Write(const Reconstruction& model, ColmapFormat format) {
  std::ostringstream c, i, p;
  if (format == ColmapFormat::kBinary) {
    WriteCamerasBinary(c, model.cameras);
    WriteImagesBinary(i, model.images);
    WritePoints3DBinary(p, model.points3D);
  } else {
    WriteCamerasText(c, model.cameras);
    WriteImagesText(i, model.images);
    WritePoints3DText(p, model.points3D);
  }
  return {c.str(), i.str(), p.str()};
}

Reconstruction Read(const Serialized& s, ColmapFormat format) {
  std::istringstream c(s.cameras), i(s.images), p(s.points);
  Reconstruction model;
  if (format == ColmapFormat::kBinary) {
    model.cameras = ReadCamerasBinary(c, "cameras.bin");
    model.images = ReadImagesBinary(i, "images.bin");
    model.points3D = ReadPoints3DBinary(p, "points3D.bin");
  } else {
    model.cameras = ReadCamerasText(c, "cameras.txt");
    model.images = ReadImagesText(i, "images.txt");
    model.points3D = ReadPoints3DText(p, "points3D.txt");
  }
  return model;
}

TEST(ColmapIo, BinaryRoundTripIsBitExact) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    const Reconstruction model = SyntheticModel(seed);
    const Serialized first = Write(model, ColmapFormat::kBinary);
    const Reconstruction read = Read(first, ColmapFormat::kBinary);
    ExpectSameModel(model, read);
    const Serialized second = Write(read, ColmapFormat::kBinary);
    EXPECT_EQ(first.cameras, second.cameras);
    EXPECT_EQ(first.images, second.images);
    EXPECT_EQ(first.points, second.points);
  }
}

TEST(ColmapIo, TextRoundTripIsValueExact) {
  const Reconstruction model = SyntheticModel(4);
  const Reconstruction read = Read(Write(model, ColmapFormat::kText), ColmapFormat::kText);
  ExpectSameModel(model, read);
}

TEST(ColmapIo, TextAndBinaryAgree) {
  const Reconstruction model = SyntheticModel(5);
  const Reconstruction via_text = Read(Write(model, ColmapFormat::kText), ColmapFormat::kText);
  const Serialized binary = Write(via_text, ColmapFormat::kBinary);
  EXPECT_EQ(binary.points, Write(model, ColmapFormat::kBinary).points);
  ExpectSameModel(model, Read(binary, ColmapFormat::kBinary));
}

// A locale whose decimal separator is a comma, as in de_DE; reading and writing must ignore it.
struct CommaDecimal : std::numpunct<char> {
  char do_decimal_point() const override { return ','; }
  char do_thousands_sep() const override { return '.'; }
  std::string do_grouping() const override { return "\3"; }
};

TEST(ColmapIo, TextIsLocaleIndependent) {
  const std::locale previous = std::locale::global(std::locale(std::locale::classic(), new CommaDecimal));
  const Reconstruction model = SyntheticModel(6);
  const Serialized text = Write(model, ColmapFormat::kText);
  const Reconstruction read = Read(text, ColmapFormat::kText);
  std::locale::global(previous);
  EXPECT_NE(text.cameras.find('.'), std::string::npos);
  ExpectSameModel(model, read);
}

TEST(ColmapIo, FolderRoundTripAndFormatDetection) {
  const auto dir = std::filesystem::temp_directory_path() / ("vdtm_colmap_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const Reconstruction model = SyntheticModel(7);
  WriteReconstruction(model, dir / "txt", ColmapFormat::kText);
  WriteReconstruction(model, dir / "bin", ColmapFormat::kBinary);
  EXPECT_EQ(DetectColmapFormat(dir / "txt"), ColmapFormat::kText);
  EXPECT_EQ(DetectColmapFormat(dir / "bin"), ColmapFormat::kBinary);
  ExpectSameModel(model, ReadReconstruction(dir / "txt"));
  const Reconstruction bin = ReadReconstruction(dir / "bin");
  ExpectSameModel(model, bin);
  ASSERT_NE(bin.FindImageByName("sub/photo_3.jpg"), nullptr);
  EXPECT_EQ(bin.FindImageByName("sub/photo_3.jpg")->image_id, 109u);
  // Nothing but the three model files is left behind (no temporaries).
  size_t files = 0;
  for ([[maybe_unused]] const auto& entry : std::filesystem::directory_iterator(dir / "bin")) ++files;
  EXPECT_EQ(files, 3u);
  std::filesystem::remove_all(dir);
}

TEST(ColmapIo, ReadsCommentsBlankLinesAndCrlf) {
  std::istringstream in("# comment\r\n\r\n1 PINHOLE 640 480 500 510 320 240\r\n  \n2 SIMPLE_RADIAL 10 20 30 5 10 0.1\n");
  const auto cameras = ReadCamerasText(in, "cameras.txt");
  ASSERT_EQ(cameras.size(), 2u);
  EXPECT_EQ(cameras[0].model, CameraModelId::kPinhole);
  EXPECT_EQ(cameras[1].params, (std::vector<double>{30, 5, 10, 0.1}));
}

TEST(ColmapIo, NumericModelIdInTextIsAccepted) {
  std::istringstream in("3 1 640 480 500 510 320 240\n");
  EXPECT_EQ(ReadCamerasText(in, "cameras.txt")[0].model, CameraModelId::kPinhole);
}

TEST(ColmapIo, SlightlyNonUnitQuaternionIsNormalised) {
  std::istringstream in("1 1.0001 0 0 0 0 0 0 1 a.jpg\n\n");
  const auto images = ReadImagesText(in, "images.txt");
  ASSERT_EQ(images.size(), 1u);
  EXPECT_DOUBLE_EQ(images[0].cam_from_world.rotation.w, 1.0);
}

// ---- malformed input: one test per case, each asserting the exact message --------------------

template <typename Fn>
std::string ErrorOf(Fn&& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string CamerasTextError(const std::string& text) {
  return ErrorOf([&] {
    std::istringstream in(text);
    ReadCamerasText(in, "cameras.txt");
  });
}

std::string ImagesTextError(const std::string& text) {
  return ErrorOf([&] {
    std::istringstream in(text);
    ReadImagesText(in, "images.txt");
  });
}

std::string PointsTextError(const std::string& text) {
  return ErrorOf([&] {
    std::istringstream in(text);
    ReadPoints3DText(in, "points3D.txt");
  });
}

TEST(ColmapIoErrors, UnknownModelName) {
  EXPECT_EQ(CamerasTextError("# x\n1 EQUIRECTANGULAR 10 10 1 2 3\n"),
            "cameras.txt:2: unsupported camera model 'EQUIRECTANGULAR'; expected one of COLMAP "
            "3.8's models (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, ...)");
}

TEST(ColmapIoErrors, NewerModelIdInText) {
  EXPECT_EQ(CamerasTextError("1 11 10 10 1 2 3\n"),
            "cameras.txt:1: unsupported camera model id 11 (COLMAP 3.8 defines 0..10)");
}

TEST(ColmapIoErrors, WrongParameterCount) {
  EXPECT_EQ(CamerasTextError("1 PINHOLE 640 480 500 320 240\n"),
            "cameras.txt:1: camera 1 (PINHOLE) has 3 parameters; expected 4 (fx, fy, cx, cy)");
}

TEST(ColmapIoErrors, InfiniteIntrinsic) {
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 640 480 inf 320 240\n"),
            "cameras.txt:1: camera parameter 1 is not a finite number (inf)");
}

TEST(ColmapIoErrors, NonPositiveFocal) {
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 640 480 -5 320 240\n"),
            "cameras.txt:1: camera 1 has a non-positive focal length (-5)");
}

TEST(ColmapIoErrors, ZeroImageSize) {
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 0 480 500 320 240\n"),
            "cameras.txt:1: camera 1 has a zero image size; expected WIDTH and HEIGHT > 0");
}

TEST(ColmapIoErrors, NotANumber) {
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 640 4x0 500 320 240\n"),
            "cameras.txt:1: expected HEIGHT (an integer in range), got '4x0'");
}

TEST(ColmapIoErrors, ByteOrderMarkIsSkippedAndOddBytesAreShown) {
  EXPECT_EQ(CamerasTextError("\xEF\xBB\xBF# written on Windows\n1 SIMPLE_PINHOLE 640 0 500 320 240\n"),
            "cameras.txt:2: camera 1 has a zero image size; expected WIDTH and HEIGHT > 0");
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 640 \xC2\xA0" "480 500 320 240\n"),
            "cameras.txt:1: expected HEIGHT (an integer in range), got '\\xC2\\xA0480'");
}

TEST(ColmapIoErrors, DuplicateCameraId) {
  EXPECT_EQ(CamerasTextError("1 SIMPLE_PINHOLE 640 480 500 320 240\n1 SIMPLE_PINHOLE 640 480 500 320 240\n"),
            "cameras.txt:2: duplicate camera id 1");
}

TEST(ColmapIoErrors, NanInPose) {
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 nan 0 0 1 a.jpg\n\n"),
            "images.txt:1: TX is not a finite number (nan)");
}

TEST(ColmapIoErrors, ZeroQuaternion) {
  EXPECT_EQ(ImagesTextError("1 0 0 0 0 0 0 0 1 a.jpg\n\n"),
            "images.txt:1: rotation quaternion (QW QX QY QZ) is zero; expected a unit quaternion");
}

TEST(ColmapIoErrors, DuplicateImageId) {
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 0 0 0 1 a.jpg\n\n1 1 0 0 0 0 0 0 1 b.jpg\n\n"),
            "images.txt:3: duplicate image id 1");
}

TEST(ColmapIoErrors, NameEscapingImagesFolder) {
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 0 0 0 1 ../secret.jpg\n\n"),
            "images.txt:1: image name '../secret.jpg' escapes the images folder through '..'");
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 0 0 0 1 /etc/passwd\n\n"),
            "images.txt:1: image name '/etc/passwd' is an absolute path; expected a path inside "
            "the images folder");
}

TEST(ColmapIoErrors, MissingPoints2DLine) {
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 0 0 0 1 a.jpg\n"),
            "images.txt:1: file ends before the POINTS2D line of image 1");
}

TEST(ColmapIoErrors, TruncatedPoints2D) {
  EXPECT_EQ(ImagesTextError("1 1 0 0 0 0 0 0 1 a.jpg\n1.5 2.5 -1 3.5\n"),
            "images.txt:2: line ends before POINTS2D y");
}

TEST(ColmapIoErrors, NanPoint) {
  EXPECT_EQ(PointsTextError("1 0 nan 0 10 20 30 0.5 1 0\n"),
            "points3D.txt:1: Y is not a finite number (nan)");
}

TEST(ColmapIoErrors, ColourOutOfRange) {
  EXPECT_EQ(PointsTextError("1 0 0 0 10 256 30 0.5 1 0\n"),
            "points3D.txt:1: expected G (an integer in range), got '256'");
}

TEST(ColmapIoErrors, DuplicatePointId) {
  EXPECT_EQ(PointsTextError("5 0 0 0 1 2 3 0.5\n5 0 0 0 1 2 3 0.5\n"),
            "points3D.txt:2: duplicate point3D id 5");
}

TEST(ColmapIoErrors, IncompleteTrack) {
  EXPECT_EQ(PointsTextError("5 0 0 0 1 2 3 0.5 1\n"),
            "points3D.txt:1: line ends before track POINT2D_IDX");
}

std::string CamerasBinaryError(const std::string& bytes) {
  return ErrorOf([&] {
    std::istringstream in(bytes);
    ReadCamerasBinary(in, "cameras.bin");
  });
}

TEST(ColmapIoErrors, TruncatedBinary) {
  Reconstruction two;
  two.cameras.push_back(Camera{1, CameraModelId::kSimplePinhole, 10, 10, {1, 2, 3}});
  two.cameras.push_back(Camera{2, CameraModelId::kOpenCV, 10, 10, {1, 1, 2, 3, 0, 0, 0, 0}});
  const std::string full = Write(two, ColmapFormat::kBinary).cameras;
  ASSERT_EQ(full.size(), 144u);
  EXPECT_EQ(CamerasBinaryError(full.substr(0, 130)),
            "cameras.bin: byte 128: file ends inside camera parameter; expected 8 more bytes, 2 left");
  Reconstruction model = SyntheticModel(8);
  EXPECT_EQ(CamerasBinaryError(full.substr(0, 5)),
            "cameras.bin: byte 0: file ends inside camera count; expected 8 more bytes, 5 left");
  // Cutting into the last image's 2D points: its count no longer fits what follows.
  const Image& last = model.images.back();
  const std::string images = Write(model, ColmapFormat::kBinary).images;
  const size_t count_at = images.size() - last.points2D.size() * 24 - 8;
  EXPECT_EQ(ErrorOf([&] {
              std::istringstream in(images.substr(0, images.size() - 3));
              ReadImagesBinary(in, "images.bin");
            }),
            "images.bin: byte " + std::to_string(count_at) + ": POINTS2D count is " +
                std::to_string(last.points2D.size()) + ", but only " +
                std::to_string(last.points2D.size() * 24 - 3) + " bytes follow (at least 24 per entry)");
}

TEST(ColmapIoErrors, CountLargerThanFile) {
  std::string bytes(8, '\0');
  const uint64_t huge = uint64_t{1} << 40;
  std::memcpy(bytes.data(), &huge, 8);
  bytes += std::string(100, '\0');
  EXPECT_EQ(CamerasBinaryError(bytes),
            "cameras.bin: byte 0: camera count is 1099511627776, but only 100 bytes follow (at "
            "least 48 per entry)");
  EXPECT_EQ(ErrorOf([&] {
              std::istringstream in(bytes);
              ReadPoints3DBinary(in, "points3D.bin");
            }),
            "points3D.bin: byte 0: point count is 1099511627776, but only 100 bytes follow (at "
            "least 51 per entry)");
}

TEST(ColmapIoErrors, UnknownModelIdBinary) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kSimplePinhole, 10, 10, {1, 2, 3}});
  std::string bytes = Write(model, ColmapFormat::kBinary).cameras;
  const int32_t newer = 11;
  std::memcpy(bytes.data() + 12, &newer, 4);
  EXPECT_EQ(CamerasBinaryError(bytes),
            "cameras.bin: byte 12: unsupported camera model id 11 (COLMAP 3.8 defines 0..10)");
}

TEST(ColmapIoErrors, TrailingBytes) {
  Reconstruction model;
  model.cameras.push_back(Camera{1, CameraModelId::kSimplePinhole, 10, 10, {1, 2, 3}});
  const std::string bytes = Write(model, ColmapFormat::kBinary).cameras + "xyz";
  EXPECT_EQ(CamerasBinaryError(bytes), "cameras.bin: byte 56: 3 unexpected bytes after the last entry");
}

TEST(ColmapIoErrors, NanPointBinary) {
  Reconstruction model = SyntheticModel(9);
  model.points3D.resize(1);
  model.points3D[0].xyz.z = std::numeric_limits<double>::quiet_NaN();
  const std::string bytes = Write(model, ColmapFormat::kBinary).points;
  EXPECT_EQ(ErrorOf([&] {
              std::istringstream in(bytes);
              ReadPoints3DBinary(in, "points3D.bin");
            }),
            "points3D.bin: byte 32: Z is not a finite number (nan)");
}

class ModelFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("vdtm_model_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void Put(const std::string& file, const std::string& text) {
    std::ofstream(dir_ / file, std::ios::binary) << text;
  }
  std::string Error() { return ErrorOf([&] { ReadReconstruction(dir_); }); }
  std::string Path(const std::string& file) { return (dir_ / file).string(); }
  std::filesystem::path dir_;
};

TEST_F(ModelFolder, ImageRefersToMissingCamera) {
  Put("cameras.txt", "1 SIMPLE_PINHOLE 640 480 500 320 240\n");
  Put("images.txt", "# header\n1 1 0 0 0 0 0 0 1 a.jpg\n\n2 1 0 0 0 0 0 0 7 b.jpg\n\n");
  Put("points3D.txt", "");
  EXPECT_EQ(Error(), Path("images.txt") +
                         ":4: image 2 (b.jpg) refers to camera 7, which cameras.txt does not define");
}

TEST_F(ModelFolder, TrackRefersToMissingImage) {
  Put("cameras.txt", "1 SIMPLE_PINHOLE 640 480 500 320 240\n");
  Put("images.txt", "1 1 0 0 0 0 0 0 1 a.jpg\n10 20 1\n");
  Put("points3D.txt", "1 0 0 1 1 2 3 0.5 1 0\n2 0 0 1 1 2 3 0.5 1 0 9 0\n");
  EXPECT_EQ(Error(), Path("points3D.txt") +
                         ":2: point 2 has a track element in image 9, which images.txt does not "
                         "define");
}

TEST_F(ModelFolder, TrackRefersToMissing2DPoint) {
  Put("cameras.txt", "1 SIMPLE_PINHOLE 640 480 500 320 240\n");
  Put("images.txt", "1 1 0 0 0 0 0 0 1 a.jpg\n10 20 1\n");
  Put("points3D.txt", "1 0 0 1 1 2 3 0.5 1 3\n");
  EXPECT_EQ(Error(), Path("points3D.txt") +
                         ":1: point 1 refers to 2D point 3 of image 1, which has only 1");
}

TEST_F(ModelFolder, DuplicateImageName) {
  Put("cameras.txt", "1 SIMPLE_PINHOLE 640 480 500 320 240\n");
  Put("images.txt", "1 1 0 0 0 0 0 0 1 a.jpg\n\n2 1 0 0 0 0 0 0 1 a.jpg\n\n");
  Put("points3D.txt", "");
  EXPECT_EQ(Error(), Path("images.txt") + ":3: duplicate image name 'a.jpg'");
}

TEST_F(ModelFolder, MissingFile) {
  Put("cameras.txt", "1 SIMPLE_PINHOLE 640 480 500 320 240\n");
  Put("images.txt", "");
  EXPECT_EQ(Error(), Path("points3D.txt") + ": file not found; expected a COLMAP model file");
}

TEST_F(ModelFolder, NoModelAtAll) {
  EXPECT_EQ(Error(), dir_.string() +
                         ": no COLMAP model here; expected cameras.bin or cameras.txt (with images "
                         "and points3D beside it)");
}

TEST_F(ModelFolder, BinaryCrossFileErrorNamesByteOffset) {
  Reconstruction model = SyntheticModel(10);
  model.images[1].camera_id = 999;
  WriteReconstruction(model, dir_, ColmapFormat::kBinary);
  const std::string error = Error();
  EXPECT_EQ(error.rfind(Path("images.bin") + ": byte ", 0), 0u) << error;
  EXPECT_NE(error.find("refers to camera 999, which cameras.bin does not define"), std::string::npos)
      << error;
}

TEST(ColmapIo, RealLundDoorModelLoads) {
  const std::filesystem::path dir = std::filesystem::path(VDTM_SOURCE_DIR) / ".." / "shared" /
                                    "datasets" / "lund_door" / "sparse" / "0";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "dataset not present at " << dir;
  std::vector<std::string> warnings;
  const Reconstruction model = ReadReconstruction(dir, &warnings);
  EXPECT_EQ(model.cameras.size(), 1u);
  EXPECT_EQ(model.cameras[0].model, CameraModelId::kSimpleRadial);
  EXPECT_EQ(model.images.size(), 12u);
  EXPECT_EQ(model.points3D.size(), 11384u);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  // Through binary and back: the same model.
  std::ostringstream bin;
  WritePoints3DBinary(bin, model.points3D);
  std::istringstream in(bin.str());
  const auto points = ReadPoints3DBinary(in, "points3D.bin");
  ASSERT_EQ(points.size(), model.points3D.size());
  EXPECT_EQ(points[100].xyz, model.points3D[100].xyz);
}

}  // namespace
}  // namespace vdtm
