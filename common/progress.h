// The progress of an hours-long stage, for its log: "12.5 min elapsed, about
// 1.2 h left", the time left as the work done so far predicts it. Shared by
// the matcher's blocks (colmap_ext/pair_matching) and parallel_mapper's
// clusters (parallel_sfm/parallel_mapper, colmap_ext/parallel_mapper_command).
#pragma once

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

}  // namespace colmap_ext
