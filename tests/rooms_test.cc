// Floors, room segmentation and scene categories on constructed buildings with known answers.
#include <gtest/gtest.h>

#include "rooms/category.h"
#include "rooms/segment.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

using testing::AddQuad;
using testing::AddWall;

// Two 4 × 4 m rooms side by side on a storey at z0; the wall between them has a 0.9 m door
// (y 1.5 … 2.4, 2.1 m high) unless `open_plan`.
void AddStorey(Mesh* m, double z0, bool open_plan) {
  const double h = 2.7;
  AddQuad(m, {0, 0, z0}, {8, 0, 0}, {0, 4, 0});      // floor, facing up
  AddQuad(m, {0, 0, z0 + h}, {0, 4, 0}, {8, 0, 0});  // ceiling, facing down
  AddWall(m, 0, 0, 8, 0, z0, h);
  AddWall(m, 8, 0, 8, 4, z0, h);
  AddWall(m, 8, 4, 0, 4, z0, h);
  AddWall(m, 0, 4, 0, 0, z0, h);
  if (open_plan) return;
  AddWall(m, 4, 0, 4, 1.5, z0, h);
  AddWall(m, 4, 2.4, 4, 4, z0, h);
  const Eigen::Vector3d lintel(4, 1.5, z0 + 2.1);
  AddQuad(m, lintel, {0, 0.9, 0}, {0, 0, h - 2.1});
  AddQuad(m, lintel, {0, 0, h - 2.1}, {0, 0.9, 0});
}

TEST(Rooms, FloorsFromTheUpwardAreaHistogram) {
  Mesh m;
  AddStorey(&m, 0.0, false);
  AddStorey(&m, 3.0, false);
  // A table top (1 m², 0.75 m up) is a peak too small to be a storey.
  AddQuad(&m, {1, 1, 0.75}, {1, 0, 0}, {0, 1, 0});
  const auto floors = DetectFloors(m, {});
  ASSERT_EQ(floors.size(), 2u);
  EXPECT_NEAR(floors[0].z_floor, 0.0, 1e-6);
  EXPECT_NEAR(floors[0].z_ceiling, 2.7, 1e-6);
  EXPECT_NEAR(floors[1].z_floor, 3.0, 1e-6);
  EXPECT_NEAR(floors[1].z_ceiling, 5.7, 1e-6);
}

TEST(Rooms, ADoorwaySeparatesTwoRooms) {
  Mesh m;
  AddStorey(&m, 0.0, false);
  const RoomSegmentation s = SegmentRooms(m, {});
  ASSERT_EQ(s.NumRooms(), 2u);
  const int32_t west = s.RoomAt({2, 2, 1.5}), east = s.RoomAt({6, 2, 1.5});
  EXPECT_GE(west, 0);
  EXPECT_GE(east, 0);
  EXPECT_NE(west, east);
  // Every floor face lies in the room on its side of x = 4.
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    const Eigen::Vector3d c = m.FaceCentroid(f), n = m.FaceCross(f).normalized();
    if (n.z() < 0.9 || c.z() > 0.1) continue;
    EXPECT_EQ(s.face_room[f], c.x() < 4 ? west : east) << "face " << f << " at " << c.transpose();
  }
  // Walls belong to the room they face: the west face of the middle wall is the west room's.
  for (size_t f = 0; f < m.NumFaces(); ++f) {
    const Eigen::Vector3d c = m.FaceCentroid(f), n = m.FaceCross(f).normalized();
    if (std::abs(c.x() - 4) < 1e-6 && c.z() > 0.3 && c.z() < 2.0 && std::abs(n.x()) > 0.9) {
      EXPECT_EQ(s.face_room[f], n.x() < 0 ? west : east);
    }
  }
  // Outside the walls is no room's free space (the floor is not closed out to the grid's
  // edge), but a point there falls back to the nearest room.
  EXPECT_LT(s.grids[0].At(s.grids[0].region, -0.15, 2), 0);
  EXPECT_LT(s.grids[0].At(s.grids[0].region, 4, -0.2), 0);
  EXPECT_EQ(s.RoomAt({-0.15, 2, 1.5}), west);
}

TEST(Rooms, AnOpenPlanIsOneRoomAndStoreysAreSeparate) {
  Mesh open;
  AddStorey(&open, 0.0, true);
  EXPECT_EQ(SegmentRooms(open, {}).NumRooms(), 1u);
  Mesh two;
  AddStorey(&two, 0.0, false);
  AddStorey(&two, 3.0, true);
  const RoomSegmentation s = SegmentRooms(two, {});
  ASSERT_EQ(s.NumRooms(), 3u);
  EXPECT_EQ(s.room_floor[s.RoomAt({6, 2, 4.5})], 1);
  EXPECT_EQ(s.room_floor[s.RoomAt({6, 2, 1.5})], 0);
  // A door wider than passage_width no longer separates.
  SegmentOptions wide;
  wide.passage_width = 0.5;
  EXPECT_EQ(SegmentRooms(two, wide).NumRooms(), 2u);
  SegmentOptions narrow;
  narrow.passage_width = 2.0;  // every 4 m room is "narrow": cores vanish except at centres
  EXPECT_NO_THROW(SegmentRooms(two, narrow));
}

// A 4 × 4 m bedroom and, east of it, a 0.8 × 1.5 m closet behind a 0.7 m door whose lintel is
// `door_top` up, under a ceiling `ceiling` up.
Mesh BedroomAndCloset(double door_top, double ceiling) {
  Mesh m;
  AddQuad(&m, {0, 0, 0}, {4, 0, 0}, {0, 4, 0});
  AddQuad(&m, {0, 0, ceiling}, {0, 4, 0}, {4, 0, 0});
  AddQuad(&m, {4, 0, 0}, {0.8, 0, 0}, {0, 1.5, 0});
  AddQuad(&m, {4, 0, ceiling}, {0, 1.5, 0}, {0.8, 0, 0});
  AddWall(&m, 0, 0, 4.8, 0, 0, ceiling);
  AddWall(&m, 4.8, 0, 4.8, 1.5, 0, ceiling);
  AddWall(&m, 4.8, 1.5, 4, 1.5, 0, ceiling);
  AddWall(&m, 4, 1.5, 4, 4, 0, ceiling);
  AddWall(&m, 4, 4, 0, 4, 0, ceiling);
  AddWall(&m, 0, 4, 0, 0, 0, ceiling);
  AddWall(&m, 4, 0, 4, 0.3, 0, ceiling);  // the closet's wall, with the door at y 0.3 … 1.0
  AddWall(&m, 4, 1.0, 4, 1.5, 0, ceiling);
  const Eigen::Vector3d lintel(4, 0.3, door_top);
  AddQuad(&m, lintel, {0, 0.7, 0}, {0, 0, ceiling - door_top});
  AddQuad(&m, lintel, {0, 0, ceiling - door_top}, {0, 0.7, 0});
  return m;
}

TEST(Rooms, AClosetBehindADoorIsItsOwnRoom) {
  // Too narrow for a core of passage_width (0.8 m < 1 m): the door's lintel closes it off.
  for (const auto& [door_top, ceiling] : {std::pair{2.1, 2.7}, std::pair{1.9, 2.4}}) {
    const Mesh m = BedroomAndCloset(door_top, ceiling);
    const RoomSegmentation s = SegmentRooms(m, {});
    ASSERT_EQ(s.NumRooms(), 2u) << "door top " << door_top;
    const int32_t bedroom = s.RoomAt({2, 2, 1.5}), closet = s.RoomAt({4.4, 0.75, 1.5});
    EXPECT_NE(bedroom, closet);
    // The closet's floor cells: its 1.2 m², less the cells its walls cover.
    const FloorGrid& g = s.grids[0];
    size_t cells = 0;
    for (int32_t r : g.region) cells += r == closet;
    EXPECT_GT(cells * g.cell * g.cell, 0.6);
    EXPECT_LT(cells * g.cell * g.cell, 1.25);
  }
  // Under a 2.4 m ceiling the band's top is 0.7 × 2.4 = 1.68 m, below the 1.9 m lintel; a
  // fixed band up to 2 m takes the lintel for wall: the closet is then walled in, and still a
  // room of its own.
  SegmentOptions fixed;
  fixed.wall_band_ceiling_share = 0;
  EXPECT_EQ(SegmentRooms(BedroomAndCloset(1.9, 2.4), fixed).NumRooms(), 2u);
  // Below min_room_area the closet joins the bedroom.
  SegmentOptions big;
  big.min_room_area = 2.0;
  EXPECT_EQ(SegmentRooms(BedroomAndCloset(2.1, 2.7), big).NumRooms(), 1u);
}

TEST(Rooms, LabelsGivenPerFaceAreKept) {
  Mesh m;
  AddStorey(&m, 0.0, true);
  std::vector<int32_t> labels(m.NumFaces(), -1);
  for (size_t f = 0; f < m.NumFaces(); ++f) labels[f] = m.FaceCentroid(f).y() < 2 ? 0 : 1;
  const RoomSegmentation s = RoomsFromLabels(m, labels, 2, {});
  EXPECT_EQ(s.face_room, labels);
  EXPECT_EQ(s.RoomAt({3, 1, 1.5}), 0);
  EXPECT_EQ(s.RoomAt({3, 3, 1.5}), 1);
  EXPECT_EQ(s.room_floor, (std::vector<int>{0, 0}));
}

TEST(Rooms, BadOptionsAreRefused) {
  SegmentOptions o;
  o.cell = 0;
  EXPECT_THROW(o.Check(), Error);
  o = {};
  o.wall_band_high = o.wall_band_low;
  EXPECT_THROW(o.Check(), Error);
}

TEST(SceneCategory, FromTheObjectsARoomHolds) {
  RoomEvidence bed;
  bed.counts = {{"bed", 1}, {"book", 1}};
  bed.long_side = 4, bed.short_side = 3.5;
  EXPECT_EQ(InferSceneCategory(bed).category, "bedroom");
  RoomEvidence bath;
  bath.counts = {{"toilet", 1}, {"sink", 1}};
  bath.long_side = 2.5, bath.short_side = 2;
  EXPECT_EQ(InferSceneCategory(bath).category, "bathroom");
  RoomEvidence kitchen;
  kitchen.counts = {{"refrigerator", 1}, {"oven", 1}, {"sink", 1}, {"microwave", 1}};
  kitchen.long_side = 4, kitchen.short_side = 3;
  const CategoryGuess k = InferSceneCategory(kitchen);
  EXPECT_EQ(k.category, "kitchen");
  EXPECT_GT(k.confidence, 0.9);
  RoomEvidence dining;
  dining.counts = {{"dining table", 1}, {"chair", 4}};
  dining.long_side = 4, dining.short_side = 3.5;
  EXPECT_EQ(InferSceneCategory(dining).category, "dining_room");
}

TEST(SceneCategory, EmptyRoomsByShape) {
  RoomEvidence square;
  square.long_side = 3, square.short_side = 3;
  const CategoryGuess e = InferSceneCategory(square);
  EXPECT_EQ(e.category, "empty_room");
  EXPECT_LT(e.confidence, 0.9);  // nothing to go on: the model is unsure
  RoomEvidence corridor;
  corridor.long_side = 8, corridor.short_side = 1.6;
  EXPECT_EQ(InferSceneCategory(corridor).category, "corridor");
  // Confidence is a probability over the 19 categories.
  EXPECT_EQ(SceneCategories().size(), 19u);
  EXPECT_GT(e.confidence, 1.0 / 19);
}

// An unfurnished building (few objects in its graph): a room's size, shape and doors, and the
// fixtures its panoramas show, decide; its missing objects say nothing.
TEST(SceneCategory, UnfurnishedRoomsBySizeDoorsAndFixtures) {
  const double rate = BuildingDetectionRate(0, 12);
  EXPECT_DOUBLE_EQ(rate, 0.02);
  EXPECT_DOUBLE_EQ(BuildingDetectionRate(60, 12), 0.5);  // 5 objects a room: furnished
  auto room = [&](double area, double long_side, double short_side, int doors) {
    RoomEvidence e;
    e.area = area, e.long_side = long_side, e.short_side = short_side, e.doors = doors;
    e.detection_rate = rate;
    return e;
  };
  EXPECT_EQ(InferSceneCategory(room(1.8, 1.5, 1.2, 1)).category, "closet");
  EXPECT_EQ(InferSceneCategory(room(6.5, 6.5, 1.0, 4)).category, "corridor");
  EXPECT_EQ(InferSceneCategory(room(26, 6, 4.5, 3)).category, "living_room");
  const CategoryGuess plain = InferSceneCategory(room(12, 4, 3, 1));
  EXPECT_NE(plain.category, "empty_room");
  EXPECT_LT(plain.confidence, 0.5);  // a 12 m² room could be many things
  // What its panoramas show settles it.
  RoomEvidence bath = room(12, 4, 3, 1);
  bath.fixtures = {{"toilet", 1}, {"sink", 1}};
  EXPECT_EQ(InferSceneCategory(bath).category, "bathroom");
  RoomEvidence kitchen = room(12, 4, 3, 1);
  kitchen.fixtures = {{"refrigerator", 1}, {"oven", 1}};
  EXPECT_EQ(InferSceneCategory(kitchen).category, "kitchen");
  // In a furnished building (rate 0.5) size and fixtures carry no weight: the objects decide,
  // and a room without any is empty.
  RoomEvidence furnished = room(1.8, 1.5, 1.2, 1);
  furnished.detection_rate = 0.5;
  furnished.fixtures = {{"toilet", 2}};
  EXPECT_EQ(InferSceneCategory(furnished).category, "empty_room");
}

TEST(SceneCategory, LowScoresWeighLess) {
  RoomEvidence unsure;
  unsure.counts = {{"bed", 0.1}, {"toilet", 1.0}, {"sink", 1.0}};
  unsure.long_side = 3, unsure.short_side = 2.5;
  EXPECT_EQ(InferSceneCategory(unsure).category, "bathroom");
}

}  // namespace
}  // namespace sg3d
