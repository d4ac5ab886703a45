// CSV with a header row: reading selected numeric columns with errors that name
// the row and column, and atomic writing.
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

namespace peic::gp {

/// Column names of the header row (trimmed). Throws peic::FileError.
std::vector<std::string> read_csv_header(const std::string& path);

/// Rows x columns matrix of the named columns, in the given order. Throws peic::FileError
/// "<path>: row R, column C ('name'): <what>" (R = line number, header is row 1, C 1-based)
/// for a missing column, a ragged row, an empty / non-numeric / NaN / Inf cell; blank lines
/// are skipped; a file with no data row is refused.
/// With NonFinite::kAllow, "nan" and "inf" cells are read as such (a record of a run that diverged).
enum class NonFinite { kRefuse, kAllow };
Eigen::MatrixXd read_csv_columns(const std::string& path, const std::vector<std::string>& columns,
                                 NonFinite non_finite = NonFinite::kRefuse);

/// Writes header + rows with 17 significant digits, atomically (temporary file + rename).
void write_csv(const std::string& path, const std::vector<std::string>& header, const Eigen::MatrixXd& data);

/// "a,b,c" -> {"a","b","c"} (trimmed, empty entries refused with peic::Error).
std::vector<std::string> split_list(const std::string& s);

/// Writes contents to path atomically (`path.tmp.<pid>`, then a rename); throws peic::FileError.
void write_file_atomic(const std::string& path, const std::string& contents);

}  // namespace peic::gp
