// Running a helper program (the plot scripts, Chromium) without a shell.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace srmpc {

// The exit code RunProcess reports when the program cannot be started (as a shell does).
inline constexpr int kExitCannotExec = 127;

// Runs args[0] (looked up on PATH) with args[1..], stdin from /dev/null and stdout and stderr
// both going to `log` (created or truncated). Waits for it and returns its exit code,
// kExitCannotExec when it cannot be started, -1 when it was killed by a signal. posix_spawn
// rather than system(): no shell, so arguments need no quoting. `args` must not be empty.
int RunProcess(const std::vector<std::string>& args, const std::filesystem::path& log);

}  // namespace srmpc
