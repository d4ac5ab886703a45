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
#include "peic/dynamics/nominal_models.hpp"
#include "peic/dynamics/physical_model.hpp"
#include "peic/experiment/closed_loop.hpp"
#include "peic/experiment/config.hpp"
#include "peic/experiment/learning.hpp"
#include "peic/gp/export_header.hpp"
#include "peic/gp/hyper_json.hpp"
#include "peic/gp/model_file.hpp"
#include "peic/gp/predict.hpp"
#include "peic/gp/train.hpp"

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
  m.attr("__version__") = PEIC_VERSION;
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
      .def("info_json", &gp::model_info_json, "What peic_gp info prints (JSON text).")
      .def_property_readonly("input_dim", &gp::GpModel::input_dim)
      .def_property_readonly("num_outputs", &gp::GpModel::num_outputs)
      .def_property_readonly("input_names", &gp::GpModel::input_names)
      .def_property_readonly("output_names", &gp::GpModel::output_names)
      .def_property_readonly("hyper", &hyper_list, "Per output: name, lengthscales, signal_var, noise_var.")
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

  m.def("run_closed_loop", &run_closed_loop, py::arg("config"), py::kw_only(), py::arg("gp_model") = "",
        py::arg("plant_model") = "", py::arg("duration") = py::none(), py::arg("bem_time_budget_ms") = py::none(),
        py::arg("repo") = "",
        "The in-process closed loop of an experiment file, as peic_closed_loop runs it: a dict of\n"
        "arrays sampled at the control rate (t, q, qd, qdd: true state; q_meas, qd_meas: what the\n"
        "controller saw; qa_ref, qe, u, var, qdd_cmd, bem_ok, saturated) and the run's outcome.");
  m.def("learn", &learn, py::arg("config"), py::kw_only(), py::arg("out") = "", py::arg("seed") = 1,
        py::arg("duration") = py::none(), py::arg("repo") = "", py::arg("verbose") = false,
        "The learning pipeline of peic_learn for an experiment file with an excitation section:\n"
        "collect, Savitzky-Golay targets, fit, held-out validation. Returns the GpModel (and writes\n"
        "it to out); raises peic.Error when validation refuses the fit.");
}
