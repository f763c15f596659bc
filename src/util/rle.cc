#include "util/rle.h"

#include <algorithm>

#include "util/error.h"

namespace sg3d {

uint64_t Rle::Area() const {
  uint64_t area = 0;
  for (size_t i = 1; i < counts.size(); i += 2) area += counts[i];
  return area;
}

void Rle::BoundingBox(int* bx, int* by, int* bw, int* bh) const {
  *bx = *by = *bw = *bh = 0;
  if (height == 0) return;
  int xmin = width, xmax = -1, ymin = height, ymax = -1;
  uint64_t pos = 0;
  for (size_t i = 0; i < counts.size(); ++i) {
    if (i % 2 == 1 && counts[i] > 0) {
      uint64_t first = pos, last = pos + counts[i] - 1;
      int x0 = static_cast<int>(first / height), x1 = static_cast<int>(last / height);
      xmin = std::min(xmin, x0);
      xmax = std::max(xmax, x1);
      if (x0 != x1) {  // the run spans a whole column somewhere
        ymin = 0;
        ymax = height - 1;
      } else {
        ymin = std::min(ymin, static_cast<int>(first % height));
        ymax = std::max(ymax, static_cast<int>(last % height));
      }
    }
    pos += counts[i];
  }
  if (xmax < 0) return;
  *bx = xmin;
  *by = ymin;
  *bw = xmax - xmin + 1;
  *bh = ymax - ymin + 1;
}

Rle EncodeMask(const uint8_t* mask, int height, int width) {
  Rle rle{height, width, {}};
  uint8_t current = 0;
  uint32_t run = 0;
  for (int x = 0; x < width; ++x) {
    for (int y = 0; y < height; ++y) {
      uint8_t v = mask[static_cast<size_t>(y) * width + x] ? 1 : 0;
      if (v != current) {
        rle.counts.push_back(run);
        run = 0;
        current = v;
      }
      ++run;
    }
  }
  rle.counts.push_back(run);
  return rle;
}

Rle EncodeMaskRoi(const uint8_t* roi, int rx, int ry, int rw, int rh, int height, int width) {
  SG3D_CHECK(rx >= 0 && ry >= 0 && rx + rw <= width && ry + rh <= height);
  Rle rle{height, width, {}};
  uint8_t current = 0;
  uint64_t run = static_cast<uint64_t>(rx) * height;  // whole columns left of the ROI: zeros
  for (int x = rx; x < rx + rw; ++x) {
    run += ry;  // rows above the ROI
    for (int y = 0; y < rh; ++y) {
      const uint8_t v = roi[static_cast<size_t>(y) * rw + (x - rx)] ? 1 : 0;
      if (v != current) {
        rle.counts.push_back(static_cast<uint32_t>(run));
        run = 0;
        current = v;
      }
      ++run;
    }
    // Rows below the ROI are zeros: they continue a zero run or start one.
    const int below = height - ry - rh;
    if (below > 0) {
      if (current == 1) {
        rle.counts.push_back(static_cast<uint32_t>(run));
        run = 0;
        current = 0;
      }
      run += below;
    }
    if (x + 1 < rx + rw && ry > 0 && current == 1) {
      rle.counts.push_back(static_cast<uint32_t>(run));
      run = 0;
      current = 0;
    }
  }
  const uint64_t right = static_cast<uint64_t>(width - rx - rw) * height;
  if (right > 0 && current == 1) {
    rle.counts.push_back(static_cast<uint32_t>(run));
    run = 0;
    current = 0;
  }
  run += right;
  rle.counts.push_back(static_cast<uint32_t>(run));
  return rle;
}

namespace {

// Writes `value` at the row-major index of every 1 pixel (the runs are column-major).
template <typename T>
void Paint(const Rle& rle, T value, T* image) {
  const size_t n = static_cast<size_t>(rle.height) * rle.width;
  size_t pos = 0;
  for (size_t i = 0; i < rle.counts.size(); ++i) {
    if (pos + rle.counts[i] > n) Fail("RLE counts exceed ", rle.height, "x", rle.width);
    if (i % 2 == 1) {
      for (size_t k = pos; k < pos + rle.counts[i]; ++k) {
        const size_t x = k / rle.height, y = k % rle.height;
        image[y * rle.width + x] = value;
      }
    }
    pos += rle.counts[i];
  }
}

}  // namespace

std::vector<uint8_t> DecodeMask(const Rle& rle) {
  std::vector<uint8_t> mask(static_cast<size_t>(rle.height) * rle.width, 0);
  Paint<uint8_t>(rle, 1, mask.data());
  return mask;
}

void PaintMask(const Rle& rle, uint32_t label, uint32_t* image) { Paint(rle, label, image); }

std::vector<uint8_t> MaskFromRuns(const std::vector<int64_t>& runs, int height, int width,
                                  const std::string& what) {
  const uint64_t n = static_cast<uint64_t>(height) * static_cast<uint64_t>(width);
  std::vector<uint8_t> mask(n, 0);
  uint64_t at = 0;
  bool drawn = false;
  for (int64_t run : runs) {
    if (run < 0 || static_cast<uint64_t>(run) > n - at) {
      Fail(what, ": expected run lengths adding up to the view's ", width, " × ", height,
           " pixels");
    }
    if (drawn) std::fill(mask.begin() + at, mask.begin() + at + run, 1);
    at += run;
    drawn = !drawn;
  }
  if (at != n) Fail(what, ": they cover ", at, " of the view's ", n, " pixels");
  return mask;
}

std::map<uint32_t, Rle> EncodeLabels(const uint32_t* labels, int height, int width) {
  struct State {
    Rle rle;
    uint64_t end = 0;  // one past the last 1 pixel, column-major
  };
  std::map<uint32_t, State> states;
  uint32_t last_label = 0;
  State* last = nullptr;
  for (int x = 0; x < width; ++x) {
    for (int y = 0; y < height; ++y) {
      uint32_t l = labels[static_cast<size_t>(y) * width + x];
      if (l == 0) continue;
      uint64_t i = static_cast<uint64_t>(x) * height + y;
      if (last == nullptr || l != last_label) {
        last = &states[l];
        last_label = l;
      }
      State& s = *last;
      if (!s.rle.counts.empty() && s.end == i) {
        ++s.rle.counts.back();
      } else {
        s.rle.counts.push_back(static_cast<uint32_t>(i - s.end));
        s.rle.counts.push_back(1);
      }
      s.end = i + 1;
    }
  }
  std::map<uint32_t, Rle> out;
  const uint64_t n = static_cast<uint64_t>(height) * width;
  for (auto& [label, s] : states) {
    s.rle.height = height;
    s.rle.width = width;
    if (s.end < n) s.rle.counts.push_back(static_cast<uint32_t>(n - s.end));
    out.emplace(label, std::move(s.rle));
  }
  return out;
}

std::string RleToString(const Rle& rle) {
  std::string s;
  const auto& c = rle.counts;
  for (size_t i = 0; i < c.size(); ++i) {
    long x = static_cast<long>(c[i]);
    if (i > 2) x -= static_cast<long>(c[i - 2]);  // pycocotools: i > 2, not i >= 2
    bool more = true;
    while (more) {
      char ch = static_cast<char>(x & 0x1f);
      x >>= 5;
      more = (ch & 0x10) ? x != -1 : x != 0;
      if (more) ch |= 0x20;
      s.push_back(static_cast<char>(ch + 48));
    }
  }
  return s;
}

Rle RleFromString(const std::string& s, int height, int width) {
  if (height <= 0 || width <= 0) Fail("RLE: invalid mask size ", height, "x", width);
  Rle rle{height, width, {}};
  size_t p = 0;
  while (p < s.size()) {
    long x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= s.size()) Fail("RLE string ends inside a count");
      int c = static_cast<unsigned char>(s[p]) - 48;
      if (c < 0 || c > 63) Fail("RLE string has an invalid character at offset ", p);
      if (k > 6) Fail("RLE string has an over-long count at offset ", p);
      x |= static_cast<long>(c & 0x1f) << (5 * k);
      more = c & 0x20;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= -1L << (5 * k);
    }
    size_t m = rle.counts.size();
    if (m > 2) x += static_cast<long>(rle.counts[m - 2]);
    if (x < 0) Fail("RLE string decodes to a negative count at offset ", p);
    rle.counts.push_back(static_cast<uint32_t>(x));
  }
  uint64_t total = 0;
  for (uint32_t c : rle.counts) total += c;
  if (total != static_cast<uint64_t>(height) * width) {
    Fail("RLE counts sum to ", total, ", expected ", height, "x", width, " = ",
         static_cast<uint64_t>(height) * width);
  }
  return rle;
}

}  // namespace sg3d
