#include "util/file_whole.h"

#include <filesystem>
#include <fstream>

#include "util/error.h"

namespace sg3d {

void WriteFileWhole(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = path + ".part";
  {
    std::ofstream out(tmp, std::ios::binary);
    write(out);
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      Fail(path, ": write failed (disk full?)");
    }
  }
  std::filesystem::rename(tmp, path);
}

void WriteFileWhole(const std::string& path, const std::string& text) {
  WriteFileWhole(path, [&](std::ostream& o) { o << text; });
}

}  // namespace sg3d
