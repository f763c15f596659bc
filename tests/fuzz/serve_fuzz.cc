// Raw bytes → `sg3d serve` (read-only, on a database with one building), as one HTTP
// connection: whatever the request line, headers, encodings and body, the server answers or
// closes, and is still answering the next ordinary request. A crash or sanitizer report in any
// of its threads, or a server that no longer answers, is a finding.
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdlib>
#include <memory>
#include <string>
#include <thread>

#include "db/database.h"
#include "db/mesh_store.h"
#include "serve/serve.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

// One connection: `request` sent (then our side shut for writing, if `shut`: an incomplete
// request then ends at once instead of at the server's read timeout), everything the server
// sends read until it closes (it closes after one request; at most a few seconds).
std::string Exchange(int port, const std::string& request, bool shut) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) std::abort();
  timeval timeout{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string reply;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) {
    ::send(fd, request.data(), request.size(), MSG_NOSIGNAL);
    if (shut) ::shutdown(fd, SHUT_WR);
    char buf[4096];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) reply.append(buf, n);
  }
  ::close(fd);
  return reply;
}

struct Served {
  std::unique_ptr<sg3d::Server> server;
  std::thread thread;
  Served() {
    const std::string db = sg3d::fuzz::Scratch("serve.db", nullptr, 0);
    std::remove(db.c_str());
    {
      auto d = sg3d::db::Database::Open(db, sg3d::db::Database::Mode::kCreate);
      d->Exec("INSERT INTO building (id, name) VALUES (1, 'fuzz')");
      sg3d::Mesh mesh;  // one triangle, a panorama looking at it
      mesh.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
      mesh.faces = {0, 1, 2};
      sg3d::db::WriteMesh(*d, 1, mesh, "mesh.ply");
      d->Exec("INSERT INTO camera (id, building_id, name, projection, width, height, fov_h, "
              "fov_v, px, py, pz, qw, qx, qy, qz) VALUES (1, 1, 'p0', 'equirectangular', 64, "
              "32, 360, 180, 0.2, 0.2, 1, 1, 0, 0, 0)");
    }
    sg3d::ServeOptions o;
    o.port = 0;
    o.timeout_s = 2;
    o.web_dir = "/nonexistent";
    server = std::make_unique<sg3d::Server>(db, o);
    thread = std::thread([this] { server->Listen(); });
    for (int i = 0; i < 200 && Exchange(server->port(), Probe(), false).empty(); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~Served() {
    server->Stop();
    thread.join();
  }
  std::string Probe() const {
    return "GET /api/overview HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(server->port()) +
           "\r\n\r\n";
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Served served;
  const int port = served.server->port();
  // The input as a request; "PORT" in it becomes the server's port, so that inputs can pass
  // the Host check and reach the handlers.
  std::string request(reinterpret_cast<const char*>(data), size);
  for (size_t at; (at = request.find("PORT")) != std::string::npos;) {
    request.replace(at, 4, std::to_string(port));
  }
  Exchange(port, request, true);
  // Still answering: the next ordinary request gets its 200. A server that is only slow (a
  // handler of an earlier input still holds the connection's lock, under the sanitizers) gets
  // three tries a second apart; one that answers none of them is a finding.
  std::string after;
  for (int attempt = 0; attempt < 4; ++attempt) {
    after = Exchange(port, served.Probe(), false);
    if (after.rfind("HTTP/1.1 200", 0) == 0) {
      if (attempt > 0) std::fprintf(stderr, "serve answered on try %d\n", attempt + 1);
      return 0;
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  std::fprintf(stderr, "serve no longer answers after this input: '%s'\n",
               after.substr(0, 80).c_str());
  std::abort();
}
