/// @file atomic_file.h
/// @brief Outputs that are never half-written: write a temporary file, then rename.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace nuoffset {

/// Check before any work that @a path can be written: its folder exists and is a folder, and
/// it is not one of @a inputs. Throws BadInput naming the path.
void checkOutputPath(const std::string& path, const std::vector<std::string>& inputs = {});

/// Write @a path atomically: @a write receives a temporary path in the same folder and must
/// create the file there; on success it is renamed over @a path, on any exception removed.
/// Temporary files are registered so that a signal handler can remove them
/// (see removePendingTemporaries).
void writeAtomically(const std::string& path, const std::function<void(const std::string&)>& write);

/// Write @a text to @a path atomically; @a what names the file kind in errors ("report").
void writeTextAtomically(const std::string& path, const std::string& text, const std::string& what);

/// Remove every temporary file still pending (async-signal-safe: unlink only).
void removePendingTemporaries() noexcept;

}  // namespace nuoffset
