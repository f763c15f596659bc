// sg3d serve: the local web page (docs/SERVE.md).
#include <signal.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <thread>

#include "cli/commands.h"
#include "cli/parse.h"
#include "serve/serve.h"

namespace sg3d::cli {

int RunServe(int argc, char** argv) {
  CLI::App app{
      "A local web page to look at a building's graph and, with --edit, to verify and correct "
      "it (docs/SERVE.md): overview, floor plans, panoramas with their instances, pinhole views "
      "with live masks, object, room and camera pages; every change lands in manual_change and "
      "can be undone. The JSON API under /api/ serves the page and scripts alike.",
      "sg3d serve"};
  std::string db;
  ServeOptions o;
  app.add_option("DB", db, "the building's database")->required();
  app.add_option("--host", o.host, "address to listen on (this machine only by default)")
      ->capture_default_str();
  app.add_option("--port", o.port, "port (0: any free one)")->capture_default_str();
  app.add_flag("--edit", o.edit, "allow edits (the database is opened read-only without it)");
  app.add_option("--token", o.token, "the edit token (default: a random one, printed)");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (const char* user = std::getenv("USER")) o.user = std::string("sg3d serve (") + user + ")";
  // SIGINT and SIGTERM stop the server from a thread of their own.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);
  Server server(db, o);
  std::printf("sg3d serve: %s on %s (%s; Ctrl-C stops)\n", db.c_str(), server.Url().c_str(),
              o.edit ? "edits allowed with this URL's token" : "read-only");
  std::fflush(stdout);
  std::thread waiter([&] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    server.Stop();
  });
  server.Listen();
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  return 0;
}

}  // namespace sg3d::cli
