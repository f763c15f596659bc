// Progress of long work on stderr: "detect: 1200/3600 frames, 41.3/s, 58 s left". A line at
// most every `interval_s` seconds, none for work that ends within the first interval (tests and
// small buildings stay quiet), and a closing line if any was printed. Add() is thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace sg3d {

class Progress {
 public:
  Progress(std::string label, std::string unit, size_t total, double interval_s = 5.0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Add(size_t n = 1);
  size_t done() const { return done_; }

 private:
  void Print(size_t done, bool last);

  const std::string label_, unit_;
  const size_t total_;
  const double interval_s_;
  const std::chrono::steady_clock::time_point start_;
  std::atomic<size_t> done_{0};
  std::mutex mutex_;
  double next_s_;
  bool printed_ = false;
};

}  // namespace sg3d
