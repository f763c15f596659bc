// sg3d serve (docs/SERVE.md): the JSON API against a synthetic building — every endpoint, every
// edit and its undo, the refusals — and a real browser (Debian's chromium, driven through
// chromedriver's WebDriver protocol) that opens the floor plan, clicks an object and relabels it.
#include "serve/serve.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "db/database.h"
#include "export/export.h"
#include "query/scene_query.h"
#include "tests/test_support.h"
#include "util/error.h"

// Last: <resolv.h>, which httplib includes, defines _res, a name Eigen's headers use.
#include <httplib.h>

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorOf;
using testing::Int;
using testing::ReadFile;
using testing::RunCommand;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;

// A server on a free port in a thread of its own, for the life of the object.
class Running {
 public:
  Running(const std::string& db, bool edit, int timeout_s = 10) {
    ServeOptions o;
    o.timeout_s = timeout_s;
    o.port = 0;
    o.edit = edit;
    o.token = "tok";
    o.user = "tester";
    server_ = std::make_unique<Server>(db, o);
    thread_ = std::thread([this] { server_->Listen(); });
    client_ = std::make_unique<httplib::Client>("127.0.0.1", server_->port());
    for (int i = 0; i < 100 && !client_->Get("/api/overview"); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }
  ~Running() {
    server_->Stop();
    thread_.join();
  }
  int port() const { return server_->port(); }
  httplib::Client& client() { return *client_; }
  json Get(const std::string& path, int expected = 200) {
    auto r = client_->Get(path);
    EXPECT_TRUE(r) << path;
    if (!r) return {};
    EXPECT_EQ(r->status, expected) << path << ": " << r->body;
    return json::parse(r->body);
  }
  // A POST as the page makes it: JSON, the token, our own Origin.
  httplib::Result Post(const std::string& path, const json& body,
                       httplib::Headers headers = {{"X-SG3D-Token", "tok"}}) {
    return client_->Post(path, headers, body.dump(), "application/json");
  }

 private:
  std::unique_ptr<Server> server_;
  std::thread thread_;
  std::unique_ptr<httplib::Client> client_;
};

class Serve : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    ASSERT_EQ(RunSg3d("synth --out " + (*dir_ / "scan") + " --seed 4 --rooms 3 --pano-width 512")
                  .exit_code,
              0);
    const auto b = RunSg3d("build " + (*dir_ / "scan") + " --db " + (*dir_ / "b.db"));
    ASSERT_EQ(b.exit_code, 0) << b.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  // A fresh copy of the built building, for a test that edits it.
  static std::string Copy(const std::string& name) {
    const std::string path = *dir_ / name;
    fs::copy_file(*dir_ / "b.db", path, fs::copy_options::overwrite_existing);
    return path;
  }
  static TempDir* dir_;
};
TempDir* Serve::dir_ = nullptr;

TEST_F(Serve, EveryReadEndpointAnswersWithTheDatabasesRows) {
  const std::string db_path = Copy("read.db");
  Running s(db_path, false);
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const json o = s.Get("/api/overview");
  EXPECT_EQ(o["building"]["name"], "synthetic building (seed 4)");
  EXPECT_EQ(o["progress"]["objects"], Int(*db, "SELECT count(*) FROM object"));
  EXPECT_EQ(o["progress"]["objects_reviewed"], 0);
  EXPECT_EQ(o["edit"], false);
  EXPECT_EQ(o["stages"].size(), 8u);
  const json v = s.Get("/api/vocabulary");
  EXPECT_EQ(v["classes"].size(), 80u);
  // The plan: every room of floor 0 with floor triangles, every object with four corners.
  const json plan = s.Get("/api/plan/0");
  EXPECT_EQ(plan["rooms"].size(), static_cast<size_t>(Int(*db, "SELECT count(*) FROM room")));
  for (const json& r : plan["rooms"]) {
    const std::string floor = r["floor_path"];
    ASSERT_FALSE(floor.empty());
    EXPECT_EQ(floor[0], 'M');
    EXPECT_EQ(floor.back(), 'Z');  // closed triangles
    EXPECT_EQ(std::count(floor.begin(), floor.end(), 'M'),
              std::count(floor.begin(), floor.end(), 'Z'));
  }
  for (const json& ob : plan["objects"]) EXPECT_EQ(ob["corners"].size(), 8u);
  EXPECT_EQ(plan["cameras"].size(), static_cast<size_t>(Int(*db, "SELECT count(*) FROM camera")));
  s.Get("/api/plan/7", 404);
  s.Get("/api/plan/4294967296", 404);  // not floor 0 cut to 32 bits
  s.Get("/api/plan/99999999999999999999", 400);
  // Lists and pages.
  const json objects = s.Get("/api/objects");
  ASSERT_EQ(objects.size(), static_cast<size_t>(Int(*db, "SELECT count(*) FROM object")));
  const int64_t id = objects[0]["id"];
  const json page = s.Get("/api/objects/" + std::to_string(id));
  EXPECT_EQ(page["object"]["class"], objects[0]["class"]);
  EXPECT_EQ(page["relations"].size(),
            static_cast<size_t>(
                Int(*db, "SELECT count(*) FROM object_pair WHERE object_a = " + std::to_string(id) +
                             " OR object_b = " + std::to_string(id))));
  s.Get("/api/objects/99999", 404);
  EXPECT_EQ(s.Get("/api/rooms").size(), static_cast<size_t>(Int(*db, "SELECT count(*) FROM room")));
  EXPECT_FALSE(s.Get("/api/rooms/1")["room"].is_null());
  EXPECT_EQ(s.Get("/api/cameras").size(),
            static_cast<size_t>(Int(*db, "SELECT count(*) FROM camera")));
  // A panorama's instances: each mask's counts cover the panorama and hold its area.
  const json inst = s.Get("/api/cameras/1/instances?stage=project");
  ASSERT_GT(inst["instances"].size(), 0u);
  for (const json& i : inst["instances"]) {
    uint64_t all = 0, ones = 0;
    for (size_t k = 0; k < i["counts"].size(); ++k) {
      all += i["counts"][k].get<uint64_t>();
      if (k % 2) ones += i["counts"][k].get<uint64_t>();
    }
    EXPECT_EQ(all, 512u * 256u);
    EXPECT_EQ(ones, i["area"].get<uint64_t>());
  }
  s.Get("/api/cameras/1/instances?stage=bogus", 400);
  // The image is the file ingest recorded, byte for byte.
  auto img = s.client().Get("/api/cameras/1/image");
  ASSERT_TRUE(img);
  {
    db::Statement p = db->Prepare("SELECT image_path FROM camera WHERE id = 1");
    ASSERT_TRUE(p.Step());
    EXPECT_EQ(img->body, ReadFile(p.Text(0)));
  }
  EXPECT_EQ(img->get_header_value("Content-Type"), "image/jpeg");
  // What the stored path holds now is served only if it is what ingest read: a symlink put in
  // its place (to a text file) is refused, and the file back in place is served again.
  {
    db::Statement p = db->Prepare("SELECT image_path FROM camera WHERE id = 1");
    ASSERT_TRUE(p.Step());
    const std::string image = p.Text(0), kept = image + ".kept";
    fs::rename(image, kept);
    testing::WriteFile(image + ".txt", "not an image\n");
    fs::create_symlink(image + ".txt", image);
    const auto swapped = s.client().Get("/api/cameras/1/image");
    ASSERT_TRUE(swapped);
    EXPECT_EQ(swapped->status, 409) << swapped->body;
    EXPECT_EQ(swapped->body.find("not an image"), std::string::npos);
    fs::remove(image);
    fs::rename(kept, image);
    EXPECT_EQ(s.client().Get("/api/cameras/1/image")->status, 200);
  }
  // A pinhole view: its masks are the query layer's for the same camera.
  const json view = s.Get("/api/cameras/1/view?yaw=30&pitch=-10&fov=80&size=160");
  EXPECT_EQ(view["width"], 160);
  EXPECT_EQ(view["image"].get<std::string>().rfind("data:image/jpeg;base64,/9j/", 0), 0u);
  query::SceneQuery q(*db);
  FrameSpec f;
  f.yaw_deg = 30, f.pitch_deg = -10, f.fov_deg = 80, f.size = 160;
  const query::CameraSpec spec =
      query::FrameCamera(q.StoredCamera(1).world_from_camera, f.PanoFromFrame(), f.Model());
  ASSERT_GT(view["objects"].size(), 0u);
  for (const json& ob : view["objects"]) {
    EXPECT_EQ(ob["visible"].get<std::vector<uint32_t>>(),
              q.Mask(spec, ob["id"], query::MaskKind::kVisible).counts);
    EXPECT_EQ(ob["amodal"].get<std::vector<uint32_t>>(),
              q.Mask(spec, ob["id"], query::MaskKind::kAmodal).counts);
  }
  s.Get("/api/cameras/1/view?fov=500", 400);
  s.Get("/api/cameras/99/view", 404);
  // The camera's registration check: what sg3d check --json says of the pose its masks were
  // cast from, the refined one where the project stage refined it.
  json check = s.Get("/api/cameras/1/check");
  const bool refined = Int(*db, "SELECT count(*) FROM camera_pose_refined WHERE camera_id = 1") > 0;
  EXPECT_EQ(check["pose"], refined ? "refined" : "registered");
  const auto cli =
      RunSg3d("check " + db_path + " --camera 1 --json" + (refined ? " --refined" : ""));
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  check.erase("pose");
  EXPECT_EQ(check, json::parse(cli.out)[0]);
  EXPECT_GT(check["edge_samples"].get<int>(), 100);
  s.Get("/api/cameras/99/check", 404);
  s.Get("/api/changes");
  s.Get("/no/such/page", 404);
  // The mesh: its counts, and each face's object as face_segment says.
  auto mesh = s.client().Get("/api/mesh");
  ASSERT_TRUE(mesh);
  ASSERT_EQ(mesh->body.substr(0, 4), "SG3M");
  uint32_t head[3];
  std::memcpy(head, mesh->body.data() + 4, sizeof head);
  EXPECT_EQ(head[0], Int(*db, "SELECT vertex_count FROM mesh"));
  EXPECT_EQ(head[1], Int(*db, "SELECT face_count FROM mesh"));
  const size_t objects_at = 16 + 12 * size_t{head[0]} + 12 * size_t{head[1]};
  ASSERT_GE(mesh->body.size(), objects_at + 8 * size_t{head[1]});
  {
    db::Statement f = db->Prepare("SELECT face_id, coalesce(object_id, -1) FROM face_segment");
    size_t checked = 0;
    while (f.Step()) {
      int32_t object = 0;
      std::memcpy(&object, mesh->body.data() + objects_at + 4 * f.Int(0), 4);
      EXPECT_EQ(object, f.Int(1));
      ++checked;
    }
    EXPECT_GT(checked, 0u);
  }
}

// The verification view of every object in a final instance: from the panorama whose instance
// of it is largest, centred on it, the whole box in frame with 20 % to spare, so the object
// shows and fills a good part of the view; an object in no panorama is a 404.
TEST_F(Serve, EachObjectHasItsVerificationView) {
  const std::string db_path = Copy("crop.db");
  Running s(db_path, false);
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  db::Statement objects = db->Prepare(
      "SELECT object_id, (SELECT camera_id FROM pano_instance q WHERE q.object_id = p.object_id "
      "AND q.stage = 'project' ORDER BY q.area DESC, q.camera_id LIMIT 1) FROM pano_instance p "
      "WHERE stage = 'project' AND object_id IS NOT NULL GROUP BY object_id");
  size_t n = 0, filled = 0;
  while (objects.Step()) {
    const int64_t id = objects.Int(0);
    const json v = s.Get("/api/objects/" + std::to_string(id) + "/crop?size=160");
    ASSERT_EQ(v["camera"], objects.Int(1)) << id;
    EXPECT_GE(v["fov"].get<double>(), 10);
    EXPECT_LE(v["fov"].get<double>(), 150);
    int64_t visible = 0;
    for (const json& o : v["objects"]) {
      if (o["id"] == id) visible = o["visible_pixels"];
    }
    EXPECT_GT(visible, 0) << "object " << id << " does not show in its own view";
    filled += visible >= 0.05 * 160 * 160;
    ++n;
  }
  ASSERT_GT(n, 5u);
  EXPECT_GE(static_cast<double>(filled) / n, 0.8) << filled << " of " << n;
  const json missing = s.Get("/api/objects/999999/crop", 404);
  EXPECT_NE(missing["error"].get<std::string>().find("in no panorama"), std::string::npos);
  // A ground truth (synth's gt.db) has true instances, not project ones: its objects have their
  // views too, from the panorama where the true instance is largest, as the export frames them.
  const std::string truth = *dir_ / "truth.db";
  fs::copy_file(*dir_ / "scan/gt.db", truth, fs::copy_options::overwrite_existing);
  Running t(truth, false);
  auto gt = db::Database::Open(truth, db::Database::Mode::kReadOnly);
  db::Statement best = gt->Prepare(
      "SELECT object_id, camera_id FROM pano_instance WHERE stage = 'ground_truth' "
      "ORDER BY area DESC, camera_id LIMIT 1");
  ASSERT_TRUE(best.Step());
  const json v = t.Get("/api/objects/" + std::to_string(best.Int(0)) + "/crop?size=160");
  EXPECT_EQ(v["camera"], best.Int(1));
}

TEST_F(Serve, EditsGoThroughSetAreRecordedAndUndone) {
  const std::string db_path = Copy("edit.db");
  Running s(db_path, true);
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const int64_t id = Int(*db, "SELECT min(id) FROM object WHERE class != 'bench'");
  std::string was;
  {
    db::Statement c = db->Prepare("SELECT class FROM object WHERE id = ?1");
    c.BindAll(id);
    ASSERT_TRUE(c.Step());
    was = c.Text(0);
  }  // (a statement left stepping would hold this connection's read snapshot)
  // Relabel: the row, and its manual_change signed by the page's user.
  auto r = s.Post("/api/edit",
                  {{"node_type", "object"}, {"id", id}, {"key", "class"}, {"value", "bench"}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const std::string where = " WHERE id = " + std::to_string(id);
  EXPECT_EQ(Int(*db, "SELECT class = 'bench' FROM object" + where), 1);
  const int64_t change = Int(*db, "SELECT max(id) FROM manual_change");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE id = " + std::to_string(change) +
                         " AND table_name = 'object' AND column = 'class' AND old_value = '" + was +
                         "' AND new_value = 'bench' AND changed_by = 'tester'"),
            1);
  // A verdict: verified_at is set, and the progress counts it.
  r = s.Post("/api/edit",
             {{"node_type", "object"}, {"id", id}, {"key", "review"}, {"value", "accepted"}});
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(Int(*db, "SELECT verified_at IS NOT NULL AND review = 'accepted' FROM object" + where),
            1);
  EXPECT_EQ(s.Get("/api/overview")["progress"]["objects_accepted"], 1);
  // Undo both: the class comes back, the verdict goes, each undo is itself a change.
  const int64_t review_change = Int(*db, "SELECT max(id) FROM manual_change");
  ASSERT_EQ(s.Post("/api/undo", {{"change", review_change}})->status, 200);
  ASSERT_EQ(s.Post("/api/undo", {{"change", change}})->status, 200);
  EXPECT_EQ(Int(*db, "SELECT review IS NULL AND verified_at IS NULL FROM object" + where), 1);
  EXPECT_EQ(Int(*db, "SELECT class = '" + was + "' FROM object" + where), 1);
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE changed_by = 'tester (undo)'"), 2);
  // A room's category and name; then clearing a name (null).
  ASSERT_EQ(
      s.Post("/api/edit",
             {{"node_type", "room"}, {"id", 1}, {"key", "scene_category"}, {"value", "garage"}})
          ->status,
      200);
  EXPECT_EQ(Int(*db,
                "SELECT scene_category = 'garage' AND scene_category_source = 'manual' "
                "FROM room WHERE id = 1"),
            1);
  ASSERT_EQ(
      s.Post("/api/edit", {{"node_type", "room"}, {"id", 1}, {"key", "name"}, {"value", nullptr}})
          ->status,
      200);
  EXPECT_EQ(Int(*db, "SELECT name IS NULL FROM room WHERE id = 1"), 1);

  // Refusals: each a 4xx with a JSON error, and nothing written.
  const int64_t changes = Int(*db, "SELECT count(*) FROM manual_change");
  auto expect = [&](const httplib::Result& res, int status, const std::string& text) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, status) << res->body;
    EXPECT_NE(json::parse(res->body)["error"].get<std::string>().find(text), std::string::npos)
        << res->body;
  };
  const json relabel = {{"node_type", "object"}, {"id", id}, {"key", "class"}, {"value", "cat"}};
  expect(s.Post("/api/edit", relabel, {}), 403, "X-SG3D-Token");
  expect(s.Post("/api/edit", relabel, {{"X-SG3D-Token", "wrong"}}), 403, "X-SG3D-Token");
  expect(s.Post("/api/edit", relabel, {{"X-SG3D-Token", "tok"}, {"Origin", "http://evil.example"}}),
         403, "cross-site");
  expect(s.Post("/api/edit", relabel, {{"X-SG3D-Token", "tok"}, {"Sec-Fetch-Site", "cross-site"}}),
         403, "cross-site");
  expect(s.client().Post("/api/edit", {{"X-SG3D-Token", "tok"}}, relabel.dump(), "text/plain"), 415,
         "application/json");
  expect(s.client().Get("/api/overview", {{"Host", "attacker.example:80"}}), 403, "Host header");
  expect(s.client().Post("/api/edit", {{"X-SG3D-Token", "tok"}}, "{not json", "application/json"),
         400, "not JSON");
  expect(s.Post("/api/edit", {{"node_type", "object"}, {"id", id}}), 400, "expected");
  expect(s.Post("/api/edit",
                {{"node_type", "object"}, {"id", id}, {"key", "class"}, {"value", "dragon"}}),
         400, "is not a COCO class");
  expect(s.Post("/api/edit",
                {{"node_type", "object"}, {"id", 99999}, {"key", "class"}, {"value", "cat"}}),
         404, "no object with id 99999");
  expect(s.Post("/api/undo", {{"change", 99999}}), 404, "no change 99999");
  auto big = s.client().Post("/api/edit", {{"X-SG3D-Token", "tok"}}, std::string(100000, ' '),
                             "application/json");
  ASSERT_TRUE(big);
  EXPECT_EQ(big->status, 413);
  // A chunked body is refused with the same 413 before it is read: 64 MiB of it neither lands
  // nor grows the server (the body is never stored, so its edit is never applied).
  const auto chunked = testing::RunCommand(
      "/usr/bin/python3 -c " +
      ShellQuote("import socket, sys\n"
                 "s = socket.create_connection(('127.0.0.1', int(sys.argv[1])))\n"
                 "s.sendall(b'POST /api/edit HTTP/1.1\\r\\nHost: 127.0.0.1:' + "
                 "sys.argv[1].encode() + b'\\r\\nX-SG3D-Token: tok\\r\\n'\n"
                 "          b'Transfer-Encoding: chunked\\r\\n\\r\\n')\n"
                 "piece = b'x' * (1 << 20)\n"
                 "try:\n"
                 "    for i in range(64): s.sendall(b'%x\\r\\n' % len(piece) + piece + b'\\r\\n')\n"
                 "except OSError: pass\n"
                 "print(s.recv(200).decode(errors='replace').splitlines()[0])\n") +
      " " + std::to_string(s.port()));
  EXPECT_NE(chunked.out.find("HTTP/1.1 413"), std::string::npos) << chunked.out << chunked.err;
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change"), changes);
}

// Slow clients (slowloris: a header byte now and then) hold a worker each until the read
// deadline cuts them off, and never keep the others from being answered: twelve of them (more
// than httplib's 8 default workers, which froze the server) are still open while four ordinary
// requests are answered, and all twelve are closed by the server once the deadline passes.
TEST_F(Serve, SlowClientsAreCutOffAndNeverFreezeTheServer) {
  auto connect_slow = [](int port, size_t n) {
    std::vector<int> fds;
    for (size_t i = 0; i < n; ++i) {
      const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_port = htons(static_cast<uint16_t>(port));
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
      EXPECT_EQ(::send(fd, "GET /api/overview HTTP/1.1\r\n", 27, MSG_NOSIGNAL), 27);
      fds.push_back(fd);
    }
    return fds;
  };
  auto still_open = [](const std::vector<int>& fds) {  // the server has closed none of them
    size_t n = 0;
    for (int fd : fds) {
      char c;
      const ssize_t r = ::recv(fd, &c, 1, MSG_DONTWAIT | MSG_PEEK);
      n += r < 0 && (errno == EAGAIN || errno == EWOULDBLOCK);
    }
    return n;
  };
  {
    // Answered while twelve slow clients hold on (a 30 s deadline: none is cut meanwhile; the
    // client's own 5 s timeout would fail these requests on a frozen server).
    Running s(*dir_ / "b.db", false, /*timeout_s=*/30);
    const std::vector<int> slow = connect_slow(s.port(), 12);
    for (int k = 0; k < 4; ++k) s.Get("/api/overview");
    EXPECT_EQ(still_open(slow), slow.size());
    for (int fd : slow) ::close(fd);
  }
  {
    // Cut off by the deadline however they trickle: a byte a second keeps each recv within its
    // timeout, and a 1 s deadline still closes them (waited for up to ten times as long).
    Running s(*dir_ / "b.db", false, /*timeout_s=*/1);
    const std::vector<int> slow = connect_slow(s.port(), 3);
    size_t open = slow.size();
    for (int t = 0; t < 40 && open > 0; ++t) {
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
      if (t % 4 == 0) {
        for (int fd : slow) ::send(fd, "X", 1, MSG_NOSIGNAL);
      }
      open = still_open(slow);
    }
    EXPECT_EQ(open, 0u) << "slow clients were never cut off";
    for (int fd : slow) ::close(fd);
    s.Get("/api/overview");
  }
}

// Merges through the API (pipeline/review.h; tests/merge_test.cc checks what they move): the
// merged object is gone, the kept one answers with the change, an undo brings it back, the
// 3D view's mesh follows, and bad merges get a 4xx naming what was wrong.
TEST_F(Serve, MergesAreMadeAndUndoneThroughTheApi) {
  const std::string db_path = Copy("merge.db");
  Running s(db_path, true);
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const int64_t kept = Int(*db, "SELECT min(id) FROM object");
  const json nearby = s.Get("/api/objects/" + std::to_string(kept))["nearby"];
  ASSERT_FALSE(nearby.empty());
  const int64_t merged = nearby[0]["id"];
  ASSERT_TRUE(nearby[0]["distance"].is_number());
  const auto mesh_before = s.client().Get("/api/mesh")->body;
  auto r = s.Post("/api/merge", {{"node_type", "object"}, {"kept", kept}, {"merged", merged}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json j = json::parse(r->body);
  EXPECT_EQ(j["reran"].size(), 2u);
  EXPECT_EQ(j["changes"][0]["column"], "merge");
  EXPECT_EQ(j["changes"][0]["new_value"], merged);
  s.Get("/api/objects/" + std::to_string(merged), 404);
  const auto mesh_after = s.client().Get("/api/mesh")->body;
  EXPECT_NE(mesh_after, mesh_before);  // the faces' object ids changed
  // A room lists the other rooms of its floor to merge with, nearest first.
  const int64_t room = Int(*db, "SELECT min(id) FROM room");
  const json rooms = s.Get("/api/rooms/" + std::to_string(room))["nearby"];
  EXPECT_EQ(static_cast<int64_t>(rooms.size()),
            Int(*db,
                "SELECT count(*) - 1 FROM room WHERE floor_id IS (SELECT floor_id FROM room "
                "WHERE id = " +
                    std::to_string(room) + ")"));
  for (size_t i = 0; i < rooms.size(); ++i) {
    EXPECT_NE(rooms[i]["id"], room);
    if (i) EXPECT_GE(rooms[i]["distance"].get<double>(), rooms[i - 1]["distance"].get<double>());
  }
  auto expect = [&](const httplib::Result& res, int status, const std::string& text) {
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, status) << res->body;
    EXPECT_NE(json::parse(res->body)["error"].get<std::string>().find(text), std::string::npos)
        << res->body;
  };
  expect(s.Post("/api/merge", {{"node_type", "object"}, {"kept", kept}}), 400, "expected");
  expect(s.Post("/api/merge", {{"node_type", "object"}, {"kept", kept}, {"merged", kept}}), 400,
         "into itself");
  expect(s.Post("/api/merge", {{"node_type", "object"}, {"kept", kept}, {"merged", merged}}), 404,
         "no object " + std::to_string(merged));
  expect(s.Post("/api/merge", {{"node_type", "floor"}, {"kept", 1}, {"merged", 2}}), 400,
         "expected object or room");
  // The undo, then the same undo again.
  ASSERT_EQ(s.Post("/api/undo", {{"change", j["change"]}})->status, 200);
  EXPECT_EQ(s.Get("/api/objects/" + std::to_string(merged))["object"]["id"], merged);
  EXPECT_EQ(s.client().Get("/api/mesh")->body, mesh_before);
  expect(s.Post("/api/undo", {{"change", j["change"]}}), 400, "no longer in force");
  // A split of the kept object's first face run (faces as [first, last] runs), and its undo.
  std::vector<int64_t> faces;
  {
    db::Statement f =
        db->Prepare("SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY 1");
    f.BindAll(kept);
    while (f.Step()) faces.push_back(f.Int(0));
  }
  ASSERT_GT(faces.size(), 2u);
  r = s.Post("/api/split", {{"object", kept},
                            {"faces", {json::array({faces[0], faces[0]}), faces[1]}},
                            {"class", "cup"}});
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json split = json::parse(r->body);
  const int64_t piece = split["object"];
  EXPECT_EQ(s.Get("/api/objects/" + std::to_string(piece))["object"]["class"], "cup");
  EXPECT_EQ(
      Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + std::to_string(piece)), 2);
  expect(s.Post("/api/split", {{"object", kept}, {"faces", "all"}}), 400, "expected");
  expect(s.Post("/api/split", {{"object", kept}, {"faces", {json::array({5, 1})}}}), 400,
         "expected");
  expect(s.Post("/api/split", {{"object", kept}, {"faces", {faces[0]}}}), 400,
         "is not the object's");
  ASSERT_EQ(s.Post("/api/undo", {{"change", split["change"]}})->status, 200);
  s.Get("/api/objects/" + std::to_string(piece), 404);
  EXPECT_EQ(s.client().Get("/api/mesh")->body, mesh_before);
}

// A drawn mask through the API: one drawn over a whole view gives the object every face the view
// sees; bodies that are not a mask of that view are refused naming what was wrong, writing
// nothing; the undo puts every face back.
TEST_F(Serve, DrawnMasksAreCheckedCastAndUndoneThroughTheApi) {
  const std::string db_path = Copy("mask.db");
  Running s(db_path, true);
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const int64_t id = Int(*db, "SELECT min(object_id) FROM pano_instance WHERE stage = 'project'");
  const json crop = s.Get("/api/objects/" + std::to_string(id) + "/crop?size=64");
  json body = {{"object", id},           {"camera", crop["camera"]}, {"yaw", crop["yaw"]},
               {"pitch", crop["pitch"]}, {"fov", crop["fov"]},       {"size", 64}};
  auto expect = [&](json b, int status, const std::string& text) {
    const auto res = s.Post("/api/mask", b);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, status) << res->body << " for " << b.dump();
    EXPECT_NE(json::parse(res->body)["error"].get<std::string>().find(text), std::string::npos)
        << res->body;
  };
  const std::string before =
      testing::RunCommand("sqlite3 " + db_path +
                          " 'SELECT * FROM face_segment ORDER BY 1' | md5sum")
          .out;
  auto with = [&](const json& patch) {  // null removes a key (RFC 7386)
    json b = body;
    b.merge_patch(patch);
    return b;
  };
  const json all = json::array({0, 64 * 64});
  expect(with({{"runs", json::array({64 * 64 - 1})}}), 400, "cover 4095 of the view's 4096 pixels");
  expect(with({{"runs", json::array({64 * 64 + 1})}}), 400,
         "adding up to the view's 64 × 64 pixels");
  expect(with({{"runs", json::array({-1, 4097})}}), 400, "run lengths");
  expect(with({{"runs", json::array({"x"})}}), 400, "run lengths");
  expect(with({{"runs", json::array({1e30})}}), 400, "run lengths");
  expect(with({{"runs", "all"}}), 400, "expected");
  expect(with({{"runs", all}, {"fov", 500}}), 400, "fov: expected a number");
  expect(with({{"runs", all}, {"camera", 99999}}), 404, "no camera");
  expect(with({{"runs", all}, {"object", nullptr}}), 400, "needs its class");
  expect(with({{"runs", all}, {"object", nullptr}, {"class", "dragon"}}), 400,
         "'dragon' is not a COCO class");
  expect(with({{"runs", json::array({4096})}}), 400, "the mask is empty");
  EXPECT_EQ(testing::RunCommand("sqlite3 " + db_path +
                                " 'SELECT * FROM face_segment ORDER BY 1' | md5sum")
                .out,
            before);
  // The whole view drawn: every face it sees is the object's.
  const auto r = s.Post("/api/mask", with({{"runs", all}}));
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  const json j = json::parse(r->body);
  EXPECT_EQ(j["object"], id);
  EXPECT_EQ(j["reran"].size(), 2u);
  // In the view the mask was drawn on, every pixel that sees an object sees this one.
  const json same = s.Get("/api/cameras/" + std::to_string(crop["camera"].get<int64_t>()) +
                          "/view?yaw=" + std::to_string(crop["yaw"].get<double>()) +
                          "&pitch=" + std::to_string(crop["pitch"].get<double>()) +
                          "&fov=" + std::to_string(crop["fov"].get<double>()) + "&size=64");
  int64_t mine = 0, others = 0;
  for (const json& o : same["objects"])
    (o["id"] == id ? mine : others) += o["visible_pixels"].get<int64_t>();
  EXPECT_GT(mine, 0);
  EXPECT_EQ(others, 0);
  ASSERT_EQ(s.Post("/api/undo", {{"change", j["change"]}})->status, 200);
  EXPECT_EQ(testing::RunCommand("sqlite3 " + db_path +
                                " 'SELECT * FROM face_segment ORDER BY 1' | md5sum")
                .out,
            before);
}

TEST_F(Serve, ReadOnlyServerRefusesEditsAndLeavesTheFileAsItWas) {
  const std::string db_path = Copy("ro.db");
  const std::string before = ReadFile(db_path);
  {
    Running s(db_path, false);
    auto r =
        s.Post("/api/edit", {{"node_type", "room"}, {"id", 1}, {"key", "name"}, {"value", "x"}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403);
    EXPECT_NE(r->body.find("read-only"), std::string::npos);
    r = s.Post("/api/merge", {{"node_type", "room"}, {"kept", 1}, {"merged", 2}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 403);
    s.Get("/api/overview");
  }
  EXPECT_EQ(ReadFile(db_path), before);
  EXPECT_NE(ErrorOf([&] { Server(*dir_ / "missing.db", {}); }).find("no such database"),
            std::string::npos);
}

// ---- A real browser -------------------------------------------------------------------------

// chromedriver on a free port, one headless chromium session, its console log.
class Browser {
 public:
  explicit Browser(int port) : port_(port) {
    pid_ = fork();
    if (pid_ == 0) {
      const std::string p = "--port=" + std::to_string(port_);
      execlp("chromedriver", "chromedriver", p.c_str(), "--log-level=OFF", nullptr);
      _exit(127);
    }
    driver_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
    driver_->set_read_timeout(60, 0);
    for (int i = 0; i < 100 && !driver_->Get("/status"); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    const json caps = {
        {"capabilities",
         {{"alwaysMatch",
           {{"browserName", "chrome"},
            {"goog:chromeOptions",
             {{"binary", "/usr/bin/chromium"},
              {"args",
               {"--headless", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
                "--hide-scrollbars", "--enable-unsafe-swiftshader"}}}},
            {"goog:loggingPrefs", {{"browser", "ALL"}}}}}}}};
    const json s = Call("POST", "/session", caps);
    session_ = s["value"]["sessionId"];
  }
  ~Browser() {
    if (!session_.empty()) Call("DELETE", "/session/" + session_);
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }
  json Call(const std::string& method, const std::string& path, const json& body = nullptr) {
    httplib::Result r = method == "POST" ? driver_->Post(path, body.is_null() ? "{}" : body.dump(),
                                                         "application/json")
                        : method == "DELETE" ? driver_->Delete(path)
                                             : driver_->Get(path);
    if (!r) return {};
    return json::parse(r->body, nullptr, false);
  }
  json Session(const std::string& method, const std::string& path, const json& body = nullptr) {
    return Call(method, "/session/" + session_ + path, body);
  }
  void Go(const std::string& url) { Session("POST", "/url", {{"url", url}}); }
  json Script(const std::string& script) {
    return Session("POST", "/execute/sync", {{"script", script}, {"args", json::array()}})["value"];
  }
  // Waits until `condition` (a JS expression) holds; false after 20 s.
  bool WaitFor(const std::string& condition) {
    for (int i = 0; i < 400; ++i) {
      if (Script("return !!(" + condition + ");") == true) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }
  std::string Element(const std::string& css) {
    const json e = Session("POST", "/element", {{"using", "css selector"}, {"value", css}});
    if (!e["value"].is_object() || e["value"].contains("error")) return "";
    return e["value"].begin().value().get<std::string>();
  }
  void Click(const std::string& element) { Session("POST", "/element/" + element + "/click"); }
  // Real pointer clicks (WebDriver actions) at points of an element, CSS pixels from its centre.
  void ClickAt(const std::string& element, const std::vector<std::pair<int, int>>& points) {
    json actions = json::array();
    for (const auto& [x, y] : points) {
      actions.push_back({{"type", "pointerMove"},
                         {"duration", 0},
                         {"origin", {{"element-6066-11e4-a52e-4f735466cecf", element}}},
                         {"x", x},
                         {"y", y}});
      actions.push_back({{"type", "pointerDown"}, {"button", 0}});
      actions.push_back({{"type", "pointerUp"}, {"button", 0}});
    }
    const json mouse = {{"type", "pointer"},
                        {"id", "mouse"},
                        {"parameters", {{"pointerType", "mouse"}}},
                        {"actions", actions}};
    Session("POST", "/actions", {{"actions", json::array({mouse})}});
    Session("DELETE", "/actions");
  }
  void Screenshot(const std::string& path) {
    const json s = Session("GET", "/screenshot");
    std::string b64 = s["value"], bytes;
    // Base64 → bytes.
    auto v = [](char c) -> int {
      if (c >= 'A' && c <= 'Z') return c - 'A';
      if (c >= 'a' && c <= 'z') return c - 'a' + 26;
      if (c >= '0' && c <= '9') return c - '0' + 52;
      return c == '+' ? 62 : c == '/' ? 63 : -1;
    };
    int buffer = 0, bits = 0;
    for (char c : b64) {
      const int d = v(c);
      if (d < 0) continue;
      buffer = (buffer << 6) | d, bits += 6;
      if (bits >= 8) bits -= 8, bytes += static_cast<char>((buffer >> bits) & 0xFF);
    }
    std::ofstream(path, std::ios::binary) << bytes;
  }
  // The console's errors (SEVERE) since the last call.
  std::vector<std::string> Errors() {
    std::vector<std::string> out;
    for (const json& e : Session("POST", "/se/log", {{"type", "browser"}})["value"]) {
      if (e["level"] == "SEVERE") out.push_back(e["message"]);
    }
    return out;
  }
  bool ok() const { return !session_.empty(); }

 private:
  int port_;
  pid_t pid_ = -1;
  std::unique_ptr<httplib::Client> driver_;
  std::string session_;
};

// A port nobody listens on now: bound to port 0, read back, closed.
int FreePort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof a;
  bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  close(fd);
  return ntohs(a.sin_port);
}

// The floor plan in headless chromium: click an object, relabel it on its page; the row and its
// manual_change are the database's; screenshots of the four views; no console error anywhere.
TEST_F(Serve, ABrowserRelabelsAnObjectFromTheFloorPlan) {
  if (RunCommand("command -v chromedriver > /dev/null && command -v chromium > /dev/null")
          .exit_code != 0) {
    GTEST_SKIP() << "chromium and chromium-driver are not installed (scripts/install-deps)";
  }
  const std::string db_path = Copy("browser.db");
  Running s(db_path, true);
  Browser b(FreePort());
  ASSERT_TRUE(b.ok()) << "chromedriver started no session";
  const std::string base = "http://127.0.0.1:" + std::to_string(s.port()) + "/";
  const char* shots = std::getenv("SG3D_SCREENSHOTS");  // docs/SERVE.md's pictures
  auto shot = [&](const std::string& name) {
    if (shots) b.Screenshot(std::string(shots) + "/" + name + ".png");
  };
  b.Go(base + "?token=tok#/");
  ASSERT_TRUE(b.WaitFor("document.body.dataset.ready === '#/'"));
  shot("overview");
  b.Go(base + "#/plan/0");
  ASSERT_TRUE(b.WaitFor("document.querySelectorAll('#plan [data-object]').length > 0"));
  // No two labels that show overlap; those that would are hidden, least important first.
  ASSERT_TRUE(b.WaitFor("document.getElementById('plan').dataset.hiddenLabels !== undefined"));
  // The legend names every kind of mark the plan draws: floors, walls, objects, cameras.
  EXPECT_TRUE(
      b.WaitFor("[...document.querySelectorAll('#plan-legend .key svg')].map(s => "
                "s.firstChild.getAttribute('class')).join() === 'room,wall,object,heading'"));
  EXPECT_EQ(b.Script("const s = [...document.querySelectorAll('#plan text.label')]"
                     ".filter(t => t.style.display !== 'none').map(t => t.getBBox());"
                     "let n = 0; for (let i = 0; i < s.length; i++) for (let j = i + 1; j < "
                     "s.length; j++) { const a = s[i], b = s[j]; if (a.x < b.x + b.width && b.x < "
                     "a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height) n++; }"
                     "return n;"),
            0);
  shot("plan");
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const int64_t id = Int(*db,
                         "SELECT min(id) FROM object WHERE class != 'bench' AND id IN "
                         "(SELECT o.id FROM object o JOIN room r ON r.id = o.room_id)");
  const std::string polygon = b.Element("#plan [data-object='" + std::to_string(id) + "']");
  ASSERT_FALSE(polygon.empty());
  b.Click(polygon);
  ASSERT_TRUE(b.WaitFor("document.body.dataset.ready === '#/object/" + std::to_string(id) + "'"));
  ASSERT_TRUE(b.WaitFor("document.getElementById('edit-class')"));
  ASSERT_TRUE(b.WaitFor("(document.body.dataset.crop || '').startsWith('object " +
                        std::to_string(id) + " camera')"));
  b.Script(
      "document.getElementById('edit-class').value = 'bench'; document.body.dataset.crop = '';");
  b.Click(b.Element("#save-class"));
  ASSERT_TRUE(
      b.WaitFor("document.querySelector('h1') && "
                "document.querySelector('h1').textContent.startsWith('bench')"));
  ASSERT_TRUE(b.WaitFor("(document.body.dataset.crop || '').startsWith('object')"));
  shot("object");
  EXPECT_EQ(Int(*db, "SELECT class = 'bench' FROM object WHERE id = " + std::to_string(id)), 1);
  EXPECT_EQ(
      Int(*db, "SELECT count(*) FROM manual_change WHERE table_name = 'object' AND row_id = " +
                   std::to_string(id) + " AND new_value = 'bench' AND changed_by = 'tester'"),
      1);
  // Merge the nearest object into this one from its page, then undo that from its changes.
  const std::string other =
      std::to_string(s.Get("/api/objects/" + std::to_string(id))["nearby"][0]["id"].get<int64_t>());
  const std::string merge_cells =
      "[...document.querySelectorAll('td')].filter(td => td.textContent === 'merge').length";
  // Nothing is preselected: a click without a choice merges nothing and says why.
  EXPECT_EQ(b.Script("return document.getElementById('merge-with').value"), "");
  b.Click(b.Element("#merge"));
  ASSERT_TRUE(
      b.WaitFor("document.getElementById('merge').nextSibling.textContent.startsWith("
                "'choose')"));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + other), 1);
  b.Script("document.getElementById('merge-with').value = '" + other + "';");
  b.Click(b.Element("#merge"));
  ASSERT_TRUE(b.WaitFor(merge_cells + " === 1"));
  shot("object-merged");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + other), 0);
  EXPECT_EQ(
      Int(*db, "SELECT count(*) FROM manual_change WHERE column = 'merge' AND row_id = " +
                   std::to_string(id) + " AND new_value = " + other + " AND changed_by = 'tester'"),
      1);
  // Undone from #/changes, which lists every change with its undo.
  b.Go(base + "#/changes");
  ASSERT_TRUE(
      b.WaitFor("document.body.dataset.ready === '#/changes' && "
                "document.querySelectorAll('button.undo').length >= 2"));
  b.Click(b.Element("button.undo"));  // the latest change comes first
  ASSERT_TRUE(b.WaitFor(merge_cells + " === 2"));
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE id = " + other), 1);
  b.Go(base + "#/camera/1");
  ASSERT_TRUE(b.WaitFor("(document.body.dataset.pano || '').startsWith('camera 1')"));
  ASSERT_TRUE(b.WaitFor("document.body.dataset.ready === '#/camera/1'"));
  // The pinhole view is drawn on load, and again on "show".
  ASSERT_TRUE(b.WaitFor("document.body.dataset.view === 'camera 1 0 0 90'"));
  b.Script("document.body.dataset.view = ''; document.getElementById('view-yaw').value = 0;");
  b.Click(b.Element("#view-show"));
  ASSERT_TRUE(b.WaitFor("document.body.dataset.view === 'camera 1 0 0 90'"));
  // How well the pose fits, as sg3d check says, under the image.
  ASSERT_TRUE(b.WaitFor("document.getElementById('registration').dataset.flagged !== undefined"));
  EXPECT_EQ(b.Script("return document.getElementById('registration').textContent")
                .get<std::string>()
                .rfind("registration: the image's edges say the ", 0),
            0u);
  shot("camera");
  // The review queue: the first object without a verdict, its verification view; the key 'a'
  // accepts it and the queue moves on, the button rejects the next; progress counts both.
  const int64_t first = Int(*db, "SELECT min(id) FROM object WHERE review IS NULL");
  const int64_t reviewed = Int(*db, "SELECT count(*) FROM object WHERE review IS NOT NULL");
  const int64_t total = Int(*db, "SELECT count(*) FROM object");
  b.Go(base + "#/review");
  ASSERT_TRUE(
      b.WaitFor("document.body.dataset.ready === '#/review' && "
                "(document.body.dataset.crop || '').startsWith('object " +
                std::to_string(first) + " ')"));
  EXPECT_EQ(b.Script("return document.body.dataset.review"),
            std::to_string(reviewed) + "/" + std::to_string(total));
  shot("review");
  b.Script("window.dispatchEvent(new KeyboardEvent('keydown', {key: 'a'}))");
  ASSERT_TRUE(b.WaitFor("document.body.dataset.review === '" + std::to_string(reviewed + 1) + "/" +
                        std::to_string(total) + "'"));
  EXPECT_EQ(Int(*db, "SELECT review = 'accepted' FROM object WHERE id = " + std::to_string(first)),
            1);
  const int64_t second =
      Int(*db, "SELECT min(id) FROM object WHERE review IS NULL AND id > " + std::to_string(first));
  ASSERT_TRUE(
      b.WaitFor("document.body.dataset.ready === '#/review/" + std::to_string(second) + "'"));
  b.Click(b.Element("#review-reject"));
  ASSERT_TRUE(b.WaitFor("document.body.dataset.review === '" + std::to_string(reviewed + 2) + "/" +
                        std::to_string(total) + "'"));
  EXPECT_EQ(Int(*db, "SELECT review = 'rejected' FROM object WHERE id = " + std::to_string(second)),
            1);
  // The 3D view, where scripts/fetch-web cached three.js (make build does).
  const char* home = std::getenv("HOME");
  if (fs::exists(std::string(home ? home : ".") + "/.cache/sg3d/web/three.module.min.js") ||
      std::getenv("SG3D_WEB_DIR")) {
    b.Go(base + "#/3d");
    ASSERT_TRUE(b.WaitFor("document.body.dataset.view3d"))
        << b.Script("return document.getElementById('main').textContent");
    shot("3d");
    // By room: a proper colouring, no two rooms that meet (their boxes within 0.3 m) alike.
    b.Go(base + "about:blank");
    b.Go(base + "#/3d/room");
    ASSERT_TRUE(b.WaitFor("document.body.dataset.view3d && document.body.dataset.roomColours"));
    const json colours =
        json::parse(b.Script("return document.body.dataset.roomColours").get<std::string>());
    std::map<int64_t, std::array<double, 6>> boxes;
    db::Statement rb =
        db->Prepare("SELECT id, min_x, min_y, min_z, max_x, max_y, max_z FROM room_box");
    while (rb.Step()) {
      boxes[rb.Int(0)] = {rb.Double(1), rb.Double(2), rb.Double(3),
                          rb.Double(4), rb.Double(5), rb.Double(6)};
    }
    ASSERT_GE(boxes.size(), 2u);
    size_t neighbours = 0;
    for (const auto& [a, p] : boxes) {
      for (const auto& [c, q] : boxes) {
        if (a >= c) continue;
        bool meet = true;
        for (int k = 0; k < 3; ++k)
          meet = meet && p[k] - 0.25 <= q[k + 3] && q[k] - 0.25 <= p[k + 3];
        if (!meet) continue;
        ++neighbours;
        EXPECT_NE(colours[std::to_string(a)], colours[std::to_string(c)]) << a << " and " << c;
      }
    }
    EXPECT_GT(neighbours, 0u);
    shot("3d-rooms");
    // Split the object's faces above its centre off into a new object, from the 3D view.
    b.Go(base + "about:blank");
    b.Go(base + "#/3d/split/" + std::to_string(id));
    ASSERT_TRUE(b.WaitFor("document.getElementById('split-above')"))
        << b.Script("return document.getElementById('main').textContent");
    // A shift-drag over the whole view selects every face of the object; then a fresh start.
    b.Script(
        "const c = document.getElementById('mesh3d'), r = c.getBoundingClientRect();"
        "const at = (type, x, y, target) => target.dispatchEvent(new MouseEvent(type, "
        "{clientX: x, clientY: y, shiftKey: true, bubbles: true}));"
        "at('mousedown', r.left + 1, r.top + 1, c); at('mousemove', r.right - 1, r.bottom - 1, c);"
        "at('mouseup', r.right - 1, r.bottom - 1, window);");
    ASSERT_TRUE(
        b.WaitFor("(t => t[0] === t[2] && t[0] !== '0')("
                  "document.getElementById('split-count').textContent.split(' '))"))
        << b.Script("return document.getElementById('split-count').textContent");
    b.Script(
        "[...document.querySelectorAll('button')].find(x => x.textContent === 'clear').click()");
    b.Click(b.Element("#split-above"));
    ASSERT_TRUE(b.WaitFor("!document.getElementById('split-count').textContent.startsWith('0 ')"));
    shot("split");
    b.Click(b.Element("#split-go"));
    ASSERT_TRUE(
        b.WaitFor("(document.body.dataset.ready || '').startsWith('#/object/') && "
                  "document.body.dataset.ready !== '#/object/" +
                  std::to_string(id) + "'"))
        << b.Script("return document.getElementById('main').textContent");
    EXPECT_EQ(Int(*db,
                  "SELECT count(*) FROM object_split s JOIN manual_change m ON m.id = "
                  "s.change_id WHERE s.object_id = " +
                      std::to_string(id) + " AND m.changed_by = 'tester'"),
              1);
    EXPECT_GT(Int(*db,
                  "SELECT count(*) FROM face_segment WHERE object_id = (SELECT new_id FROM "
                  "object_split)"),
              0);
  }
  const std::vector<std::string> errors = b.Errors();
  EXPECT_TRUE(errors.empty()) << errors.front();
}

// The paper's verification in the browser, by pointer: an object's mask corrected on its
// verification view (a polygon erasing half of it) is cast onto the mesh and comes back in the
// same view as drawn; a missing object drawn with its class on one of a panorama's five views
// becomes an object of its own, survives a rerun of the project stage, and both are undone
// from #/changes, every face back where it was.
TEST_F(Serve, ABrowserCorrectsAMaskAndAddsAMissingObject) {
  if (RunCommand("command -v chromedriver > /dev/null && command -v chromium > /dev/null")
          .exit_code != 0) {
    GTEST_SKIP() << "chromium and chromium-driver are not installed (scripts/install-deps)";
  }
  const std::string db_path = Copy("draw.db");
  Running s(db_path, true);
  Browser b(FreePort());
  ASSERT_TRUE(b.ok());
  const std::string base = "http://127.0.0.1:" + std::to_string(s.port()) + "/";
  const char* shots = std::getenv("SG3D_SCREENSHOTS");
  auto shot = [&](const std::string& name) {
    if (shots) b.Screenshot(std::string(shots) + "/" + name + ".png");
  };
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const std::string faces = "SELECT face_id, object_id FROM face_segment ORDER BY face_id";
  auto dump = [&] {
    std::string out;
    db::Statement st = db->Prepare(faces);
    while (st.Step()) out += std::to_string(st.Int(0)) + ":" + st.Text(1) + ",";
    return out;
  };
  const std::string before = dump();
  const int64_t id = Int(*db,
                         "SELECT object_id FROM face_segment WHERE object_id IS NOT NULL GROUP BY "
                         "object_id ORDER BY count(*) DESC LIMIT 1");
  const std::string o = std::to_string(id);
  const int64_t held = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + o);
  b.Go(base + "?token=tok#/object/" + o);
  ASSERT_TRUE(b.WaitFor("(document.body.dataset.crop || '').startsWith('object " + o + " ')"));
  b.Click(b.Element("#correct-mask"));
  ASSERT_TRUE(
      b.WaitFor("document.getElementById('draw') && "
                "+document.getElementById('draw').dataset.pixels > 0"));
  // The mask's box on the canvas, in CSS pixels from the canvas's centre.
  const json box = b.Script(
      "const c = document.getElementById('draw'), m = c.maskEditor.mask(), w = c.width;"
      "let x0 = w, x1 = -1, y0 = c.height, y1 = -1;"
      "m.forEach((v, p) => { if (v) { const x = p % w, y = Math.floor(p / w);"
      "  x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); } "
      "});"
      "const s = c.getBoundingClientRect().width / w;"
      "return [x0, x1, y0, y1].map(v => Math.round((v - w / 2) * s));");
  const int x0 = box[0].get<int>() - 2, x1 = box[1].get<int>() + 2, y0 = box[2].get<int>() - 2,
            y1 = box[3].get<int>() + 2, xm = (x0 + x1) / 2;
  b.Click(b.Element("#tool-polygon-erase"));
  // The left half of its box, corner by corner, closed on the first corner.
  b.ClickAt(b.Element("#draw"), {{x0, y0}, {xm, y0}, {xm, y1}, {x0, y1}, {x0, y0}});
  const int64_t drawn = std::stoll(
      b.Script("return document.getElementById('draw').dataset.pixels").get<std::string>());
  EXPECT_GT(drawn, 0);
  shot("draw");
  b.Script(
      "window.drawnMask = Array.from(document.getElementById('draw').maskEditor.mask());"
      "document.body.dataset.crop = '';");
  b.Click(b.Element("#mask-save"));
  ASSERT_TRUE(b.WaitFor("(document.body.dataset.crop || '').startsWith('object " + o + " ')"))
      << b.Script("return document.getElementById('main').textContent");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM manual_change WHERE column = 'mask' AND row_id = " + o +
                         " AND changed_by = 'tester'"),
            1);
  const int64_t kept = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + o);
  EXPECT_LT(kept, held);
  EXPECT_GT(kept, 0);
  // Cast to the mesh and back into the same view: what was drawn, up to faces the polygon's
  // edge cuts (a face goes with the side that holds most of its pixels).
  b.Script("window.agree = null; fetch('/api/objects/" + o +
           "/crop?size=480').then(r => r.json()).then(v => {"
           "const me = v.objects.find(x => x.id === " +
           o +
           "); const m = countsToMask(me.visible, "
           "v.width, v.height); let both = 0, either = 0; m.forEach((a, p) => { const d = "
           "window.drawnMask[p]; both += a && d; either += a || d; }); window.agree = both / "
           "either; });");
  ASSERT_TRUE(b.WaitFor("window.agree !== null"));
  const double agree = b.Script("return window.agree").get<double>();
  EXPECT_GE(agree, 0.9);
  RecordProperty("browser_mask_iou", std::to_string(agree));
  // Undone from #/changes: every face as it was.
  b.Go(base + "#/changes");
  ASSERT_TRUE(
      b.WaitFor("document.body.dataset.ready === '#/changes' && "
                "document.querySelector('button.undo')"));
  b.Click(b.Element("button.undo"));
  ASSERT_TRUE(b.WaitFor("document.querySelectorAll('button.undo').length === 2"));
  EXPECT_EQ(dump(), before);
  // A missing object: the first of a panorama's five views, every object accepted but one, a
  // tv drawn on it.
  for (const json& row : s.Get("/api/objects")) {
    if (row["id"] == id) continue;
    s.Post("/api/edit",
           {{"node_type", "object"}, {"id", row["id"]}, {"key", "review"}, {"value", "accepted"}});
  }
  b.Go(base + "?token=tok&reload#/missing/5/1");  // a fresh page: the header counts the verdicts
  ASSERT_TRUE(b.WaitFor("document.body.dataset.missing === 'camera 5 view 1'"));
  shot("missing");
  b.Go(base + "?token=tok#/missing/1/0");
  ASSERT_TRUE(b.WaitFor("document.body.dataset.missing === 'camera 1 view 0'"));
  b.Script("document.getElementById('missing-class').value = 'tv';");
  b.Click(b.Element("#missing-draw"));
  ASSERT_TRUE(b.WaitFor("document.getElementById('draw')"));
  b.Click(b.Element("#tool-polygon"));
  b.ClickAt(b.Element("#draw"), {{-40, -40}, {40, -40}, {40, 40}, {-40, 40}, {-40, -40}});
  ASSERT_TRUE(b.WaitFor("+document.getElementById('draw').dataset.pixels > 0"));
  b.Click(b.Element("#mask-save"));
  ASSERT_TRUE(
      b.WaitFor("/^#\\/object\\/\\d+$/.test(document.body.dataset.ready || '') && "
                "document.querySelector('h1').textContent.startsWith('tv')"))
      << b.Script("return document.getElementById('main').textContent");
  const int64_t added = Int(*db, "SELECT id FROM object WHERE source = 'manual'");
  const std::string a = std::to_string(added);
  EXPECT_EQ(Int(*db, "SELECT class = 'tv' FROM object WHERE id = " + a), 1);
  const int64_t added_faces = Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + a);
  EXPECT_GT(added_faces, 0);
  // A rerun of the project stage keeps it, with its faces; its page still shows it.
  const auto rerun = RunSg3d("build " + (*dir_ / "scan") + " --db " + db_path + " --from project");
  ASSERT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM face_segment WHERE object_id = " + a), added_faces);
  b.Go(base + "#/objects");
  ASSERT_TRUE(b.WaitFor("document.body.dataset.ready === '#/objects'"));
  b.Go(base + "#/object/" + a);
  ASSERT_TRUE(b.WaitFor("document.body.dataset.ready === '#/object/" + a +
                        "' && "
                        "document.querySelector('h1').textContent.startsWith('tv #" +
                        a + "')"));
  // Its undo, from #/changes, frees its faces.
  const int64_t add = Int(*db, "SELECT id FROM manual_change WHERE column = 'add'");
  b.Go(base + "#/changes");
  ASSERT_TRUE(
      b.WaitFor("document.body.dataset.ready === '#/changes' && "
                "document.getElementById('undo-" +
                std::to_string(add) + "')"));
  const int64_t changes = Int(*db, "SELECT count(*) FROM manual_change");
  b.Click(b.Element("#undo-" + std::to_string(add)));
  ASSERT_TRUE(b.WaitFor("document.querySelectorAll('button.undo').length === " +
                        std::to_string(changes + 1)))  // the undo is a change too
      << b.Script("return document.getElementById('main').textContent");
  EXPECT_EQ(Int(*db, "SELECT count(*) FROM object WHERE source = 'manual'"), 0);
  const std::vector<std::string> errors = b.Errors();
  EXPECT_TRUE(errors.empty()) << errors.front();
}

// A walk of posed pinhole images: a camera's view and an object's verification view are the
// image itself, whole, with the objects the query layer sees through the camera's own lens
// (those the project stage back-projected into it).
TEST(ServePinhole, APosedImagesViewIsTheImageItself) {
  TempDir dir;
  ASSERT_EQ(RunSg3d("synth --out " + dir / "walk" +
                    " --seed 4 --rooms 1 --walk 12 --walk-width 160 "
                    "--walk-height 120 --walk-k1 -0.1 --no-panoramas")
                .exit_code,
            0);
  const auto b = RunSg3d("build " + dir / "walk" + " --db " + dir / "w.db");
  ASSERT_EQ(b.exit_code, 0) << b.err;
  auto db = db::Database::Open(dir / "w.db", db::Database::Mode::kReadOnly);
  const int64_t camera = Int(*db,
                             "SELECT camera_id FROM pano_instance WHERE stage = 'project' "
                             "GROUP BY camera_id ORDER BY count(*) DESC, camera_id LIMIT 1");
  Running s(dir / "w.db", false);
  const json v = s.Get("/api/cameras/" + std::to_string(camera) + "/view?yaw=40&fov=20");
  EXPECT_EQ(v["width"], 160);
  EXPECT_EQ(v["height"], 120);
  std::map<int64_t, int64_t> seen;
  for (const json& o : v["objects"]) seen[o["id"].get<int64_t>()] = o["visible_pixels"];
  db::Statement p = db->Prepare(
      "SELECT object_id, area FROM pano_instance WHERE stage = 'project' AND camera_id = ?1");
  p.BindAll(camera);
  size_t n = 0;
  while (p.Step()) {
    ++n;
    EXPECT_EQ(seen[p.Int(0)], p.Int(1)) << "object " << p.Int(0);
  }
  EXPECT_GT(n, 0u);
  const int64_t object = Int(*db,
                             "SELECT object_id FROM pano_instance WHERE stage = 'project' "
                             "ORDER BY area DESC LIMIT 1");
  const json crop = s.Get("/api/objects/" + std::to_string(object) + "/crop");
  EXPECT_EQ(crop["object"], object);
  // A tile of the 160 × 120 image around the object, with the object in it.
  EXPECT_LE(crop["width"].get<int>(), 160);
  EXPECT_LE(crop["height"].get<int>(), 120);
  EXPECT_GE(crop["width"].get<int>(), 8);
  bool shown = false;
  for (const json& o : crop["objects"]) shown = shown || o["id"] == object;
  EXPECT_TRUE(shown) << crop.dump().substr(0, 400);
}

}  // namespace
}  // namespace sg3d
