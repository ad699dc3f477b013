// The regressor of eq. (5)/(19): layouts, parameter order, and the structured Y a and Y^T sigma
// against the dense Y for every structure and DOF count.
// skyreach-test: sanitize (also run under ASan + UBSan: san_test_regressor, tests/cpp/CMakeLists.txt)
#include <random>
#include <string>

#include <skyreach/regressor.hpp>

#include "check.hpp"

using namespace skyreach;

namespace {

template <int N>
void check_layout(Eigen::Index n, Structure k, Structure c, Structure m, bool friction, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Regressor<double, Dynamic, Dynamic> reg;
  const RegressorLayout layout{k, c, m, friction};
  CHECK(reg.configure(n, layout).ok());
  const Eigen::Index p = reg.parameters();
  CHECK_EQ(p, static_cast<Eigen::Index>(parameter_count(static_cast<int>(n), k, c, m, friction)));
  RegressorSignals<double, Dynamic> s;
  s.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    s.displacement(i) = uni(rng);
    s.relative_velocity(i) = uni(rng);
    s.mass_signal(i) = uni(rng);
    s.friction_signal(i) = uni(rng) > 0 ? 1.0 : -1.0;
  }
  Eigen::MatrixXd Y(n, p);
  reg.dense(s, Y);
  Eigen::VectorXd a = Eigen::VectorXd::NullaryExpr(p, [&]() { return uni(rng); });
  Eigen::VectorXd sigma = Eigen::VectorXd::NullaryExpr(n, [&]() { return uni(rng); });
  Eigen::VectorXd ya(n), yts(p);
  reg.apply(s, a, ya);
  reg.transpose_apply(s, sigma, yts);
  CHECK_NEAR((ya - Y * a).cwiseAbs().maxCoeff(), 0.0, 1e-14);
  CHECK_NEAR((yts - Y.transpose() * sigma).cwiseAbs().maxCoeff(), 0.0, 1e-14);

  // Y a equals K d + C d' + M q_m + F sgn for the matrices packed from a: build random matrices of
  // the layout's structure, pack them, and compare.
  auto structured = [&](Structure st) {
    Eigen::MatrixXd A = Eigen::MatrixXd::NullaryExpr(n, n, [&]() { return uni(rng); });
    if (st == Structure::Symmetric) A = (A + A.transpose()).eval();
    if (st == Structure::Diagonal) A = Eigen::MatrixXd(A.diagonal().asDiagonal());
    return A;
  };
  const Eigen::MatrixXd K = structured(k), C = structured(c), M = structured(m);
  const Eigen::VectorXd F = Eigen::VectorXd::NullaryExpr(n, [&]() { return uni(rng) + 1.0; });
  Eigen::VectorXd packed(p);
  reg.pack(K, C, M, F, packed);
  reg.apply(s, packed, ya);
  Eigen::VectorXd expect = K * s.displacement + C * s.relative_velocity + M * s.mass_signal;
  if (friction) expect += F.cwiseProduct(s.friction_signal);
  CHECK_NEAR((ya - expect).cwiseAbs().maxCoeff(), 0.0, 1e-13);
}

}  // namespace

int main() {
  // SDOF is exactly eq. (18)-(19): a = [k, c, m, f], Y = [d, d', -kbar s/(s + cbar) d, sgn(d')].
  {
    Regressor<double, 1, 4> reg;
    CHECK(reg.configure(1, RegressorLayout{}).ok());
    RegressorSignals<double, 1> s;
    s.resize(1);
    s.displacement(0) = 2.0;
    s.relative_velocity(0) = 3.0;
    s.mass_signal(0) = 5.0;
    s.friction_signal(0) = -1.0;
    Eigen::Matrix<double, 1, 4> Y = Eigen::Matrix<double, 1, 4>::Zero();
    reg.dense(s, Y);
    CHECK_EQ(Y(0, 0), 2.0);
    CHECK_EQ(Y(0, 1), 3.0);
    CHECK_EQ(Y(0, 2), 5.0);
    CHECK_EQ(Y(0, 3), -1.0);
    const char* expected[] = {"k", "c", "m", "f"};
    for (int j = 0; j < 4; ++j) {
      char buf[16];
      reg.parameter_name(j, buf, sizeof buf);
      CHECK_EQ(std::string(buf), std::string(expected[j]));
    }
    // Friction column switchable: three parameters, [k, c, m].
    Regressor<double, 1, 3> nofric;
    CHECK(nofric.configure(1, RegressorLayout{Structure::Diagonal, Structure::Diagonal, Structure::Diagonal, false})
              .ok());
    // A fixed parameter count that does not match the layout is refused at configuration.
    Regressor<double, 1, 3> wrong;
    CHECK(wrong.configure(1, RegressorLayout{}).code == ConfigCode::SizeMismatch);
  }
  // Multi-DOF names and counts.
  {
    Regressor<double, Dynamic, Dynamic> reg;
    CHECK(reg.configure(3, RegressorLayout{Structure::Symmetric, Structure::Diagonal, Structure::Full, true}).ok());
    CHECK_EQ(reg.parameters(), Eigen::Index{6 + 3 + 9 + 3});
    char buf[16];
    reg.parameter_name(1, buf, sizeof buf);
    CHECK_EQ(std::string(buf), std::string("K[0,1]"));
    reg.parameter_name(6, buf, sizeof buf);
    CHECK_EQ(std::string(buf), std::string("C[0,0]"));
    reg.parameter_name(20, buf, sizeof buf);
    CHECK_EQ(std::string(buf), std::string("F[2,2]"));
  }
  // One gain per block, for any layout: K symmetric (6), C diagonal (3), M full (9), F (3).
  {
    const RegressorLayout layout{Structure::Symmetric, Structure::Diagonal, Structure::Full, true};
    Eigen::VectorXd g(21);
    block_gains(3, layout, {1.0, 2.0, 3.0, 4.0}, g);
    CHECK(g.segment(0, 6).isConstant(1.0));
    CHECK(g.segment(6, 3).isConstant(2.0));
    CHECK(g.segment(9, 9).isConstant(3.0));
    CHECK(g.segment(18, 3).isConstant(4.0));
  }
  static_assert(parameter_count(6, Structure::Symmetric, Structure::Symmetric, Structure::Symmetric, true) == 69,
                "6-DOF symmetric: 3 x 21 + 6");
  std::mt19937 rng(11);
  const Structure all[] = {Structure::Diagonal, Structure::Symmetric, Structure::Full};
  for (Eigen::Index n = 1; n <= 4; ++n)
    for (Structure k : all)
      for (Structure c : all)
        for (Structure m : all)
          for (bool fr : {true, false}) check_layout<Dynamic>(n, k, c, m, fr, rng);
  return check_summary("regressor");
}
