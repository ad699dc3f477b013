// The core must build and run with -fno-exceptions -fno-rtti -Wall -Wextra -Werror (embedded
// targets): this TU includes every core header and drives fixed, dynamic and float controllers.
#include <skyreach/skyreach.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;

template <typename Ctl, typename Cfg>
void drive(const Cfg& cfg) {
  Ctl ctl;
  CHECK(ctl.configure(cfg).ok());
  const skyreach_test::InputStream in(20000, ctl.dofs(), cfg.sample_rate_hz);
  typename Ctl::DofVec d, g;
  fit_size(d, ctl.dofs(), 1);
  fit_size(g, ctl.dofs(), 1);
  ctl.engage();
  for (Eigen::Index k = 0; k < in.d.rows(); ++k) {
    d = in.d.row(k).transpose().template cast<typename Ctl::DofVec::Scalar>();
    g = in.g.row(k).transpose().template cast<typename Ctl::DofVec::Scalar>();
    ctl.step(d, g);
  }
  CHECK(ctl.output().allFinite());
  CHECK(ctl.estimates().allFinite());
  CHECK(ctl.status() == StepStatus::Ok || ctl.status() == StepStatus::Saturated);
}

int main() {
  drive<SdofController>(SdofConfig::paper());
  drive<SdofControllerF>(SdofConfig::paper());
  drive<DynamicController>(skyreach_test::make_config<Dynamic, Dynamic, Dynamic>(3, 4, Structure::Symmetric, true));
  // Errors are reported as values, not thrown.
  SdofConfig bad = SdofConfig::paper();
  bad.kd(0, 0) = -1.0;
  SdofController ctl;
  const ConfigStatus s = ctl.configure(bad);
  CHECK(s.code == ConfigCode::NotSymmetricPositiveDefinite);
  CHECK(ctl.step(Eigen::Matrix<double, 1, 1>::Zero(), Eigen::Matrix<double, 1, 1>::Zero()) == StepStatus::NotConfigured);
  return check_summary("controller_no_exceptions");
}
