#pragma once
// Files that must never be lost or half-written: calibration results, registrations, configs that
// the system writes itself.
//
// WriteFileAtomically writes to a temporary file in the same folder, flushes it to disk, then
// renames it over the target, so a reader (or a crash) sees either the old file or the new one.
// With keep_previous, the file it replaces is kept as `<path>.<N>` with N one above the highest
// kept so far (calibration.json.1, calibration.json.2, ...): history is never overwritten.

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace ostnav {

// Returns the path the previous version was kept at, if there was one and keep_previous is set.
// Throws std::runtime_error naming the path and the system's reason on failure; the target is
// then unchanged.
std::optional<std::filesystem::path> WriteFileAtomically(const std::filesystem::path& path,
                                                         std::string_view contents,
                                                         bool keep_previous = true);

// Reads a whole file; throws std::runtime_error naming the path and the reason.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace ostnav
