#include "framing/image_io.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "util/checksum.h"
#include "util/error.h"

namespace sg3d {

void ReadColorImage(const std::string& path, Image8* out) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) Fail(path, ": cannot read image (missing, or not a JPEG or PNG)");
  out->Resize(img.cols, img.rows, 3);
  img.copyTo(cv::Mat(img.rows, img.cols, CV_8UC3, out->data.data()));
}

void WriteColorImage(const Image8& image, const std::string& path, int jpeg_quality) {
  const cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                  const_cast<uint8_t*>(image.data.data()));
  if (!cv::imwrite(path, m, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality})) {
    Fail(path, ": cannot write image");
  }
}

std::string EncodeJpeg(const Image8& image, int jpeg_quality) {
  const cv::Mat m(image.height, image.width, image.channels == 3 ? CV_8UC3 : CV_8UC1,
                  const_cast<uint8_t*>(image.data.data()));
  std::vector<uchar> bytes;
  if (!cv::imencode(".jpg", m, bytes, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality})) {
    Fail("cannot encode a ", image.width, "x", image.height, " image as JPEG");
  }
  return std::string(bytes.begin(), bytes.end());
}

void ReadPanoramaImage(const db::PanoramaRow& p, Image8* out) {
  VerifyFileChecksum(p.image_path, p.image_checksum);
  ReadColorImage(p.image_path, out);
  if (out->width != p.width || out->height != p.height) {
    Fail(p.image_path, p.pinhole ? ": image is " : ": panorama is ", out->width, "x", out->height,
         ", the database says ", p.width, "x", p.height);
  }
}

}  // namespace sg3d
