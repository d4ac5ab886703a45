// peic's Python bindings (pybind11): the compiled module peic._peic, re-exported by
// python/peic/__init__.py. GP fit / load / save / predict / export-header, the
// dynamics D(q), H(q, qd) of URDF and nominal models, a controller built from an
// experiment file with step() on numpy arrays, the learning pipeline and the
// in-process closed loop. Arrays come in as Eigen::Ref (no copy of a float64
// C-contiguous array) and go out as NumPy arrays that own the Eigen result (moved,
// not copied); peic::Error and peic::FileError become peic.Error and peic.FileError
// with peic's messages; long calls release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "peic/control/config.hpp"
#include "peic/control/controller_stack.hpp"
#include "peic/core/error.hpp"
#include "peic/core/robot.hpp"
#include "peic/core/run_settings.hpp"
#include "peic/core/version.hpp"
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/experiment/config.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/sim/robot.hpp"
#include "peic/gp/export_header.hpp"
#include "peic/gp/hyper_json.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"
#include "peic/sim/plant_setup.hpp"

#include <yaml-cpp/yaml.h>

namespace py = pybind11;
using namespace peic;

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstRowsRef = Eigen::Ref<const RowMatrix>;
using ConstVecRef = Eigen::Ref<const Eigen::VectorXd>;

std::string shape(Eigen::Index r, Eigen::Index c) { return "(" + std::to_string(r) + ", " + std::to_string(c) + ")"; }

void need_size(const ConstVecRef& v, int n, const char* what) {
  if (v.size() != n)
    throw py::value_error(std::string(what) + ": expected " + std::to_string(n) + " entries, got " +
                          std::to_string(v.size()));
}

/// A built-in robot name or a robot file.
RobotDescription describe(const std::string& robot) {
  return is_robot_file(robot) ? load_robot_file(robot) : robot_description(robot);
}

// ---- GP -------------------------------------------------------------------------------------

gp::SparseMethod sparse_method(const std::string& s) { return gp::sparse_method_from_string(s); }

gp::ChannelHyper hyper_from_dict(const py::dict& d, int nx, int output) {
  const std::string where = "hyper[" + std::to_string(output) + "]";
  for (const char* k : {"lengthscales", "signal_var", "noise_var"})
    if (!d.contains(k)) throw py::value_error(where + ": missing '" + k + "'");
  gp::ChannelHyper h;
  h.lengthscales = d["lengthscales"].cast<Eigen::VectorXd>();
  h.signal_var = d["signal_var"].cast<double>();
  h.noise_var = d["noise_var"].cast<double>();
  if (h.lengthscales.size() != nx)
    throw py::value_error(where + ": " + std::to_string(h.lengthscales.size()) + " lengthscales for " +
                          std::to_string(nx) + " inputs");
  return h;
}

gp::GpModel fit(const ConstRowsRef& X, const ConstRowsRef& Y, const std::string& sparse, int basis, int restarts,
                const py::object& hyper, bool optimize, const std::string& normalize, std::uint64_t seed,
                int max_iter, int hyperopt_subset, std::vector<std::string> input_names,
                std::vector<std::string> output_names, const std::optional<RowMatrix>& inducing, bool verbose) {
  if (X.rows() != Y.rows())
    throw py::value_error("fit: X has " + std::to_string(X.rows()) + " rows, Y " + std::to_string(Y.rows()));
  if (X.rows() == 0 || X.cols() == 0 || Y.cols() == 0) throw py::value_error("fit: X and Y need rows and columns");
  if (normalize != "none" && normalize != "inputs" && normalize != "targets" && normalize != "both")
    throw py::value_error("fit: normalize must be none, inputs, targets or both, got '" + normalize + "'");
  gp::FitOptions opt;
  opt.sparse = sparse_method(sparse);
  opt.num_basis = basis;
  opt.restarts = restarts;
  opt.optimize = optimize;
  opt.normalize_inputs = normalize == "inputs" || normalize == "both";
  opt.normalize_targets = normalize == "targets" || normalize == "both";
  opt.seed = seed;
  opt.max_iterations = max_iter;
  opt.hyperopt_subset = hyperopt_subset;
  opt.input_names = std::move(input_names);
  opt.output_names = std::move(output_names);
  const int nx = static_cast<int>(X.cols()), ny = static_cast<int>(Y.cols());
  if (!hyper.is_none()) {  // a list of dicts (one per output) or a hyper.json path
    if (py::isinstance<py::str>(hyper)) {
      const std::string path = hyper.cast<std::string>();
      const std::vector<gp::NamedHyper> hs = gp::read_hyper_json(path);
      if (static_cast<int>(hs.size()) != ny)
        throw FileError(path, std::to_string(hs.size()) + " outputs for " + std::to_string(ny) + " target columns");
      for (const auto& h : hs) {
        if (h.hyper.lengthscales.size() != nx)
          throw FileError(path, "output '" + h.name + "': " + std::to_string(h.hyper.lengthscales.size()) +
                                    " lengthscales for " + std::to_string(nx) + " inputs");
        opt.initial_hyper.push_back(h.hyper);
      }
    } else {
      const py::list l = hyper.cast<py::list>();
      if (static_cast<int>(l.size()) != ny)
        throw py::value_error("fit: hyper has " + std::to_string(l.size()) + " entries for " + std::to_string(ny) +
                              " outputs");
      for (int c = 0; c < ny; ++c) opt.initial_hyper.push_back(hyper_from_dict(l[c].cast<py::dict>(), nx, c));
    }
  }
  if (!optimize && opt.initial_hyper.empty()) throw py::value_error("fit: optimize=False needs hyper");
  if (inducing) {
    if (opt.sparse != gp::SparseMethod::kVfe) throw py::value_error("fit: inducing needs sparse='vfe'");
    if (inducing->cols() != nx)
      throw py::value_error("fit: inducing has shape " + shape(inducing->rows(), inducing->cols()) + ", X has " +
                            std::to_string(nx) + " columns");
    opt.inducing = *inducing;  // fit() takes M from its rows
  } else if (opt.sparse != gp::SparseMethod::kNone && X.rows() < basis)
    throw py::value_error("fit: " + std::to_string(X.rows()) + " rows, fewer than the " + std::to_string(basis) +
                          " basis points");
  if (verbose) opt.log = [](const std::string& s) { std::cerr << "peic.gp.fit: " << s << "\n"; };
  const Eigen::MatrixXd Xm = X, Ym = Y;
  py::gil_scoped_release release;
  return gp::fit(Xm, Ym, opt);
}

py::tuple predict(const gp::GpModel& model, const ConstRowsRef& X) {
  if (X.cols() != model.input_dim())
    throw py::value_error("predict: X has shape " + shape(X.rows(), X.cols()) + ", the model takes " +
                          std::to_string(model.input_dim()) + " inputs per row");
  const int ny = model.num_outputs();
  RowMatrix mean(X.rows(), ny), var(X.rows(), ny);
  {
    py::gil_scoped_release release;
    gp::GpWorkspace ws(model);
    Eigen::VectorXd x(model.input_dim()), m(ny), v(ny);
    for (Eigen::Index r = 0; r < X.rows(); ++r) {
      x = X.row(r).transpose();
      gp::predict(model, ws, x, m, v);
      mean.row(r) = m.transpose();
      var.row(r) = v.transpose();
    }
  }
  return py::make_tuple(std::move(mean), std::move(var));
}

/// The posterior covariance of each output between the rows of X: cov(x, x') = sf2 k(x, x') -
/// (F e_x) . (F e_x'), the cross term of the latent variance sf2 - |F e|^2 (eq. (14); F, e as in
/// gp_model.hpp, for exact, SoD and VFE models alike). Returns (mean, cov), cov of shape
/// (outputs, rows, rows).
py::tuple predict_cov(const gp::GpModel& model, const ConstRowsRef& X) {
  if (X.cols() != model.input_dim())
    throw py::value_error("predict_cov: X has shape " + shape(X.rows(), X.cols()) + ", the model takes " +
                          std::to_string(model.input_dim()) + " inputs per row");
  const int ny = model.num_outputs();
  const Eigen::Index R = X.rows();
  RowMatrix mean(R, ny);
  py::array_t<double> cov({static_cast<py::ssize_t>(ny), static_cast<py::ssize_t>(R), static_cast<py::ssize_t>(R)});
  auto c = cov.mutable_unchecked<3>();
  {
    py::gil_scoped_release release;
    gp::GpWorkspace ws(model);
    Eigen::VectorXd m(ny), v(ny);
    for (Eigen::Index r = 0; r < R; ++r) {
      gp::predict(model, ws, X.row(r).transpose(), m, v);
      mean.row(r) = m.transpose();
    }
    for (int ch = 0; ch < ny; ++ch) {
      const gp::GpChannel& g = model.channel(ch);
      const int M = g.num_basis();
      RowMatrix U(R, model.input_dim());  // u = sqrt(W) (x - x_offset)
      RowMatrix G(R, M);                  // rows F e_x
      for (Eigen::Index r = 0; r < R; ++r) {
        U.row(r) = (X.row(r) - model.x_offset().transpose()).cwiseProduct(g.sqrt_w.transpose());
        const Eigen::VectorXd e =
            (-0.5 * (g.basis.rowwise() - U.row(r)).rowwise().squaredNorm().array()).exp().matrix();
        G.row(r) = (g.var_factor.triangularView<Eigen::Lower>() * e).transpose();
      }
      for (Eigen::Index i = 0; i < R; ++i)
        for (Eigen::Index j = 0; j <= i; ++j) {
          const double k = g.hyper.signal_var * std::exp(-0.5 * (U.row(i) - U.row(j)).squaredNorm());
          c(ch, i, j) = c(ch, j, i) = k - G.row(i).dot(G.row(j));
        }
    }
  }
  return py::make_tuple(std::move(mean), cov);
}

py::list hyper_list(const gp::GpModel& model) {
  py::list l;
  for (int c = 0; c < model.num_outputs(); ++c) {
    py::dict d;
    d["name"] = model.output_names()[c];
    d["lengthscales"] = model.hyper(c).lengthscales;
    d["signal_var"] = model.hyper(c).signal_var;
    d["noise_var"] = model.hyper(c).noise_var;
    l.append(d);
  }
  return l;
}

// ---- control ---------------------------------------------------------------------------------

/// A controller built from an experiment file's controller part, with its models.
class Controller {
 public:
  Controller(const std::string& config, const std::string& gp_model, std::optional<double> bem_time_budget_ms,
             const std::string& repo) {
    setup_ = control::load_controller_setup(config);
    if (!gp_model.empty()) setup_.gp_model = cli::absolute(gp_model);
    if (bem_time_budget_ms) {
      if (!(*bem_time_budget_ms >= 0)) throw py::value_error("bem_time_budget_ms must be >= 0 (0: no time limit)");
      setup_.bem.time_budget_s = *bem_time_budget_ms * 1e-3;
    }
    stack_ = control::make_controller(setup_, cli::data_root(repo));
    const int N = stack_.model->dof();
    reading_.q.setZero(N);
    reading_.qd.setZero(N);
  }
  int n() const { return stack_.model->num_actuated(); }
  int m() const { return stack_.model->num_unactuated(); }
  /// u from the sensors at time t (model coordinates); the step itself allocates nothing.
  Eigen::VectorXd step(double t, const ConstVecRef& q, const ConstVecRef& qd) {
    const int N = n() + m();
    need_size(q, N, "q");
    need_size(qd, N, "qd");
    reading_.t = t;
    for (int i = 0; i < N; ++i) {
      reading_.q[i] = q[i];
      reading_.qd[i] = qd[i];
    }
    stack_.controller->step(reading_, t, out_);
    return Eigen::VectorXd(out_.u);
  }
  void reset() { stack_.controller->reset(); }
  const control::BalanceController& controller() const { return *stack_.controller; }
  const DynamicsModel& model() const { return *stack_.model; }
  const control::Command& last() const { return out_; }
  const control::ControllerSetup& setup() const { return setup_; }

 private:
  control::ControllerSetup setup_;
  control::ControllerStack stack_;
  control::SensorReading reading_;
  control::Command out_;
};

// ---- the plant ---------------------------------------------------------------------------------

/// What the plant gives after reset() or a step(): the sensor reading (what a controller may see)
/// and the true state (evaluation only), model coordinates.
struct Observation {
  double t = 0.0;
  Eigen::VectorXd q, qd;                  ///< encoders and velocity estimates, q = J^-1 theta
  Eigen::VectorXd q_true, qd_true, qdd_true;
  bool failed = false;                    ///< lost balance or left the joint range
  std::string fail_reason;
};

/// The plant side of an experiment file (or of a robot file at a given rate): the MuJoCo plant
/// and its sensors, stepped one control period at a time exactly as run_closed_loop steps them
/// (zero-order hold of u over the period's physics substeps, then a sensor sample).
/// (PyPlant: the Python class peic.Plant; peic::Plant is the C++ plant interface behind it.)
class PyPlant {
 public:
  PyPlant(const std::string& file, const std::string& plant_model, std::optional<double> rate_hz,
        const std::string& repo_arg)
      : setup_(plant_setup(file, rate_hz)),
        plant_(sim::make_plant(with_model(setup_, plant_model), cli::data_root(repo_arg))),
        sensors_(setup_.sensors),
        robot_(plant_, sensors_),
        opt_(options(setup_)),
        rs_(robot_, opt_, "peic.Plant") {
    reset();
  }
  const Observation& reset() {
    rs_.start(robot_, opt_);
    k_ = 0;
    obs_.failed = false;
    obs_.fail_reason.clear();
    return observe();
  }
  const Observation& step(const ConstVecRef& u) {
    need_size(u, rs_.n, "u");
    const Eigen::VectorXd uu = u;
    sim::step_period(plant_, rs_.substeps, [&](int) -> const Eigen::VectorXd& { return uu; });
    ++k_;
    return observe();
  }
  const Observation& last() const { return obs_; }
  const sim::PlantSetup& setup() const { return setup_; }
  const experiment::RunSetup& run_setup() const { return rs_; }
  const sim::MujocoPlant& plant() const { return plant_; }

 private:
  static sim::PlantSetup plant_setup(const std::string& file, std::optional<double> rate_hz) {
    YAML::Node doc;
    try {
      doc = YAML::LoadFile(file);
    } catch (const YAML::Exception& e) {
      throw FileError(file, e.what());
    }
    if (!doc.IsMap() || !doc["joints"]) {  // an experiment file (load_plant_setup says what is wrong)
      if (rate_hz) throw py::value_error("rate_hz: an experiment file gives its rate (rate_hz is for a robot file)");
      return sim::load_plant_setup(file);
    }
    if (!rate_hz || !(*rate_hz > 0)) throw py::value_error("rate_hz: a robot file needs the control rate, > 0");
    sim::PlantSetup p;  // a robot file: its MJCF, encoders, velocity filter and limits
    p.run.path = file;
    p.run.name = file;
    p.run.robot = file;
    p.run.description = load_robot_file(file);
    const RobotDescription& d = p.run.description;
    p.run.n = d.num_actuated;
    p.run.m = d.dof() - d.num_actuated;
    p.run.rate_hz = *rate_hz;
    if (d.balance_loss_limit > 0) p.run.balance_loss_limit = d.balance_loss_limit;
    p.run.input_limits = d.input_limits;
    p.mjcf = d.mjcf;
    p.sensors.resolution = d.encoder_resolution;
    if (d.velocity_cutoff_hz > 0) p.sensors.velocity_cutoff_hz = d.velocity_cutoff_hz;
    p.sensors.dt = 1.0 / *rate_hz;
    return p;
  }
  static sim::PlantSetup with_model(sim::PlantSetup p, const std::string& plant_model) {
    if (!plant_model.empty()) p.mjcf = cli::absolute(plant_model);
    return p;
  }
  static experiment::RunOptions options(const sim::PlantSetup& p) {  // as experiment::run_options
    experiment::RunOptions opt;
    opt.duration_s = p.run.duration_s;
    opt.rate_hz = p.run.rate_hz;
    opt.balance_loss_limit = p.run.balance_loss_limit;
    if (!p.initial_q.empty()) opt.q0 = Eigen::Map<const Eigen::VectorXd>(p.initial_q.data(), p.initial_q.size());
    opt.joint_from_model = p.run.description.joint_from_model;
    return opt;
  }
  const Observation& observe() {
    // time stamps as run_closed_loop and the plant process give them (integer microseconds)
    obs_.t = static_cast<double>(k_ * std::llround(rs_.T * 1e6)) * 1e-6;
    const Eigen::VectorXd th = plant_.q();
    Eigen::VectorXd thm, thdm;
    sensors_.sample(th, thm, thdm);
    obs_.q = rs_.to_model(thm);
    obs_.qd = rs_.to_model(thdm);
    obs_.q_true = rs_.to_model(th);
    obs_.qd_true = rs_.to_model(plant_.qd());
    obs_.qdd_true = rs_.to_model(plant_.qdd());
    const std::string why = sim::divergence(plant_, rs_.model_from_joint, opt_.balance_loss_limit);
    if (!why.empty() && !obs_.failed) {  // the first failure is kept
      obs_.failed = true;
      obs_.fail_reason = why;
    }
    return obs_;
  }

  sim::PlantSetup setup_;
  sim::MujocoPlant plant_;
  sim::SensorModel sensors_;
  sim::MujocoRobot robot_;  // the two behind peic::Plant, for RunSetup
  experiment::RunOptions opt_;
  experiment::RunSetup rs_;
  long long k_ = 0;
  Observation obs_;
};

// ---- the in-process closed loop -------------------------------------------------------------

py::dict run_log_dict(const experiment::RunLog& log) {
  py::dict d;
  const int K = log.steps;
  auto rows = [K](const Eigen::MatrixXd& M) { return RowMatrix(M.topRows(K)); };
  d["t"] = Eigen::VectorXd(log.t.head(K));
  d["q"] = rows(log.q_true);
  d["qd"] = rows(log.qd_true);
  d["qdd"] = rows(log.qdd_true);
  d["q_meas"] = rows(log.q_meas);
  d["qd_meas"] = rows(log.qd_meas);
  d["qa_ref"] = rows(log.qa_ref);
  d["qe"] = rows(log.qe);
  d["u"] = rows(log.u);
  d["var"] = rows(log.var);
  d["qdd_cmd"] = rows(log.qdd_cmd);
  d["excitation"] = rows(log.excitation);  // the excitation applied (after a back-off), 0 without one
  d["bem_ok"] = Eigen::VectorXi(log.bem_ok.head(K));
  d["saturated"] = Eigen::VectorXi(log.saturated.head(K));
  d["n"] = log.n;
  d["m"] = log.m;
  d["failed"] = log.failed;
  d["fail_time"] = log.failed ? py::object(py::float_(log.fail_time)) : py::object(py::none());
  d["fail_reason"] = log.fail_reason;
  d["bem_failures"] = log.bem_failures;
  d["bem_timeouts"] = log.bem_timeouts;
  d["saturations"] = log.saturations;
  return d;
}

py::dict run_closed_loop(const std::string& config, const std::string& gp_model, const std::string& plant_model,
                         std::optional<double> duration, std::optional<double> bem_time_budget_ms,
                         const std::string& repo_arg) {
  const std::string repo = cli::data_root(repo_arg);
  ExperimentConfig cfg = load_experiment_config(config);
  if (!gp_model.empty()) cfg.controller.gp_model = cli::absolute(gp_model);
  if (!plant_model.empty()) cfg.plant.mjcf = cli::absolute(plant_model);
  if (bem_time_budget_ms) {
    if (!(*bem_time_budget_ms >= 0)) throw py::value_error("bem_time_budget_ms must be >= 0 (0: no time limit)");
    cfg.controller.bem.time_budget_s = *bem_time_budget_ms * 1e-3;
  }
  experiment::RunLog log;
  {
    py::gil_scoped_release release;
    auto stack = control::make_controller(cfg.controller, repo);
    sim::MujocoPlant plant = sim::make_plant(cfg.plant, repo);
    sim::SensorModel sensors(cfg.plant.sensors);
    experiment::RunOptions opt = experiment::run_options(cfg);
    if (duration) {
      if (!(*duration > 0)) throw py::value_error("duration must be > 0 s");
      opt.duration_s = *duration;
    }
    log = experiment::run_closed_loop(plant, sensors, *stack.controller, opt);
  }
  py::dict d = run_log_dict(log);
  d["name"] = cfg.run().name;
  d["rate_hz"] = cfg.run().rate_hz;
  return d;
}

gp::GpModel learn(const std::string& config, const std::string& out, std::uint64_t seed,
                  std::optional<double> duration, const std::string& repo_arg, bool verbose) {
  const std::string repo = cli::data_root(repo_arg);
  const ExperimentConfig cfg = load_experiment_config(config);
  experiment::LearnOptions opt;
  opt.seed = seed;
  if (duration) opt.duration_s = *duration;
  if (verbose) opt.log = [](const std::string& s) { std::cerr << "peic.learn: " << s << "\n"; };
  gp::GpModel model;
  {
    py::gil_scoped_release release;
    model = experiment::learn(cfg, repo, opt).model;
  }
  if (!out.empty()) gp::save_model(model, out);
  return model;
}

}  // namespace

PYBIND11_MODULE(_peic, m) {
  m.doc() = "peic: GP-enhanced EIC/PEIC control of underactuated balance robots (Han & Yi)";
  m.attr("__version__") = peic::version();
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<FileError> file_error(m, "FileError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileError& e) {
      file_error(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });

  // GP
  py::class_<gp::GpModel>(m, "GpModel", "A GP model of the residual H^e (eq. (14)): one channel per output.")
      .def_static("load", &gp::load_model, py::arg("path"), "Reads a .gpm file (peic_gp train, peic_learn).")
      .def("save", [](const gp::GpModel& g, const std::string& path) { gp::save_model(g, path); }, py::arg("path"),
           "Writes the model (.gpm), atomically.")
      .def("predict", &predict, py::arg("X"),
           "Mean and latent variance (without the noise variance) of each output at each row of X:\n"
           "two arrays of shape (rows, outputs), as peic_gp predict writes them.")
      .def("export_header",
           [](const gp::GpModel& g, const std::string& path, const std::string& ns) { gp::export_header(g, path, ns); },
           py::arg("path"), py::arg("namespace") = "peic_gp_model",
           "Writes the model as a C++ header of constexpr arrays (peic/gp/static_model.hpp).")
      .def("info_json", [](const gp::GpModel& g) { return gp::model_info_json(g); }, "What peic_gp info prints (JSON text).")
      .def_property_readonly("input_dim", &gp::GpModel::input_dim)
      .def_property_readonly("num_outputs", &gp::GpModel::num_outputs)
      .def_property_readonly("input_names", &gp::GpModel::input_names)
      .def_property_readonly("output_names", &gp::GpModel::output_names)
      .def_property_readonly("hyper", &hyper_list, "Per output: name, lengthscales, signal_var, noise_var.")
      .def("predict_cov", &predict_cov, py::arg("X"),
           "Mean (rows, outputs) and the latent posterior covariance between the rows of X of each\n"
           "output, shape (outputs, rows, rows).")
      .def_property_readonly("log_marginal_likelihood",
                             [](const gp::GpModel& g) {
                               std::vector<double> l;
                               for (const auto& c : g.channels()) l.push_back(c.log_marginal_likelihood);
                               return l;
                             },
                             "Per output: the log marginal likelihood of the fit (exact, SoD subset) or VFE's bound.")
      .def_property_readonly("sparse", [](const gp::GpModel& g) { return std::string(gp::to_string(g.sparse())); })
      .def_property_readonly("num_basis", [](const gp::GpModel& g) {
        std::vector<int> b;
        for (int c = 0; c < g.num_outputs(); ++c) b.push_back(g.num_basis(c));
        return b;
      })
      .def(py::pickle([](const gp::GpModel& g) { return py::bytes(gp::serialize_model(g)); },
                      [](const py::bytes& b) { return gp::deserialize_model(std::string(b), "a pickled GpModel"); }))
      .def("__repr__", [](const gp::GpModel& g) {
        return "<peic.GpModel " + std::to_string(g.input_dim()) + " inputs, " + std::to_string(g.num_outputs()) +
               " outputs>";
      });
  m.def("fit", &fit, py::arg("X"), py::arg("Y"), py::kw_only(), py::arg("sparse") = "none", py::arg("basis") = 256,
        py::arg("restarts") = 3, py::arg("hyper") = py::none(), py::arg("optimize") = true,
        py::arg("normalize") = "none", py::arg("seed") = 1, py::arg("max_iter") = 300,
        py::arg("hyperopt_subset") = 512, py::arg("input_names") = std::vector<std::string>{},
        py::arg("output_names") = std::vector<std::string>{}, py::arg("inducing") = py::none(),
        py::arg("verbose") = false,
        "Fits one GP per column of Y on the rows of X, with the options of peic_gp train:\n"
        "sparse none|sod|vfe, basis M, restarts, hyper (a list of {lengthscales, signal_var,\n"
        "noise_var} per output, or a hyper.json path: the start, or with optimize=False the\n"
        "hyperparameters), normalize none|inputs|targets|both, seed, max_iter, hyperopt_subset,\n"
        "inducing (vfe: M x inputs inducing points fitted elsewhere, e.g. by GPyTorch).");
  m.def("kernel_isa", [] { return std::string(gp::kernel_isa_name(gp::kernel_isa())); },
        "The GP query kernels in use: avx512, avx2 or portable (PEIC_GP_KERNELS chooses).");

  // dynamics
  py::class_<DynamicsModel>(m, "DynamicsModel", "D(q) qdd + H(q, qd) = B u, eq. (1)-(2), actuated coordinates first.")
      .def("mass",
           [](const DynamicsModel& d, const ConstVecRef& q) {
             need_size(q, d.dof(), "q");
             MatNd D;
             d.mass(VecNd(q), D);
             return Eigen::MatrixXd(D);
           },
           py::arg("q"), "The inertia matrix D(q).")
      .def("bias",
           [](const DynamicsModel& d, const ConstVecRef& q, const ConstVecRef& qd) {
             need_size(q, d.dof(), "q");
             need_size(qd, d.dof(), "qd");
             VecNd H;
             d.bias(VecNd(q), VecNd(qd), H);
             return Eigen::VectorXd(H);
           },
           py::arg("q"), py::arg("qd"), "H(q, qd) = C(q, qd) qd + G(q).")
      .def_property_readonly("dof", &DynamicsModel::dof)
      .def_property_readonly("num_actuated", &DynamicsModel::num_actuated)
      .def_property_readonly("num_unactuated", &DynamicsModel::num_unactuated)
      .def_property_readonly("name", &DynamicsModel::name);
  m.def("physical_model",
        [](const std::string& urdf, const std::string& robot) {
          return std::unique_ptr<DynamicsModel>(make_physical_model(describe(robot), urdf));
        },
        py::arg("urdf"), py::arg("robot"),
        "The rigid-body model of a URDF with the robot's drives and coordinate map;\n"
        "robot: a built-in name (furuta, leg) or a robot file.");
  m.def("nominal_model",
        [](const std::string& name, const std::string& robot) { return make_nominal_model(name, describe(robot)); },
        py::arg("name"), py::arg("robot"),
        "A nominal model by name: the paper's (n1, n2, leg) or one of a robot file's nominal_models.");

  // control
  py::class_<Controller>(m, "Controller",
                         "The controller of an experiment file (its controller part), with its models.")
      .def(py::init<const std::string&, const std::string&, std::optional<double>, const std::string&>(),
           py::arg("config"), py::kw_only(), py::arg("gp_model") = "", py::arg("bem_time_budget_ms") = py::none(),
           py::arg("repo") = "")
      .def("step", &Controller::step, py::arg("t"), py::arg("q"), py::arg("qd"),
           "u from the sensors at time t (model coordinates, what the robot's encoders give).")
      .def("reset", &Controller::reset, "Forget the run's state (BEM warm start, filters, counters).")
      .def_property_readonly("n", &Controller::n)
      .def_property_readonly("m", &Controller::m)
      .def_property_readonly("rate_hz", [](const Controller& c) { return c.setup().run.rate_hz; })
      .def_property_readonly("law", [](const Controller& c) { return std::string(peic::to_string(c.setup().law)); })
      .def_property_readonly("model", &Controller::model, py::return_value_policy::reference_internal,
                             "The controller's model (physical or nominal): D(q), H(q, qd).")
      .def_property_readonly("bem", [](const Controller& c) { return Eigen::VectorXd(c.controller().data().qe); },
                             "The BEM estimate qhat_u^e of the last step, eq. (20).")
      .def_property_readonly("bem_ok", [](const Controller& c) { return c.last().bem_ok; })
      .def_property_readonly("saturated", [](const Controller& c) { return c.last().saturated; })
      .def_property_readonly("u_unsaturated", [](const Controller& c) { return Eigen::VectorXd(c.last().u_unsaturated); })
      .def_property_readonly("variance", [](const Controller& c) { return Eigen::VectorXd(c.controller().data().var); },
                             "The GP variances of the last step (all channels; 0 without a GP).")
      .def_property_readonly("stats", [](const Controller& c) {
        const control::ControllerData& d = c.controller().data();
        py::dict s;
        s["steps"] = d.steps;
        s["bem_failures"] = d.bem_failures;
        s["bem_timeouts"] = d.bem_timeouts;
        s["saturations"] = d.saturations;
        s["gp_solve_failures"] = d.gp_solve_failures;
        return s;
      });

  py::class_<Observation>(m, "Observation",
                          "What the plant gives: the sensor reading t, q, qd (what a controller may see) and\n"
                          "the true state q_true, qd_true, qdd_true (evaluation only), model coordinates.")
      .def_readonly("t", &Observation::t)
      .def_readonly("q", &Observation::q)
      .def_readonly("qd", &Observation::qd)
      .def_readonly("q_true", &Observation::q_true)
      .def_readonly("qd_true", &Observation::qd_true)
      .def_readonly("qdd_true", &Observation::qdd_true)
      .def_readonly("failed", &Observation::failed, "lost balance or left the joint range (from then on)")
      .def_readonly("fail_reason", &Observation::fail_reason)
      .def("__repr__", [](const Observation& o) {
        return "<peic.Observation t=" + std::to_string(o.t) + (o.failed ? " failed: " + o.fail_reason : "") + ">";
      });
  py::class_<PyPlant>(m, "Plant",
                    "The MuJoCo plant of an experiment file (its plant part: MJCF, sensors, rate, initial\n"
                    "state) or of a robot file at rate_hz, stepped one control period at a time as\n"
                    "run_closed_loop and peic_plant --lockstep step it. A loop closed in Python::\n\n"
                    "    obs = plant.reset()\n"
                    "    while obs.t < 10:\n"
                    "        obs = plant.step(controller.step(obs.t, obs.q, obs.qd))")
      .def(py::init<const std::string&, const std::string&, std::optional<double>, const std::string&>(),
           py::arg("file"), py::kw_only(), py::arg("plant_model") = "", py::arg("rate_hz") = py::none(),
           py::arg("repo") = "")
      .def("reset", &PyPlant::reset, py::return_value_policy::copy,
           "Rest at the initial state, time 0; returns the first observation.")
      .def("step", &PyPlant::step, py::arg("u"), py::return_value_policy::copy,
           "Holds u (model units, n entries) over one control period; returns the observation after it.")
      .def_property_readonly("observation", &PyPlant::last, py::return_value_policy::copy)
      .def_property_readonly("n", [](const PyPlant& p) { return p.run_setup().n; })
      .def_property_readonly("m", [](const PyPlant& p) { return p.run_setup().m; })
      .def_property_readonly("rate_hz", [](const PyPlant& p) { return p.setup().run.rate_hz; })
      .def_property_readonly("duration_s", [](const PyPlant& p) { return p.setup().run.duration_s; },
                             "The experiment file's run duration (what run_closed_loop runs).")
      .def_property_readonly("substeps", [](const PyPlant& p) { return p.run_setup().substeps; })
      .def_property_readonly("timestep", [](const PyPlant& p) { return p.plant().timestep(); })
      .def_property_readonly("joints", [](const PyPlant& p) { return p.setup().run.description.joints; })
      .def_property_readonly("input_limits",
                             [](const PyPlant& p) {
                               std::vector<double> l;
                               for (int i = 0; i < p.plant().num_inputs(); ++i) l.push_back(p.plant().input_limit(i));
                               return l;
                             });

  m.def("run_closed_loop", &run_closed_loop, py::arg("config"), py::kw_only(), py::arg("gp_model") = "",
        py::arg("plant_model") = "", py::arg("duration") = py::none(), py::arg("bem_time_budget_ms") = py::none(),
        py::arg("repo") = "",
        "The in-process closed loop of an experiment file, as peic_closed_loop runs it: a dict of\n"
        "arrays sampled at the control rate (t, q, qd, qdd: true state; q_meas, qd_meas: what the\n"
        "controller saw; qa_ref, qe, u, var, qdd_cmd, bem_ok, saturated) and the run's outcome.");
  m.def("error_stats",
        [](const ConstVecRef& t, const ConstRowsRef& e, double t_from, double t_end) {
          if (t.size() != e.rows())
            throw py::value_error("error_stats: " + std::to_string(t.size()) + " times for e of shape " +
                                  shape(e.rows(), e.cols()));
          const experiment::AbsErrorStats s = experiment::abs_error_stats(t, e, t_from, t_end);
          py::dict d;
          d["mean"] = s.mean;
          d["std"] = s.std;
          d["max"] = s.max;
          d["samples"] = s.samples;
          return d;
        },
        py::arg("t"), py::arg("e"), py::kw_only(), py::arg("t_from") = 0.0,
        py::arg("t_end") = std::numeric_limits<double>::infinity(),
        "Table I's statistics of an error signal e (rows at times t): mean, std (of the population) and\n"
        "max of ``|e|`` per column over t_from <= t < t_end, and the number of samples; NaN where none.\n"
        "The C++ experiment::abs_error_stats, which peic_closed_loop uses too.");
  m.def("learn", &learn, py::arg("config"), py::kw_only(), py::arg("out") = "", py::arg("seed") = 1,
        py::arg("duration") = py::none(), py::arg("repo") = "", py::arg("verbose") = false,
        "The learning pipeline of peic_learn for an experiment file with an excitation section:\n"
        "collect, Savitzky-Golay targets, fit, held-out validation. Returns the GpModel (and writes\n"
        "it to out); raises peic.Error when validation refuses the fit.");
}
