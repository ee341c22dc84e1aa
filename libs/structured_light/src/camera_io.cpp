#include "civnav/structured_light/camera_io.h"

#include <sys/stat.h>
#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <vector>

namespace civnav::structured_light {
namespace {

std::string Join(const std::string& file, const std::string& key, const std::string& what) {
  std::string s = file;
  if (!key.empty()) s += ": " + key;
  return s + ": " + what;
}

bool IsRegularFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

struct Matrix {
  int rows = 0, cols = 0;
  std::vector<double> data;
};

std::string Shape(const Matrix& m) { return std::to_string(m.rows) + "x" + std::to_string(m.cols); }

// Reads a FileStorage node as a matrix: a map with rows, cols, data (OpenCV's !!opencv-matrix or
// ROS's {rows, cols, data}) or a flat sequence (rows = 1).
Matrix ReadMatrix(const cv::FileNode& node, const std::string& file, const std::string& key) {
  Matrix m;
  cv::FileNode data;
  if (node.isMap()) {
    const cv::FileNode r = node["rows"], c = node["cols"];
    data = node["data"];
    if (r.empty() || c.empty() || data.empty())
      throw CameraFileError(file, key, "a matrix map needs rows, cols and data");
    if (!r.isInt() || !c.isInt())
      throw CameraFileError(file, key, "rows and cols must be integers");
    m.rows = static_cast<int>(r);
    m.cols = static_cast<int>(c);
  } else if (node.isSeq()) {
    data = node;
  } else {
    throw CameraFileError(file, key, "expected a matrix (rows, cols, data) or a list of numbers");
  }
  if (!data.isSeq()) throw CameraFileError(file, key, "data must be a list of numbers");
  for (const cv::FileNode& e : data) {
    if (!e.isReal() && !e.isInt())
      throw CameraFileError(file, key, "data holds a value that is not a number");
    const double x = static_cast<double>(e);
    if (!std::isfinite(x)) throw CameraFileError(file, key, "data holds a non-finite value");
    m.data.push_back(x);
  }
  if (node.isSeq()) {
    m.rows = 1;
    m.cols = static_cast<int>(m.data.size());
  } else if (static_cast<size_t>(m.rows) * m.cols != m.data.size()) {
    throw CameraFileError(
        file, key,
        "rows x cols = " + Shape(m) + " but data has " + std::to_string(m.data.size()) + " values");
  }
  return m;
}

void SetK(const Matrix& k, const std::string& file, const std::string& key, CameraIntrinsics* c) {
  if (k.data.size() != 9 || (k.rows != 3 && k.rows != 1))
    throw CameraFileError(file, key, "expected 3x3 (9 values), got " + Shape(k));
  const std::vector<double>& a = k.data;
  for (double x : a)
    if (!std::isfinite(x)) throw CameraFileError(file, key, "holds a non-finite value");
  if (a[1] != 0 || a[3] != 0 || a[6] != 0 || a[7] != 0 || a[8] != 1)
    throw CameraFileError(file, key,
                          "not a pinhole camera matrix [fx 0 cx; 0 fy cy; 0 0 1] (skew and other "
                          "off-diagonal terms must be 0, K[2][2] 1)");
  if (!(a[0] > 0) || !(a[4] > 0))
    throw CameraFileError(
        file, key,
        "fx and fy must be > 0 (got " + std::to_string(a[0]) + ", " + std::to_string(a[4]) + ")");
  c->fx = a[0];
  c->cx = a[2];
  c->fy = a[4];
  c->cy = a[5];
}

void SetD(const Matrix& d, const std::string& file, const std::string& key, CameraIntrinsics* c) {
  const size_t n = d.data.size();
  if ((d.rows != 1 && d.cols != 1) || !(n == 4 || n == 5 || n == 8 || n == 12 || n == 14))
    throw CameraFileError(file, key, "expected 1x4 or 1x5 (k1 k2 p1 p2 [k3]), got " + Shape(d));
  for (double x : d.data)
    if (!std::isfinite(x)) throw CameraFileError(file, key, "holds a non-finite value");
  for (size_t i = 5; i < n; ++i)
    if (d.data[i] != 0)
      throw CameraFileError(file, key,
                            "coefficient " + std::to_string(i) +
                                " is not 0: only k1 k2 p1 p2 k3 (plumb_bob) are supported");
  c->k1 = d.data[0];
  c->k2 = d.data[1];
  c->p1 = d.data[2];
  c->p2 = d.data[3];
  c->k3 = n >= 5 ? d.data[4] : 0.0;
}

// The first of `keys` present in `fs`; empty when none is (then `found` is empty).
cv::FileNode Find(const cv::FileStorage& fs, const std::vector<std::string>& keys,
                  std::string* found) {
  for (const std::string& k : keys) {
    cv::FileNode n = fs[k];
    if (!n.empty()) {
      *found = k;
      return n;
    }
  }
  found->clear();
  return cv::FileNode();
}

std::string ListKeys(const std::vector<std::string>& keys) {
  std::string s;
  for (size_t i = 0; i < keys.size(); ++i) s += (i ? " | " : "") + keys[i];
  return s;
}

int ReadSize(const cv::FileNode& n, const std::string& file, const std::string& key) {
  if (!n.isInt()) throw CameraFileError(file, key, "must be an integer");
  const int v = static_cast<int>(n);
  if (v <= 0) throw CameraFileError(file, key, "must be > 0 (got " + std::to_string(v) + ")");
  return v;
}

std::string ReadWhole(const std::string& path, const std::string& what_for) {
  std::ifstream in(path, std::ios::binary);
  if (!in || !IsRegularFile(path))
    throw CameraFileError(path, "", "cannot open the " + what_for + " file");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// numpy.savetxt text: rows of numbers separated by whitespace or commas, `#` comments.
Matrix ReadText(const std::string& path, const std::string& what_for) {
  const std::string text = ReadWhole(path, what_for);
  Matrix m;
  std::istringstream lines(text);
  std::string line;
  int lineno = 0;
  while (std::getline(lines, line)) {
    ++lineno;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    for (char& ch : line)
      if (ch == ',' || ch == '\t' || ch == '\r' || ch == ';') ch = ' ';
    std::istringstream fields(line);
    std::string tok;
    int cols = 0;
    while (fields >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        throw CameraFileError(path, "line " + std::to_string(lineno),
                              "\"" + tok + "\" is not a number");
      if (!std::isfinite(x))
        throw CameraFileError(path, "line " + std::to_string(lineno),
                              "\"" + tok + "\" is not finite");
      m.data.push_back(x);
      ++cols;
    }
    if (cols == 0) continue;
    if (m.rows > 0 && cols != m.cols)
      throw CameraFileError(
          path, "line " + std::to_string(lineno),
          "has " + std::to_string(cols) + " values, the lines before " + std::to_string(m.cols));
    m.cols = cols;
    ++m.rows;
  }
  if (m.rows == 0) throw CameraFileError(path, "", "holds no numbers");
  return m;
}

}  // namespace

CameraFileError::CameraFileError(std::string file, std::string key, const std::string& what)
    : std::runtime_error(Join(file, key, what)), file_(std::move(file)), key_(std::move(key)) {}

CameraIntrinsics LoadCameraFileStorage(const std::string& path) {
  std::string text = ReadWhole(path, "camera");
  cv::FileStorage fs;
  // ROS camera_info YAML has no "%YAML:1.0" line, which OpenCV's YAML reader wants.
  const bool xml = text.compare(0, 5, "<?xml") == 0;
  if (!xml && text.compare(0, 5, "%YAML") != 0) text = "%YAML:1.0\n---\n" + text;
  try {
    fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                      (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
  } catch (const cv::Exception& e) {
    throw CameraFileError(path, "", std::string("not a readable YAML/XML file: ") + e.msg);
  }
  if (!fs.isOpened()) throw CameraFileError(path, "", "not a readable YAML/XML file");
  CameraIntrinsics c;
  try {
    const std::vector<std::string> kk = {"camera_matrix", "cameraMatrix", "K", "k"};
    const std::vector<std::string> dk = {"distortion_coefficients", "distCoeffs", "D", "d"};
    std::string key;
    cv::FileNode n = Find(fs, kk, &key);
    if (key.empty()) throw CameraFileError(path, ListKeys(kk), "missing (no camera matrix)");
    SetK(ReadMatrix(n, path, key), path, key, &c);
    n = Find(fs, dk, &key);
    if (key.empty()) throw CameraFileError(path, ListKeys(dk), "missing (no distortion)");
    SetD(ReadMatrix(n, path, key), path, key, &c);
    const cv::FileNode model = fs["distortion_model"];
    if (!model.empty()) {
      const std::string m = model.isString() ? static_cast<std::string>(model) : "";
      if (m != "plumb_bob" && m != "radtan" && m != "rational_polynomial")
        throw CameraFileError(path, "distortion_model",
                              "\"" + m +
                                  "\" is not supported (plumb_bob, radtan or rational_polynomial "
                                  "with the extra terms 0)");
    }
    for (const auto& [wk, hk] : std::vector<std::pair<std::string, std::string>>{
             {"image_width", "image_height"}, {"width", "height"}}) {
      const cv::FileNode w = fs[wk], h = fs[hk];
      if (w.empty() && h.empty()) continue;
      if (w.empty() || h.empty())
        throw CameraFileError(path, w.empty() ? wk : hk, "missing (the other size key is given)");
      c.width = ReadSize(w, path, wk);
      c.height = ReadSize(h, path, hk);
      break;
    }
  } catch (const cv::Exception& e) {
    throw CameraFileError(path, "", std::string("cannot be read: ") + e.msg);
  }
  return c;
}

CameraIntrinsics LoadCameraText(const std::string& k_path, const std::string& d_path) {
  CameraIntrinsics c;
  const Matrix k = ReadText(k_path, "camera matrix");
  if (k.rows != 3 || k.cols != 3)
    throw CameraFileError(k_path, "K", "expected 3x3, got " + Shape(k));
  SetK(k, k_path, "K", &c);
  SetD(ReadText(d_path, "distortion"), d_path, "D", &c);
  return c;
}

CameraIntrinsics LoadCamera(const std::string& spec) {
  const size_t comma = spec.find(',');
  CameraIntrinsics c;
  if (comma == std::string::npos || IsRegularFile(spec)) {
    c = LoadCameraFileStorage(spec);
  } else {
    const std::string k = spec.substr(0, comma), d = spec.substr(comma + 1);
    if (k.empty() || d.empty() || d.find(',') != std::string::npos)
      throw CameraFileError(spec, "", "expected FILE or K_FILE,D_FILE");
    c = LoadCameraText(k, d);
  }
  std::string error;
  if (!c.IsValid(&error)) throw CameraFileError(spec, "", error);
  return c;
}

}  // namespace civnav::structured_light
