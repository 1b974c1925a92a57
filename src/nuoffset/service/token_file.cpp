#include "nuoffset/service/token_file.h"

#include <sstream>

#include "nuoffset/detail/csv.h"
#include "nuoffset/errors.h"

namespace nuoffset {

std::vector<std::string> readTokenFile(const std::string& path) {
  std::istringstream in(detail::readTextFile(path, "token file"));
  std::vector<std::string> tokens;
  std::string line;
  while (std::getline(in, line)) {
    const size_t b = line.find_first_not_of(" \t\r");
    const size_t e = line.find_last_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    tokens.push_back(line.substr(b, e - b + 1));
  }
  if (tokens.empty()) throw BadInput(path + ": the token file holds no token");
  return tokens;
}

}  // namespace nuoffset
