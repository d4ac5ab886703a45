// Model files: round trip (single GP and local experts), version 1 files still load, and
// refusal of truncated / corrupted / wrong-version / foreign files with a clear reason;
// atomic save.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "gp_test_util.hpp"
#include "peic/core/error.hpp"
#include "peic/gp/local.hpp"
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

/// Two models (either kind) that answer a query exactly alike.
template <class Model, class Workspace>
void expect_same_answers(const Model& a, const Model& b) {
  Workspace w1(a), w2(b);
  Eigen::VectorXd ma(2), va(2), mb(2), vb(2);
  const Eigen::Vector3d x(0.1, -0.4, 1.2);
  predict(a, w1, x, ma, va);
  predict(b, w2, x, mb, vb);
  EXPECT_EQ(ma, mb);
  EXPECT_EQ(va, vb);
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
    expect_same_answers<GpModel, GpWorkspace>(m, r);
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

namespace {
/// A version 1 file of m (the single-GP payload alone), as the builds before local experts wrote it.
std::string version1_file(const GpModel& m) {
  const std::string v2 = serialize_model(m);
  std::string payload = v2.substr(32 + 4);  // header, then the u32 model kind
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : payload) h = (h ^ c) * 1099511628211ull;
  std::string out = v2.substr(0, 32);
  const std::uint32_t one = 1;
  const std::uint64_t n = payload.size();
  std::memcpy(&out[8], &one, 4);
  std::memcpy(&out[16], &n, 8);
  std::memcpy(&out[24], &h, 8);
  return out + payload;
}
}  // namespace

TEST(GpModelFile, Version1FilesStillLoad) {
  const fs::path d = tmpdir();
  const GpModel m = small_model(SparseMethod::kVfe);
  const fs::path p = d / "v1.gpm";
  spit(p, version1_file(m));
  EXPECT_EQ(model_file_kind(p.string()), ModelKind::kSingle);
  const GpModel r = load_model(p.string());
  EXPECT_EQ(serialize_model(r), serialize_model(m));  // the same model, written as version 2
  const LocalGpModel one = load_local_model(p.string());  // a single GP: one expert
  EXPECT_EQ(one.num_experts(), 1);
  GpWorkspace w(m);
  LocalGpWorkspace lw(one);
  Eigen::VectorXd a(2), b(2), va(2), vb(2);
  const Eigen::Vector3d x(0.2, 0.1, -0.3);
  predict(m, w, x, a, va);
  predict(one, lw, x, b, vb);
  EXPECT_EQ(a, b);
  EXPECT_EQ(va, vb);
  fs::remove_all(d);
}

TEST(GpModelFile, LocalExpertsRoundTripExactly) {
  const fs::path d = tmpdir();
  Eigen::MatrixXd X, Y;
  make_data(120, 3, 22, X, Y);
  LocalFitOptions lo;
  lo.num_experts = 3;
  lo.active_experts = 2;
  lo.gate_inputs = {0, 1};
  lo.expert.sparse = SparseMethod::kVfe;
  lo.expert.num_basis = 8;
  lo.expert.restarts = 1;
  lo.expert.max_iterations = 20;
  lo.expert.input_names = {"q1", "q2", "dq1"};
  lo.expert.output_names = {"Ha", "Hu"};
  const LocalGpModel m = fit_local(X, Y, lo);
  const fs::path p = d / "local.gpm";
  save_model(m, p.string());
  EXPECT_EQ(model_file_kind(p.string()), ModelKind::kLocal);
  const LocalGpModel r = load_local_model(p.string());
  EXPECT_EQ(r.num_experts(), 3);
  EXPECT_EQ(r.active_experts(), 2);
  EXPECT_EQ(r.centers(), m.centers());
  EXPECT_EQ(r.gate_scale(), m.gate_scale());
  EXPECT_EQ(serialize_model(r), serialize_model(m));
  expect_same_answers<LocalGpModel, LocalGpWorkspace>(m, r);
  // a single-GP loader names what the file holds
  const std::string what = load_error(p);
  EXPECT_NE(what.find("local GP experts"), std::string::npos) << what;
  // damage inside an expert's payload is refused like any other
  std::string bytes = serialize_model(m);
  spit(p, bytes.substr(0, bytes.size() - 50));
  EXPECT_THROW(load_local_model(p.string()), peic::FileError);
  fs::remove_all(d);
}

TEST(GpModelFile, SaveToUnwritablePlaceThrows) {
  const GpModel m = small_model(SparseMethod::kNone);
  EXPECT_THROW(save_model(m, "/nonexistent-dir/x/m.gpm"), peic::FileError);
}
