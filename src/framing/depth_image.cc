#include "framing/depth_image.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "scan/image_header.h"
#include "scan/scan.h"
#include "sql/frame_stage_sql.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// The depth image beside a posed image, for databases ingested before schema 14: native scans'
// <stem>.depth.png beside it, or ScanNet's exported depth/<stem>.png beside its color/ folder.
std::string DepthImageBeside(const std::string& image_path) {
  std::error_code ec;  // a name too long to look up is no depth image, not an error
  const std::string native = DepthPathOf(image_path);
  if (fs::is_regular_file(native, ec)) return native;
  const fs::path p(image_path);
  if (p.parent_path().filename() == "color") {
    const fs::path scannet = p.parent_path().parent_path() / "depth" / (p.stem().string() + ".png");
    if (fs::is_regular_file(scannet, ec)) return scannet.string();
  }
  return "";
}

// ScanNet's depth lens, SRC/intrinsic/intrinsic_depth.txt beside SRC/depth/: a 4 × 4 K, pixel
// centres on integers (½ added to cx, cy, as its colour K is read), for a depth image of
// `width` × `height`. None where the file is missing or holds no camera matrix.
std::optional<PinholeModel> ScanNetDepthLens(const std::string& depth_image, int width,
                                             int height) {
  const fs::path k =
      fs::path(depth_image).parent_path().parent_path() / "intrinsic" / "intrinsic_depth.txt";
  std::error_code ec;
  if (!fs::is_regular_file(k, ec) || fs::file_size(k, ec) > 4096) return std::nullopt;
  std::ifstream in(k);
  std::vector<double> m;
  for (double v; m.size() < 16 && in >> v;) m.push_back(v);
  if (m.size() < 16 || !(m[0] > 0) || !(m[5] > 0) || !std::isfinite(m[2]) || !std::isfinite(m[6])) {
    return std::nullopt;
  }
  return PinholeModel(width, height, m[0], m[5], m[2] + 0.5, m[6] + 0.5);
}

}  // namespace

std::vector<std::string> DepthImagePaths(db::Database& db,
                                         const std::vector<db::PanoramaRow>& cameras) {
  std::map<int64_t, std::string> stored;
  if (db.SchemaVersion() >= 14) {
    db::Statement d = db.Prepare(sql::kDepthImagePaths);
    while (d.Step()) stored[d.Int(0)] = d.Text(1);
  }
  std::vector<std::string> out;
  for (const db::PanoramaRow& c : cameras) {
    auto it = stored.find(c.id);
    out.push_back(!c.pinhole           ? std::string()
                  : it != stored.end() ? it->second
                                       : DepthImageBeside(c.image_path));
  }
  return out;
}

DepthImage ReadDepthImage(const std::string& path, const PinholeModel& image_lens) {
  // The header first, before anything is decoded.
  const ImageHeader header = ReadImageHeader(path);
  if (header.format != "png") {
    Fail(path, ": expected a 16-bit PNG depth image, found a ", header.format);
  }
  if (header.width < 1 || header.height < 1 || header.width > limits::kMaxImageSide ||
      header.height > limits::kMaxImageSide ||
      int64_t{header.width} * header.height > limits::kMaxImagePixels) {
    Fail(path, ": ", header.width, " × ", header.height, " is no depth image's size (at most ",
         limits::kMaxImageSide, " a side, ", limits::kMaxImagePixels, " pixels)");
  }
  DepthImage d;
  d.width = header.width;
  d.height = header.height;
  if (d.width == image_lens.width() && d.height == image_lens.height()) {
    d.lens = image_lens;
  } else {
    d.lens = ScanNetDepthLens(path, d.width, d.height);
    if (!d.lens &&
        int64_t{d.width} * image_lens.height() == int64_t{d.height} * image_lens.width()) {
      // Of the image's shape: the colour image's view at another resolution (a phone's depth
      // registered to its colour camera, 256 × 192 to 1920 × 1440), the lens scaled, as
      // nerfstudio resizes such depth to its image.
      const double s = static_cast<double>(d.width) / image_lens.width();
      d.lens = PinholeModel(d.width, d.height, image_lens.fx() * s, image_lens.fy() * s,
                            image_lens.cx() * s, image_lens.cy() * s, image_lens.distortion());
      d.note = "through the image's lens scaled to " + std::to_string(d.width) + " × " +
               std::to_string(d.height);
    }
    if (!d.lens) {
      d.note = "not compared: " + std::to_string(d.width) + " × " + std::to_string(d.height) +
               ", not the image's " + std::to_string(image_lens.width()) + " × " +
               std::to_string(image_lens.height()) +
               " nor of its shape, and no intrinsic/intrinsic_depth.txt";
      return d;
    }
  }
  const cv::Mat depth = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (depth.type() != CV_16UC1 || depth.cols != d.width || depth.rows != d.height) {
    Fail(path, ": expected 16-bit single-channel depth (millimetres)");
  }
  d.mm.resize(static_cast<size_t>(d.width) * d.height);
  for (int y = 0; y < d.height; ++y) {
    std::memcpy(d.mm.data() + static_cast<size_t>(y) * d.width, depth.ptr<uint16_t>(y),
                sizeof(uint16_t) * d.width);
  }
  return d;
}

}  // namespace sg3d
