// Files written whole: under a temporary name (PATH.part), renamed to PATH once every byte is
// out, so that no reader ever finds a half-written file under its final name. A failed write
// (a full disk) removes the temporary file and fails naming PATH.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace sg3d {

void WriteFileWhole(const std::string& path, const std::function<void(std::ostream&)>& write);
void WriteFileWhole(const std::string& path, const std::string& text);

}  // namespace sg3d
