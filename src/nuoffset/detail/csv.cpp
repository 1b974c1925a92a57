#include "nuoffset/detail/csv.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "nuoffset/errors.h"

namespace nuoffset::detail {

namespace {

std::string trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

}  // namespace

std::string formatNumber(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void CsvTable::requireExactly(const std::vector<std::string>& names) const {
  for (const std::string& n : names)
    if (!has(n)) throw BadInput(origin + ": missing column '" + n + "'");
  for (const std::string& c : columns)
    if (std::find(names.begin(), names.end(), c) == names.end())
      throw BadInput(origin + ": unknown column '" + c + "'");
}

CsvTable parseCsv(const std::string& text, const std::string& origin, size_t maxRows) {
  CsvTable t;
  t.origin = origin;
  if (text.find('\0') != std::string::npos)
    throw BadInput(origin + ": not a text file (contains NUL bytes)");
  std::istringstream in(text);
  std::string raw;
  size_t lineNo = 0;
  bool header = false;
  while (std::getline(in, raw)) {
    ++lineNo;
    const std::string line = trim(raw);
    const std::string where = origin + ": line " + std::to_string(lineNo) + ": ";
    if (line.empty()) continue;
    if (line[0] == '#') {
      const std::string body = lower(trim(line.substr(1)));
      if (body.rfind("unit:", 0) == 0) {
        try {
          t.unit = parseUnit(trim(body.substr(5)));
        } catch (const BadInput& e) {
          throw BadInput(where + e.what());
        }
      }
      continue;
    }
    const std::vector<std::string> fields = splitFields(line);
    if (!header) {
      for (const std::string& f : fields) {
        const std::string name = lower(f);
        if (name.empty()) throw BadInput(where + "empty column name in the header");
        if (!t.index.emplace(name, t.columns.size()).second)
          throw BadInput(where + "column '" + name + "' appears twice");
        t.columns.push_back(name);
      }
      header = true;
      continue;
    }
    if (fields.size() != t.columns.size())
      throw BadInput(where + "expected " + std::to_string(t.columns.size()) +
                     " comma-separated fields, got " + std::to_string(fields.size()));
    if (t.rows.size() >= maxRows)
      throw BadInput(origin + ": more than " + std::to_string(maxRows) + " rows");
    std::vector<double> row;
    row.reserve(fields.size());
    for (size_t i = 0; i < fields.size(); ++i) {
      const std::string& f = fields[i];
      char* end = nullptr;
      errno = 0;
      const double v = f.empty() ? NAN : std::strtod(f.c_str(), &end);
      if (f.empty() || end != f.c_str() + f.size() || !std::isfinite(v))
        throw BadInput(where + "column '" + t.columns[i] + "': '" + f.substr(0, 40) +
                       "' is not a finite number");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineNo);
  }
  if (!header) throw BadInput(origin + ": empty table (no header line with column names)");
  return t;
}

std::string readTextFile(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw BadInput(what + " '" + path + "': no such file");
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t(256) << 20;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxBytes)
    throw BadInput(what + " '" + path + "': " + std::to_string(size >> 20) +
                   " MiB is too large for a text file of this kind (limit 256 MiB)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BadInput(what + " '" + path + "': cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace nuoffset::detail
