// GpModel consistency checks.
#include "peic/gp/gp_model.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include "peic/core/error.hpp"

namespace peic::gp {

const char* to_string(SparseMethod m) {
  switch (m) {
    case SparseMethod::kNone: return "none";
    case SparseMethod::kSoD: return "sod";
    case SparseMethod::kVfe: return "vfe";
  }
  return "unknown";
}

SparseMethod sparse_method_from_string(const std::string& s) {
  if (s == "none") return SparseMethod::kNone;
  if (s == "sod") return SparseMethod::kSoD;
  if (s == "vfe") return SparseMethod::kVfe;
  throw Error("unknown sparse method '" + s + "' (expected none, sod or vfe)");
}

namespace {
bool finite(const Eigen::MatrixXd& m) { return m.allFinite(); }

/// F's lower triangle as GpChannel::var_panels: for each panel of kVarPanel columns j.., the
/// blocks of kVarPanel rows i >= j, each column-major; zeros above the diagonal and beyond M.
Eigen::VectorXd var_panels(const Eigen::MatrixXd& F) {
  constexpr int P = kVarPanel;
  const int M = static_cast<int>(F.rows()), Mp = padded_basis(M), nb = Mp / P;
  Eigen::VectorXd out(static_cast<Eigen::Index>(nb) * (nb + 1) / 2 * P * P);
  Eigen::Index n = 0;
  for (int j = 0; j < Mp; j += P)
    for (int i = j; i < Mp; i += P)
      for (int k = j; k < j + P; ++k)
        for (int r = i; r < i + P; ++r) out[n++] = (r < M && k < M && r >= k) ? F(r, k) : 0.0;
  return out;
}
}  // namespace

GpModel::GpModel(GpModelMeta meta, std::vector<GpChannel> channels)
    : meta_(std::move(meta)), channels_(std::move(channels)) {
  const int nx = static_cast<int>(meta_.x_offset.size());
  if (nx < 1 || nx > kMaxInputDim)
    throw Error("GP model: input dimension " + std::to_string(nx) + " outside 1.." + std::to_string(kMaxInputDim));
  if (channels_.empty()) throw Error("GP model: no output channel");
  if (static_cast<int>(meta_.input_names.size()) != nx)
    throw Error("GP model: " + std::to_string(meta_.input_names.size()) + " input names for " + std::to_string(nx) +
                " inputs");
  if (meta_.output_names.size() != channels_.size())
    throw Error("GP model: " + std::to_string(meta_.output_names.size()) + " output names for " +
                std::to_string(channels_.size()) + " channels");
  if (meta_.x_scale.size() == 0) meta_.x_scale = Eigen::VectorXd::Ones(nx);
  if (meta_.x_scale.size() != nx || !finite(meta_.x_scale) || !finite(meta_.x_offset))
    throw Error("GP model: bad input offset / scale");
  std::set<std::string> names(meta_.input_names.begin(), meta_.input_names.end());
  if (static_cast<int>(names.size()) != nx) throw Error("GP model: duplicate input name");
  max_basis_ = 0;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const GpChannel& ch = channels_[c];
    const std::string where = "GP model, channel '" + ch.name + "': ";
    const Eigen::Index M = ch.alpha.size();
    if (ch.name != meta_.output_names[c]) throw Error(where + "name differs from output name");
    if (M < 1) throw Error(where + "no basis point");
    if (ch.hyper.lengthscales.size() != nx || ch.sqrt_w.size() != nx || ch.basis.rows() != M ||
        ch.basis.cols() != nx || ch.var_factor.rows() != M || ch.var_factor.cols() != M)
      throw Error(where + "inconsistent sizes");
    if (!finite(ch.hyper.lengthscales) || !(ch.hyper.lengthscales.array() > 0).all() ||
        !(std::isfinite(ch.hyper.signal_var) && ch.hyper.signal_var > 0) ||
        !(std::isfinite(ch.hyper.noise_var) && ch.hyper.noise_var >= 0))
      throw Error(where + "hyperparameters must be finite and positive");
    if (!finite(ch.sqrt_w) || !finite(ch.basis) || !finite(ch.alpha) || !finite(ch.var_factor) ||
        !std::isfinite(ch.prior_mean) || !std::isfinite(ch.jitter))
      throw Error(where + "non-finite model data");
    max_basis_ = std::max(max_basis_, static_cast<int>(M));
    channels_[c].var_panels = var_panels(ch.var_factor);
  }
}

}  // namespace peic::gp
