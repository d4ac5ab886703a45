// hyper.json reading (through yaml-cpp: JSON is YAML) and model info JSON.
#include "peic/gp/hyper_json.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>

#include "peic/core/error.hpp"
#include "peic/gp/model_file.hpp"

namespace peic::gp {

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string quote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string array(const Eigen::VectorXd& v) {
  std::string o = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) o += (i ? ", " : "") + num(v[i]);
  return o + "]";
}

double number(const YAML::Node& n, const std::string& path, const std::string& where) {
  if (!n || !n.IsScalar()) throw FileError(path, where + ": missing or not a number");
  try {
    return n.as<double>();
  } catch (const YAML::Exception&) {
    throw FileError(path, where + ": not a number ('" + n.Scalar() + "')");
  }
}

}  // namespace

std::vector<NamedHyper> read_hyper_json(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw FileError(path, "cannot open hyperparameter file");
  } catch (const YAML::Exception& e) {
    throw FileError(path, std::string("not valid JSON: ") + e.what());
  }
  if (!root.IsMap() || !root["outputs"] || !root["outputs"].IsSequence())
    throw FileError(path, "expected {\"outputs\": [{\"name\", \"lengthscales\", \"signal_var\", \"noise_var\"}, ...]}");
  std::vector<NamedHyper> out;
  const YAML::Node outs = root["outputs"];
  for (std::size_t k = 0; k < outs.size(); ++k) {
    const YAML::Node o = outs[k];
    std::string where = "outputs[" + std::to_string(k) + "]";
    if (!o.IsMap()) throw FileError(path, where + ": not an object");
    NamedHyper nh;
    if (!o["name"] || !o["name"].IsScalar()) throw FileError(path, where + ": missing \"name\"");
    nh.name = o["name"].Scalar();
    where += " ('" + nh.name + "')";
    const YAML::Node ls = o["lengthscales"];
    if (!ls || !ls.IsSequence() || ls.size() == 0)
      throw FileError(path, where + ": \"lengthscales\" must be a non-empty array");
    nh.hyper.lengthscales.resize(static_cast<Eigen::Index>(ls.size()));
    for (std::size_t i = 0; i < ls.size(); ++i) {
      const double v = number(ls[i], path, where + ".lengthscales[" + std::to_string(i) + "]");
      if (!(v > 0) || !std::isfinite(v)) throw FileError(path, where + ": lengthscales must be > 0");
      nh.hyper.lengthscales[static_cast<Eigen::Index>(i)] = v;
    }
    nh.hyper.signal_var = number(o["signal_var"], path, where + ".signal_var");
    nh.hyper.noise_var = number(o["noise_var"], path, where + ".noise_var");
    if (!(nh.hyper.signal_var > 0) || !std::isfinite(nh.hyper.signal_var))
      throw FileError(path, where + ": signal_var must be > 0");
    if (!(nh.hyper.noise_var > 0) || !std::isfinite(nh.hyper.noise_var))
      throw FileError(path, where + ": noise_var must be > 0");
    out.push_back(std::move(nh));
  }
  return out;
}

std::string model_info_json(const GpModel& m) {
  std::string o = "{\n  \"format_version\": " + std::to_string(kModelFormatVersion) + ",\n  \"inputs\": [";
  for (int i = 0; i < m.input_dim(); ++i) o += (i ? ", " : "") + quote(m.input_names()[i]);
  o += "],\n  \"outputs\": [\n";
  for (int c = 0; c < m.num_outputs(); ++c) {
    const GpChannel& ch = m.channel(c);
    o += "    {\"name\": " + quote(ch.name) + ", \"lengthscales\": " + array(ch.hyper.lengthscales) +
         ", \"signal_var\": " + num(ch.hyper.signal_var) + ", \"noise_var\": " + num(ch.hyper.noise_var) +
         ", \"log_marginal_likelihood\": " + num(ch.log_marginal_likelihood) +
         ", \"prior_mean\": " + num(ch.prior_mean) + ", \"jitter\": " + num(ch.jitter) +
         ", \"n_basis\": " + std::to_string(ch.num_basis()) + "}" + (c + 1 < m.num_outputs() ? ",\n" : "\n");
  }
  o += "  ],\n  \"n_train\": " + std::to_string(m.n_train()) + ",\n  \"n_basis\": " + std::to_string(m.max_basis()) +
       ",\n  \"sparse\": " + quote(to_string(m.sparse())) + ",\n  \"normalize_inputs\": " +
       (m.meta().normalized_inputs ? "true" : "false") + ",\n  \"normalize_targets\": " +
       (m.meta().normalized_targets ? "true" : "false") + "\n}\n";
  return o;
}

std::string model_info_json(const LocalGpModel& m) {
  std::string o = "{\n  \"format_version\": " + std::to_string(kModelFormatVersion) +
                  ",\n  \"kind\": \"local\",\n  \"experts\": " + std::to_string(m.num_experts()) +
                  ",\n  \"active_experts\": " + std::to_string(m.active_experts()) +
                  ",\n  \"gate_scale\": " + array(m.gate_scale()) + ",\n  \"centers\": [";
  for (int k = 0; k < m.num_experts(); ++k) o += (k ? ", " : "") + array(m.centers().row(k).transpose());
  o += "],\n  \"expert_models\": [\n";
  for (int k = 0; k < m.num_experts(); ++k) {
    std::string e = model_info_json(m.expert(k));
    while (!e.empty() && e.back() == '\n') e.pop_back();
    o += e + (k + 1 < m.num_experts() ? ",\n" : "\n");
  }
  return o + "  ]\n}\n";
}

std::string hyper_json(const GpModel& m) {
  std::string o = "{\"outputs\": [\n";
  for (int c = 0; c < m.num_outputs(); ++c) {
    const GpChannel& ch = m.channel(c);
    o += "  {\"name\": " + quote(ch.name) + ", \"lengthscales\": " + array(ch.hyper.lengthscales) +
         ", \"signal_var\": " + num(ch.hyper.signal_var) + ", \"noise_var\": " + num(ch.hyper.noise_var) + "}" +
         (c + 1 < m.num_outputs() ? ",\n" : "\n");
  }
  return o + "]}\n";
}

}  // namespace peic::gp
