#include "colmap_ext/commands.h"

#include <algorithm>

#include "colmap_ext/commands/parallel_mapper_command.h"
#include "colmap_ext/commands/vlad_hnsw_matcher.h"

namespace colmap_ext {

void AddCommands(CommandTable* commands) {
  commands->emplace_back("parallel_mapper", &RunParallelMapper);
  commands->emplace_back("vlad_hnsw_matcher", &RunVladHnswMatcher);
  std::sort(commands->begin(), commands->end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
}

}  // namespace colmap_ext
