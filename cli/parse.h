// Shared by the CLI's command files.
#pragma once

#include <CLI/CLI.hpp>

namespace sg3d::cli {

// Parses argv with CLI11; returns -1 to go on, or the exit code (help, bad options).
inline int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return -1;
}

}  // namespace sg3d::cli
