/// @file token_file.h
/// @brief Bearer-token files, as the server and the client read them.
#pragma once

#include <string>
#include <vector>

namespace nuoffset {

/// The tokens in @a path: one per line, surrounding blanks trimmed; empty lines and lines
/// starting with '#' skipped.
/// \throw BadInput naming the file when it cannot be read or holds no token
std::vector<std::string> readTokenFile(const std::string& path);

}  // namespace nuoffset
