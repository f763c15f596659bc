#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "util/blob.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/limits.h"
#include "util/majority.h"
#include "util/progress.h"
#include "util/rle.h"

namespace sg3d {
namespace {

TEST(Rle, HandComputedSmallMask) {
  // h = 2, w = 3, row-major:  0 1 1 / 0 1 0. Column-major: 0 0 | 1 1 | 1 0 → runs 2, 3, 1.
  const uint8_t mask[] = {0, 1, 1, 0, 1, 0};
  const Rle rle = EncodeMask(mask, 2, 3);
  EXPECT_EQ(rle.counts, (std::vector<uint32_t>{2, 3, 1}));
  EXPECT_EQ(RleToString(rle), "231");
  EXPECT_EQ(rle.Area(), 3u);
  int x, y, w, h;
  rle.BoundingBox(&x, &y, &w, &h);
  EXPECT_EQ(x, 1);
  EXPECT_EQ(y, 0);
  EXPECT_EQ(w, 2);
  EXPECT_EQ(h, 2);
}

TEST(Rle, StringMatchesPycocotoolsDifferenceEncoding) {
  // From the 4th count on, pycocotools writes the difference to the count two back, in 5-bit
  // groups with a continuation bit, offset by 48. 40 − 5 = 35 → 'S' '1'.
  Rle a{6, 8, {0, 5, 3, 40}};
  EXPECT_EQ(RleToString(a), "053S1");
  EXPECT_EQ(RleFromString("053S1", 6, 8).counts, a.counts);
  // A negative difference: 3 − 10 = −7 → one group 25 with the sign bit → 'I'.
  Rle b{4, 4, {1, 10, 2, 3}};
  EXPECT_EQ(RleToString(b), "1:2I");
  EXPECT_EQ(RleFromString("1:2I", 4, 4).counts, b.counts);
}

TEST(Rle, RandomMasksRoundTrip) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const int h = 1 + rng() % 40, w = 1 + rng() % 40;
    std::vector<uint8_t> mask(h * w);
    const int density = rng() % 100;
    for (auto& m : mask) m = (static_cast<int>(rng() % 100) < density) ? 1 : 0;
    const Rle rle = EncodeMask(mask.data(), h, w);
    const Rle back = RleFromString(RleToString(rle), h, w);
    EXPECT_EQ(back.counts, rle.counts);
    EXPECT_EQ(DecodeMask(back), mask);
  }
}

TEST(Rle, RoiEncodingEqualsFullEncoding) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int h = 1 + rng() % 20, w = 1 + rng() % 20;
    const int rx = rng() % w, ry = rng() % h;
    const int rw = 1 + rng() % (w - rx), rh = 1 + rng() % (h - ry);
    std::vector<uint8_t> roi(rw * rh), full(h * w, 0);
    for (int y = 0; y < rh; ++y) {
      for (int x = 0; x < rw; ++x) {
        roi[y * rw + x] = (rng() % 3 == 0) ? 1 : 0;
        full[(ry + y) * w + rx + x] = roi[y * rw + x];
      }
    }
    EXPECT_EQ(EncodeMaskRoi(roi.data(), rx, ry, rw, rh, h, w).counts,
              EncodeMask(full.data(), h, w).counts)
        << trial;
  }
}

TEST(Rle, LabelImageGivesOneMaskPerLabel) {
  std::mt19937 rng(3);
  const int h = 17, w = 23;
  std::vector<uint32_t> labels(h * w);
  for (auto& l : labels) l = rng() % 4;  // 0 = none, 1..3 labels
  const auto rles = EncodeLabels(labels.data(), h, w);
  ASSERT_EQ(rles.size(), 3u);
  for (const auto& [label, rle] : rles) {
    std::vector<uint8_t> mask(h * w);
    for (int i = 0; i < h * w; ++i) mask[i] = labels[i] == label;
    EXPECT_EQ(rle.counts, EncodeMask(mask.data(), h, w).counts) << "label " << label;
  }
}

TEST(Rle, MalformedStringsAreRefused) {
  EXPECT_THROW(RleFromString("23", 2, 3), Error);     // sums to 5, not 6
  EXPECT_THROW(RleFromString("2\x7f", 2, 3), Error);  // character out of range
  EXPECT_THROW(RleFromString("2S", 2, 3), Error);     // ends inside a count
  EXPECT_THROW(RleFromString("6", 0, 3), Error);      // no such mask size
}

TEST(Blob, RoundTripAndSizeCheck) {
  const std::vector<float> v = {1.5f, -2.25f, 3e10f};
  const std::string s = EncodeFloat32(v);
  ASSERT_EQ(s.size(), 12u);
  EXPECT_EQ(static_cast<unsigned char>(s[0]), 0x00);  // 1.5f = 0x3FC00000, little-endian
  EXPECT_EQ(static_cast<unsigned char>(s[3]), 0x3F);
  EXPECT_EQ(DecodeFloat32(s.data(), s.size(), 3, "v"), v);
  EXPECT_THROW(DecodeFloat32(s.data(), s.size(), 4, "v"), Error);
  const std::vector<uint32_t> u = {0, 1, 0xFFFFFFFFu};
  const std::string t = EncodeUint32(u);
  EXPECT_EQ(DecodeUint32(t.data(), t.size(), 3, "u"), u);
}

TEST(Checksum, KnownFnv1aValues) {
  Fnv1a64 empty;
  EXPECT_EQ(empty.HexDigest(), "cbf29ce484222325");
  Fnv1a64 a;
  a.Update("a", 1);
  EXPECT_EQ(a.HexDigest(), "af63dc4c8601ec8c");
}

// Progress lines: none for work that ends within the interval; with a zero interval every Add
// prints done/total and the rate, and the end says done.
TEST(Progress, QuietForShortWorkElseDoneTotalAndRate) {
  ::testing::internal::CaptureStderr();
  {
    Progress quiet("detect", "frames", 10, 60.0);
    for (int i = 0; i < 10; ++i) quiet.Add();
    EXPECT_EQ(quiet.done(), 10u);
  }
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  ::testing::internal::CaptureStderr();
  {
    Progress loud("detect", "frames", 10, 0.0);
    loud.Add(3);
  }
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("detect: 3/10 frames, "), std::string::npos) << err;
  EXPECT_NE(err.find("/s"), std::string::npos) << err;
  EXPECT_NE(err.find(", done\n"), std::string::npos) << err;
}

// Hand case: new sets A = {0,1,2,3}, B = {4,5}, faces 6, 7 in none. Earlier set 10 = {0,1,2}
// (3 of A's 4: the same), 11 = {3,4,5,6,7} (B's 2 of 5: not more than half of 11), 12 = {4}
// (half of B only: not the same), 13 = {99} (out of range: nothing).
TEST(SameThings, MoreThanHalfBothWays) {
  const std::vector<int32_t> face_new{0, 0, 0, 0, 1, 1, -1, -1};
  SameThings same(face_new);
  for (int64_t f : {0, 1, 2}) same.Add(10, f);
  for (int64_t f : {3, 4, 5, 6, 7}) same.Add(11, f);
  same.Add(12, 4);
  same.Add(13, 99);
  const std::map<int64_t, int32_t> m = same.Matches();
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m.at(10), 0);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// JSON from outside nests at most limits::kMaxJsonDepth levels: deeper text is refused while it
// is parsed, naming its source, and shallower text parses as before.
TEST(JsonDepth, DeeperThanTheLimitIsRefusedWhileParsing) {
  auto nested = [](int depth) { return std::string(depth, '[') + std::string(depth, ']'); };
  EXPECT_NO_THROW(nlohmann::json::parse(nested(limits::kMaxJsonDepth),
                                        json_fields::DepthLimit("x.json")));
  try {
    nlohmann::json::parse(nested(200000), json_fields::DepthLimit("x.json"));
    ADD_FAILURE() << "200 000 nested arrays parsed";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.json: JSON nested deeper than 64 levels"),
              std::string::npos)
        << e.what();
  }
  // Objects count as arrays do, and ordered_json takes the same callback.
  std::string objects;
  for (int i = 0; i < 100; ++i) objects += "{\"a\":";
  objects += "1" + std::string(100, '}');
  EXPECT_THROW(nlohmann::ordered_json::parse(objects,
                                             json_fields::DepthLimit<nlohmann::ordered_json>("y")),
               Error);
}

}  // namespace
}  // namespace sg3d
