#pragma once
#include <string>
namespace sg3d {
// The current time, UTC, ISO 8601 with milliseconds: 2026-12-14T06:18:57.042Z.
std::string UtcNowIso8601();
}  // namespace sg3d
