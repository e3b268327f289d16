#pragma once
// Finding the project's data files (deploy/envs, deploy/models) from any working directory.

#include <string>

namespace navrl {

// A relative `path` that exists from the working directory is returned as is; else it is
// looked up beside the executable (build tree: build/bin/navrl -> <source>/path; install:
// bin/navrl -> share/navrl/<path without its first component>). Returns `path` unchanged
// when nothing exists, so the caller's error names what the user asked for.
std::string find_project_path(const std::string& path);

}  // namespace navrl
