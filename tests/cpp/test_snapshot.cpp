// Snapshots and warm start (snapshot.hpp, issue 10 item 2):
//   - restore() into a fresh controller continues bit for bit (outputs, a-hat, sigma, statuses,
//     counters) for fixed SDOF double and float, Dynamic 3-DOF and the model-reference law, with the
//     robust options and the sensor-fault detectors on; a controller that was not restored does not;
//   - the state the visitors list is what snapshot_state_bytes() says, and the default capacity is
//     exact for fixed sizes;
//   - a snapshot of another configuration is refused naming the field, and one of another format
//     version, precision, law or size, or a corrupt one, is refused with the controller untouched;
//   - set_estimates() checks size, finiteness, precision and the projection set, and engaging from
//     restored estimates is bumpless: sigma-hat = 0 and the first output is B+ Y a-hat.
// skyreach-test: sanitize (also run under ASan + UBSan: san_test_snapshot; it copies state as bytes)
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <type_traits>

#include <skyreach/controller.hpp>
#include <skyreach/model_reference.hpp>
#include <skyreach/snapshot.hpp>

#include "check.hpp"
#include "controller_fixtures.hpp"

using namespace skyreach;
using skyreach_test::make_config;

namespace {

template <typename Ctl>
struct is_model_reference : std::false_type {};
template <typename S, int N, int R, int P>
struct is_model_reference<ModelReferenceController<S, N, R, P>> : std::true_type {};

template <typename Ctl>
using SnapshotOf = Snapshot<typename Ctl::DofVec::Scalar, Ctl::DofVec::RowsAtCompileTime,
                            Ctl::ActVec::RowsAtCompileTime, Ctl::ParamVec::RowsAtCompileTime>;

// The paper's configuration with every robust option and every sensor-fault detector on, so that
// their states are part of what must be restored.
template <int N, int R, int P>
ControllerConfig<N, R, P> robust(Eigen::Index n) {
  ControllerConfig<N, R, P> c = make_config<N, R, P>(n, n, Structure::Diagonal, false);
  const Eigen::Index p = c.initial_estimates.size();
  const Eigen::VectorXd half = 1e-3 * c.P.diagonal().cwiseSqrt();  // a-hat's range in the paper's units
  c.projection = Projection::Box;
  c.projection_min = -half;
  c.projection_max = half;
  c.nominal_estimates = Eigen::VectorXd::Zero(p);
  c.dead_zone = 1e-8;
  c.leakage = Leakage::Sigma;
  c.leakage_rate = 0.05;
  c.friction_boundary_layer = 1e-5;
  c.fault_output = FaultOutput::HoldLast;
  c.frozen_samples = 50;
  c.max_geophone_slew = Eigen::VectorXd::Constant(n, 5.0);
  c.disconnect_samples = 500;
  c.disconnect_geophone_range = 1e-12;
  c.disconnect_gap_range = 1e-3;
  return c;
}

template <int N, int R, int P>
ModelReferenceConfig<N, R, P> tracking(const ControllerConfig<N, R, P>& law) {
  ModelReferenceConfig<N, R, P> c;
  c.law = law;
  c.tracking_bandwidth_hz = Eigen::VectorXd::Constant(law.target_frequency_hz.size(), 10.0);
  return c;
}

// A 10 Hz base motion seen by the gap sensor and the geophone, with noise, one NaN sample and one
// geophone spike (the fault paths), per sample k.
struct Stream {
  Eigen::Index n;
  std::mt19937 rng{11};
  std::normal_distribution<double> noise{0.0, 1.0};
  void sample(long k, Eigen::VectorXd& d, Eigen::VectorXd& g, Eigen::VectorXd& v0) {
    const double w = 2.0 * pi * 10.0, t = static_cast<double>(k) * 1e-4;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double ph = 0.4 * static_cast<double>(i);
      d(i) = -5e-6 * std::sin(w * t + ph) + 2e-8 * noise(rng);
      g(i) = 4e-6 * std::cos(w * t + ph) + 3e-8 * noise(rng);
      v0(i) = 5e-6 * w * std::cos(w * t + ph);
    }
    if (k % 7001 == 3000) d(0) = std::numeric_limits<double>::quiet_NaN();
    if (k % 9001 == 5000) g(n - 1) = 1e-3;  // a spike beyond the slew limit
  }
};

template <typename Ctl>
StepStatus step(Ctl& c, const Eigen::VectorXd& d, const Eigen::VectorXd& g, const Eigen::VectorXd& v0) {
  using S = typename Ctl::DofVec::Scalar;
  typename Ctl::DofVec ds = d.cast<S>(), gs = g.cast<S>(), vs = v0.cast<S>();
  if constexpr (is_model_reference<Ctl>::value)
    return c.step(ds, gs, vs);
  else
    return c.step(ds, gs);
}

template <typename A, typename B>
bool bit_equal(const A& a, const B& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(typename A::Scalar) * a.size()) == 0;
}

template <typename Snap>
bool same_bytes(const Snap& a, const Snap& b) {
  return a.size() == b.size() && std::memcmp(&a, &b, a.size()) == 0;
}

// Runs A for `before` samples (engaging at 1000), snapshots it, restores the snapshot into a
// freshly configured B, then steps both `after` samples with the same inputs (a disengage and a
// re-engage among them): every result must be identical, bit for bit. A third controller C, not
// restored but configured and engaged at the same sample as B's continuation, must differ.
template <typename Ctl, typename Cfg>
void check_continuation(const char* name, const Cfg& cfg, long before, long after) {
  using Snap = SnapshotOf<Ctl>;
  static_assert(std::is_trivially_copyable<Snap>::value, "a Snapshot is trivially copyable");
  auto a = std::make_unique<Ctl>(), b = std::make_unique<Ctl>(), c = std::make_unique<Ctl>();
  if (!CHECK(a->configure(cfg).ok() && b->configure(cfg).ok() && c->configure(cfg).ok())) return;
  const Eigen::Index n = a->dofs();
  Stream in{n};
  Eigen::VectorXd d(n), g(n), v0(n);
  long k = 0;
  for (; k < before; ++k) {
    if (k == 1000) a->engage();
    in.sample(k, d, g, v0);
    step(*a, d, g, v0);
  }
  auto snap = std::make_unique<Snap>();
  CHECK(a->snapshot(*snap).ok());
  // Through raw storage, as a restart would read it back.
  auto stored = std::make_unique<unsigned char[]>(sizeof(Snap));
  std::memcpy(stored.get(), snap.get(), snap->size());
  auto loaded = std::make_unique<Snap>();
  std::memcpy(static_cast<void*>(loaded.get()), stored.get(), snap->size());
  const SnapshotStatus r = b->restore(*loaded);
  if (!CHECK(r.ok())) std::printf("%s: restore refused: %s: %s\n", name, r.field, r.message);
  auto again = std::make_unique<Snap>();
  CHECK(b->snapshot(*again).ok());
  CHECK(same_bytes(*snap, *again));  // the restored state is the saved one, byte for byte
  CHECK(b->engaged() == a->engaged());
  CHECK(bit_equal(b->output(), a->output()));
  CHECK(bit_equal(b->sigma(), a->sigma()));
  CHECK_EQ(std::memcmp(&b->counters(), &a->counters(), sizeof(StepCounters)), 0);
  CHECK_EQ(snap->header.counters.steps, static_cast<std::uint64_t>(before));
  c->engage();

  long differing = 0, faults = 0, compared = 0;
  bool identical = true;
  for (long j = 0; j < after; ++j, ++k) {
    if (j == after / 2) {
      a->disengage();
      b->disengage();
      c->disengage();
    }
    if (j == after / 2 + 200) {
      a->engage();
      b->engage();
      c->engage();
    }
    in.sample(k, d, g, v0);
    const StepStatus sa = step(*a, d, g, v0), sb = step(*b, d, g, v0);
    step(*c, d, g, v0);
    faults += is_fault(sa) ? 1 : 0;
    identical = identical && sa == sb && bit_equal(a->output(), b->output()) &&
                bit_equal(a->estimates(), b->estimates()) && bit_equal(a->sigma(), b->sigma()) &&
                bit_equal(a->corrected_velocity(), b->corrected_velocity()) &&
                bit_equal(a->relative_velocity(), b->relative_velocity());
    differing += bit_equal(a->output(), c->output()) ? 0 : 1;
    ++compared;
  }
  CHECK(identical);
  CHECK_EQ(std::memcmp(&b->counters(), &a->counters(), sizeof(StepCounters)), 0);
  CHECK(b->all_states_finite());
  CHECK(faults > 0);                                  // the continuation went through fault paths too
  CHECK(differing > compared / 2);                    // without the restore the outputs differ: the test can fail
  CHECK(a->estimates().cwiseAbs().maxCoeff() > 0.0);  // and a-hat has learned something
  std::printf("%-36s %ld + %ld samples, %zu bytes of state: identical %s; %ld faulted samples; an "
              "unrestored controller differs on %ld\n",
              name, before, after, static_cast<std::size_t>(snap->header.state_bytes), identical ? "yes" : "NO", faults,
              differing);
}

// The state the visitors list equals snapshot_state_bytes(); the default capacity of fixed sizes is
// exact for the model-reference law (and 4n Scalars more than the model-reaching one uses).
template <typename Ctl, typename Cfg>
void check_state_size(const Cfg& cfg, SnapshotLaw law) {
  using Scalar = typename Ctl::DofVec::Scalar;
  auto c = std::make_unique<Ctl>();
  if (!CHECK(c->configure(cfg).ok())) return;
  snapshot_detail::Counter count;
  c->visit_state(count);
  const int n = static_cast<int>(c->dofs()), r = static_cast<int>(c->actuators()),
            p = static_cast<int>(c->parameters());
  CHECK_EQ(count.bytes, snapshot_state_bytes<Scalar>(law, n, r, p));
  if constexpr (Ctl::DofVec::RowsAtCompileTime != Dynamic) {
    const std::size_t cap = SnapshotOf<Ctl>::capacity;
    const std::size_t mr_extra = 4 * static_cast<std::size_t>(n) * sizeof(Scalar);
    CHECK_EQ(count.bytes, law == SnapshotLaw::ModelReference ? cap : cap - mr_extra);
  }
}

void check_refusals() {
  using Ctl = DynamicController;
  using Snap = Snapshot<double, Dynamic, Dynamic, Dynamic>;
  const DynamicConfig cfg = robust<Dynamic, Dynamic, Dynamic>(3);
  auto a = std::make_unique<Ctl>(), b = std::make_unique<Ctl>();
  CHECK(a->configure(cfg).ok());
  Stream in{3};
  Eigen::VectorXd d(3), g(3), v0(3);
  a->engage();
  for (long k = 0; k < 3000; ++k) {
    in.sample(k, d, g, v0);
    step(*a, d, g, v0);
  }
  auto s = std::make_unique<Snap>();
  CHECK(a->snapshot(*s).ok());

  // A controller of another configuration refuses, naming the field; its state is untouched.
  const auto refused = [&](const DynamicConfig& other, const char* field, SnapshotCode code) {
    CHECK(b->configure(other).ok());
    // Stepped with readings of its own size (step()'s precondition, asserted in the sanitizer
    // build, which found this test stepping the 1-DOF case with 3-DOF readings).
    const Eigen::Index n = other.target_frequency_hz.size();
    Stream b_in{n};
    Eigen::VectorXd bd(n), bg(n), bv0(n);
    for (long k = 0; k < 50; ++k) {
      b_in.sample(k, bd, bg, bv0);
      step(*b, bd, bg, bv0);
    }
    auto before = std::make_unique<Snap>(), after = std::make_unique<Snap>();
    CHECK(b->snapshot(*before).ok());
    const SnapshotStatus r = b->restore(*s);
    CHECK(r.code == code);
    if (!CHECK_EQ(std::string(r.field), std::string(field))) std::printf("  message: %s\n", r.message);
    CHECK(std::strstr(r.message, field) != nullptr || code != SnapshotCode::ConfigMismatch);
    CHECK(b->snapshot(*after).ok());
    CHECK(same_bytes(*before, *after));
  };
  {
    DynamicConfig o = cfg;
    o.dead_zone = 2e-8;
    refused(o, "dead_zone", SnapshotCode::ConfigMismatch);
    o = cfg;
    o.P(2, 2) *= 1.0 + 1e-15;  // the smallest change counts
    refused(o, "P", SnapshotCode::ConfigMismatch);
    o = cfg;
    o.structure.friction = false;
    o.P = o.P.topLeftCorner(9, 9).eval();
    o.initial_estimates = o.initial_estimates.head(9).eval();
    o.nominal_estimates = o.nominal_estimates.head(9).eval();
    o.projection_min = o.projection_min.head(9).eval();
    o.projection_max = o.projection_max.head(9).eval();
    refused(o, "parameters", SnapshotCode::SizeMismatch);  // sizes are checked before the fields
    o = cfg;
    o.frozen_samples = 60;
    refused(o, "frozen_samples", SnapshotCode::ConfigMismatch);
    o = cfg;
    o.max_base_velocity = Eigen::VectorXd::Constant(3, 10.0);  // the default, but given: another config
    refused(o, "max_base_velocity", SnapshotCode::ConfigMismatch);
    refused(robust<Dynamic, Dynamic, Dynamic>(1), "dofs", SnapshotCode::SizeMismatch);
  }
  // Several fields: the first is named, the others counted.
  {
    DynamicConfig o = cfg;
    o.leakage_rate = 0.1;
    o.disengage_after_faults = 100;
    CHECK(b->configure(o).ok());
    const SnapshotStatus r = b->restore(*s);
    CHECK_EQ(std::string(r.field), std::string("leakage_rate"));
    CHECK(std::strstr(r.message, "and 1 more: disengage_after_faults") != nullptr);
  }
  // Header: version, magic (and the other byte order), checksum, precision, law, capacity.
  CHECK(b->configure(cfg).ok());
  const auto code_of = [&](const Snap& x, const char* field) {
    const SnapshotStatus r = b->restore(x);
    if (!CHECK_EQ(std::string(r.field), std::string(field))) std::printf("  message: %s\n", r.message);
    return r.code;
  };
  {
    auto x = std::make_unique<Snap>(*s);
    x->header.format_version = snapshot_format_version + 1;
    CHECK(code_of(*x, "format_version") == SnapshotCode::FormatMismatch);
    *x = *s;
    x->header.magic = 0x12345678u;
    CHECK(code_of(*x, "magic") == SnapshotCode::NotASnapshot);
    x->header.magic = 0x53594B53u;  // snapshot_magic with its bytes swapped
    CHECK(code_of(*x, "magic") == SnapshotCode::NotASnapshot);
    CHECK(std::strstr(b->restore(*x).message, "byte order") != nullptr);
    *x = *s;
    x->data[17] ^= 0x01;  // one bit of the state
    CHECK(code_of(*x, "checksum") == SnapshotCode::Corrupt);
    *x = *s;
    x->header.state_bytes = static_cast<std::uint32_t>(Snap::capacity + 1);
    CHECK(code_of(*x, "state_bytes") == SnapshotCode::Corrupt);
    *x = *s;
    x->header.field_hash[3] ^= 1u;  // a header field is covered by the checksum too
    CHECK(code_of(*x, "checksum") == SnapshotCode::Corrupt);
    CHECK(b->restore(*s).ok());  // and the original still restores
  }
  {
    // The bytes of a float controller's snapshot read as a double one's.
    auto f = std::make_unique<Controller<float, Dynamic, Dynamic, Dynamic>>();
    CHECK(f->configure(cfg).ok());
    auto fs = std::make_unique<Snapshot<float, Dynamic, Dynamic, Dynamic>>();
    CHECK(f->snapshot(*fs).ok());
    auto x = std::make_unique<Snap>();
    std::memcpy(static_cast<void*>(x.get()), fs.get(), fs->size());
    CHECK(code_of(*x, "precision") == SnapshotCode::PrecisionMismatch);
    // The model-reference controller's snapshot into the model-reaching one.
    auto m = std::make_unique<DynamicModelReferenceController>();
    CHECK(m->configure(tracking(cfg)).ok());
    CHECK(m->snapshot(*x).ok());
    CHECK(code_of(*x, "law") == SnapshotCode::LawMismatch);
    CHECK(m->restore(*s).code == SnapshotCode::LawMismatch);
    // Not configured.
    auto u = std::make_unique<Ctl>();
    CHECK(u->restore(*s).code == SnapshotCode::NotConfigured);
    CHECK(u->snapshot(*x).code == SnapshotCode::NotConfigured);
  }
  {
    // A Dynamic controller larger than the capacity: refused with the capacity it needs.
    Snapshot<double, Dynamic, Dynamic, Dynamic, 256> small;
    const SnapshotStatus r = a->snapshot(small);
    CHECK(r.code == SnapshotCode::TooLarge);
    CHECK(std::strstr(r.message, std::to_string(s->header.state_bytes).c_str()) != nullptr);
  }
  {
    // The model-reference law names its own field, and the shared ones as "law.<field>".
    auto m1 = std::make_unique<DynamicModelReferenceController>(),
         m2 = std::make_unique<DynamicModelReferenceController>();
    auto mc = tracking(cfg);
    CHECK(m1->configure(mc).ok());
    auto ms = std::make_unique<Snap>();
    CHECK(m1->snapshot(*ms).ok());
    mc.tracking_bandwidth_hz(1) = 12.0;
    CHECK(m2->configure(mc).ok());
    CHECK_EQ(std::string(m2->restore(*ms).field), std::string("tracking_bandwidth_hz"));
    mc = tracking(cfg);
    mc.law.leakage = Leakage::E;
    CHECK(m2->configure(mc).ok());
    CHECK_EQ(std::string(m2->restore(*ms).field), std::string("law.leakage"));
  }
}

// Every name of the field list is distinct, and the fingerprint of a field responds to it alone
// (here, for the fields the refusals above do not cover, the scalar ones by a perturbation).
void check_field_list() {
  for (int i = 0; i < controller_config_field_count; ++i)
    for (int j = i + 1; j < controller_config_field_count; ++j)
      CHECK(std::strcmp(controller_config_fields[i], controller_config_fields[j]) != 0);
  CHECK(max_config_fields >= model_reference_config_field_count);
  const DynamicConfig c = DynamicConfig::paper(2);
  const ConfigFingerprint f0 = controller_config_fingerprint(c);
  CHECK_EQ(f0.field_count, controller_config_field_count);
  DynamicConfig o = c;
  o.sample_rate_hz = 20000.0;
  const ConfigFingerprint f1 = controller_config_fingerprint(o);
  int changed = 0;
  for (int i = 0; i < f0.field_count; ++i) changed += f0.field[i] != f1.field[i] ? 1 : 0;
  CHECK_EQ(changed, 1);
  CHECK(f0.field[0] != f1.field[0]);  // sample_rate_hz is the first field
  CHECK(f0.config_hash != f1.config_hash);
  o = c;
  o.dead_zone = -0.0;  // == 0.0: the same setting, the same fingerprint
  CHECK(controller_config_fingerprint(o).config_hash == f0.config_hash);
  o.dead_zone = 1e-300;
  CHECK(controller_config_fingerprint(o).config_hash != f0.config_hash);
}

// Warm start: set_estimates() checks what it takes; engaging from restored estimates is bumpless.
template <typename Ctl, typename Cfg>
void check_warm_start(const char* name, const Cfg& cfg) {
  using ParamVec = typename Ctl::ParamVec;
  using Scalar = typename ParamVec::Scalar;
  auto learner = std::make_unique<Ctl>(), warm = std::make_unique<Ctl>();
  if (!CHECK(learner->configure(cfg).ok() && warm->configure(cfg).ok())) return;
  const Eigen::Index n = learner->dofs(), p = learner->parameters();
  Stream in{n};
  Eigen::VectorXd d(n), g(n), v0(n);
  learner->engage();
  for (long k = 0; k < 20000; ++k) {
    in.sample(k, d, g, v0);
    step(*learner, d, g, v0);
  }
  const ParamVec learned = learner->estimates();
  CHECK(learned.cwiseAbs().maxCoeff() > 0.0);

  // Refusals leave a-hat as it was.
  const ParamVec a0 = warm->estimates();
  Eigen::VectorXd wrong = Eigen::VectorXd::Zero(p + 1);
  CHECK(warm->set_estimates(wrong).code == ConfigCode::SizeMismatch);
  Eigen::VectorXd bad = learned.template cast<double>();
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  ConfigStatus s = warm->set_estimates(bad);
  CHECK(s.code == ConfigCode::NotFinite);
  CHECK_EQ(std::string(s.field), std::string("estimates"));
  bad(1) = 0.5 * static_cast<double>(std::numeric_limits<Scalar>::max());
  CHECK(warm->set_estimates(bad).code == ConfigCode::InvalidRange);  // within 2^10 of overflow
  bad = learned.template cast<double>();
  bad(0) = 2.0e-3 * std::sqrt(1e14);  // beyond the box's projection_max (1e-3 sqrt(P))
  s = warm->set_estimates(bad);
  CHECK(s.code == ConfigCode::InvalidRange);
  CHECK(std::strstr(s.message, "projection box") != nullptr);
  CHECK(bit_equal(warm->estimates(), a0));

  // The filters run disengaged, then the learned estimates are set and the loop engaged: at that
  // sample sigma-hat = 0 exactly and u = B+ Y a-hat, nothing beyond what a-hat implies.
  for (long k = 0; k < 2000; ++k) {
    in.sample(k, d, g, v0);
    step(*warm, d, g, v0);
  }
  CHECK(warm->set_estimates(learned).ok());
  CHECK(bit_equal(warm->estimates(), learned));
  warm->engage();
  long k = 2000;
  in.sample(k, d, g, v0);
  while (std::isnan(d(0)) || is_fault(step(*warm, d, g, v0))) in.sample(++k, d, g, v0);  // a clean sample
  CHECK(warm->sigma().cwiseAbs().maxCoeff() == Scalar(0));
  typename Ctl::DofVec force(n);
  warm->regressor().apply(warm->regressor_signals(), learned, force);  // Y a-hat
  const typename Ctl::ActVec expected = warm->B_pinv() * force;
  const double scale = static_cast<double>(expected.cwiseAbs().maxCoeff());
  const double bump = static_cast<double>((warm->output() - expected).cwiseAbs().maxCoeff());
  CHECK(scale > 0.0);
  CHECK(bump == 0.0);  // the law's own u = B+ (Y a-hat - k_d 0), to the bit
  std::printf("%-36s first engaged output %.6g V, |u - B+ Y a-hat| = %.3g V, sigma-hat = 0\n", name,
              static_cast<double>(warm->output()(0)), bump);
}

// A snapshot taken between engage() and the next step() holds the pending seat: the restored
// controller seats its manifold on that step as the original does.
void check_pending_seat() {
  const DynamicConfig cfg = robust<Dynamic, Dynamic, Dynamic>(2);
  auto a = std::make_unique<DynamicController>(), b = std::make_unique<DynamicController>();
  CHECK(a->configure(cfg).ok() && b->configure(cfg).ok());
  Stream in{2};
  Eigen::VectorXd d(2), g(2), v0(2);
  long k = 0;
  for (; k < 2500; ++k) {
    in.sample(k, d, g, v0);
    step(*a, d, g, v0);
  }
  a->engage();
  auto s = std::make_unique<Snapshot<double, Dynamic, Dynamic, Dynamic>>();
  CHECK(a->snapshot(*s).ok());
  CHECK(b->restore(*s).ok());
  CHECK(b->engaged());
  bool identical = true;
  for (long j = 0; j < 500; ++j, ++k) {
    in.sample(k, d, g, v0);
    identical = identical && step(*a, d, g, v0) == step(*b, d, g, v0) && bit_equal(a->output(), b->output()) &&
                bit_equal(a->sigma(), b->sigma());
    if (j == 0) CHECK(b->sigma().cwiseAbs().maxCoeff() == 0.0);  // seated on the first step
  }
  CHECK(identical);
}

}  // namespace

int main() {
  using DynF = Controller<float, Dynamic, Dynamic, Dynamic>;
  const auto sdof = robust<1, 1, 4>(1);
  const auto dyn3 = robust<Dynamic, Dynamic, Dynamic>(3);
  check_continuation<SdofController>("fixed SDOF double", sdof, 12000, 12000);
  check_continuation<SdofControllerF>("fixed SDOF float", sdof, 12000, 12000);
  check_continuation<DynamicController>("dynamic 3-DOF double", dyn3, 12000, 8000);
  check_continuation<DynF>("dynamic 3-DOF float", dyn3, 12000, 8000);
  check_continuation<SdofModelReferenceController>("model-reference fixed SDOF", tracking(sdof), 12000, 12000);
  check_continuation<ModelReferenceController<float, 1, 1, 4>>("model-reference fixed SDOF float", tracking(sdof),
                                                               12000, 12000);
  check_continuation<DynamicModelReferenceController>("model-reference dynamic 3-DOF", tracking(dyn3), 12000, 8000);

  check_state_size<SdofController>(sdof, SnapshotLaw::ModelReaching);
  check_state_size<SdofControllerF>(sdof, SnapshotLaw::ModelReaching);
  check_state_size<SdofModelReferenceController>(tracking(sdof), SnapshotLaw::ModelReference);
  check_state_size<ModelReferenceController<float, 1, 1, 4>>(tracking(sdof), SnapshotLaw::ModelReference);
  check_state_size<DynamicController>(dyn3, SnapshotLaw::ModelReaching);
  check_state_size<DynF>(dyn3, SnapshotLaw::ModelReaching);
  check_state_size<DynamicModelReferenceController>(tracking(dyn3), SnapshotLaw::ModelReference);
  {
    // The default Dynamic capacity holds the 6-DOF platform exactly.
    const auto six = make_config<Dynamic, Dynamic, Dynamic>(6, 8, Structure::Symmetric, false);
    auto m = std::make_unique<DynamicModelReferenceController>();
    CHECK(m->configure(tracking(six)).ok());
    snapshot_detail::Counter count;
    m->visit_state(count);
    CHECK_EQ(count.bytes, (Snapshot<double, Dynamic, Dynamic, Dynamic>::capacity));
  }

  check_pending_seat();
  check_refusals();
  check_field_list();

  check_warm_start<SdofController>("warm start fixed SDOF double", sdof);
  check_warm_start<SdofControllerF>("warm start fixed SDOF float", sdof);
  check_warm_start<DynamicController>("warm start dynamic 3-DOF", dyn3);
  check_warm_start<SdofModelReferenceController>("warm start model-reference SDOF", tracking(sdof));
  return check_summary("test_snapshot");
}
