// Friction laws of the simulated plant, per degree of freedom, normalised to the Coulomb level F:
// the plant's friction force on coordinate i is F_i * phi(v), v = x_i' - x0_i' (eq. 1).
//
//   Coulomb   phi = sgn(v), sgn(0) = 0                        the paper's model (section II-A)
//   Stribeck  phi = g(v) tanh(v / v_eps)                       regularised, memoryless
//   LuGre     phi = sigma0 z + sigma1 z',                      dynamic bristle model
//             z'  = v - sigma0 |v| z / g(v)                    (Canudas de Wit et al., 1995)
//
// with the Stribeck curve g(v) = 1 + (F_s/F_c - 1) exp(-(v/v_s)^2): the steady sliding force, F_s at
// v -> 0 and F_c at |v| >> v_s. Coulomb is discontinuous at v = 0 and cannot stick: near a stop it
// chatters by about F h / m in velocity (h the integration step). The paper notes that this model
// "is not valid at zero velocity"; Stribeck and LuGre are the more realistic laws there. LuGre has
// presliding (a spring of stiffness sigma0 F for displacements below F_s/(sigma0 F)) and steady
// state phi = g(v) sgn(v). sigma0 is in N/m and sigma1 in N s/m per newton of F, so the classic
// values (sigma0 = 1e5, sigma1 ~ sqrt(sigma0)) for F = 1 N scale with the friction level. The
// plant's viscous damping C plays the role of LuGre's sigma2.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

namespace skyreach::sim {

enum class FrictionModel : std::uint8_t { Coulomb = 0, Stribeck = 1, LuGre = 2 };

inline const char* to_string(FrictionModel m) {
  switch (m) {
    case FrictionModel::Coulomb: return "coulomb";
    case FrictionModel::Stribeck: return "stribeck";
    case FrictionModel::LuGre: return "lugre";
  }
  return "unknown";
}

// Parses "coulomb", "stribeck" or "lugre"; false (and `out` untouched) otherwise.
inline bool parse_friction_model(const char* s, FrictionModel& out) {
  if (s == nullptr) return false;
  if (std::strcmp(s, "coulomb") == 0) return out = FrictionModel::Coulomb, true;
  if (std::strcmp(s, "stribeck") == 0) return out = FrictionModel::Stribeck, true;
  if (std::strcmp(s, "lugre") == 0) return out = FrictionModel::LuGre, true;
  return false;
}

inline bool valid(FrictionModel m) {
  return m == FrictionModel::Coulomb || m == FrictionModel::Stribeck || m == FrictionModel::LuGre;
}

// One normalised friction law (per newton of Coulomb level).
struct FrictionLaw {
  FrictionModel model = FrictionModel::Coulomb;
  double static_ratio = 1.5;         // F_s / F_c
  double stribeck_velocity = 1e-4;   // v_s, m/s
  double smoothing_velocity = 1e-6;  // v_eps, m/s (Stribeck)
  double bristle_stiffness = 1e5;    // sigma0, N/m per N (LuGre)
  double bristle_damping = 300.0;    // sigma1, N s/m per N (LuGre)

  bool has_state() const { return model == FrictionModel::LuGre; }

  // g(v): steady sliding force per N of F_c.
  double stribeck_curve(double v) const {
    const double r = v / stribeck_velocity;
    return 1.0 + (static_ratio - 1.0) * std::exp(-r * r);
  }

  // phi(v) of the memoryless laws (Coulomb, Stribeck); for LuGre use lugre_* below.
  double memoryless(double v) const {
    if (model == FrictionModel::Stribeck) return stribeck_curve(v) * std::tanh(v / smoothing_velocity);
    return static_cast<double>((v > 0.0) - (v < 0.0));
  }

  // LuGre bristle deflection rate z' (m/s) at relative velocity v and deflection z (m).
  double lugre_rate(double v, double z) const { return v - bristle_stiffness * std::abs(v) * z / stribeck_curve(v); }

  // LuGre phi given the deflection and its rate.
  double lugre_force(double z, double z_rate) const { return bristle_stiffness * z + bristle_damping * z_rate; }

  // phi for either kind: z and z_rate (out) are used only by LuGre.
  double force(double v, double z, double& z_rate) const {
    if (model == FrictionModel::LuGre) {
      z_rate = lugre_rate(v, z);
      return lugre_force(z, z_rate);
    }
    z_rate = 0.0;
    return memoryless(v);
  }

  // Steady-state phi at constant sliding velocity v (all laws): sgn(v) g(v) for Stribeck/LuGre.
  double steady_state(double v) const {
    if (model == FrictionModel::Coulomb) return memoryless(v);
    if (model == FrictionModel::Stribeck) return memoryless(v);
    return static_cast<double>((v > 0.0) - (v < 0.0)) * stribeck_curve(v);
  }
};

}  // namespace skyreach::sim
