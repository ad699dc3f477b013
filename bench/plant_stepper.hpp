// The simulator's plant and sensor chain, one control sample at a time, for the benchmarks.
//
// sim::run() (cpp/include/skyreach/sim/simulation.hpp) runs a whole record in one call, which is
// right for studies but not for a periodic real-time loop that must call the controller itself.
// This stepper is the same per-sample physics taken apart into the two halves around the
// controller call, built from the simulator's own components (Plant, AnalogGeophone, AnalogLowpass2,
// Converter, HermiteSegment, NormalSource, rk4_step):
//
//   sense(k)         step 1 of simulation.hpp: sensor noise drawn, anti-aliasing outputs sampled at
//                    t_k, ADC, back to SI units -> gap d (m) and geophone (m/s)
//   actuate(k, u)    steps 4-5: delay line, DAC, then `substeps` RK4 steps over [t_k, t_k+1) with u
//                    held, the base motion interpolated by cubic Hermite, noise held per RK4 step
//
// It leaves out what only the record needs (the ideal skyhook target, the base-velocity sensor, the
// result arrays) and LuGre bristle states (refused in configure()). With the same settings and seed,
// driving a DynamicController with it reproduces sim::run()'s samples bit for bit: the latency
// benchmark checks that on paper-10hz and prints the largest difference.
//
// It does not include simulation.hpp (the costliest header to compile), so that the instruction-count
// program the CI gate builds stays cheap: LoopSettings carries what the loop needs, with a copy of
// SimulationConfig::paper_10hz()'s plant, sensor and excitation settings, which that same bit-for-bit
// check keeps honest.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include <skyreach/sim/analog_filter.hpp>
#include <skyreach/sim/converter.hpp>
#include <skyreach/sim/excitation.hpp>
#include <skyreach/sim/hermite.hpp>
#include <skyreach/sim/plant.hpp>
#include <skyreach/sim/random.hpp>
#include <skyreach/sim/rk4.hpp>
#include <skyreach/sim/sensors.hpp>

namespace skyreach_bench {

// What the per-sample loop needs of a SimulationConfig.
struct LoopSettings {
  skyreach::sim::PlantConfig plant;
  skyreach::sim::SensorConfig sensors;
  skyreach::sim::ExcitationConfig excitation;
  double sample_rate_hz = 10000.0;
  int substeps = 10;
  std::uint64_t seed = 1;

  // SimulationConfig::paper_10hz() (simulation.hpp), the parts the loop reads.
  static LoopSettings paper_10hz() {
    LoopSettings c;
    c.plant = skyreach::sim::PlantConfig::sdof(1.0, 12.0, 0.03, 0.004);
    c.sensors.geophone_gain = 5e3;
    c.sensors.gap_gain = 2e4;
    c.sensors.geophone_noise_density = 3e-10;
    c.sensors.gap_noise_density = 1e-10;
    c.sensors.delay_samples = 1;
    c.excitation = skyreach::sim::ExcitationConfig{};
    c.sample_rate_hz = 10000.0;
    c.substeps = 10;
    c.seed = 1;
    return c;
  }
  // The same from any SimulationConfig-like object (no simulation.hpp needed here).
  template <class SimulationConfigLike>
  static LoopSettings of(const SimulationConfigLike& s) {
    LoopSettings c;
    c.plant = s.plant;
    c.sensors = s.sensors;
    c.excitation = s.excitation;
    c.sample_rate_hz = s.controller.sample_rate_hz;
    c.substeps = s.substeps;
    c.seed = s.seed;
    return c;
  }
};

// NC: DOF count fixed at compile time (as the simulator's inner loop does for 1-3 DOF), or -1.
template <int NC>
class PlantSensorStepper {
 public:
  using Vec = Eigen::Matrix<double, NC == -1 ? Eigen::Dynamic : NC, 1>;

  // Builds the components and generates `samples` control samples of base motion (the excitation of
  // cfg, seeded by cfg.seed). The plant starts moving with the base, as in sim::run().
  skyreach::ConfigStatus configure(const LoopSettings& cfg, Eigen::Index samples) {
    using namespace skyreach;
    using namespace skyreach::sim;
    ConfigStatus s = plant_.configure(cfg.plant);
    if (!s) return s;
    if (plant_.has_bristle_state())
      return ConfigStatus::error(ConfigCode::InvalidOption, "plant.friction_model",
                                 "the benchmark stepper has no LuGre bristle states; use coulomb or stribeck");
    n_ = plant_.dofs();
    r_ = plant_.actuators();
    if (NC > 0 && n_ != NC)
      return ConfigStatus::error(ConfigCode::SizeMismatch, "plant.M", "the stepper was instantiated for %d DOF, got %d",
                                 NC, static_cast<int>(n_));
    s = cfg.sensors.validate();
    if (!s) return s;
    if (cfg.substeps < 1 || !(cfg.sample_rate_hz > 0.0))
      return ConfigStatus::error(ConfigCode::InvalidRange, "substeps", "need substeps >= 1 and a positive rate");
    s = cfg.excitation.validate(n_, cfg.sample_rate_hz);
    if (!s) return s;
    s = generate_base_motion(cfg.excitation, n_, cfg.sample_rate_hz, samples, cfg.seed, nullptr, nullptr, x0_, v0_);
    if (!s) return s;
    samples_ = x0_.rows();

    const SensorConfig& sc = cfg.sensors;
    geophone_ = sc.geophone();
    aa_ = sc.anti_aliasing_filter();
    use_aa_ = sc.anti_aliasing;
    adc_ = sc.adc();
    dac_ = sc.dac();
    gap_gain_ = sc.gap_gain;
    geo_gain_ = sc.geophone_gain;
    inv_gap_gain_ = 1.0 / sc.gap_gain;
    inv_geo_gain_ = 1.0 / sc.geophone_gain;
    substeps_ = cfg.substeps;
    T_ = 1.0 / cfg.sample_rate_hz;
    h_ = T_ / substeps_;

    const std::size_t nn = static_cast<std::size_t>(n_);
    y_.assign(Blocks * nn, 0.0);
    for (std::size_t i = 0; i < nn; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      y_[off(X) + i] = x0_(0, ii);
      y_[off(V) + i] = v0_(0, ii);
      y_[off(GP) + i] = v0_(0, ii);  // geophone core at the steady state of a constant velocity
    }
    ws_.resize(y_.size());

    gap_sd_ = sc.gap_noise_density / std::sqrt(2.0 * h_);
    geo_sd_ = sc.geophone_noise_density / std::sqrt(2.0 * h_);
    gap_rng_.clear();
    geo_rng_.clear();
    for (std::size_t i = 0; i < nn; ++i) {
      gap_rng_.emplace_back(stream_seed(cfg.seed, streams::gap_noise + i));
      geo_rng_.emplace_back(stream_seed(cfg.seed, streams::geophone_noise + i));
    }
    gap_noise_.assign(nn, 0.0);
    geo_noise_.assign(nn, 0.0);
    points_ = static_cast<std::size_t>(2 * substeps_ + 1);
    bx_.assign(points_ * nn, 0.0);
    bv_.assign(points_ * nn, 0.0);
    seg_.assign(nn, HermiteSegment{});
    ring_ = static_cast<std::size_t>(sc.delay_samples) + 1;
    delay_line_.assign(ring_ * static_cast<std::size_t>(r_), 0.0);
    u_applied_.assign(static_cast<std::size_t>(r_), 0.0);
    au_.assign(nn, 0.0);
    d_.resize(n_);
    g_.resize(n_);
    return ConfigStatus::success();
  }

  Eigen::Index samples() const { return samples_; }
  Eigen::Index dofs() const { return n_; }

  // Step 1 at t_k: gap sensor and geophone after anti-aliasing and ADC, in SI units.
  void sense(Eigen::Index k) {
    draw_noise();  // held over the first RK4 step of [t_k, t_k+1)
    for (std::size_t i = 0; i < static_cast<std::size_t>(nn()); ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      const double x = y_[off(X) + i], v = y_[off(V) + i];
      const double gap_analog = use_aa_ ? y_[off(AGP) + i] : x - x0_(k, ii) + gap_noise_[i];
      const double geo_analog =
          use_aa_ ? y_[off(AVP) + i] : geophone_.output(v, y_[off(GP) + i], y_[off(GQ) + i]) + geo_noise_[i];
      d_(ii) = adc_(gap_gain_ * gap_analog) * inv_gap_gain_;
      g_(ii) = adc_(geo_gain_ * geo_analog) * inv_geo_gain_;
    }
  }
  const Vec& gap() const { return d_; }
  const Vec& geophone() const { return g_; }
  double platform_velocity(Eigen::Index i) const { return y_[off(V) + static_cast<std::size_t>(i)]; }

  // Steps 4-5: u (r commands computed at t_k) into the delay line, DAC, integrate [t_k, t_k+1).
  // Needs k + 1 < samples().
  void actuate(Eigen::Index k, const double* u) {
    const std::size_t rr = static_cast<std::size_t>(r_), n = static_cast<std::size_t>(nn());
    const std::size_t slot = static_cast<std::size_t>(k) % ring_;
    const std::size_t due = (slot + 1) % ring_;
    for (std::size_t j = 0; j < rr; ++j) delay_line_[slot * rr + j] = u[j];
    for (std::size_t j = 0; j < rr; ++j) u_applied_[j] = dac_(delay_line_[due * rr + j]);

    plant_.actuator_acceleration(u_applied_.data(), au_.data());
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Index ii = static_cast<Eigen::Index>(i);
      seg_[i].fit(x0_(k, ii), v0_(k, ii), x0_(k + 1, ii), v0_(k + 1, ii), T_);
    }
    for (std::size_t m = 0; m < points_; ++m) {
      const double tau = static_cast<double>(m) / static_cast<double>(2 * substeps_);
      for (std::size_t i = 0; i < n; ++i) {
        bx_[m * n + i] = seg_[i].position(tau);
        bv_[m * n + i] = seg_[i].velocity(tau);
      }
    }
    const double t0 = static_cast<double>(k) * T_;
    for (int j = 0; j < substeps_; ++j) {
      if (j > 0) draw_noise();
      base_index_ = static_cast<std::size_t>(2 * j);
      skyreach::sim::rk4_step<state_size>(Rhs{this}, t0 + j * h_, h_, y_.data(), ws_);
    }
  }

 private:
  enum Block : std::size_t { X = 0, V, GP, GQ, AGP, AGQ, AVP, AVQ, Blocks };
  static constexpr int state_size = NC > 0 ? static_cast<int>(Blocks) * NC : -1;

  Eigen::Index nn() const { return NC > 0 ? NC : n_; }
  std::size_t off(Block b) const { return static_cast<std::size_t>(b) * static_cast<std::size_t>(nn()); }

  void draw_noise() {
    const std::size_t n = static_cast<std::size_t>(nn());
    if (gap_sd_ > 0.0)
      for (std::size_t i = 0; i < n; ++i) gap_noise_[i] = gap_sd_ * gap_rng_[i].normal();
    if (geo_sd_ > 0.0)
      for (std::size_t i = 0; i < n; ++i) geo_noise_[i] = geo_sd_ * geo_rng_[i].normal();
  }

  // Right-hand side of the plant (eq. 1), the geophone (eq. 15) and both anti-aliasing filters.
  struct Rhs {
    PlantSensorStepper* s;
    void operator()(int stage, double, const double* yy, double* dy) const {
      static constexpr std::size_t stage_offset[4] = {0, 1, 1, 2};
      const std::size_t n = static_cast<std::size_t>(s->nn());
      const std::size_t m = s->base_index_ + stage_offset[stage];
      const double* x0 = &s->bx_[m * n];
      const double* v0 = &s->bv_[m * n];
      s->plant_.template derivative<NC, false>(yy + s->off(X), yy + s->off(V), nullptr, x0, v0, s->au_.data(),
                                               dy + s->off(V), nullptr);
      for (std::size_t i = 0; i < n; ++i) {
        const double v = yy[s->off(V) + i];
        dy[s->off(X) + i] = v;
        const double gp = yy[s->off(GP) + i], gq = yy[s->off(GQ) + i];
        s->geophone_.derivative(gp, gq, v, dy[s->off(GP) + i], dy[s->off(GQ) + i]);
        if (s->use_aa_) {
          s->aa_.derivative(yy[s->off(AGP) + i], yy[s->off(AGQ) + i], yy[s->off(X) + i] - x0[i] + s->gap_noise_[i],
                            dy[s->off(AGP) + i], dy[s->off(AGQ) + i]);
          s->aa_.derivative(yy[s->off(AVP) + i], yy[s->off(AVQ) + i], s->geophone_.output(v, gp, gq) + s->geo_noise_[i],
                            dy[s->off(AVP) + i], dy[s->off(AVQ) + i]);
        } else {
          dy[s->off(AGP) + i] = dy[s->off(AGQ) + i] = dy[s->off(AVP) + i] = dy[s->off(AVQ) + i] = 0.0;
        }
      }
    }
  };

  skyreach::sim::Plant plant_;
  skyreach::sim::AnalogGeophone geophone_{};
  skyreach::sim::AnalogLowpass2 aa_{};
  skyreach::sim::Converter adc_, dac_;
  bool use_aa_ = true;
  double gap_gain_ = 1.0, geo_gain_ = 1.0, inv_gap_gain_ = 1.0, inv_geo_gain_ = 1.0;
  int substeps_ = 1;
  double T_ = 1.0, h_ = 1.0, gap_sd_ = 0.0, geo_sd_ = 0.0;
  Eigen::Index n_ = 0, r_ = 0, samples_ = 0;
  Eigen::MatrixXd x0_, v0_;  // base motion, samples x n
  std::vector<double> y_;
  skyreach::sim::Rk4Workspace ws_;
  std::vector<skyreach::sim::NormalSource> gap_rng_, geo_rng_;
  std::vector<double> gap_noise_, geo_noise_, bx_, bv_, delay_line_, u_applied_, au_;
  std::vector<skyreach::sim::HermiteSegment> seg_;
  std::size_t points_ = 0, ring_ = 1, base_index_ = 0;
  Vec d_, g_;
};

}  // namespace skyreach_bench
