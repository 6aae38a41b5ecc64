// `palpate analyze | statics | sense`: the model of Xu & Simaan at one configuration.
// Units at this edge: mm, degrees, grams-force, g*mm; SI inside palp::core.

#include <cmath>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "palp/core/config_error.hpp"
#include "palp/core/force_sensor.hpp"
#include "palp/core/kinematics.hpp"
#include "palp/core/notation.hpp"
#include "palp/core/screw_analysis.hpp"
#include "palp/core/screw_metric.hpp"
#include "palp/core/statics.hpp"

namespace palp::cli {
namespace {

using core::Configuration;
using core::RobotParameters;
using core::Vector3;
using core::Vector6;
using nlohmann::json;

constexpr double kGramMillimetresPerNewtonMetre =
    1.0 / (core::kNewtonsPerGramForce * core::kMetresPerMillimetre);

// Robot parameter flags, the same on every model subcommand (Table II defaults).
struct ParameterFlags {
  double length_mm = 50.0;
  double pitch_radius_mm = 3.0;
  double kappa = 1.0;
  double theta_c_deg = 0.0;
  double youngs_modulus_gpa = 62.0;
  double outer_diameter_mm = 0.889;
  double inner_diameter_mm = 0.762;
  double primary_youngs_modulus_gpa = 62.0;
  double primary_outer_diameter_mm = 0.889;
  double primary_inner_diameter_mm = 0.762;
  CLI::Option* primary_youngs = nullptr;
  CLI::Option* primary_outer = nullptr;
  CLI::Option* primary_inner = nullptr;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--length-mm", length_mm,
                   "backbone length L (Table II: 50; 55 reproduces the paper's Table III)")
        ->capture_default_str();
    cmd.add_option("--pitch-radius-mm", pitch_radius_mm, "pitch circle radius r of the secondary backbones")
        ->capture_default_str();
    cmd.add_option("--kappa", kappa, "calibration gain of Eq. (32) (1 = nominal; the paper's rig: 1.169)")
        ->capture_default_str();
    cmd.add_option("--theta-c-deg", theta_c_deg,
                   "calibration offset of Eq. (32) (0 = nominal; the paper's rig: 15.21)")
        ->capture_default_str();
    cmd.add_option("--youngs-modulus-gpa", youngs_modulus_gpa, "Young's modulus E of the backbones")
        ->capture_default_str();
    cmd.add_option("--outer-diameter-mm", outer_diameter_mm, "outer diameter of the backbone tubes")
        ->capture_default_str();
    cmd.add_option("--inner-diameter-mm", inner_diameter_mm, "inner diameter of the backbone tubes")
        ->capture_default_str();
    primary_youngs =
        cmd.add_option("--primary-youngs-modulus-gpa", primary_youngs_modulus_gpa,
                       "Young's modulus of the primary backbone (default: --youngs-modulus-gpa)");
    primary_outer = cmd.add_option("--primary-outer-diameter-mm", primary_outer_diameter_mm,
                                   "outer diameter of the primary backbone (default: --outer-diameter-mm)");
    primary_inner = cmd.add_option("--primary-inner-diameter-mm", primary_inner_diameter_mm,
                                   "inner diameter of the primary backbone (default: --inner-diameter-mm)");
  }

  // The flag (and the value given there) behind a RobotParameters field, so that an
  // error names what the user typed.
  std::string describe(const std::string& key) const {
    const auto with = [](const char* flag, double value) { return fmt::format("{} {}", flag, value); };
    if (key == "length_m") return with("--length-mm", length_mm);
    if (key == "pitch_radius_m") return with("--pitch-radius-mm", pitch_radius_mm);
    if (key == "kappa") return with("--kappa", kappa);
    if (key == "theta_c_rad") return with("--theta-c-deg", theta_c_deg);
    if (key == "youngs_modulus_secondary_pa") return with("--youngs-modulus-gpa", youngs_modulus_gpa);
    if (key == "outer_diameter_secondary_m") return with("--outer-diameter-mm", outer_diameter_mm);
    if (key == "inner_diameter_secondary_m") return with("--inner-diameter-mm", inner_diameter_mm);
    if (key == "youngs_modulus_primary_pa") {
      return primary_youngs->count() ? with("--primary-youngs-modulus-gpa", primary_youngs_modulus_gpa)
                                     : with("--youngs-modulus-gpa", youngs_modulus_gpa);
    }
    if (key == "outer_diameter_primary_m") {
      return primary_outer->count() ? with("--primary-outer-diameter-mm", primary_outer_diameter_mm)
                                    : with("--outer-diameter-mm", outer_diameter_mm);
    }
    if (key == "inner_diameter_primary_m") {
      return primary_inner->count() ? with("--primary-inner-diameter-mm", primary_inner_diameter_mm)
                                    : with("--inner-diameter-mm", inner_diameter_mm);
    }
    return key;
  }

  RobotParameters to_parameters() const {
    RobotParameters p = core::table_ii_parameters();
    p.length_m = core::mm_to_m(length_mm);
    p.pitch_radius_m = core::mm_to_m(pitch_radius_mm);
    p.kappa = kappa;
    p.theta_c_rad = core::deg_to_rad(theta_c_deg);
    p.youngs_modulus_secondary_pa = core::gpa_to_pa(youngs_modulus_gpa);
    p.outer_diameter_secondary_m = core::mm_to_m(outer_diameter_mm);
    p.inner_diameter_secondary_m = core::mm_to_m(inner_diameter_mm);
    p.youngs_modulus_primary_pa =
        core::gpa_to_pa(primary_youngs->count() ? primary_youngs_modulus_gpa : youngs_modulus_gpa);
    p.outer_diameter_primary_m =
        core::mm_to_m(primary_outer->count() ? primary_outer_diameter_mm : outer_diameter_mm);
    p.inner_diameter_primary_m =
        core::mm_to_m(primary_inner->count() ? primary_inner_diameter_mm : inner_diameter_mm);
    try {
      p.validate();
    } catch (const core::ConfigError& e) {
      throw UsageError(describe(e.key()) + ": invalid (" + e.key() + " " + e.reason() + ")");
    }
    return p;
  }
};

// The configuration flags shared by the three subcommands.
struct ConfigurationFlags {
  double theta_deg = 0.0;
  double delta_deg = 0.0;

  void add_to(CLI::App& cmd) {
    cmd.add_option("--theta-deg", theta_deg, "tip angle theta_L in degrees (90 = straight, 0 = bent by 90)")
        ->required()
        ->check(CLI::Range(0.0, 180.0));
    cmd.add_option("--delta-deg", delta_deg, "bending-plane angle delta in degrees")->required();
  }

  Configuration to_configuration(const RobotParameters& params) const {
    require_finite("--theta-deg", theta_deg);
    require_finite("--delta-deg", delta_deg);
    const Configuration psi{core::deg_to_rad(theta_deg), core::deg_to_rad(delta_deg)};
    try {
      core::validate_configuration(params, psi);
    } catch (const std::invalid_argument& e) {
      throw UsageError(std::string("--theta-deg: ") + e.what());
    }
    return psi;
  }

  static void require_finite(const std::string& flag, double v) {
    if (!std::isfinite(v)) throw UsageError(flag + ": must be a finite number");
  }
};

void require_finite(const std::string& flag, const std::vector<double>& values) {
  for (double v : values) ConfigurationFlags::require_finite(flag, v);
}

Vector3 to_vector3(const std::vector<double>& v) { return {v.at(0), v.at(1), v.at(2)}; }

// --- formatting ----------------------------------------------------------------------

json json_matrix(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

json json_vector(const Eigen::VectorXd& v) {
  json a = json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

// Finite numbers as JSON numbers, infinity as the string "inf" (JSON has no infinity).
json json_number(double v) { return std::isfinite(v) ? json(v) : json("inf"); }

// Rounds values that would print as "-0.0000" to zero.
double tidy(double v, int precision) { return std::abs(v) < 0.5 * std::pow(10.0, -precision) ? 0.0 : v; }

void print_matrix(std::ostream& out, const std::string& title, const Eigen::MatrixXd& M, int precision = 4) {
  out << title << "\n";
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    out << "  [";
    for (Eigen::Index j = 0; j < M.cols(); ++j)
      out << fmt::format(" {:>{}.{}f}", tidy(M(i, j), precision), precision + 5, precision);
    out << " ]\n";
  }
}

std::string format_vector(const Vector3& v, int precision = 4) {
  return fmt::format("[{:.{}f}, {:.{}f}, {:.{}f}]", tidy(v(0), precision), precision, tidy(v(1), precision),
                     precision, tidy(v(2), precision), precision);
}

Vector6 wrench_from_edge_units(const Vector3& force_g, const Vector3& moment_gmm) {
  Vector6 W;
  W.head<3>() = force_g * core::kNewtonsPerGramForce;
  W.tail<3>() = moment_gmm / kGramMillimetresPerNewtonMetre;
  return W;
}

json wrench_json(const Vector6& W) {
  return {{"force_g", json_vector(W.head<3>() / core::kNewtonsPerGramForce)},
          {"moment_gmm", json_vector(W.tail<3>() * kGramMillimetresPerNewtonMetre)}};
}

std::string configuration_line(const ConfigurationFlags& c, const RobotParameters& p) {
  return fmt::format("theta_L = {} deg, delta = {} deg, L = {} mm, r = {} mm, kappa = {}, theta_c = {} deg",
                     c.theta_deg, c.delta_deg, core::m_to_mm(p.length_m), core::m_to_mm(p.pitch_radius_m),
                     p.kappa, core::rad_to_deg(p.theta_c_rad));
}

// --- analyze -------------------------------------------------------------------------

struct AnalyzeCommand {
  ParameterFlags params;
  ConfigurationFlags config;
  bool as_json = false;

  void run(CommandContext& ctx) const {
    const RobotParameters p = params.to_parameters();
    const Configuration psi = config.to_configuration(p);
    const core::ScrewAnalysis a = core::analyze_screws(p, psi);
    const core::TipPose pose = core::tip_pose(p, psi);
    const Vector3 gains(core::force_noise_gain(p, psi, Vector3::UnitX()),
                        core::force_noise_gain(p, psi, Vector3::UnitY()),
                        core::force_noise_gain(p, psi, Vector3::UnitZ()));
    if (as_json) {
      json screws = json::array();
      for (const core::Screw& s : a.sensible_screws) {
        screws.push_back({{"pitch_mm", s.infinite_pitch ? json("inf") : json(core::m_to_mm(s.pitch_m))},
                          {"infinite_pitch", s.infinite_pitch},
                          {"direction", json_vector(s.direction_B)},
                          {"point_mm", json_vector(core::m_to_mm(s.point_B_m))}});
      }
      const json j = {
          {"theta_deg", config.theta_deg},
          {"delta_deg", config.delta_deg},
          {"length_mm", core::m_to_mm(p.length_m)},
          {"J_x_psi", json_matrix(a.J_x_psi_mm)},
          {"singular_values", json_vector(a.singular_values)},
          {"rank", a.rank},
          {"condition_number", json_number(a.condition_number)},
          {"U_x", json_matrix(a.U_x)},
          {"V_x", json_matrix(a.V_x)},
          {"sensible_screws", screws},
          {"insensible_basis", json_matrix(a.insensible_basis)},
          {"tip_position_mm", json_vector(core::m_to_mm(pose.p_BT_B))},
          {"force_noise_gain",
           {{"x", json_number(gains(0))}, {"y", json_number(gains(1))}, {"z", json_number(gains(2))}}},
      };
      ctx.out << j.dump() << "\n";
      return;
    }
    std::ostream& out = ctx.out;
    out << "Screw analysis at " << configuration_line(config, p) << "\n\n";
    print_matrix(out, "J_x_psi (Eq. 6; linear rows in mm/rad, angular rows dimensionless):", a.J_x_psi_mm);
    out << "\n";
    print_matrix(out, "U_x (left singular vectors; columns 1..2 sensible, 3..6 insensible):", a.U_x);
    out << "\n";
    out << fmt::format("D_x: singular values {:.4f}, {:.4f} mm/rad (rank {}, condition number {})\n",
                       a.singular_values(0), a.singular_values(1), a.rank,
                       std::isfinite(a.condition_number) ? fmt::format("{:.4f}", a.condition_number) : "inf");
    print_matrix(out, "V_x:", a.V_x);
    out << "\nSensible wrench screws (Eq. 31, at the tip, frame B):\n";
    for (std::size_t i = 0; i < a.sensible_screws.size(); ++i) {
      const core::Screw& s = a.sensible_screws[i];
      if (s.infinite_pitch) {
        out << fmt::format("  u{}: pure moment (infinite pitch) about {}\n", i + 1,
                           format_vector(s.direction_B));
      } else {
        out << fmt::format("  u{}: pitch {:.4f} mm, direction {}, point on axis {} mm\n", i + 1,
                           tidy(core::m_to_mm(s.pitch_m), 4), format_vector(s.direction_B),
                           format_vector(core::m_to_mm(s.point_B_m)));
      }
    }
    out << "\n";
    print_matrix(out, "Insensible basis (Nul(J_x_psi^T), Eq. 30):", a.insensible_basis);
    out << "\n"
        << "Tip position: " << format_vector(core::m_to_mm(pose.p_BT_B), 3) << " mm\n"
        << fmt::format(
               "Force noise gain (tip force std per unit joint-force noise): x {:.4f}, y {:.4f}, z {:.4f}\n",
               gains(0), gains(1), gains(2));
  }
};

// --- statics -------------------------------------------------------------------------

struct StaticsCommand {
  ParameterFlags params;
  ConfigurationFlags config;
  std::vector<double> force_g;
  std::vector<double> moment_gmm{0.0, 0.0, 0.0};
  bool as_json = false;

  void run(CommandContext& ctx) const {
    const RobotParameters p = params.to_parameters();
    const Configuration psi = config.to_configuration(p);
    require_finite("--force-g", force_g);
    require_finite("--moment-gmm", moment_gmm);
    const Vector6 W = wrench_from_edge_units(to_vector3(force_g), to_vector3(moment_gmm));
    const Vector3 tau_g = core::actuation_forces(p, psi, W) / core::kNewtonsPerGramForce;  // Eq. (15)
    if (as_json) {
      const json j = {{"theta_deg", config.theta_deg},
                      {"delta_deg", config.delta_deg},
                      {"force_g", force_g},
                      {"moment_gmm", moment_gmm},
                      {"tau_g", json_vector(tau_g)}};
      ctx.out << j.dump() << "\n";
      return;
    }
    ctx.out << "Actuation forces holding " << configuration_line(config, p) << "\n"
            << "under the tip force " << format_vector(to_vector3(force_g), 3) << " g and moment "
            << format_vector(to_vector3(moment_gmm), 3) << " g*mm (Eq. 15):\n"
            << fmt::format("  tau_1 = {:>12.6f} g\n  tau_2 = {:>12.6f} g\n  tau_3 = {:>12.6f} g\n", tau_g(0),
                           tau_g(1), tau_g(2));
  }
};

// --- sense ---------------------------------------------------------------------------

struct SenseCommand {
  ParameterFlags params;
  ConfigurationFlags config;
  std::vector<double> tau_g;
  std::vector<double> tare_g;
  std::string prior = "xy-plane";
  std::vector<double> normal;
  std::vector<double> tangent;
  bool as_json = false;

  static Vector3 unit_from(const std::string& flag, const std::vector<double>& v) {
    require_finite(flag, v);
    const Vector3 u = to_vector3(v);
    if (u.norm() < 1e-9) throw UsageError(flag + ": must be a nonzero vector");
    return u.normalized();
  }

  core::WrenchPrior make_prior() const {
    if (prior == "none") return core::WrenchPrior::none();
    if (prior == "xy-plane") return core::WrenchPrior::xy_plane();
    if (normal.empty()) throw UsageError("--normal: required by --prior " + prior);
    const Vector3 n = unit_from("--normal", normal);
    if (prior == "normal") return core::WrenchPrior::frictionless_normal(n);
    // point-friction
    if (tangent.empty()) throw UsageError("--tangent: required by --prior point-friction");
    const Vector3 t = unit_from("--tangent", tangent);
    if (std::abs(n.dot(t)) > 1e-6) throw UsageError("--tangent: must be orthogonal to --normal");
    return core::WrenchPrior::point_contact_with_friction(n, t);
  }

  void run(CommandContext& ctx) const {
    const RobotParameters p = params.to_parameters();
    const Configuration psi = config.to_configuration(p);
    require_finite("--tau-g", tau_g);
    require_finite("--tare-g", tare_g);
    const core::WrenchPrior wrench_prior = make_prior();
    std::optional<Vector3> tare_N;
    if (!tare_g.empty()) tare_N = to_vector3(tare_g) * core::kNewtonsPerGramForce;
    const core::IntrinsicForceSensor sensor(p);
    const core::SensedWrench s =
        sensor.sense(psi, to_vector3(tau_g) * core::kNewtonsPerGramForce, wrench_prior, tare_N);
    // The residual is a generalized force of Eq. (16) (N m per rad): reported in g*mm.
    const double residual_gmm = s.residual * kGramMillimetresPerNewtonMetre;
    const Vector3 force_g = s.force_B() / core::kNewtonsPerGramForce;
    const Vector3 moment_gmm = s.moment_B() * kGramMillimetresPerNewtonMetre;
    if (as_json) {
      const json j = {{"theta_deg", config.theta_deg},     {"delta_deg", config.delta_deg},
                      {"prior", wrench_prior.name()},      {"tared", tare_N.has_value()},
                      {"force_g", json_vector(force_g)},   {"moment_gmm", json_vector(moment_gmm)},
                      {"residual", residual_gmm},          {"residual_unit", "g*mm"},
                      {"sensible", wrench_json(s.W_sb_B)}, {"insensible", wrench_json(s.W_isb_B)}};
      ctx.out << j.dump() << "\n";
      return;
    }
    ctx.out << "Sensed tip wrench at " << configuration_line(config, p) << "\n"
            << "prior " << wrench_prior.name() << (tare_N ? ", tared" : "") << " (Eqs. 16-20):\n"
            << "  force     " << format_vector(force_g, 6) << " g\n"
            << "  moment    " << format_vector(moment_gmm, 6) << " g*mm\n"
            << fmt::format("  residual  {:.3g} g*mm (consistency of the prior with the joint forces)\n",
                           residual_gmm)
            << "  sensible part   force " << format_vector(s.W_sb_B.head<3>() / core::kNewtonsPerGramForce, 6)
            << " g, moment " << format_vector(s.W_sb_B.tail<3>() * kGramMillimetresPerNewtonMetre, 6)
            << " g*mm\n";
  }
};

template <typename Command>
void attach(CLI::App& cmd, CommandContext& ctx, std::shared_ptr<Command> command) {
  command->params.add_to(cmd);
  cmd.add_flag("--json", command->as_json, "print one JSON object");
  cmd.callback([&ctx, command] { command->run(ctx); });
}

}  // namespace

void register_core_commands(CLI::App& app, CommandContext& ctx) {
  {
    auto command = std::make_shared<AnalyzeCommand>();
    CLI::App* cmd = app.add_subcommand(
        "analyze",
        "SVD and screw analysis of J_x_psi at one configuration: sensible and insensible wrenches");
    command->config.add_to(*cmd);
    attach(*cmd, ctx, command);
  }
  {
    auto command = std::make_shared<StaticsCommand>();
    CLI::App* cmd = app.add_subcommand(
        "statics", "actuation forces tau (grams-force) that hold a configuration under a tip wrench");
    command->config.add_to(*cmd);
    cmd->add_option("--force-g", command->force_g, "tip force FX FY FZ in grams-force, frame B")
        ->required()
        ->expected(3);
    cmd->add_option("--moment-gmm", command->moment_gmm, "tip moment MX MY MZ in g*mm, frame B")
        ->expected(3)
        ->capture_default_str();
    attach(*cmd, ctx, command);
  }
  {
    auto command = std::make_shared<SenseCommand>();
    CLI::App* cmd = app.add_subcommand(
        "sense", "intrinsic force sensing: the tip wrench from the backbone forces tau (grams-force)");
    command->config.add_to(*cmd);
    cmd->add_option("--tau-g", command->tau_g, "actuation forces T1 T2 T3 in grams-force")
        ->required()
        ->expected(3);
    cmd->add_option(
           "--tare-g", command->tare_g,
           "baseline forces A B C (grams-force) at the same configuration out of contact: replaces grad E")
        ->expected(3);
    cmd->add_option("--prior", command->prior,
                    "a priori knowledge: xy-plane (force in the base XY-plane, no moment; the paper's), "
                    "point-friction (force in the plane of --normal and --tangent, no moment), "
                    "normal (force along --normal only), none")
        ->check(CLI::IsMember({"xy-plane", "point-friction", "normal", "none"}))
        ->capture_default_str();
    cmd->add_option("--normal", command->normal, "contact normal X Y Z in frame B (normalized)")->expected(3);
    cmd->add_option("--tangent", command->tangent, "contact tangent X Y Z in frame B, for point-friction")
        ->expected(3);
    attach(*cmd, ctx, command);
  }
}

}  // namespace palp::cli
