// The datasets' own index files (docs/DATASETS.md) → their readers, the rest of each layout
// fixed and valid. The first byte picks the file: 0 Gibson's camera_poses.csv, 1 a 2D-3D-S pose
// JSON, 2 Matterport's .house, 3 ZInD's zind_data.json, 4 nerfstudio's transforms.json, 5 a
// COLMAP images.txt, 6 a COLMAP images.bin (beside a fixed cameras.bin), 7 a ScanNet pose file
// (SensReader's pose/0.txt), 8 a ScanNet aggregation.json (beside fixed segments and label
// table), 9 a ScanNet .sens (beside its mesh, no export); the rest is its content.
#include <filesystem>
#include <fstream>

#include "datasets/datasets.h"
#include "framing/image_io.h"
#include "scan/mesh_io.h"
#include "tests/fuzz/fuzz_support.h"

namespace fs = std::filesystem;

namespace {

struct Layouts {
  std::string root, gibson, area, house, home, capture, workspace, scene, sens_scene;
};

void Write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

void Image(const fs::path& p, int width) {
  fs::create_directories(p.parent_path());
  sg3d::Image8 image;
  image.Resize(width, width / 2 > 0 ? width / 2 : 1, 3);
  std::fill(image.data.begin(), image.data.end(), 100);
  sg3d::WriteColorImage(image, p.string());
}

const Layouts& Fixed() {
  static const Layouts l = [] {
    Layouts l;
    l.root = fs::path(sg3d::fuzz::Scratch("x", nullptr, 0)).parent_path().string();
    const fs::path r(l.root);
    l.gibson = (r / "Model").string();
    Write(r / "Model/mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    Image(r / "Model/pano/rgb/point_p0_view_equirectangular_domain_rgb.png", 16);
    l.area = (r / "area_1").string();
    Write(r / "area_1/3d/semantic.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl chair_1_office_1_1\nf 1 2 3\n");
    Image(r / "area_1/pano/rgb/camera_a_office_1_frame_equirectangular_domain_rgb.png", 16);
    l.house = (r / "h1").string();
    sg3d::Mesh m;
    m.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    m.faces = {0, 1, 2};
    m.face_properties["face_material"] = {1};
    fs::create_directories(r / "h1/house_segmentations");
    sg3d::WritePly(m, (r / "h1/house_segmentations/h1.ply").string(),
                   sg3d::PlyFormat::kBinaryLittleEndian, {"face_material"});
    std::string conf = "dataset matterport\n";
    for (int t = 0; t < 3; ++t) {
      for (int y = 0; y < 6; ++y) {
        conf += "scan p0_d" + std::to_string(t) + "_" + std::to_string(y) + ".png p0_i" +
                std::to_string(t) + "_" + std::to_string(y) + ".jpg 1 0 0 0 0 1 0 0 0 0 1 1.5 0 0 0 1\n";
      }
    }
    Write(r / "h1/undistorted_camera_parameters/h1.conf", conf);
    for (int k = 0; k < 6; ++k) {
      Image(r / ("h1/matterport_skybox_images/p0_skybox" + std::to_string(k) + "_sami.jpg"), 8);
    }
    l.home = (r / "000").string();
    Image(r / "000/panos/p.jpg", 16);
    l.capture = (r / "capture").string();
    Write(r / "capture/mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    Image(r / "capture/images/f0.jpg", 16);
    l.workspace = (r / "workspace").string();
    fs::create_directories(r / "workspace");
    sg3d::WritePly(m, (r / "workspace/meshed-poisson.ply").string(),
                   sg3d::PlyFormat::kBinaryLittleEndian, {});
    Image(r / "workspace/images/f0.jpg", 16);
    // cameras.bin: one OPENCV camera 16 x 8 (id 1), as COLMAP writes it.
    std::string cams;
    auto put = [&cams](const auto& v) { cams.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(uint64_t{1}), put(int32_t{1}), put(int32_t{4}), put(uint64_t{16}), put(uint64_t{8});
    for (double p : {10.0, 10.0, 8.0, 4.0, -0.1, 0.0, 0.0, 0.0}) put(p);
    Write(r / "workspace/sparse/cameras.bin", cams);
    Write(r / "workspace/sparse/cameras.txt", "1 OPENCV 16 8 10 10 8 4 -0.1 0 0 0\n");
    l.scene = (r / "scene0000_00").string();
    fs::create_directories(r / "scene0000_00");
    sg3d::WritePly(m, (r / "scene0000_00/scene0000_00_vh_clean_2.ply").string(),
                   sg3d::PlyFormat::kBinaryLittleEndian, {});
    Image(r / "scene0000_00/color/0.jpg", 16);
    Write(r / "scene0000_00/intrinsic/intrinsic_color.txt",
          "10 0 7.5 0\n0 10 3.5 0\n0 0 1 0\n0 0 0 1\n");
    Write(r / "scene0000_00/pose/0.txt", "1 0 0 1\n0 0 -1 2\n0 1 0 1.5\n0 0 0 1\n");
    Write(r / "scene0000_00/scene0000_00_vh_clean_2.0.010000.segs.json",
          "{\"segIndices\": [4, 4, 7]}");
    l.sens_scene = (r / "scene0001_00").string();
    fs::create_directories(r / "scene0001_00");
    sg3d::WritePly(m, (r / "scene0001_00/scene0001_00_vh_clean_2.ply").string(),
                   sg3d::PlyFormat::kBinaryLittleEndian, {});
    Write(r / "scannetv2-labels.combined.tsv",
          "id\traw_category\tnyu40class\n1\tsofa\tsofa\n2\toffice chair\tchair\n");
    return l;
  }();
  return l;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const Layouts& l = Fixed();
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  sg3d::SourceOptions o;
  o.work_dir = l.root + "/work";
  std::string src;
  switch (data[0] % 10) {
    case 0:
      Write(l.gibson + "/camera_poses.csv", text);
      o.format = "gibson", src = l.gibson;
      break;
    case 1:
      Write(l.area + "/pano/pose/camera_a_office_1_frame_equirectangular_domain_pose.json", text);
      o.format = "2d3ds", src = l.area;
      break;
    case 2:
      Write(l.house + "/house_segmentations/h1.house", text);
      o.format = "matterport", src = l.house;
      break;
    case 3:
      Write(l.home + "/zind_data.json", text);
      o.format = "zind", src = l.home;
      break;
    case 4:
      Write(l.capture + "/transforms.json", text);
      o.format = "nerfstudio", src = l.capture;
      break;
    case 5:  // text: no images.bin, so the .txt pair is read
      fs::remove(l.workspace + "/sparse/images.bin");
      Write(l.workspace + "/sparse/images.txt", text);
      o.format = "colmap", src = l.workspace;
      break;
    case 6:
      Write(l.workspace + "/sparse/images.bin", text);
      o.format = "colmap", src = l.workspace;
      break;
    case 7:
      fs::remove(l.scene + "/scene0000_00.aggregation.json");
      Write(l.scene + "/pose/0.txt", text);
      o.format = "scannet", src = l.scene;
      break;
    case 9:
      Write(l.sens_scene + "/scene0001_00.sens", text);
      o.format = "scannet", src = l.sens_scene;
      break;
    default:
      Write(l.scene + "/pose/0.txt", "1 0 0 1\n0 0 -1 2\n0 1 0 1.5\n0 0 0 1\n");
      Write(l.scene + "/scene0000_00.aggregation.json", text);
      o.format = "scannet", src = l.scene;
      break;
  }
  sg3d::fuzz::Expect([&] { sg3d::ReadSource(src, o); });
  return 0;
}
