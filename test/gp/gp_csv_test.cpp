// CSV reader: named columns, and errors naming row and column.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "peic/core/error.hpp"
#include "peic/gp/csv.hpp"

using namespace peic::gp;
namespace fs = std::filesystem;

namespace {
fs::path write_tmp(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / ("peic_gp_csv_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const fs::path p = d / name;
  std::ofstream(p) << text;
  return p;
}
std::string error_of(const std::string& text, const std::vector<std::string>& cols) {
  const fs::path p = write_tmp("t.csv", text);
  try {
    read_csv_columns(p.string(), cols);
  } catch (const peic::FileError& e) {
    return e.what();
  }
  return "(no error)";
}
}  // namespace

TEST(GpCsv, ReadsNamedColumnsInOrder) {
  const fs::path p = write_tmp("ok.csv", "a, b ,c\r\n1,2,3\r\n\n4.5,-5e-1, 6\n");
  const Eigen::MatrixXd M = read_csv_columns(p.string(), {"c", "a"});
  ASSERT_EQ(M.rows(), 2);
  ASSERT_EQ(M.cols(), 2);
  EXPECT_EQ(M(0, 0), 3);
  EXPECT_EQ(M(0, 1), 1);
  EXPECT_EQ(M(1, 0), 6);
  EXPECT_EQ(M(1, 1), 4.5);
  EXPECT_EQ(read_csv_columns(p.string(), {"b"})(1, 0), -0.5);
  EXPECT_EQ(read_csv_header(p.string()), (std::vector<std::string>{"a", "b", "c"}));
}

TEST(GpCsv, ErrorsNameRowAndColumn) {
  EXPECT_NE(error_of("a,b\n1,2\n", {"a", "z"}).find("no column 'z'"), std::string::npos);
  const std::string nn = error_of("a,b\n1,2\n3,abc\n", {"a", "b"});
  EXPECT_NE(nn.find("row 3, column 2 ('b'): non-numeric value 'abc'"), std::string::npos) << nn;
  EXPECT_NE(error_of("a,b\n1,nan\n", {"b"}).find("row 2, column 2 ('b')"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,nan\n", {"b"}).find("NaN or Inf"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,-inf\n", {"b"}).find("NaN or Inf"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,1e999\n", {"b"}).find("NaN or Inf"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,2\n3\n", {"a"}).find("row 3: 1 fields, the header has 2"), std::string::npos);
  EXPECT_NE(error_of("a,b\n1,\n", {"b"}).find("row 2, column 2 ('b'): empty cell"), std::string::npos);
  EXPECT_NE(error_of("a,b\n", {"a"}).find("no data rows"), std::string::npos);
  EXPECT_NE(error_of("", {"a"}).find("empty file"), std::string::npos);
  // a non-numeric column that is not asked for is fine
  EXPECT_EQ(error_of("a,label\n1,left\n", {"a"}), "(no error)");
}

TEST(GpCsv, NonFiniteCellsOnlyWhenAllowed) {  // a diverged run's record (peic_replay)
  const fs::path p = write_tmp("diverged.csv", "t,q\n0,0.5\n1,nan\n2,-inf\n");
  EXPECT_THROW(read_csv_columns(p.string(), {"t", "q"}), peic::FileError);
  const Eigen::MatrixXd M = read_csv_columns(p.string(), {"t", "q"}, NonFinite::kAllow);
  ASSERT_EQ(M.rows(), 3);
  EXPECT_EQ(M(0, 1), 0.5);
  EXPECT_TRUE(std::isnan(M(1, 1)));
  EXPECT_TRUE(std::isinf(M(2, 1)) && M(2, 1) < 0);
  // everything else is still an error
  const fs::path q = write_tmp("bad.csv", "t,q\n0,x\n");
  EXPECT_THROW(read_csv_columns(q.string(), {"t", "q"}, NonFinite::kAllow), peic::FileError);
}

TEST(GpCsv, WriteIsAtomicAndRoundTrips) {
  const fs::path p = write_tmp("out.csv", "");
  Eigen::MatrixXd M(2, 2);
  M << 0.1, 1e-300, -3.0, 1.0 / 3.0;
  write_csv(p.string(), {"u", "v"}, M);
  const Eigen::MatrixXd R = read_csv_columns(p.string(), {"u", "v"});
  EXPECT_EQ(R, M);
  EXPECT_THROW(write_csv("/nonexistent-dir/x.csv", {"u"}, M.leftCols(1)), peic::FileError);
}
