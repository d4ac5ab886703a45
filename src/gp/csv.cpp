// CSV reading (named numeric columns, row/column errors) and atomic writing.
#include "peic/gp/csv.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "peic/core/error.hpp"

namespace peic::gp {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::string unquote(const std::string& s) {
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') return s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto p = line.find(',', start);
    out.push_back(trim(line.substr(start, p == std::string::npos ? std::string::npos : p - start)));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return out;
}

bool blank(const std::string& line) { return trim(line).empty(); }

std::ifstream open_in(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw FileError(path, "cannot open: " + std::string(std::strerror(errno)));
  return in;
}

std::vector<std::string> header_of(std::ifstream& in, const std::string& path) {
  std::string line;
  while (std::getline(in, line)) {
    if (blank(line)) throw FileError(path, "row 1: empty header row (expected column names)");
    std::vector<std::string> h = split_fields(line);
    for (std::size_t i = 0; i < h.size(); ++i) {
      h[i] = trim(unquote(h[i]));
      if (h[i].empty()) throw FileError(path, "row 1, column " + std::to_string(i + 1) + ": empty column name");
    }
    return h;
  }
  throw FileError(path, "empty file (expected a header row with column names)");
}

}  // namespace

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out = split_fields(s);
  for (const auto& e : out)
    if (e.empty()) throw Error("empty name in list '" + s + "'");
  return out;
}

std::vector<std::string> read_csv_header(const std::string& path) {
  std::ifstream in = open_in(path);
  return header_of(in, path);
}

Eigen::MatrixXd read_csv_columns(const std::string& path, const std::vector<std::string>& columns,
                                 NonFinite non_finite) {
  std::ifstream in = open_in(path);
  const std::vector<std::string> header = header_of(in, path);
  std::map<std::string, int> pos;
  for (std::size_t i = 0; i < header.size(); ++i) pos.emplace(header[i], static_cast<int>(i));
  std::vector<int> col(columns.size());
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const auto it = pos.find(columns[k]);
    if (it == pos.end()) {
      std::string have;
      for (std::size_t i = 0; i < header.size(); ++i) have += (i ? ", " : "") + header[i];
      throw FileError(path, "row 1: no column '" + columns[k] + "' in the header (columns: " + have + ")");
    }
    int count = 0;
    for (const auto& h : header) count += (h == columns[k]);
    if (count > 1) throw FileError(path, "row 1: column name '" + columns[k] + "' appears more than once");
    col[k] = it->second;
  }
  std::vector<double> values;
  std::string line;
  long row = 1;
  long n = 0;
  while (std::getline(in, line)) {
    ++row;
    if (blank(line)) continue;
    const std::vector<std::string> f = split_fields(line);
    if (f.size() != header.size())
      throw FileError(path, "row " + std::to_string(row) + ": " + std::to_string(f.size()) + " fields, the header has " +
                                std::to_string(header.size()) + " (ragged row)");
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const std::string& cell = f[col[k]];
      const std::string where = "row " + std::to_string(row) + ", column " + std::to_string(col[k] + 1) + " ('" +
                                columns[k] + "'): ";
      if (cell.empty()) throw FileError(path, where + "empty cell");
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0') throw FileError(path, where + "non-numeric value '" + cell + "'");
      if (!std::isfinite(v) && non_finite == NonFinite::kRefuse) throw FileError(path, where + "value '" + cell + "' is NaN or Inf (not allowed)");
      values.push_back(v);
    }
    ++n;
  }
  if (in.bad()) throw FileError(path, "read error");
  if (n == 0) throw FileError(path, "no data rows after the header");
  Eigen::MatrixXd M(n, static_cast<Eigen::Index>(columns.size()));
  for (long r = 0; r < n; ++r)
    for (std::size_t k = 0; k < columns.size(); ++k)
      M(r, static_cast<Eigen::Index>(k)) = values[static_cast<std::size_t>(r) * columns.size() + k];
  return M;
}

void write_file_atomic(const std::string& path, const std::string& contents) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FileError(path, "cannot write: " + std::string(std::strerror(errno)));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) {
      std::remove(tmp.c_str());
      throw FileError(path, "write failed: " + std::string(std::strerror(errno)));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw FileError(path, "cannot rename the temporary file into place: " + why);
  }
}

void write_csv(const std::string& path, const std::vector<std::string>& header, const Eigen::MatrixXd& data) {
  std::string s;
  for (std::size_t i = 0; i < header.size(); ++i) s += (i ? "," : "") + header[i];
  s += '\n';
  char buf[40];
  for (Eigen::Index r = 0; r < data.rows(); ++r) {
    for (Eigen::Index c = 0; c < data.cols(); ++c) {
      std::snprintf(buf, sizeof buf, "%.17g", data(r, c));
      if (c) s += ',';
      s += buf;
    }
    s += '\n';
  }
  write_file_atomic(path, s);
}

}  // namespace peic::gp
