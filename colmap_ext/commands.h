// The commands this project adds to the `colmap` executable; called from
// COLMAP's exe/colmap.cc (patches/0001-register-colmap-ext-commands.patch).
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace colmap_ext {

using CommandTable =
    std::vector<std::pair<std::string, std::function<int(int, char**)>>>;

// Appends our commands and keeps the table sorted by name, as `colmap help`
// lists it.
void AddCommands(CommandTable* commands);

}  // namespace colmap_ext
