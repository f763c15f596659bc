#include "util/progress.h"

#include <cstdio>

namespace sg3d {

Progress::Progress(std::string label, std::string unit, size_t total, double interval_s)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      interval_s_(interval_s),
      start_(std::chrono::steady_clock::now()),
      next_s_(interval_s) {}

Progress::~Progress() {
  if (printed_) Print(done_, true);
}

void Progress::Add(size_t n) {
  const size_t done = done_ += n;
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (t < next_s_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (t < next_s_) return;
  next_s_ = t + interval_s_;
  Print(done, false);
}

void Progress::Print(size_t done, bool last) {
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = t > 0 ? done / t : 0.0;
  char left[64] = "";
  if (!last && rate > 0 && total_ > done) {
    const double s = (total_ - done) / rate;
    if (s >= 60) {
      std::snprintf(left, sizeof left, ", %d min %02d s left", static_cast<int>(s / 60),
                    static_cast<int>(s) % 60);
    } else {
      std::snprintf(left, sizeof left, ", %.0f s left", s);
    }
  }
  std::fprintf(stderr, "%s: %zu/%zu %s, %.1f/s%s%s\n", label_.c_str(), done, total_, unit_.c_str(),
               rate, left, last ? ", done" : "");
  std::fflush(stderr);
  printed_ = true;
}

}  // namespace sg3d
