#include "datasets/datasets.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "datasets/conventions.h"
#include "scan/mesh_io.h"
#include "sql/datasets_scripts.h"
#include "util/error.h"

extern char** environ;

namespace sg3d {

namespace fs = std::filesystem;

void SourceOptions::Check() const {
  FindDatasetFormat(Table(), format);
  if (!(quaternion_tolerance > 0 && quaternion_tolerance < 0.5)) {
    Fail("ingest: quaternion_tolerance must be in (0, 0.5), got ", quaternion_tolerance);
  }
}

Scan ReadSource(const std::string& src, const SourceOptions& options) {
  options.Check();
  const DatasetFormat& format = FindDatasetFormat(options.Table(), options.format);
  Scan scan = format.read(src, options);
  scan.format = format.name;  // the building's source_format
  if (!options.building.empty()) scan.name = options.building;
  return scan;
}

ConvertResult ConvertToNative(const std::string& src, const std::string& out,
                              const SourceOptions& options) {
  options.Check();
  if (fs::exists(out)) Fail(out, ": exists; convert writes a new folder");
  fs::create_directories(out);
  const Scan scan = ReadSource(src, options);
  ConvertResult r;
  r.notes = scan.notes;
  const Mesh mesh = ReadScanMesh(scan);
  ValidateMesh(mesh, scan.mesh_path);
  WritePly(mesh, (fs::path(out) / "mesh.ply").string());
  r.faces = mesh.NumFaces();
  Scan& native = r.scan = scan;
  native.dir = out;
  native.mesh_file = "mesh.ply";
  native.rooms_file.reset();
  native.ground_truth_db.reset();
  native.ground_truth_distractors.reset();
  for (ScanCamera& c : native.panoramas) c.file = fs::absolute(c.path).string();
  for (ScanCamera& c : native.images) c.file = fs::absolute(c.path).string();
  WriteScan(native);
  for (const auto& [from, name] : {std::pair{scan.truth_objects_file, "truth_objects.txt"},
                                   std::pair{scan.truth_rooms_file, "truth_rooms.txt"}}) {
    if (!from) continue;
    fs::copy_file(*from, fs::path(out) / name);
    r.label_files.push_back((fs::path(out) / name).string());
  }
  return r;
}

std::string LookupName(const NameTable& table, const std::string& key) {
  for (const auto& [k, v] : table) {
    if (k == key) return v;
  }
  return "";
}

bool FileExists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec) && !ec;
}

bool NewerThanAll(const std::string& made, const std::vector<std::string>& inputs) {
  if (!FileExists(made)) return false;
  const auto t = std::filesystem::last_write_time(made);
  for (const std::string& p : inputs) {
    if (std::filesystem::last_write_time(p) > t) return false;
  }
  return true;
}

std::vector<std::string> SplitOn(const std::string& text, char sep) {
  std::vector<std::string> out(1);
  for (char c : text) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

void RunNpzHelper(const std::vector<std::string>& args, const std::string& what) {
  // Debian's python3 (/usr/bin) has python3-numpy; another python3 first on PATH may not.
  const std::string python =
      fs::exists("/usr/bin/python3") ? std::string("/usr/bin/python3") : std::string("python3");
  // A fresh private folder (mkdtemp: a random name, mode 0700), never one another user could
  // have made beforehand, and python3 -I: neither the script's folder nor PYTHON* variables nor
  // the user's site packages are searched for the modules it imports.
  std::string name = (fs::temp_directory_path() / "sg3d-npz-XXXXXX").string();
  if (!::mkdtemp(name.data())) {
    Fail(what, ": cannot make a private temporary folder in ", fs::temp_directory_path().string(),
         ": ", std::strerror(errno));
  }
  const fs::path dir = name;
  const fs::path script = dir / "sg3d_npz.py", errors = dir / "stderr.txt";
  {
    std::ofstream out(script);
    out << sql::kSg3dNpz;
    if (!out) Fail(script.string(), ": cannot write the annotation helper");
  }
  std::vector<std::string> argv_s = {python, "-I", script.string()};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, errors.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  if (rc == 0) waitpid(pid, &status, 0);
  std::ifstream in(errors);
  std::stringstream err;
  err << in.rdbuf();
  std::string message = err.str();
  fs::remove_all(dir);
  if (rc != 0) {
    Fail(what, ": cannot run ", python, " (install python3-numpy: scripts/install-deps)");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    // The helper's own error is its last line; a traceback (numpy missing) ends in one too.
    while (!message.empty() && message.back() == '\n') message.pop_back();
    const size_t nl = message.rfind('\n');
    if (nl != std::string::npos) message = message.substr(nl + 1);
    if (message.find("No module named 'numpy'") != std::string::npos) {
      Fail(what, ": ", python, " has no numpy (install python3-numpy: scripts/install-deps)");
    }
    Fail(message.empty() ? what + ": the annotation helper failed" : message);
  }
}

}  // namespace sg3d
