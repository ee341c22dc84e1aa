#include "civnav/structured_light/camera_io.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

namespace civnav::structured_light {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = std::string(CIVNAV_BINARY_DIR) + "/sl_camera_io_" + name;
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& spec) {
  try {
    LoadCamera(spec);
  } catch (const CameraFileError& e) {
    return e.what();
  }
  return "";
}

const char* const kOpenCvYaml = R"(%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 320.5, 0., 501., 240.25, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.02, 0.001, -0.002, 0.003 ]
)";

void ExpectTheSameCamera(const CameraIntrinsics& c, bool k3 = true) {
  EXPECT_DOUBLE_EQ(c.fx, 500);
  EXPECT_DOUBLE_EQ(c.fy, 501);
  EXPECT_DOUBLE_EQ(c.cx, 320.5);
  EXPECT_DOUBLE_EQ(c.cy, 240.25);
  EXPECT_DOUBLE_EQ(c.k1, -0.1);
  EXPECT_DOUBLE_EQ(c.k2, 0.02);
  EXPECT_DOUBLE_EQ(c.p1, 0.001);
  EXPECT_DOUBLE_EQ(c.p2, -0.002);
  EXPECT_DOUBLE_EQ(c.k3, k3 ? 0.003 : 0.0);
}

TEST(CameraIo, OpenCvYaml) {
  const CameraIntrinsics c = LoadCamera(Write("opencv.yaml", kOpenCvYaml));
  ExpectTheSameCamera(c);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
}

TEST(CameraIo, OpenCvYamlVariantNamesWithoutSize) {
  std::string t = kOpenCvYaml;
  t.replace(t.find("image_width: 640\nimage_height: 480\n"), 34, "");
  t.replace(t.find("camera_matrix"), 13, "cameraMatrix");
  t.replace(t.find("distortion_coefficients"), 23, "distCoeffs");
  const CameraIntrinsics c = LoadCamera(Write("variant.yaml", t));
  ExpectTheSameCamera(c);
  EXPECT_FALSE(c.HasImageSize());
}

TEST(CameraIo, FlatKAndDWithFourCoefficients) {
  const CameraIntrinsics c =
      LoadCamera(Write("flat.yaml",
                       "%YAML:1.0\nK: [ 500, 0, 320.5, 0, 501, 240.25, 0, 0, 1 ]\n"
                       "D: [ -0.1, 0.02, 0.001, -0.002 ]\n"));
  ExpectTheSameCamera(c, false);
}

TEST(CameraIo, OpenCvXml) {
  const CameraIntrinsics c = LoadCamera(Write("opencv.xml", R"(<?xml version="1.0"?>
<opencv_storage>
<image_width>640</image_width>
<image_height>480</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    500. 0. 320.5 0. 501. 240.25 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    -0.1 0.02 0.001 -0.002 0.003</data></distortion_coefficients>
</opencv_storage>
)"));
  ExpectTheSameCamera(c);
  EXPECT_EQ(c.width, 640);
}

TEST(CameraIo, RosCameraInfoYaml) {
  // As camera_calibration_parsers writes it: no %YAML line, {rows, cols, data} maps, R and P.
  const CameraIntrinsics c = LoadCamera(Write("ros.yaml", R"(image_width: 640
image_height: 480
camera_name: narrow_stereo
camera_matrix:
  rows: 3
  cols: 3
  data: [500, 0, 320.5, 0, 501, 240.25, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.1, 0.02, 0.001, -0.002, 0.003]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [400, 0, 300, 0, 0, 400, 200, 0, 0, 0, 1, 0]
)"));
  ExpectTheSameCamera(c);  // P's different focal length is not applied
  EXPECT_EQ(c.height, 480);
}

TEST(CameraIo, RosCameraInfoMessageStyle) {
  // As `rostopic echo` prints a sensor_msgs/CameraInfo.
  const CameraIntrinsics c = LoadCamera(Write("ros_msg.yaml", R"(header:
  seq: 3
  frame_id: "camera"
height: 480
width: 640
distortion_model: "plumb_bob"
D: [-0.1, 0.02, 0.001, -0.002, 0.003]
K: [500.0, 0.0, 320.5, 0.0, 501.0, 240.25, 0.0, 0.0, 1.0]
R: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
P: [500.0, 0.0, 320.5, 0.0, 0.0, 501.0, 240.25, 0.0, 0.0, 0.0, 1.0, 0.0]
binning_x: 0
binning_y: 0
)"));
  ExpectTheSameCamera(c);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
}

TEST(CameraIo, NumpySavetxtPair) {
  // np.savetxt("K.txt", K); np.savetxt("D.txt", D) with D 1-D (one value per line).
  const std::string k = Write("K.txt",
                              "5.000000000000000000e+02 0.000000000000000000e+00 "
                              "3.205000000000000000e+02\n"
                              "0.000000000000000000e+00 5.010000000000000000e+02 "
                              "2.402500000000000000e+02\n"
                              "0.000000000000000000e+00 0.000000000000000000e+00 "
                              "1.000000000000000000e+00\n");
  const std::string d = Write("D.txt",
                              "-1.000000000000000056e-01\n2.000000000000000042e-02\n"
                              "1.000000000000000021e-03\n-2.000000000000000042e-03\n"
                              "2.999999999999999940e-03\n");
  CameraIntrinsics c = LoadCamera(k + "," + d);
  ExpectTheSameCamera(c);
  EXPECT_FALSE(c.HasImageSize());
  // D as one row (shape (1, 5)), comma-delimited, with a header comment.
  const std::string d2 = Write("D2.txt", "# k1 k2 p1 p2 k3\n-0.1,0.02,0.001,-0.002,0.003\n");
  ExpectTheSameCamera(LoadCamera(k + "," + d2));
}

TEST(CameraIo, ErrorsNameTheFileAndKey) {
  const std::string missing_d =
      Write("missing_d.yaml", "%YAML:1.0\nK: [ 500, 0, 320.5, 0, 501, 240.25, 0, 0, 1 ]\n");
  std::string e = ErrorOf(missing_d);
  EXPECT_NE(e.find(missing_d), std::string::npos) << e;
  EXPECT_NE(e.find("distortion_coefficients"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;

  e = ErrorOf(Write("missing_k.yaml", "%YAML:1.0\nD: [ 0, 0, 0, 0 ]\n"));
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;

  e = ErrorOf(Write("shape.yaml", "%YAML:1.0\nK: [ 500, 0, 320, 0, 501, 240 ]\nD: [0,0,0,0]\n"));
  EXPECT_NE(e.find("K: expected 3x3"), std::string::npos) << e;

  e = ErrorOf(
      Write("dshape.yaml", "%YAML:1.0\nK: [ 500, 0, 320, 0, 501, 240, 0, 0, 1 ]\nD: [0.1, 0.2]\n"));
  EXPECT_NE(e.find("D: expected 1x4 or 1x5"), std::string::npos) << e;

  e = ErrorOf(Write("rowscols.yaml",
                    "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 2, 3]\nD: [0,0,0,0]\n"));
  EXPECT_NE(e.find("camera_matrix: rows x cols = 3x3 but data has 3"), std::string::npos) << e;

  e = ErrorOf(Write("nan.yaml",
                    "%YAML:1.0\nK: [ 500, 0, 320, 0, 501, 240, 0, 0, 1 ]\nD: [.nan, 0, 0, 0]\n"));
  EXPECT_NE(e.find("D: data holds a non-finite value"), std::string::npos) << e;

  e = ErrorOf(
      Write("fx.yaml", "%YAML:1.0\nK: [ -500, 0, 320, 0, 501, 240, 0, 0, 1 ]\nD: [0, 0, 0, 0]\n"));
  EXPECT_NE(e.find("K: fx and fy must be > 0"), std::string::npos) << e;

  e = ErrorOf(
      Write("skew.yaml", "%YAML:1.0\nK: [ 500, 3, 320, 0, 501, 240, 0, 0, 1 ]\nD: [0, 0, 0, 0]\n"));
  EXPECT_NE(e.find("K: not a pinhole camera matrix"), std::string::npos) << e;

  e = ErrorOf(Write("fisheye.yaml",
                    "%YAML:1.0\nK: [ 500, 0, 320, 0, 501, 240, 0, 0, 1 ]\nD: [0, 0, 0, 0]\n"
                    "distortion_model: equidistant\n"));
  EXPECT_NE(e.find("distortion_model: \"equidistant\" is not supported"), std::string::npos) << e;

  e = ErrorOf(Write("half_size.yaml",
                    "%YAML:1.0\nK: [ 500, 0, 320, 0, 501, 240, 0, 0, 1 ]\nD: [0, 0, 0, 0]\n"
                    "image_width: 640\n"));
  EXPECT_NE(e.find("image_height: missing"), std::string::npos) << e;

  e = ErrorOf("/nonexistent/cam.yaml");
  EXPECT_NE(e.find("/nonexistent/cam.yaml: cannot open"), std::string::npos) << e;

  e = ErrorOf(Write("garbage.yaml", "%YAML:1.0\n: : [\n"));
  EXPECT_NE(e.find("garbage.yaml"), std::string::npos) << e;
  EXPECT_FALSE(e.empty());

  const std::string k_bad = Write("Kbad.txt", "500 0 320\n0 501 240\n");
  const std::string d_ok = Write("Dok.txt", "0 0 0 0\n");
  e = ErrorOf(k_bad + "," + d_ok);
  EXPECT_NE(e.find("Kbad.txt: K: expected 3x3, got 2x3"), std::string::npos) << e;
  const std::string k_nan = Write("Knan.txt", "500 0 320\n0 nan 240\n0 0 1\n");
  e = ErrorOf(k_nan + "," + d_ok);
  EXPECT_NE(e.find("Knan.txt: line 2: \"nan\" is not finite"), std::string::npos) << e;
  const std::string k_word = Write("Kword.txt", "500 0 320\n0 5x1 240\n0 0 1\n");
  e = ErrorOf(k_word + "," + d_ok);
  EXPECT_NE(e.find("line 2: \"5x1\" is not a number"), std::string::npos) << e;
  const std::string k_ok = Write("Kok.txt", "500 0 320\n0 501 240\n0 0 1\n");
  e = ErrorOf(k_ok + ",/nonexistent/D.txt");
  EXPECT_NE(e.find("/nonexistent/D.txt: cannot open the distortion file"), std::string::npos) << e;
  EXPECT_EQ(ErrorOf(k_ok + "," + d_ok), "");
}

TEST(CameraIo, RealTranscribedKheraCalibration) {
  const std::string path = std::string(CIVNAV_DATA_DIR) + "/stripe/khera/calib_transcribed.yaml";
  if (!std::ifstream(path)) GTEST_SKIP() << "real calibration absent: " << path;
  const CameraIntrinsics c = LoadCamera(path);
  EXPECT_DOUBLE_EQ(c.fx, 514.41205);
  EXPECT_DOUBLE_EQ(c.fy, 685.92876);
  EXPECT_DOUBLE_EQ(c.cx, 329.83671);
  EXPECT_DOUBLE_EQ(c.cy, 237.71471);
  EXPECT_DOUBLE_EQ(c.k1, -0.350373);
  EXPECT_DOUBLE_EQ(c.k2, 0.158447);
  EXPECT_DOUBLE_EQ(c.p1, 0.000735);
  EXPECT_DOUBLE_EQ(c.p2, -0.000231);
  EXPECT_DOUBLE_EQ(c.k3, 0.0);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  // The strong barrel distortion does not fold inside this image.
  EXPECT_EQ(BuildValidityMask(Camera(c)).masked, 0);
}

}  // namespace
}  // namespace civnav::structured_light
