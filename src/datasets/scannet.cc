// ScanNet scans (docs/DATASETS.md, "ScanNet"): a scan's folder with its mesh and the frames
// ScanNet's own SensReader (SensReader/python/SensorData.py) exports from the .sens file:
//
//   SRC/<scene>_vh_clean_2.ply        the mesh (ScanNet's world frame, z up)
//   SRC/color/<i>.jpg                 colour frames (1296 × 968), i the frame index
//   SRC/pose/<i>.txt                  camera → world, 4 × 4, OpenCV camera axes; a frame whose
//                                     tracking failed has -inf / nan in it and is skipped
//   SRC/intrinsic/intrinsic_color.txt the colour camera's 4 × 4 K (fx, fy, cx, cy; pixel
//                                     centres on integers, as OpenCV's: ½ is added to cx, cy)
//   SRC/<scene>.aggregation.json and SRC/<scene>_vh_clean_2.0.010000.segs.json, with
//   scannetv2-labels.combined.tsv in SRC or a folder above it: the annotation, read as
//   votenet's load_scannet_data.py reads it (segGroups' objectId, label and segments; segIndices
//   per vertex; the tsv's raw_category → nyuClass, nyu40class), becomes the ground truth (optional)
//
// (export_color_images, export_poses and export_intrinsics write exactly these; save_mat_to_file
// writes each row of a matrix on a line, numbers separated by spaces.) Or, where SRC has no
// color/ folder, the scan's own SRC/<scene>.sens, read as SensorData.py's load() reads it: its
// colour frames (JPEG or PNG bytes) are written to the work folder once, and its float poses
// and colour K are the frames'; its depth (zlib_ushort or raw) is written there as the export's
// depth/<i>.png and intrinsic/intrinsic_depth.txt, for sg3d check. Frames are named
// frame_<i> with i zero-padded to 5 digits (frame_00042), in index order. ScanNet's colour frames
// come undistorted: no lens terms.
#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "datasets/conventions.h"
#include "datasets/datasets.h"
#include "scan/image_header.h"
#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/limits.h"
#include "util/majority.h"
#include "util/progress.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// A .sens file's bytes in order, each read bounded by what is left of the file: a field that
// runs past its end fails naming the file, the field and its offset.
class SensBytes {
 public:
  explicit SensBytes(const std::string& path) : path_(path), in_(path, std::ios::binary) {
    if (!in_) Fail(path, ": cannot open");
    in_.seekg(0, std::ios::end);
    size_ = static_cast<uint64_t>(in_.tellg());
    in_.seekg(0);
  }
  template <typename T>
  T Get(const char* field) {
    T v;
    Read(&v, sizeof v, field);
    return v;
  }
  void Read(void* out, uint64_t n, const char* field) {
    Need(n, field);
    in_.read(static_cast<char*>(out), static_cast<std::streamsize>(n));
    offset_ += n;
  }
  void Skip(uint64_t n, const char* field) {
    Need(n, field);
    in_.seekg(static_cast<std::streamoff>(n), std::ios::cur);
    offset_ += n;
  }
  uint64_t left() const { return size_ - offset_; }

 private:
  void Need(uint64_t n, const char* field) {
    if (n > left() || !in_) {
      Fail(path_, ": ", field, " at byte ", offset_, " runs past the end of the file (", n,
           " bytes wanted, ", left(), " left)");
    }
  }
  std::string path_;
  std::ifstream in_;
  uint64_t size_ = 0, offset_ = 0;
};

struct SensFrame {
  fs::path image;
  fs::path depth;  // out/depth/<i>.png; empty where the frame has no depth sg3d can decode
  Eigen::Matrix4d world_from_camera;
};
// The frames of a .sens file, colour images written under `out` (out/<i>.jpg or .png; kept
// where newer than the .sens, as the work folder's other made files are), and their depth.
struct SensFrames {
  Eigen::Matrix4d color_k;
  int width = 0, height = 0;
  std::map<long, SensFrame> frames;  // by index
  std::string depth_note;            // why no depth was written, if none was
};

// One frame's depth bytes as 16-bit millimetres (`depth_shift` units per metre: ScanNet's 1000),
// written as a PNG to `out`. zlib_ushort (1) is inflated, raw_ushort (0) taken as it is; false
// (nothing written) unless they give exactly width × height values. Depth only refines a pose,
// so a frame whose depth does not decode keeps its colour and pose.
bool WriteSensDepth(const std::vector<char>& bytes, int32_t type, uint32_t w, uint32_t h,
                    float shift, const fs::path& out) {
  cv::Mat1w depth(static_cast<int>(h), static_cast<int>(w));
  const uLongf want = static_cast<uLongf>(w) * h * 2;
  if (type == 1) {
    uLongf got = want;
    if (uncompress(reinterpret_cast<Bytef*>(depth.data), &got,
                   reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()) != Z_OK ||
        got != want) {
      return false;
    }
  } else {
    if (bytes.size() != want) return false;
    std::memcpy(depth.data, bytes.data(), want);
  }
  if (shift != 1000.0f) depth.convertTo(depth, CV_16U, 1000.0 / shift);
  fs::create_directories(out.parent_path());
  if (!cv::imwrite(out.string(), depth)) Fail(out.string(), ": cannot write");
  return true;
}

Eigen::Matrix4d SensMatrix(SensBytes* in, const char* field) {
  float m[16];
  in->Read(m, sizeof m, field);
  Eigen::Matrix4d out;
  for (int i = 0; i < 16; ++i) out(i / 4, i % 4) = m[i];  // row-major, as numpy's reshape(4, 4)
  return out;
}

SensFrames ReadSens(const std::string& path, const fs::path& out) {
  SensBytes in(path);
  SensFrames s;
  const uint32_t version = in.Get<uint32_t>("version");
  if (version != 4) Fail(path, ": version: expected 4 (SensorData's), got ", version);
  const uint64_t name_length = in.Get<uint64_t>("sensor_name length");
  if (name_length > 4096) Fail(path, ": sensor_name: ", name_length, " bytes (at most 4096)");
  in.Skip(name_length, "sensor_name");
  s.color_k = SensMatrix(&in, "intrinsic_color");
  SensMatrix(&in, "extrinsic_color");
  const Eigen::Matrix4d depth_k = SensMatrix(&in, "intrinsic_depth");
  SensMatrix(&in, "extrinsic_depth");
  const int32_t color_type = in.Get<int32_t>("color_compression_type");
  if (color_type != 1 && color_type != 2) {
    Fail(path, ": color_compression_type: expected 2 (jpeg) or 1 (png), got ", color_type);
  }
  const int32_t depth_type = in.Get<int32_t>("depth_compression_type");
  const uint32_t w = in.Get<uint32_t>("color_width"), h = in.Get<uint32_t>("color_height");
  if (!limits::ImageSizeWithin(w, h)) {
    Fail(path, ": color_width x color_height: ", w, "x", h, " is not an image size sg3d takes");
  }
  s.width = static_cast<int>(w), s.height = static_cast<int>(h);
  const uint32_t dw = in.Get<uint32_t>("depth_width"), dh = in.Get<uint32_t>("depth_height");
  const float depth_shift = in.Get<float>("depth_shift");
  // Depth is kept where sg3d can decode it (zlib_ushort, raw_ushort; not occi_ushort) with a
  // plausible size, shift and lens: written as SensReader's export_depth_images writes it
  // (out/depth/<i>.png, millimetres) with out/intrinsic/intrinsic_depth.txt, for sg3d check.
  bool keep_depth = depth_type == 0 || depth_type == 1;
  if (!keep_depth) {
    s.depth_note = "depth_compression_type " + std::to_string(depth_type) + " is not read";
  } else if (!limits::ImageSizeWithin(static_cast<int64_t>(dw), static_cast<int64_t>(dh)) ||
             !(depth_shift > 0) || !std::isfinite(depth_shift) || !depth_k.allFinite() ||
             !(depth_k(0, 0) > 0) || !(depth_k(1, 1) > 0)) {
    keep_depth = false;
    s.depth_note = "its depth header (size, depth_shift, intrinsic_depth) is not usable";
  }
  const uint64_t n = in.Get<uint64_t>("num_frames");
  constexpr uint64_t kFrameHeader = 16 * 4 + 4 * 8;  // pose, two timestamps, two sizes
  if (n > in.left() / kFrameHeader) {
    Fail(path, ": num_frames: ", n, " frames cannot fit in the ", in.left(), " bytes left");
  }
  // Each frame becomes a file in the work folder: a bound, so that a file of a million tiny
  // frames cannot fill a disk's inodes (ScanNet's longest scans have about 10 000).
  constexpr uint64_t kMaxFrames = 200'000;
  if (n > kMaxFrames) Fail(path, ": num_frames: ", n, " (at most ", kMaxFrames, ")");
  fs::create_directories(out);
  if (keep_depth) {
    fs::create_directories(out / "intrinsic");
    std::ofstream k(out / "intrinsic" / "intrinsic_depth.txt");
    k.precision(17);
    for (int r = 0; r < 4; ++r) {
      k << depth_k(r, 0) << " " << depth_k(r, 1) << " " << depth_k(r, 2) << " " << depth_k(r, 3)
        << "\n";
    }
    if (!k) Fail((out / "intrinsic" / "intrinsic_depth.txt").string(), ": cannot write");
  }
  std::vector<char> bytes;
  size_t undecoded = 0;
  Progress progress("ingest", ".sens frames read", n);
  for (uint64_t i = 0; i < n; ++i) {
    const Eigen::Matrix4d pose = SensMatrix(&in, "camera_to_world");
    in.Get<uint64_t>("timestamp_color"), in.Get<uint64_t>("timestamp_depth");
    const uint64_t color_bytes = in.Get<uint64_t>("color_size_bytes");
    const uint64_t depth_bytes = in.Get<uint64_t>("depth_size_bytes");
    if (color_bytes == 0 || color_bytes > (uint64_t{64} << 20)) {
      Fail(path, ": frame ", i, ": color_size_bytes: ", color_bytes, " (expected 1 to 64 MiB)");
    }
    const fs::path image = out / (std::to_string(i) + (color_type == 2 ? ".jpg" : ".png"));
    if (NewerThanAll(image.string(), {path})) {
      in.Skip(color_bytes, "color_data");
    } else {
      bytes.resize(color_bytes);
      in.Read(bytes.data(), color_bytes, "color_data");
      std::ofstream f(image, std::ios::binary);
      f.write(bytes.data(), static_cast<std::streamsize>(color_bytes));
      if (!f) Fail(image.string(), ": cannot write");
    }
    SensFrame& frame = s.frames[static_cast<long>(i)];
    frame.image = image;
    frame.world_from_camera = pose;
    const fs::path depth = out / "depth" / (std::to_string(i) + ".png");
    if (!keep_depth || depth_bytes == 0 || depth_bytes > (uint64_t{64} << 20)) {
      in.Skip(depth_bytes, "depth_data");
    } else if (NewerThanAll(depth.string(), {path})) {
      in.Skip(depth_bytes, "depth_data");
      frame.depth = depth;
    } else {
      bytes.resize(depth_bytes);
      in.Read(bytes.data(), depth_bytes, "depth_data");
      if (WriteSensDepth(bytes, depth_type, dw, dh, depth_shift, depth)) {
        frame.depth = depth;
      } else {
        ++undecoded;
      }
    }
    progress.Add();
  }
  if (undecoded) {
    s.depth_note = std::to_string(undecoded) + " frames' depth_data did not decode as " +
                   std::to_string(dw) + "x" + std::to_string(dh) +
                   (depth_type == 1 ? " zlib_ushort" : " raw_ushort") + " depth; not kept";
  }
  return s;
}

// A 4 × 4 matrix as save_mat_to_file writes it; `finite` false when any entry is inf or nan
// (SensReader writes -inf for a lost frame). Fails naming the file for anything else.
Eigen::Matrix4d ReadMatrix(const std::string& path, bool* finite) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  Eigen::Matrix4d m;
  *finite = true;
  for (int r = 0; r < 4; ++r) {
    std::string line;
    if (!std::getline(in, line)) Fail(path, ": expected 4 rows of 4 numbers, got ", r, " rows");
    std::istringstream s(line);
    for (int c = 0; c < 4; ++c) {
      std::string word;
      if (!(s >> word)) Fail(path, ":", r + 1, ": expected 4 numbers");
      try {
        size_t used = 0;
        m(r, c) = std::stod(word, &used);
        if (used != word.size()) throw std::invalid_argument("trailing");
      } catch (const std::out_of_range&) {
        m(r, c) = std::nan("");
      } catch (const std::exception&) {
        Fail(path, ":", r + 1, ": '", word, "' is not a number");
      }
      *finite = *finite && std::isfinite(m(r, c));
    }
  }
  return m;
}

// The COCO class of an annotated object: its raw label when that is a COCO class (or one of a
// few of ScanNet's names for one), else its NYU40 class's COCO class; "" for none (walls,
// cabinets, shelves and the other things COCO has no class for).
// A raw category's row of scannetv2-labels.combined.tsv: its NYU class (ScanNet's finer
// mapping: "water bottle" → bottle, "mug" → cup) and its NYU40 class.
struct LabelRow {
  std::string nyu_class, nyu40_class;
};

std::string CocoClassOf(const std::string& raw, const std::map<std::string, LabelRow>& labels) {
  static const NameTable coco_names = {{"chair", "chair"},
                                       {"couch", "couch"},
                                       {"sofa", "couch"},
                                       {"bed", "bed"},
                                       {"bunk bed", "bed"},
                                       {"toilet", "toilet"},
                                       {"sink", "sink"},
                                       {"tv", "tv"},
                                       {"television", "tv"},
                                       {"monitor", "tv"},
                                       {"laptop", "laptop"},
                                       {"microwave", "microwave"},
                                       {"oven", "oven"},
                                       {"stove", "oven"},  // a kitchen range: COCO's oven
                                       {"toaster", "toaster"},
                                       {"refrigerator", "refrigerator"},
                                       {"mini fridge", "refrigerator"},
                                       {"book", "book"},
                                       {"books", "book"},
                                       {"clock", "clock"},
                                       {"alarm clock", "clock"},
                                       {"vase", "vase"},
                                       {"bottle", "bottle"},
                                       {"cup", "cup"},
                                       {"bowl", "bowl"},
                                       {"potted plant", "potted plant"},
                                       {"plant", "potted plant"},
                                       {"keyboard", "keyboard"},
                                       {"mouse", "mouse"},
                                       {"backpack", "backpack"},
                                       {"suitcase", "suitcase"},
                                       {"suitcases", "suitcase"},
                                       {"luggage", "suitcase"},
                                       {"teddy bear", "teddy bear"},
                                       {"stuffed animal", "teddy bear"},
                                       {"bench", "bench"},
                                       {"dining table", "dining table"},
                                       {"person", "person"},
                                       {"umbrella", "umbrella"},
                                       {"scissors", "scissors"},
                                       {"cell phone", "cell phone"}};
  // NYU40 classes with a COCO class (the others: none).
  static const NameTable nyu_to_coco = {{"bed", "bed"},
                                        {"chair", "chair"},
                                        {"sofa", "couch"},
                                        {"table", "dining table"},
                                        {"desk", "dining table"},
                                        {"books", "book"},
                                        {"refridgerator", "refrigerator"},
                                        {"television", "tv"},
                                        {"person", "person"},
                                        {"toilet", "toilet"},
                                        {"sink", "sink"}};
  auto lower = [](std::string v) {
    for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return v;
  };
  const std::string direct = LookupName(coco_names, lower(raw));
  if (!direct.empty()) return direct;
  const auto it = labels.find(raw);
  if (it == labels.end()) return "";
  // ScanNet's NYU class "bench" holds its workbenches: tables, not COCO's benches (seats).
  if (lower(raw) == "workbench") return LookupName(nyu_to_coco, it->second.nyu40_class);
  // The NYU class through the same names (bottles of every kind, cups and mugs), then NYU40.
  const std::string by_nyu = LookupName(coco_names, lower(it->second.nyu_class));
  return by_nyu.empty() ? LookupName(nyu_to_coco, it->second.nyu40_class) : by_nyu;
}

// scannetv2-labels.combined.tsv: raw_category → nyuClass and nyu40class, by the header's
// column names (a table without nyuClass maps through nyu40class alone).
std::map<std::string, LabelRow> ReadLabelTable(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  std::string line;
  if (!std::getline(in, line)) Fail(path, ": empty (expected a header line)");
  const std::vector<std::string> header = SplitOn(line, '\t');
  int raw = -1, nyu = -1, nyu_class = -1;
  for (size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "raw_category") raw = static_cast<int>(i);
    if (header[i] == "nyu40class") nyu = static_cast<int>(i);
    if (header[i] == "nyuClass") nyu_class = static_cast<int>(i);
  }
  if (raw < 0 || nyu < 0) Fail(path, ": the header has no raw_category and nyu40class columns");
  std::map<std::string, LabelRow> out;
  for (int n = 2; std::getline(in, line); ++n) {
    const std::vector<std::string> f = SplitOn(line, '\t');
    if (static_cast<int>(f.size()) <= std::max(raw, nyu)) continue;  // a short line: no mapping
    LabelRow& row = out[f[raw]];
    row.nyu40_class = f[nyu];
    if (nyu_class >= 0 && nyu_class < static_cast<int>(f.size())) row.nyu_class = f[nyu_class];
  }
  return out;
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open");
  try {
    return nlohmann::json::parse(in, json_fields::DepthLimit(path));
  } catch (const nlohmann::json::exception& e) {
    Fail(path, ": not valid JSON: ", e.what());
  }
}

// The annotation as per-face label files in `out`: each face's object is its vertices'
// majority (ScanNet labels vertices, through their segments); one room, the scan, for all.
void ReadAnnotation(const Scan& scan, const std::string& scene, const fs::path& out,
                    const std::string& aggregation_path, const std::string& segs_path,
                    const std::string& labels_path, std::vector<std::string>* classes) {
  const std::map<std::string, LabelRow> labels = ReadLabelTable(labels_path);
  const nlohmann::json segs = ReadJson(segs_path);
  const json_fields::Ctx sctx{segs_path, ""};
  const nlohmann::json& indices =
      json_fields::Array(json_fields::Required(segs, sctx, "segIndices"), sctx.Key("segIndices"));
  const Mesh mesh = ReadScanMesh(scan);
  if (indices.size() != mesh.NumVertices()) {
    Fail(segs_path, ": segIndices has ", indices.size(), " entries, the mesh ", mesh.NumVertices(),
         " vertices");
  }
  std::vector<int64_t> vertex_segment(indices.size());
  for (size_t i = 0; i < indices.size(); ++i) {
    if (!indices[i].is_number_integer())
      sctx.Key("segIndices").Index(i).FailMessage("expected an integer");
    vertex_segment[i] = indices[i].get<int64_t>();
  }
  const nlohmann::json agg = ReadJson(aggregation_path);
  const json_fields::Ctx actx{aggregation_path, ""};
  const nlohmann::json& groups =
      json_fields::Array(json_fields::Required(agg, actx, "segGroups"), actx.Key("segGroups"));
  std::map<int64_t, int> segment_object;  // segment → index into names (+1)
  std::vector<std::string> names, coco;
  std::set<std::string> used;
  for (size_t g = 0; g < groups.size(); ++g) {
    const json_fields::Ctx gctx = actx.Key("segGroups").Index(g);
    const nlohmann::json& group = json_fields::Object(groups[g], gctx);
    const std::string label =
        json_fields::String(json_fields::Required(group, gctx, "label"), gctx.Key("label"));
    const double object_id =
        json_fields::Number(json_fields::Required(group, gctx, "objectId"), gctx.Key("objectId"));
    const std::string cls = CocoClassOf(label, labels);
    if (cls.empty()) continue;  // no COCO class: background in the truth
    names.push_back(scene + "_object_" + std::to_string(static_cast<int64_t>(object_id)));
    coco.push_back(cls);
    used.insert(cls);
    const nlohmann::json& segments =
        json_fields::Array(json_fields::Required(group, gctx, "segments"), gctx.Key("segments"));
    for (size_t k = 0; k < segments.size(); ++k) {
      if (!segments[k].is_number_integer()) {
        gctx.Key("segments").Index(k).FailMessage("expected an integer");
      }
      segment_object[segments[k].get<int64_t>()] = static_cast<int>(names.size());
    }
  }
  fs::create_directories(out);
  std::ofstream objects(out / "objects.txt"), rooms(out / "rooms.txt");
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    std::map<int, int> votes;
    for (int k = 0; k < 3; ++k) {
      const auto it = segment_object.find(vertex_segment[mesh.faces[3 * f + k]]);
      ++votes[it == segment_object.end() ? 0 : it->second];
    }
    const int object = Majority(votes, 0);
    objects << (object ? names[object - 1] + "\t" + coco[object - 1] : std::string("-")) << "\n";
    rooms << scene << "\n";
  }
  if (!objects || !rooms) Fail(out.string(), ": cannot write the annotation's label files");
  classes->assign(used.begin(), used.end());
}

}  // namespace

Scan ReadScannet(const std::string& src, const SourceOptions& options) {
  Scan scan;
  scan.dir = src;
  scan.format = "scannet";
  const std::string scene = fs::path(src).filename().string();
  scan.name = options.building.empty() ? scene : options.building;
  scan.mesh_file = scene + "_vh_clean_2.ply";
  scan.mesh_path = (fs::path(src) / scan.mesh_file).string();
  if (!fs::exists(scan.mesh_path)) {
    Fail(src, ": no ", scan.mesh_file,
         " (a ScanNet scan's folder is named by its scene and holds "
         "its mesh and its .sens or the SensReader export: color/, pose/, intrinsic/)");
  }
  // The frames, by index: each one's image, and its camera → world where it has one (finite
  // false: tracking was lost).
  struct FrameIn {
    fs::path image;
    fs::path depth;     // its depth image (exported depth/<i>.png, or the .sens's, written)
    std::string where;  // what names its pose in an error
    bool posed = false, finite = true;
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    int width = 0, height = 0;  // the size its source says it has (a .sens header); 0: any
  };
  std::map<long, FrameIn> frames;
  Eigen::Matrix4d k;
  const fs::path colour_dir = fs::path(src) / "color";
  const fs::path sens = fs::path(src) / (scene + ".sens");
  std::string lost_where;
  if (!fs::is_directory(colour_dir) && FileExists(sens.string())) {
    SG3D_CHECK(!options.work_dir.empty(), "the ScanNet reader needs a work folder");
    scan.json_path = sens.string();  // what the building's checksum covers
    const SensFrames s = ReadSens(sens.string(), fs::path(options.work_dir) / "scannet" / scene);
    k = s.color_k;
    if (!k.allFinite() || !(k(0, 0) > 0) || !(k(1, 1) > 0)) {
      Fail(sens.string(), ": intrinsic_color: expected a camera matrix with fx, fy > 0");
    }
    if (!s.depth_note.empty()) scan.notes.push_back(sens.string() + ": " + s.depth_note);
    for (const auto& [index, f] : s.frames) {
      FrameIn& in = frames[index];
      in.image = f.image;
      in.depth = f.depth;
      in.where = sens.string() + ": frame " + std::to_string(index);
      in.posed = true;
      in.finite = f.world_from_camera.allFinite();
      in.t = f.world_from_camera;
      in.width = s.width, in.height = s.height;
    }
    lost_where = "-inf in its camera_to_world";
  } else {
    const std::string k_path = (fs::path(src) / "intrinsic" / "intrinsic_color.txt").string();
    scan.json_path = k_path;  // what the building's checksum covers
    bool finite = true;
    k = ReadMatrix(k_path, &finite);
    if (!finite || !(k(0, 0) > 0) || !(k(1, 1) > 0)) {
      Fail(k_path, ": expected a colour camera matrix with fx, fy > 0");
    }
    // The frames: color/<i>.jpg with pose/<i>.txt, by index.
    if (!fs::is_directory(colour_dir)) {
      Fail(colour_dir.string(), ": not found (SensReader's --export_color_images), and no ",
           sens.filename().string());
    }
    for (const auto& e : fs::directory_iterator(colour_dir)) {
      if (e.path().extension() != ".jpg") continue;
      const std::string stem = e.path().stem().string();
      if (stem.empty() || stem.size() > 9 ||
          stem.find_first_not_of("0123456789") != std::string::npos) {
        continue;  // not a frame SensReader wrote
      }
      FrameIn& in = frames[std::stol(stem)];
      in.image = e.path();
      // Its depth image, SensReader's --export_depth_images: depth/<i>.png (millimetres, through
      // the depth camera's own lens, intrinsic/intrinsic_depth.txt, read by sg3d check).
      std::error_code ec;  // a name too long to look up is no depth image
      const fs::path depth = fs::path(src) / "depth" / (stem + ".png");
      if (fs::is_regular_file(depth, ec)) in.depth = depth;
    }
    if (frames.empty()) Fail(colour_dir.string(), ": no frames (<index>.jpg)");
    for (auto& [index, in] : frames) {
      in.where = (fs::path(src) / "pose" / (std::to_string(index) + ".txt")).string();
      in.posed = FileExists(in.where);
      if (in.posed) in.t = ReadMatrix(in.where, &in.finite);
    }
    lost_where = "-inf in pose/<i>.txt";
  }
  size_t lost = 0, unposed = 0;
  for (const auto& [index, in] : frames) {
    if (!in.posed) {
      ++unposed;
      continue;
    }
    if (!in.finite) {
      ++lost;
      continue;
    }
    const Eigen::Matrix4d& t = in.t;
    const Eigen::Matrix3d r = t.block<3, 3>(0, 0);
    if ((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() > options.quaternion_tolerance ||
        r.determinant() < 0) {
      Fail(in.where, ": the rotation block is not a rotation (orthonormal, determinant 1)");
    }
    ScanCamera cam;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05ld", index);
    cam.name = name;
    cam.file = fs::path(in.image).parent_path() == colour_dir
                   ? "color/" + in.image.filename().string()
                   : in.image.string();
    cam.path = in.image.string();
    // Its depth image, SensReader's --export_depth_images: depth/<i>.png (millimetres, through
    // the depth camera's own lens, intrinsic/intrinsic_depth.txt, read by sg3d check).
    cam.depth_path = in.depth.string();
    const ImageHeader h = ReadImageHeader(cam.path);
    if (in.width && (h.width != in.width || h.height != in.height)) {
      Fail(in.where, ": its colour image is ", h.width, "x", h.height,
           ", the header's color_width x color_height ", in.width, "x", in.height);
    }
    cam.width = h.width;
    cam.height = h.height;
    cam.intrinsics = PinholeIntrinsics{k(0, 0), k(1, 1), k(0, 2) + 0.5, k(1, 2) + 0.5, {}};
    cam.world_from_camera.rotation = Eigen::Quaterniond(r).normalized();
    cam.world_from_camera.position = t.block<3, 1>(0, 3);
    CheckCamera(cam, in.where);
    scan.images.push_back(std::move(cam));
  }
  if (lost) {
    scan.notes.push_back(std::to_string(lost) + " frames of " + scene +
                         " have no pose (tracking lost: " + lost_where + "); skipped");
  }
  if (unposed) scan.notes.push_back(std::to_string(unposed) + " frames have no pose file; skipped");
  if (scan.images.empty()) Fail(src, ": no frame has a valid pose");

  // The annotation, where the scan has one (the test scans have none).
  const fs::path dir(src);
  const std::string aggregation = (dir / (scene + ".aggregation.json")).string();
  const std::string segs = (dir / (scene + "_vh_clean_2.0.010000.segs.json")).string();
  if (FileExists(aggregation) && FileExists(segs)) {
    std::string labels;
    for (fs::path d = fs::absolute(dir); labels.empty(); d = d.parent_path()) {
      if (FileExists((d / "scannetv2-labels.combined.tsv").string())) {
        labels = (d / "scannetv2-labels.combined.tsv").string();
      }
      if (d == d.parent_path()) break;
    }
    if (labels.empty()) {
      Fail(aggregation,
           ": the annotation needs scannetv2-labels.combined.tsv (ScanNet's label "
           "map) in ",
           src, " or a folder above it");
    }
    SG3D_CHECK(!options.work_dir.empty(), "the ScanNet reader needs a work folder");
    const fs::path out = fs::path(options.work_dir) / "scannet_annotation";
    ReadAnnotation(scan, scene, out, aggregation, segs, labels, &scan.truth_classes);
    scan.truth_objects_file = (out / "objects.txt").string();
    scan.truth_rooms_file = (out / "rooms.txt").string();
    scan.notes.push_back("ScanNet annotation " + aggregation + " read as ground truth (" +
                         std::to_string(scan.truth_classes.size()) + " COCO classes)");
  }
  return scan;
}

}  // namespace sg3d
