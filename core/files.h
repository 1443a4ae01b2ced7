#pragma once
// File helpers: whole-file reads with clear errors, and atomic writes (temp file, then rename)
// so that a crash never leaves a half-written result or checkpoint.
#include <filesystem>
#include <string>
#include <string_view>

namespace socnav {

// Reads a whole file; throws InputError naming the path when it is missing or unreadable.
std::string ReadFile(const std::filesystem::path& path);

// Writes `data` to `path` atomically: writes `path.tmp.<pid>`, flushes, then renames.
// Creates the parent directory when missing.
void WriteFileAtomic(const std::filesystem::path& path, std::string_view data);

}  // namespace socnav
