// Integration test of the peic_gp program: train / predict / info on small CSVs,
// fixed hyperparameters against the sklearn fixture, and bad input (exit status,
// a one-line error naming row and column, no output file).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gp_test_util.hpp"
#include "peic/gp/csv.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"

using namespace peic::gp;
using namespace peic::gp::testing;
namespace fs = std::filesystem;

namespace {

#ifdef PEIC_GP_EXE
const std::string kExe = PEIC_GP_EXE;
#else
const std::string kExe;
#endif

struct CliRun {
  int status;
  std::string out, err;
};

class GpCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (kExe.empty()) GTEST_SKIP() << "peic_gp is not built (PEIC_BUILD_APPS=OFF)";
    dir_ = fs::temp_directory_path() / ("peic_gp_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  CliRun run(const std::string& args) {
    const std::string o = (dir_ / "stdout").string(), e = (dir_ / "stderr").string();
    const int rc = std::system((kExe + " " + args + " > " + o + " 2> " + e).c_str());
    CliRun r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(o), slurp(e)};
    return r;
  }
  static std::string slurp(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  fs::path dir_;
};

}  // namespace

TEST_F(GpCli, HelpAndUsageErrors) {
  CliRun r = run("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("peic_gp train"), std::string::npos);
  EXPECT_EQ(run("train --help").status, 0);
  r = run("train --data x.csv --bogus 1");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown option --bogus"), std::string::npos);
  EXPECT_EQ(run("").status, 2);
  EXPECT_EQ(run("frobnicate").status, 2);
  r = run("train --data x.csv --x a --y b --out m.gpm --no-optimize");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--hyper"), std::string::npos);
}

TEST_F(GpCli, TrainPredictInfo) {
  const std::string train = data_dir() + "sk2d_train.csv", query = data_dir() + "sk2d_query.csv";
  CliRun r = run("train --data " + train + " --x q,qd --y ha,hu --out " + path("m.gpm") + " --restarts 2");
  ASSERT_EQ(r.status, 0) << r.err;
  r = run("info --model " + path("m.gpm"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\"outputs\""), std::string::npos);
  EXPECT_NE(r.out.find("\"name\": \"ha\""), std::string::npos);
  EXPECT_NE(r.out.find("\"lengthscales\""), std::string::npos);
  EXPECT_NE(r.out.find("\"signal_var\""), std::string::npos);
  EXPECT_NE(r.out.find("\"noise_var\""), std::string::npos);
  EXPECT_NE(r.out.find("\"log_marginal_likelihood\""), std::string::npos);
  EXPECT_NE(r.out.find("\"n_train\": 60"), std::string::npos);
  EXPECT_NE(r.out.find("\"n_basis\": 60"), std::string::npos);
  EXPECT_NE(r.out.find("\"sparse\": \"none\""), std::string::npos);
  const YAML::Node info = YAML::Load(r.out);  // valid JSON
  EXPECT_EQ(info["outputs"].size(), 2u);
  r = run("predict --model " + path("m.gpm") + " --data " + query + " --out " + path("p.csv"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_csv_header(path("p.csv")), (std::vector<std::string>{"ha_mean", "ha_var", "hu_mean", "hu_var"}));
  const Eigen::MatrixXd P = read_csv_columns(path("p.csv"), {"ha_mean", "ha_var", "hu_mean", "hu_var"});
  const Eigen::MatrixXd Q = read_csv_columns(query, {"q", "qd"});
  ASSERT_EQ(P.rows(), Q.rows());
  const GpModel m = load_model(path("m.gpm"));
  GpWorkspace ws(m);
  Eigen::VectorXd mean(2), var(2);
  for (Eigen::Index k = 0; k < Q.rows(); ++k) {
    predict(m, ws, Q.row(k).transpose(), mean, var);
    EXPECT_DOUBLE_EQ(P(k, 0), mean[0]);
    EXPECT_DOUBLE_EQ(P(k, 3), var[1]);
  }
  for (const char* s : {"sod", "vfe"}) {
    r = run("train --data " + train + " --x q,qd --y ha --out " + path("s.gpm") + " --sparse " + s +
            " --basis 20 --restarts 1");
    ASSERT_EQ(r.status, 0) << r.err;
    r = run("info --model " + path("s.gpm"));
    EXPECT_NE(r.out.find("\"n_basis\": 20"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(std::string("\"sparse\": \"") + s + "\""), std::string::npos);
  }
}

TEST_F(GpCli, FixedHyperparametersReproduceSklearn) {
  const auto sk = read_sklearn("sk3d");
  std::ostringstream js;
  js.precision(17);
  js << "{\"outputs\": [{\"name\": \"f\", \"lengthscales\": [" << sk[0].hyper.lengthscales[0] << ", "
     << sk[0].hyper.lengthscales[1] << ", " << sk[0].hyper.lengthscales[2] << "], \"signal_var\": "
     << sk[0].hyper.signal_var << ", \"noise_var\": " << sk[0].hyper.noise_var << "}]}";
  write("hyper.json", js.str());
  CliRun r = run("train --data " + data_dir() + "sk3d_train.csv --x a,b,c --y f --out " + path("m.gpm") + " --hyper " +
              path("hyper.json") + " --no-optimize");
  ASSERT_EQ(r.status, 0) << r.err;
  r = run("predict --model " + path("m.gpm") + " --data " + data_dir() + "sk3d_query.csv --out " + path("p.csv"));
  ASSERT_EQ(r.status, 0) << r.err;
  const Eigen::MatrixXd P = read_csv_columns(path("p.csv"), {"f_mean", "f_var"});
  for (Eigen::Index k = 0; k < P.rows(); ++k) {
    EXPECT_NEAR(P(k, 0), sk[0].mean[k], 1e-8 * std::abs(sk[0].mean[k]));
    EXPECT_NEAR(P(k, 1), sk[0].var[k], 1e-8 * std::abs(sk[0].var[k]));
  }
  r = run("info --model " + path("m.gpm"));
  const YAML::Node info = YAML::Load(r.out);
  EXPECT_NEAR(info["outputs"][0]["signal_var"].as<double>(), sk[0].hyper.signal_var, 1e-12);
  EXPECT_NEAR(info["outputs"][0]["log_marginal_likelihood"].as<double>(), sk[0].lml, 1e-8 * std::abs(sk[0].lml));
  // normalization is optional and undone in what info reports
  r = run("train --data " + data_dir() + "sk3d_train.csv --x a,b,c --y f --out " + path("n.gpm") + " --hyper " +
          path("hyper.json") + " --no-optimize --normalize both");
  ASSERT_EQ(r.status, 0) << r.err;
  const YAML::Node ni = YAML::Load(run("info --model " + path("n.gpm")).out);
  EXPECT_NEAR(ni["outputs"][0]["lengthscales"][1].as<double>(), sk[0].hyper.lengthscales[1],
              1e-12 * sk[0].hyper.lengthscales[1]);
  EXPECT_NEAR(ni["outputs"][0]["noise_var"].as<double>(), sk[0].hyper.noise_var, 1e-12 * sk[0].hyper.noise_var);
}

TEST_F(GpCli, BadCsvIsRefusedWithoutOutput) {
  struct Bad {
    std::string text, expect, extra;
  };
  const std::vector<Bad> cases = {
      {"a,b,y\n1,2,3\n4,5,6\n", "no column 'c'", "--x a,c"},
      {"a,b,y\n1,2,3\n4,x5,6\n", "row 3, column 2 ('b'): non-numeric", ""},
      {"a,b,y\n1,2,3\n4,5,nan\n", "row 3, column 3 ('y')", ""},
      {"a,b,y\n1,2,3\n4,inf,6\n", "row 3, column 2 ('b')", ""},
      {"a,b,y\n1,2,3\n4,5\n", "row 3: 2 fields", ""},
      {"a,b,y\n1,2,3\n4,5,6\n7,8,9\n", "fewer than the 5 basis points", "--sparse vfe --basis 5"},
  };
  for (const Bad& b : cases) {
    write("bad.csv", b.text);
    const std::string x = b.extra.find("--x") != std::string::npos ? "" : "--x a,b ";
    const CliRun r = run("train --data " + path("bad.csv") + " " + x + "--y y --out " + path("m.gpm") + " " + b.extra);
    EXPECT_NE(r.status, 0) << b.text;
    EXPECT_NE(r.err.find(b.expect), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one-line error: " << r.err;
    EXPECT_FALSE(fs::exists(path("m.gpm"))) << "output written for: " << b.text;
  }
  // predict: bad query and bad model, no output file
  ASSERT_EQ(run("train --data " + data_dir() + "sk2d_train.csv --x q,qd --y ha --out " + path("m.gpm") +
                " --restarts 1").status, 0);
  write("q.csv", "q,qd\n1,2\n3,oops\n");
  CliRun r = run("predict --model " + path("m.gpm") + " --data " + path("q.csv") + " --out " + path("p.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("row 3, column 2 ('qd')"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("p.csv")));
  write("junk.gpm", "not a model");
  r = run("predict --model " + path("junk.gpm") + " --data " + data_dir() + "sk2d_query.csv --out " + path("p.csv"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("not a peic GP model file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(path("p.csv")));
  r = run("info --model " + path("missing.gpm"));
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("cannot open"), std::string::npos);
}
