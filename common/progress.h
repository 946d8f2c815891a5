// The progress of an hours-long stage, for its log: "12.5 min elapsed, about
// 1.2 h left", the time left as the work done so far predicts it. Shared by
// the matcher's blocks (colmap_ext/pair_matching) and global descriptors
// (colmap_ext/vlad_hnsw_matcher) and parallel_mapper's clusters
// (parallel_sfm/parallel_mapper, colmap_ext/parallel_mapper_command).
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>
#include <string>

namespace colmap_ext {

// Seconds under 90, minutes under 90, hours beyond: "45s", "12.5 min", "1.2 h".
inline std::string DurationText(const double seconds) {
  char text[32];
  if (seconds < 90) {
    std::snprintf(text, sizeof(text), "%.0fs", seconds);
  } else if (seconds < 90 * 60) {
    std::snprintf(text, sizeof(text), "%.1f min", seconds / 60);
  } else {
    std::snprintf(text, sizeof(text), "%.1f h", seconds / 3600);
  }
  return text;
}

// `done` of `total` units of work (blocks, images) in `elapsed_seconds`:
// the time elapsed and, while work is left, the time left at the rate so far.
inline std::string ProgressText(const double done, const double total,
                                const double elapsed_seconds) {
  std::string text = DurationText(elapsed_seconds) + " elapsed";
  if (done > 0 && done < total) {
    text += ", about " + DurationText(elapsed_seconds / done * (total - done)) + " left";
  }
  return text;
}

// Units of work (clusters) as they finish, each weighing its share of the
// work (its images): "[k/n]" and the time left at the rate so far, over the
// work done in this run. A unit reused from an earlier run is no work of
// this one, so it leaves the total. Not thread-safe.
class ProgressMeter {
 public:
  ProgressMeter(const size_t num_units, const double total_work)
      : num_units_(num_units), total_work_(total_work),
        start_(std::chrono::steady_clock::now()) {}

  void Finish(const double work, const bool reused = false) {
    ++num_done_;
    if (reused) {
      total_work_ -= work;
    } else {
      done_work_ += work;
    }
  }
  // "[k/n]", the units finished.
  std::string Count() const {
    return "[" + std::to_string(num_done_) + "/" + std::to_string(num_units_) + "]";
  }
  // ProgressText of the work so far, `elapsed_seconds` after the start.
  std::string Text(const double elapsed_seconds) const {
    return ProgressText(done_work_, total_work_, elapsed_seconds);
  }
  std::string Text() const {
    return Text(std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
                    .count());
  }

 private:
  size_t num_units_, num_done_ = 0;
  double total_work_, done_work_ = 0;
  std::chrono::steady_clock::time_point start_;
};

// At most one progress line per interval of a stage's clock (the seconds
// since the stage began): Due() is true, and counts as a line, once the
// interval has passed since the last line, or since the start.
class LineThrottle {
 public:
  explicit LineThrottle(const double interval_seconds = 30)
      : interval_(interval_seconds) {}
  bool Due(const double seconds) {
    if (seconds - last_ < interval_) return false;
    last_ = seconds;
    return true;
  }
  // For the next stage, whose clock starts again at 0.
  void Restart() { last_ = 0; }

 private:
  double interval_;
  double last_ = 0;
};

}  // namespace colmap_ext
