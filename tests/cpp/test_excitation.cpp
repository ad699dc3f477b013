// The eq. (14) Gram matrix (analysis/excitation.hpp) of constructed signals with known column
// angles, for 1- and 2-DOF layouts. Its agreement with a numpy sum is tested in
// tests/python/test_analysis*.py; the rest of the offline analysis is scipy's (skyreach.analysis).
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>

#include <skyreach/analysis/excitation.hpp>
#include <skyreach/skyhook_target.hpp>

#include "check.hpp"

using namespace skyreach;
using namespace skyreach::analysis;

namespace {

const double two_pi = 2.0 * pi;

void gram_of_constructed_signals() {
  const double fs = 10000.0, f = 10.0, w = two_pi * f, phi = pi / 6.0;
  const SkyhookTarget target = SkyhookTarget::from_hz(1.2, 0.7);
  const double kbar = target.kbar(), cbar = target.cbar(), lead = std::atan(cbar / w);
  const double gain = kbar * w / std::hypot(w, cbar);
  const Eigen::Index N = 60000;  // 6 s
  Eigen::MatrixXd d(N, 1), dd(N, 1), m(N, 1), fr(N, 1);
  for (Eigen::Index k = 0; k < N; ++k) {
    const double t = static_cast<double>(k) / fs;
    d(k) = std::sin(w * t);
    dd(k) = std::sin(w * t + phi);
    m(k) = -gain * std::sin(w * t + lead);
    fr(k) = std::cos(w * t + 0.1) >= 0.0 ? 1.0 : -1.0;
  }
  const RegressorLayout layout{};  // SDOF: a = [k, c, m, f]
  GramWindows g;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 1.0, 2.0, 0, g).ok());
  CHECK_EQ(g.gram.size(), 2u);  // [1, 3) and [3, 5); [5, 7) does not fit in 6 s
  CHECK(g.parameter_names == std::vector<std::string>({"k", "c", "m", "f"}));
  const Eigen::MatrixXd& G = g.gram[0];
  CHECK_REL(G(0, 0), 1.0, 1e-12);  // integral of sin^2 over 2 s
  CHECK_REL(G(3, 3), 2.0, 1e-15);  // sgn^2 = 1 over 2 s, as the paper's G_44 = 2.0
  CHECK_REL(G(0, 1), std::cos(phi), 1e-12);
  CHECK_REL(G(0, 2), -gain * std::cos(lead), 1e-12);
  CHECK_NEAR((G - G.transpose()).cwiseAbs().maxCoeff(), 0.0, 0.0);
  CHECK_NEAR(g.angle_deg[0](0, 1), 30.0, 1e-9);
  CHECK_NEAR(g.angle_deg[0](0, 2), lead * 180.0 / pi, 1e-9);
  CHECK(std::abs(lead * 180.0 / pi - 9.537) < 1e-3);
  CHECK_NEAR(g.angle_deg[0](1, 0), 30.0, 1e-9);
  CHECK_NEAR(g.angle_deg[0](2, 2), 0.0, 0.0);
  CHECK_NEAR(g.correlation[0](0, 1), std::cos(phi), 1e-12);
  // The singular values are G's eigenvalues. Three columns at one frequency span only {sin, cos}, so
  // G has rank 3: one singular value is zero up to rounding and the condition number is beyond 1e12,
  // the paper's "singular values 2.0, 8.64e-8, 7.18e-8, and 0".
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
  for (int i = 0; i < 3; ++i)
    CHECK_NEAR(g.singular_values(0, i), eig.eigenvalues()(3 - i), 1e-12 * eig.eigenvalues()(3));
  CHECK(g.singular_values(0, 3) < 1e-12 * g.singular_values(0, 0));
  CHECK(g.condition_number(0) > 1e12);
  CHECK(g.correlation_condition_number(0) > 1e12);
  // A zero column makes its angles and the correlation NaN; a second frequency makes G regular.
  RegressorLayout no_m{};
  const Eigen::MatrixXd zero_m = Eigen::MatrixXd::Zero(N, 1);
  CHECK(excitation_gram({d, dd, zero_m, fr}, no_m, fs, 1.0, 2.0, 1, g).ok());
  CHECK(std::isnan(g.angle_deg[0](0, 2)) && std::isnan(g.correlation_condition_number(0)));  // zero column
  GramWindows kcf;
  Eigen::MatrixXd m2(N, 1);  // a mass column at 20 Hz: a fourth independent direction
  for (Eigen::Index k = 0; k < N; ++k) m2(k) = std::sin(2.0 * w * static_cast<double>(k) / fs);
  CHECK(excitation_gram({d, dd, m2, fr}, no_m, fs, 1.0, 2.0, 1, kcf).ok());
  const Eigen::MatrixXd& H = kcf.gram[0];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eh(H);
  CHECK(eh.eigenvalues()(0) > 1e-3);
  CHECK_REL(kcf.condition_number(0), eh.eigenvalues()(3) / eh.eigenvalues()(0), 1e-9);
  // Exactly collinear columns (m = -kbar d): angle 0 up to acos's conditioning at 1 (sqrt(2 eps) rad),
  // and a singular G (condition number beyond 1e12).
  const Eigen::MatrixXd m_collinear = -kbar * d;
  CHECK(excitation_gram({d, dd, m_collinear, fr}, layout, fs, 1.0, 2.0, 1, g).ok());
  CHECK_NEAR(g.angle_deg[0](0, 2), 0.0, 1e-5);
  CHECK(g.correlation_condition_number(0) > 1e12);
  // Consecutive windows partition the record: their Grams add up to the Gram of the union.
  GramWindows two, one;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.5, 2.5, 2, two).ok());
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.5, 5.0, 1, one).ok());
  CHECK(((two.gram[0] + two.gram[1]) - one.gram[0]).cwiseAbs().maxCoeff() <= 1e-12 * one.gram[0].cwiseAbs().maxCoeff());
  CHECK_NEAR(two.t_last(1), 5.5, 1e-15);
  // Friction off: three parameters, the friction record is not needed.
  RegressorLayout no_f{};
  no_f.friction = false;
  CHECK(excitation_gram({d, dd, m, Eigen::MatrixXd()}, no_f, fs, 0.0, 2.0, 3, g).ok());
  CHECK_EQ(g.gram[0].rows(), 3);
  // Errors name the argument.
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 1.0, 2.0, 3, g).field, "count") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 7.0, 2.0, 1, g).field, "start") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, fr}, layout, fs, 0.0, -2.0, 1, g).field, "window") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd.topRows(10), m, fr}, layout, fs, 0.0, 1.0, 1, g).field,
                    "relative_velocity") == 0);
  CHECK(std::strcmp(excitation_gram({d, dd, m, Eigen::MatrixXd()}, layout, fs, 0.0, 1.0, 1, g).field,
                    "friction_signal") == 0);
}

// Multi-DOF columns follow Regressor::dense(): diagonal K has one DOF per column (K0 and K1 are
// orthogonal), a symmetric K's off-diagonal column is [d1; d0].
void gram_of_two_dof_layouts() {
  const double fs = 1000.0;
  const Eigen::Index N = 4000;
  Eigen::MatrixXd d(N, 2), dd(N, 2), m(N, 2), fr(N, 2);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (Eigen::Index k = 0; k < N; ++k)
    for (Eigen::Index i = 0; i < 2; ++i) d(k, i) = g(rng), dd(k, i) = g(rng), m(k, i) = g(rng), fr(k, i) = g(rng);
  GramWindows diag, sym;
  CHECK(excitation_gram({d, dd, m, fr}, RegressorLayout{}, fs, 0.0, 4.0, 1, diag).ok());
  const Eigen::MatrixXd& G = diag.gram[0];
  CHECK_EQ(G.rows(), 8);
  CHECK_REL(G(0, 0), d.col(0).squaredNorm() / fs, 1e-12);
  CHECK_NEAR(G(0, 1), 0.0, 0.0);
  CHECK_REL(G(0, 2), d.col(0).dot(dd.col(0)) / fs, 1e-12);
  RegressorLayout layout{};
  layout.stiffness = Structure::Symmetric;
  CHECK(excitation_gram({d, dd, m, fr}, layout, fs, 0.0, 4.0, 1, sym).ok());
  CHECK_EQ(sym.gram[0].rows(), 9);
  CHECK(sym.parameter_names[1] == "K[0,1]");
  CHECK_REL(sym.gram[0](1, 1), (d.col(0).squaredNorm() + d.col(1).squaredNorm()) / fs, 1e-12);
  CHECK_REL(sym.gram[0](0, 1), d.col(0).dot(d.col(1)) / fs, 1e-12);
}

// y = y_ref + A e^{-(t - t_e)/tau} after t_e: settled when A e^{-(t - t_e)/tau} <= h, at the first sample
// at or after t_e + tau ln(A/h).

}  // namespace

int main() {
  gram_of_constructed_signals();
  gram_of_two_dof_layouts();
  return check_summary("test_excitation");
}
