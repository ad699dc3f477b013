// The core must build and run with -fno-exceptions -fno-rtti -Wall -Wextra -Werror (embedded
// targets): this TU includes every core header and drives fixed, dynamic and float controllers, both
// the model-reaching and the model-reference one.
#include <cstring>

#include <skyreach/skyreach.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;

// reads_base_velocity: the controller is the model-reference one (step takes v0m too); the stream's
// geophone reading stands in for it.
template <typename Ctl, bool reads_base_velocity = false, typename Cfg>
void drive(const Cfg& cfg, double fs) {
  Ctl ctl;
  CHECK(ctl.configure(cfg).ok());
  const skyreach_test::InputStream in(20000, ctl.dofs(), fs);
  typename Ctl::DofVec d, g;
  fit_size(d, ctl.dofs(), 1);
  fit_size(g, ctl.dofs(), 1);
  ctl.engage();
  for (Eigen::Index k = 0; k < in.d.rows(); ++k) {
    d = in.d.row(k).transpose().template cast<typename Ctl::DofVec::Scalar>();
    g = in.g.row(k).transpose().template cast<typename Ctl::DofVec::Scalar>();
    if constexpr (reads_base_velocity)
      ctl.step(d, g, g);
    else
      ctl.step(d, g);
  }
  CHECK(ctl.output().allFinite());
  CHECK(ctl.estimates().allFinite());
  CHECK(ctl.status() == StepStatus::Ok || ctl.status() == StepStatus::Saturated);
}

int main() {
  drive<SdofController>(SdofConfig::paper(), 1e4);
  drive<SdofControllerF>(SdofConfig::paper(), 1e4);
  drive<DynamicController>(skyreach_test::make_config<Dynamic, Dynamic, Dynamic>(3, 4, Structure::Symmetric, true),
                           1e4);
  drive<SdofModelReferenceController, true>(SdofModelReferenceConfig::paper(), 1e4);
  drive<SdofModelReferenceControllerF, true>(SdofModelReferenceConfig::paper(), 1e4);
  {
    DynamicModelReferenceConfig mr = DynamicModelReferenceConfig::paper(3);
    mr.law = skyreach_test::make_config<Dynamic, Dynamic, Dynamic>(3, 4, Structure::Symmetric, true);
    drive<DynamicModelReferenceController, true>(mr, 1e4);
  }
  // Errors are reported as values, not thrown.
  SdofConfig bad = SdofConfig::paper();
  bad.kd(0, 0) = -1.0;
  SdofController ctl;
  const ConfigStatus s = ctl.configure(bad);
  CHECK(s.code == ConfigCode::NotSymmetricPositiveDefinite);
  CHECK(ctl.step(Eigen::Matrix<double, 1, 1>::Zero(), Eigen::Matrix<double, 1, 1>::Zero()) ==
        StepStatus::NotConfigured);
  SdofModelReferenceConfig bad_mr = SdofModelReferenceConfig::paper();
  bad_mr.tracking_bandwidth_hz(0) = -1.0;
  SdofModelReferenceController mr;
  CHECK(mr.configure(bad_mr).code == ConfigCode::NotPositive);
  bad_mr = SdofModelReferenceConfig::paper();
  bad_mr.law.kd(0, 0) = -1.0;
  const ConfigStatus s_mr = mr.configure(bad_mr);
  CHECK(s_mr.code == ConfigCode::NotSymmetricPositiveDefinite);
  CHECK(std::strcmp(s_mr.field, "law.kd") == 0);
  const Eigen::Matrix<double, 1, 1> zero = Eigen::Matrix<double, 1, 1>::Zero();
  CHECK(mr.step(zero, zero, zero) == StepStatus::NotConfigured);
  return check_summary("controller_no_exceptions");
}
