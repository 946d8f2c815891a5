// Registers a command's own options with COLMAP's OptionManager and keeps
// their values readable: OptionManager::AddDefaultOption only feeds the
// parser, so OptionManager::Write (the project.ini beside each model) and
// anything that must know "the options of this run" would miss them.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "util/option_manager.h"

namespace colmap_ext {

// What a change of an option means for a rerun that reuses stored work (the
// workspace of parallel_mapper): kStoredResults options shape what was
// stored (the partition, the cluster models), so a change redoes it;
// kLaterStages options (paths, run controls, the stages after the stored
// ones) leave it valid.
enum class OptionScope { kStoredResults, kLaterStages };

class OptionRegistry {
 public:
  explicit OptionRegistry(colmap::OptionManager* manager) : manager_(manager) {}

  template <typename T>
  void AddDefaultOption(const std::string& name, T* value,
                        const std::string& help,
                        const OptionScope scope = OptionScope::kStoredResults) {
    manager_->AddDefaultOption(name, value, help);
    Record(name, value, scope);
  }
  template <typename T>
  void AddRequiredOption(
      const std::string& name, T* value, const std::string& help,
      const OptionScope scope = OptionScope::kStoredResults) {
    manager_->AddRequiredOption(name, value, help);
    Record(name, value, scope);
  }

  // "name=value" lines of every option registered here, in order.
  std::string ValuesText() const { return Values(nullptr); }

  // The same, of the kStoredResults options only: what a fingerprint of
  // stored work must hold.
  std::string StoredResultsText() const {
    const OptionScope scope = OptionScope::kStoredResults;
    return Values(&scope);
  }

  // The options named "Section.name" as ini sections ("[Section]", then
  // "name=value" lines), in order of registration; to be appended to what
  // OptionManager::Write wrote, so that a project.ini holds them too.
  std::string IniSections() const {
    std::string text, section;
    for (const auto& [name, value, scope] : values_) {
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
  struct Entry {
    std::string name;
    std::function<std::string()> value;
    OptionScope scope;
  };

  // Of all options (only == nullptr) or of those of scope *only.
  std::string Values(const OptionScope* only) const {
    std::string text;
    for (const auto& [name, value, scope] : values_) {
      if (only == nullptr || scope == *only)
        text += name + "=" + value() + "\n";
    }
    return text;
  }

  template <typename T>
  void Record(const std::string& name, const T* value,
              const OptionScope scope) {
    values_.push_back({name,
                       [value] {
                         std::ostringstream out;
                         out << *value;
                         return out.str();
                       },
                       scope});
  }

  colmap::OptionManager* manager_;
  std::vector<Entry> values_;
};

}  // namespace colmap_ext
