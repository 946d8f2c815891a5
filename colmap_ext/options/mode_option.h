// A mode option ("auto", "hnsw", ...) read as text from the command line or
// an ini file and parsed once, at the option boundary, into the enum the
// libraries take; a typo is an error that names the allowed values.
#pragma once

#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace colmap_ext {

template <typename Enum>
using ModeNames = std::vector<std::pair<std::string, Enum>>;

// Sets `*mode` to the value `text` names in `names`; otherwise prints
// "ERROR: --<option> '<text>' is not one of: a, b, c" and returns false.
template <typename Enum>
[[nodiscard]] bool ParseMode(const std::string& option, const std::string& text,
                             const ModeNames<Enum>& names, Enum* mode) {
  std::string allowed;
  for (const auto& [name, value] : names) {
    if (name == text) {
      *mode = value;
      return true;
    }
    allowed += (allowed.empty() ? "" : ", ") + name;
  }
  std::cerr << "ERROR: --" << option << " '" << text << "' is not one of: "
            << allowed << std::endl;
  return false;
}

}  // namespace colmap_ext
