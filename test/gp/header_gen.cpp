// Build-time helper for gp_header_export_check: trains a model on a committed
// fixture (sk2d, both outputs), saves it and exports it as a C++ header.
//   gp_header_gen <model.gpm> <header.hpp>
#include <cstdio>
#include <exception>

#include "peic/gp/csv.hpp"
#include "peic/gp/export_header.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/train.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: gp_header_gen <model.gpm> <header.hpp>\n");
    return 2;
  }
  try {
    using namespace peic::gp;
    const std::string csv = std::string(PEIC_SOURCE_DIR) + "/test/data/gp/sk2d_train.csv";
    const Eigen::MatrixXd X = read_csv_columns(csv, {"q", "qd"});
    const Eigen::MatrixXd Y = read_csv_columns(csv, {"ha", "hu"});
    FitOptions o;
    o.restarts = 2;
    o.normalize_targets = true;  // exercise the prior mean too
    o.input_names = {"q", "qd"};
    o.output_names = {"ha", "hu"};
    const GpModel m = fit(X, Y, o);
    save_model(m, argv[1]);
    export_header(m, argv[2], "peic_test::fixture_model");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gp_header_gen: %s\n", e.what());
    return 1;
  }
}
