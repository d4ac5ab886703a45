// Model files: round trip, and refusal of truncated / corrupted / wrong-version
// / foreign files with a clear reason; atomic save.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "gp_test_util.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;
namespace fs = std::filesystem;

namespace {

fs::path tmpdir() {
  fs::path d = fs::temp_directory_path() / ("peic_gp_file_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

std::string load_error(const fs::path& p) {
  try {
    load_model(p.string());
  } catch (const peic::FileError& e) {
    EXPECT_EQ(e.path(), p.string());
    return e.what();
  }
  ADD_FAILURE() << "load_model accepted " << p;
  return "";
}

GpModel small_model(SparseMethod s) {
  Eigen::MatrixXd X, Y;
  make_data(60, 3, 21, X, Y);
  FitOptions o;
  o.sparse = s;
  o.num_basis = 12;
  o.restarts = 1;
  o.max_iterations = 30;
  o.input_names = {"q1", "q2", "dq1"};
  o.output_names = {"Ha", "Hu"};
  o.normalize_targets = true;
  return fit(X, Y, o);
}

}  // namespace

TEST(GpModelFile, RoundTripIsExact) {
  const fs::path d = tmpdir();
  for (SparseMethod s : {SparseMethod::kNone, SparseMethod::kSoD, SparseMethod::kVfe}) {
    const GpModel m = small_model(s);
    const fs::path p = d / "m.gpm";
    save_model(m, p.string());
    const GpModel r = load_model(p.string());
    EXPECT_EQ(r.input_names(), m.input_names());
    EXPECT_EQ(r.output_names(), m.output_names());
    EXPECT_EQ(r.sparse(), s);
    EXPECT_EQ(r.n_train(), 60);
    EXPECT_EQ(r.meta().normalized_targets, true);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(r.num_basis(c), m.num_basis(c));
      EXPECT_EQ(r.hyper(c).lengthscales, m.hyper(c).lengthscales);
      EXPECT_EQ(r.hyper(c).signal_var, m.hyper(c).signal_var);
      EXPECT_EQ(r.hyper(c).noise_var, m.hyper(c).noise_var);
      EXPECT_EQ(r.channel(c).log_marginal_likelihood, m.channel(c).log_marginal_likelihood);
      EXPECT_EQ(r.channel(c).var_factor, m.channel(c).var_factor);
    }
    GpWorkspace w1(m), w2(r);
    Eigen::VectorXd a(2), b(2), c(2), e(2);
    const Eigen::Vector3d x(0.1, -0.4, 1.2);
    predict(m, w1, x, a, b);
    predict(r, w2, x, c, e);
    EXPECT_EQ(a, c);
    EXPECT_EQ(b, e);
    for (const auto& entry : fs::directory_iterator(d))
      EXPECT_EQ(entry.path().filename().string().find(".tmp."), std::string::npos) << "temporary file left behind";
  }
  fs::remove_all(d);
}

TEST(GpModelFile, BadFilesAreRefusedWithAReason) {
  const fs::path d = tmpdir();
  const GpModel m = small_model(SparseMethod::kNone);
  const std::string good = serialize_model(m);
  const fs::path p = d / "bad.gpm";

  EXPECT_NE(load_error(d / "missing.gpm").find("cannot open"), std::string::npos);

  spit(p, good.substr(0, good.size() / 2));
  EXPECT_NE(load_error(p).find("truncated"), std::string::npos);
  spit(p, good.substr(0, 20));
  EXPECT_NE(load_error(p).find("truncated"), std::string::npos);

  std::string corrupt = good;
  corrupt[good.size() - 100] ^= 0x5a;
  spit(p, corrupt);
  EXPECT_NE(load_error(p).find("checksum"), std::string::npos);

  std::string version = good;
  version[8] = 7;  // format version field
  spit(p, version);
  const std::string ve = load_error(p);
  EXPECT_NE(ve.find("version 7"), std::string::npos) << ve;

  spit(p, "x1,x2\n1,2\n");
  EXPECT_NE(load_error(p).find("not a peic GP model"), std::string::npos);

  spit(p, good + "junk");
  EXPECT_NE(load_error(p).find("corrupted"), std::string::npos);
  fs::remove_all(d);
}

TEST(GpModelFile, SaveToUnwritablePlaceThrows) {
  const GpModel m = small_model(SparseMethod::kNone);
  EXPECT_THROW(save_model(m, "/nonexistent-dir/x/m.gpm"), peic::FileError);
}
