#pragma once
// The version and commit this binary was built from. They live in one
// translation unit generated at configure time (build_info.cpp.in), so a new
// commit recompiles that file alone, not every file that prints them.

namespace forager::mission {

const char* BuildVersion();  // the CMake project version, "0.1.0"
const char* BuildCommit();   // `git rev-parse --short=12 HEAD` at configure, or "unknown"

}  // namespace forager::mission
