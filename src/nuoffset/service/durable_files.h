/// @file durable_files.h
/// @brief What the service needs of the file system to never lose or half-show a job: files
/// and folders flushed to disk, folders renamed into place, checksums, random ids.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "nuoffset/service/job_store.h"

namespace nuoffset {

/// Write all @a size bytes at @a data to descriptor @a fd (retrying short writes and EINTR).
/// \return false with errno set when a write fails
bool writeAll(int fd, const char* data, size_t size);

/// Write @a bytes to @a path (created or replaced) and flush it to disk.
/// \throw IoError naming the file and the system's reason (e.g. no space left on device).
void writeFileDurably(const std::string& path, const std::string& bytes);

/// Flush the entries of folder @a dir (after a create or rename inside it).
void syncFolder(const std::string& dir);

/// Flush every file under @a dir, then the folders.
/// \throw IoError naming the first file that fails
void syncTree(const std::string& dir);

/// Rename folder @a from to @a to (same file system; @a to must not exist), then flush the
/// parent of @a to. \throw IoError
void renameFolderDurably(const std::string& from, const std::string& to);

/// SHA-256 of the file at @a path, lowercase hex. \throw IoError
std::string sha256OfFile(const std::string& path);

/// Every regular file under @a dir with its size and SHA-256, names relative to @a dir
/// ('/'-separated), sorted by name.
std::vector<StoredFile> checksumTree(const std::string& dir);

/// 128 bits from the system's random source as 32 lowercase hex digits (job ids).
std::string randomId128();

/// A name the service accepts for an upload or a result file: 1-128 characters of
/// [A-Za-z0-9._+-], not starting with '.', so no path separators, no "..", no NUL.
bool isSafeFileName(const std::string& name);

}  // namespace nuoffset
