#pragma once
// The version and commit this binary was built from. They live in one
// translation unit stamped at every build (build_info.cpp.in,
// cmake/BuildInfo.cmake), so a new commit recompiles that file alone, not every
// file that prints them.

namespace forager::mission {

const char* BuildVersion();  // the CMake project version, "0.1.0"
// `git rev-parse --short=12 HEAD` at build, "-dirty" appended when tracked files
// differed from it; "unknown" outside a git checkout.
const char* BuildCommit();

}  // namespace forager::mission
