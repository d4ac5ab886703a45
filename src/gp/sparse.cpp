// Sparse GPs: greedy subset selection and the VFE collapsed bound (Titsias 2009).
#include "peic/gp/sparse.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <cmath>
#include <limits>

#include "peic/core/error.hpp"
#include "peic/gp/exact.hpp"

namespace peic::gp {

Eigen::MatrixXd select_rows(const Eigen::MatrixXd& X, const std::vector<int>& idx) {
  Eigen::MatrixXd R(static_cast<Eigen::Index>(idx.size()), X.cols());
  for (std::size_t k = 0; k < idx.size(); ++k) R.row(static_cast<Eigen::Index>(k)) = X.row(idx[k]);
  return R;
}

Eigen::VectorXd select_rows(const Eigen::VectorXd& y, const std::vector<int>& idx) {
  Eigen::VectorXd r(static_cast<Eigen::Index>(idx.size()));
  for (std::size_t k = 0; k < idx.size(); ++k) r[static_cast<Eigen::Index>(k)] = y[idx[k]];
  return r;
}

std::vector<int> greedy_variance_selection(const Eigen::MatrixXd& X, const ChannelHyper& h, int M) {
  const Eigen::Index N = X.rows(), nx = X.cols();
  if (M > N) M = static_cast<int>(N);
  const double sf2 = h.signal_var;
  const Eigen::VectorXd off = X.colwise().mean().transpose();
  const Eigen::MatrixXd U = scale_inputs(X, off, sqrt_w(h));
  Eigen::VectorXd d = Eigen::VectorXd::Constant(N, sf2);  // residual variance (pivoted Cholesky of K_se)
  Eigen::MatrixXd L(N, M);
  Eigen::VectorXd kc(N);
  std::vector<int> idx;
  idx.reserve(M);
  for (int k = 0; k < M; ++k) {
    Eigen::Index p = 0;
    const double dmax = d.maxCoeff(&p);
    if (!(dmax > 1e-10 * sf2)) break;
    idx.push_back(static_cast<int>(p));
    kc.array() = (U.col(0).array() - U(p, 0)).square();
    for (Eigen::Index i = 1; i < nx; ++i) kc.array() += (U.col(i).array() - U(p, i)).square();
    kc.array() = sf2 * (-0.5 * kc.array()).exp();
    if (k > 0) kc.noalias() -= L.leftCols(k) * L.row(p).head(k).transpose();
    L.col(k) = kc / std::sqrt(dmax);
    d.array() -= L.col(k).array().square();
    d[p] = -std::numeric_limits<double>::infinity();
  }
  return idx;
}

namespace {

struct VfeParts {
  Eigen::MatrixXd Linv;   // L_mm^-1
  Eigen::MatrixXd C;      // A A^T, A = L^-1 K_mn  (= L^-1 S L^-T, S = K_mn K_nm)
  Eigen::MatrixXd Binv;   // (I + C / s2)^-1
  Eigen::VectorXd b;      // K_mn y
  double logdetB = 0, jitter = 0;
};

void vfe_parts(const Eigen::MatrixXd& Kmn, const Eigen::MatrixXd& Kmm_se, const Eigen::VectorXd& y, double sf2,
               double s2, VfeParts& P) {
  const Eigen::Index M = Kmm_se.rows();
  Eigen::LLT<Eigen::MatrixXd> lu;
  P.jitter = robust_cholesky(Kmm_se, lu, sf2);
  P.Linv = lu.matrixL().solve(Eigen::MatrixXd::Identity(M, M));
  P.Linv.triangularView<Eigen::StrictlyUpper>().setZero();
  // C as a Gram matrix A A^T: positive semi-definite in floating point too
  Eigen::MatrixXd A = Kmn;
  lu.matrixL().solveInPlace(A);
  P.C = Eigen::MatrixXd::Zero(M, M);
  P.C.selfadjointView<Eigen::Lower>().rankUpdate(A);
  P.C.triangularView<Eigen::StrictlyUpper>() = P.C.transpose();
  P.b.noalias() = Kmn * y;
  Eigen::MatrixXd B = P.C / s2;
  B.diagonal().array() += 1.0;
  Eigen::LLT<Eigen::MatrixXd> lb(B);
  if (lb.info() != Eigen::Success)
    throw Error("GP (VFE): I + C / noise is not positive definite (noise variance " + std::to_string(s2) +
                " too small against the signal? use a larger noise variance or normalize the targets)");
  P.logdetB = 2.0 * lb.matrixLLT().diagonal().array().log().sum();
  P.Binv = lb.solve(Eigen::MatrixXd::Identity(M, M));
}

}  // namespace

double vfe_bound(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z, const ChannelHyper& h,
                 Eigen::VectorXd* grad, double* jitter_out) {
  const Eigen::Index N = X.rows(), M = Z.rows(), nx = X.cols();
  const double sf2 = h.signal_var, s2 = h.noise_var;
  const Eigen::VectorXd off = X.colwise().mean().transpose();
  const Eigen::VectorXd sw = sqrt_w(h);
  const Eigen::MatrixXd Ux = scale_inputs(X, off, sw);
  const Eigen::MatrixXd Uz = scale_inputs(Z, off, sw);
  const Eigen::MatrixXd Kmn = se_cross(Uz, Ux, sf2);  // M x N
  const Eigen::MatrixXd Kmm = se_cross(Uz, Uz, sf2);
  VfeParts P;
  vfe_parts(Kmn, Kmm, y, sf2, s2, P);
  if (jitter_out) *jitter_out = P.jitter;
  const Eigen::VectorXd Lb = P.Linv * P.b;
  const Eigen::VectorXd w = P.Binv * Lb;            // L^T P^-1 b
  const Eigen::VectorXd v = P.Linv.transpose() * w;  // P^-1 b
  const double yy = y.squaredNorm(), bv = P.b.dot(v), trC = P.C.trace();
  const double Nd = static_cast<double>(N);
  const double F = -0.5 * Nd * std::log(2.0 * M_PI) - 0.5 * P.logdetB - 0.5 * Nd * std::log(s2) - 0.5 * yy / s2 +
                   0.5 * bv / (s2 * s2) - 0.5 * Nd * sf2 / s2 + 0.5 * trC / s2;
  if (grad) {
    // I - B^-1 = B^-1 C / s2 (accurate when C is small)
    const Eigen::MatrixXd ImB = P.Binv * P.C / s2;
    // G_S = dF/dS, G_K = dF/dK_mm, both L^-T [..] L^-1 with a well-scaled middle.
    Eigen::MatrixXd midS = 0.5 * ImB / s2 - (0.5 / (s2 * s2 * s2)) * w * w.transpose();
    Eigen::MatrixXd midK = -0.5 * ImB * P.C / s2 - (0.5 / (s2 * s2)) * w * w.transpose();
    midS = 0.5 * (midS + midS.transpose()).eval();
    midK = 0.5 * (midK + midK.transpose()).eval();
    const Eigen::MatrixXd GS = P.Linv.transpose() * midS * P.Linv;
    const Eigen::MatrixXd GK = P.Linv.transpose() * midK * P.Linv;
    // dF/dK_mn = 2 G_S K_mn + v y^T / s2^2, contracted with dK_mn
    Eigen::MatrixXd H(M, N);
    H.noalias() = 2.0 * GS * Kmn;
    H.noalias() += (v / (s2 * s2)) * y.transpose();
    H.array() *= Kmn.array();
    const Eigen::VectorXd colsum = H.colwise().sum().transpose();
    const Eigen::VectorXd rowsum = H.rowwise().sum();
    const Eigen::MatrixXd HU = H * Ux;  // M x nx
    const Eigen::MatrixXd HK = GK.cwiseProduct(Kmm);
    const Eigen::VectorXd rsK = HK.rowwise().sum();
    const Eigen::MatrixXd HKU = HK * Uz;
    grad->resize(nx + 2);
    for (Eigen::Index i = 0; i < nx; ++i) {
      const auto ux = Ux.col(i).array();
      const auto uz = Uz.col(i).array();
      (*grad)[i] = ux.square().matrix().dot(colsum) + uz.square().matrix().dot(rowsum) -
                   2.0 * Uz.col(i).dot(HU.col(i)) +
                   2.0 * (uz.square().matrix().dot(rsK) - Uz.col(i).dot(HKU.col(i)));
    }
    (*grad)[nx] = H.sum() + HK.sum() - 0.5 * Nd * sf2 / s2;
    const double trPinvS = (P.Binv.cwiseProduct(P.C)).sum();  // tr(P^-1 S) = tr(B^-1 C)
    const double vSv = (Kmn.transpose() * v).squaredNorm();
    const double dF_ds2 = 0.5 * trPinvS / (s2 * s2) - 0.5 * Nd / s2 + 0.5 * yy / (s2 * s2) - bv / (s2 * s2 * s2) +
                          0.5 * vSv / (s2 * s2 * s2 * s2) + 0.5 * Nd * sf2 / (s2 * s2) - 0.5 * trC / (s2 * s2);
    (*grad)[nx + 1] = s2 * dF_ds2;
  }
  return F;
}

GpChannel build_vfe_channel(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::MatrixXd& Z,
                            const ChannelHyper& h, const Eigen::VectorXd& x_offset) {
  const double sf2 = h.signal_var, s2 = h.noise_var;
  const Eigen::Index M = Z.rows();
  GpChannel ch;
  ch.hyper = h;
  ch.sqrt_w = sqrt_w(h);
  ch.basis = scale_inputs(Z, x_offset, ch.sqrt_w);
  const Eigen::MatrixXd Ux = scale_inputs(X, x_offset, ch.sqrt_w);
  const Eigen::MatrixXd Kmn = se_cross(ch.basis, Ux, sf2);
  const Eigen::MatrixXd Kmm = se_cross(ch.basis, ch.basis, sf2);
  VfeParts P;
  vfe_parts(Kmn, Kmm, y, sf2, s2, P);
  ch.jitter = P.jitter;
  const Eigen::VectorXd w = P.Binv * (P.Linv * P.b);
  ch.alpha = (sf2 / s2) * (P.Linv.transpose() * w);  // sf2 s2^-1 P^-1 K_mn y
  // K_mm^-1 - P^-1 = L^-T (I - B^-1) L^-1 = G^T G,  G = diag(sqrt(c / (s2 + c))) V^T L^-1, C = V diag(c) V^T;
  // then the lower-triangular F with F^T F = G^T G from a QL factorization of G (QR of G reversed).
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P.C);
  const Eigen::VectorXd c = es.eigenvalues().cwiseMax(0.0);
  const Eigen::VectorXd d = (c.array() / (s2 + c.array())).sqrt();
  const Eigen::MatrixXd G = sf2 * (d.asDiagonal() * es.eigenvectors().transpose() * P.Linv);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(G.reverse());
  Eigen::MatrixXd R = qr.matrixQR().triangularView<Eigen::Upper>();
  ch.var_factor = R.reverse();  // lower triangular
  (void)M;
  ch.log_marginal_likelihood = vfe_bound(X, y, Z, h, nullptr, nullptr);
  return ch;
}

}  // namespace peic::gp
