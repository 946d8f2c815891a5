// Registers a command's own options with COLMAP's OptionManager and keeps
// their values readable: OptionManager::AddDefaultOption only feeds the
// parser, so OptionManager::Write (the project.ini beside each model) and
// anything that must know "the options of this run" would miss them.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "util/option_manager.h"

namespace colmap_ext {

class OptionRegistry {
 public:
  explicit OptionRegistry(colmap::OptionManager* manager) : manager_(manager) {}

  template <typename T>
  void AddDefaultOption(const std::string& name, T* value,
                        const std::string& help) {
    manager_->AddDefaultOption(name, value, help);
    Record(name, value);
  }
  template <typename T>
  void AddRequiredOption(const std::string& name, T* value,
                         const std::string& help) {
    manager_->AddRequiredOption(name, value, help);
    Record(name, value);
  }

  // "name=value" lines of every option registered here, in order.
  std::string ValuesText() const {
    std::string text;
    for (const auto& [name, value] : values_) text += name + "=" + value() + "\n";
    return text;
  }

  // The options named "Section.name" as ini sections ("[Section]", then
  // "name=value" lines), in order of registration; to be appended to what
  // OptionManager::Write wrote, so that a project.ini holds them too.
  std::string IniSections() const {
    std::string text, section;
    for (const auto& [name, value] : values_) {
      const size_t dot = name.find('.');
      if (dot == std::string::npos) continue;  // command-line level
      if (name.substr(0, dot) != section) {
        section = name.substr(0, dot);
        text += "[" + section + "]\n";
      }
      text += name.substr(dot + 1) + "=" + value() + "\n";
    }
    return text;
  }

 private:
  template <typename T>
  void Record(const std::string& name, const T* value) {
    values_.emplace_back(name, [value] {
      std::ostringstream out;
      out << *value;
      return out.str();
    });
  }

  colmap::OptionManager* manager_;
  std::vector<std::pair<std::string, std::function<std::string()>>> values_;
};

}  // namespace colmap_ext
