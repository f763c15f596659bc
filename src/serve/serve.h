// sg3d serve (docs/SERVE.md): a local web page to look at a building's graph — overview, floor
// plans, panoramas with their instances and pinhole views with live masks, object, room and
// camera pages — and, with --edit, to verify and correct it: every change goes through
// edits::ApplyEdit (as sg3d set does), lands in manual_change and can be undone. The pages are
// embedded in the binary; the JSON API under /api/ serves them and scripts alike.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace sg3d {

struct ServeOptions {
  std::string host = "127.0.0.1";   // where it listens: this machine only, unless told
  int port = 8765;                  // 0: any free port
  bool edit = false;                // without it the database is opened read-only
  std::string token;                // edits need it (X-SG3D-Token); empty: a random one
  std::string user = "sg3d serve";  // manual_change.changed_by of the page's edits
  size_t max_body_bytes = 64 * 1024;
  int timeout_s = 10;  // reading and writing one request
  // Where scripts/fetch-web cached three.js (the 3D view); empty: $SG3D_WEB_DIR, else
  // ~/.cache/sg3d/web.
  std::string web_dir;
};

class Server {
 public:
  // Opens the database (read-only without --edit) and binds; fails naming the database or
  // the address.
  Server(const std::string& db_path, const ServeOptions& options);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  int port() const;                  // the bound port
  const std::string& token() const;  // the edit token of this run
  std::string Url() const;           // http://host:port/ (with ?token= when editing)
  // Serves until Stop() (from another thread or a signal handler's thread).
  void Listen();
  void Stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sg3d
