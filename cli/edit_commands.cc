// sg3d set, merge, split, reshape and undo: people's edits (src/edits), with the reruns they make
// stale (pipeline/review.h).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "cli/commands.h"
#include "cli/parse.h"
#include "edits/edit.h"
#include "framing/frame_set.h"
#include "framing/image_io.h"
#include "pipeline/review.h"
#include "query/camera_spec.h"
#include "util/error.h"

namespace sg3d::cli {

namespace {

// "3,7,10-12" → 3, 7, 10, 11, 12 (face ids; empty items are skipped); throws naming `flag` for
// anything else.
// A hand-listed face set is bounded before it is expanded: a range 0-1e12 would never end.
constexpr int64_t kMaxListedFaces = 10'000'000;

std::vector<int64_t> ParseFaceList(const std::string& text, const std::string& flag) {
  std::vector<int64_t> out;
  std::stringstream in(text);
  std::string token;
  while (std::getline(in, token, ',')) {
    if (token.empty()) continue;
    const size_t dash = token.find('-', 1);
    try {
      size_t used = 0;
      const int64_t a = std::stoll(token.substr(0, dash), &used);
      if (used != token.substr(0, dash).size() || a < 0) throw std::invalid_argument(token);
      int64_t b = a;
      if (dash != std::string::npos) {
        b = std::stoll(token.substr(dash + 1), &used);
        if (used != token.substr(dash + 1).size() || b < a) throw std::invalid_argument(token);
      }
      if (b - a >= kMaxListedFaces - static_cast<int64_t>(out.size())) {
        Fail(flag, ": more than ", kMaxListedFaces, " faces listed");
      }
      for (int64_t f = a; f <= b; ++f) out.push_back(f);
    } catch (const std::invalid_argument&) {
      Fail(flag, ": '", token, "' is not a face id or a range A-B of them");
    } catch (const std::out_of_range&) {
      Fail(flag, ": '", token, "' is not a face id or a range A-B of them");
    }
  }
  // Each face once, in order: "3,3" or overlapping ranges name one face once.
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace

int RunSet(int argc, char** argv) {
  CLI::App app{
      "Set a node's attribute by hand: building name|function, room name|scene_category, "
      "object class|material|visual_texture|tactile_texture (checked against the "
      "vocabularies); with --attribute, any key of your own on any node. Column changes are "
      "recorded in manual_change.",
      "sg3d set"};
  std::string db_path;
  edits::Edit e;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("NODE", e.node_type, "building, room, object (camera, floor with --attribute)")
      ->required();
  app.add_option("ID", e.id, "the node's id")->required();
  app.add_option("KEY", e.key, "the column (or, with --attribute, any key)")->required();
  app.add_option("VALUE", e.value, "the new value")->required();
  app.add_flag("--attribute", e.user_attribute, "store KEY = VALUE in the attribute table");
  e.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d set";
  app.add_option("--by", e.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  edits::ApplyEdit(*db, e);
  std::printf("%s %lld: %s = %s\n", e.node_type.c_str(), static_cast<long long>(e.id),
              e.key.c_str(), e.value.c_str());
  return 0;
}

int RunMerge(int argc, char** argv) {
  CLI::App app{
      "Merge two objects or two rooms by hand: MERGED's faces, instances (objects) or objects "
      "and cameras (rooms) go to KEPT, and MERGED is deleted. The attributes and relations "
      "stages run again where they had run. Recorded as a manual change, undone by sg3d undo; "
      "a rerun of the project (rooms) stage makes the merge again on the new objects (rooms) "
      "that are the same things.",
      "sg3d merge"};
  std::string db_path;
  edits::Merge m;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("NODE", m.node_type, "object or room")->required();
  app.add_option("KEPT", m.kept, "the id that stays")->required();
  app.add_option("MERGED", m.merged, "the id merged into it")->required();
  m.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d merge";
  app.add_option("--by", m.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const int64_t change = MergeNodes(
      *db, m, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  std::printf("%s %lld merged into %s %lld (change %lld)\n", m.node_type.c_str(),
              static_cast<long long>(m.merged), m.node_type.c_str(), static_cast<long long>(m.kept),
              static_cast<long long>(change));
  return 0;
}

int RunSplit(int argc, char** argv) {
  CLI::App app{
      "Split faces off an object by hand: they become a new object (of --class, or the "
      "object's), with the object's instances split by the pixels that see them. The "
      "attributes and relations stages run again where they had run. Recorded as a manual "
      "change, undone by sg3d undo; a rerun of the project stage makes the split again.",
      "sg3d split"};
  std::string db_path, faces, faces_file;
  edits::Split split;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("OBJECT", split.object, "the object's id")->required();
  app.add_option("--faces", faces, "face ids to split off: 3,7,10-12");
  app.add_option("--faces-file", faces_file, "a file of face ids (whitespace or commas)");
  app.add_option("--class", split.cls, "the new object's class (COCO; default: the object's)");
  split.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d split";
  app.add_option("--by", split.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  split.faces = ParseFaceList(faces, "--faces");
  if (!faces_file.empty()) {
    std::ifstream in(faces_file);
    if (!in) Fail(faces_file, ": cannot read the face list");
    std::string list((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::replace_if(
        list.begin(), list.end(), [](char c) { return std::isspace(c); }, ',');
    for (int64_t f : ParseFaceList(list, faces_file)) split.faces.push_back(f);
  }
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const auto [change, made] = SplitObject(
      *db, split, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  std::printf("%zu faces of object %lld split off as object %lld (change %lld)\n",
              split.faces.size(), static_cast<long long>(split.object),
              static_cast<long long>(made), static_cast<long long>(change));
  return 0;
}

int RunReshape(int argc, char** argv) {
  CLI::App app{
      "Give an object the faces a mask drawn on a view covers, or add an object the pipeline "
      "missed (OBJECT 0 with --class; source 'manual'). The mask is a PNG, non-black where "
      "drawn, of a view of --camera: a panorama's square pinhole view (--yaw, --pitch, --fov; "
      "its side the PNG's) or a posed image itself. The faces it covers become the object's, "
      "those of its own the view shows outside it no object's; or name faces with --add and "
      "--remove. Instances are cast again, the attributes and relations stages rerun; recorded "
      "as a manual change, undone by sg3d undo; a rerun of the project stage makes it again.",
      "sg3d reshape"};
  std::string db_path, add, remove, mask_path, camera;
  edits::Reshape r;
  double yaw = 0, pitch = 0, fov = 90;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("OBJECT", r.object, "the object's id; 0: a new object of --class")->required();
  app.add_option("--class", r.cls, "a new object's class (COCO)");
  app.add_option("--add", add, "face ids that become the object's: 3,7,10-12");
  app.add_option("--remove", remove, "face ids of the object's that become no object's");
  app.add_option("--mask", mask_path, "a PNG drawn on a view of --camera (non-black: the object)");
  app.add_option("--camera", camera, "the view's camera (name or id)");
  app.add_option("--yaw", yaw, "the view's yaw on a panorama, degrees")->capture_default_str();
  app.add_option("--pitch", pitch, "the view's pitch, degrees")->capture_default_str();
  app.add_option("--fov", fov, "the view's horizontal field of view, degrees")
      ->capture_default_str();
  r.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d reshape";
  app.add_option("--by", r.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (r.object < 0) Fail("OBJECT: expected an object's id, or 0 for a new object");
  if (r.object == 0 && r.cls.empty()) Fail("a new object (OBJECT 0) needs --class");
  if (r.object != 0 && !r.cls.empty()) {
    Fail("--class is for a new object (OBJECT 0); relabel with sg3d set DB object ID class C");
  }
  if (mask_path.empty() == (add.empty() && remove.empty())) {
    Fail("give either --mask (with --camera) or --add / --remove");
  }
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  auto report = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  std::pair<int64_t, int64_t> done;
  if (mask_path.empty()) {
    r.add = ParseFaceList(add, "--add");
    r.remove = ParseFaceList(remove, "--remove");
    done = ReshapeObject(*db, r, report);
  } else {
    if (camera.empty()) Fail("--mask needs --camera, the view's camera");
    Image8 png;
    ReadColorImage(mask_path, &png);
    const query::CameraSpec cam = query::NamedCamera(*db, camera);
    PinholeModel model = cam.panorama ? PinholeModel(1, 1, 1, 1, 0, 0) : cam.Pinhole();
    Pose pose = cam.world_from_camera;
    if (cam.panorama) {
      if (png.width != png.height) {
        Fail(mask_path, ": a panorama's view is square; the mask is ", png.width, " × ",
             png.height);
      }
      if (!(fov >= 10 && fov <= 150)) Fail("--fov: expected 10 to 150 degrees, got ", fov);
      FrameSpec f;
      f.yaw_deg = yaw, f.pitch_deg = pitch, f.fov_deg = fov, f.size = png.width;
      const query::CameraSpec view = query::FrameCamera(pose, f.PanoFromFrame(), f.Model());
      pose = view.world_from_camera;
      model = view.Pinhole();
    } else if (png.width != cam.width || png.height != cam.height) {
      Fail(mask_path, ": the mask is ", png.width, " × ", png.height, ", camera ", camera,
           "'s image ", cam.width, " × ", cam.height);
    }
    std::vector<uint8_t> mask(static_cast<size_t>(png.width) * png.height);
    for (size_t p = 0; p < mask.size(); ++p) {
      const uint8_t* c = png.data.data() + png.channels * p;
      mask[p] = std::any_of(c, c + png.channels, [](uint8_t v) { return v != 0; });
    }
    done = DrawMask(*db, r, pose, model, mask, report);
  }
  std::printf("%s %lld (change %lld)\n", r.object ? "reshaped object" : "added object",
              static_cast<long long>(done.second), static_cast<long long>(done.first));
  return 0;
}

int RunUndo(int argc, char** argv) {
  CLI::App app{
      "Undo a manual change (its id in manual_change, sg3d info or sg3d serve): a column "
      "takes back its value from before, a merge is undone; the undo is itself a change.",
      "sg3d undo"};
  std::string db_path;
  int64_t change = 0;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("CHANGE", change, "manual_change.id")->required();
  std::string by = std::getenv("USER") ? std::getenv("USER") : "sg3d undo";
  app.add_option("--by", by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const auto [type, id] = UndoChange(*db, change, by + " (undo)", [](const std::string& line) {
    std::fprintf(stderr, "%s\n", line.c_str());
  });
  std::printf("change %lld undone (%s %lld)\n", static_cast<long long>(change), type.c_str(),
              static_cast<long long>(id));
  return 0;
}

}  // namespace sg3d::cli
