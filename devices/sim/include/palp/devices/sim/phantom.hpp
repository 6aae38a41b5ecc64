#pragma once
// The silicone phantom fixed to the stage top (sample frame K), its contact mechanics and
// its ground truth. SI units (m, Pa, N) everywhere in this interface; K-frame coordinates.
//
// Geometry: a block [0, size_x] x [0, size_y] in K's xy, its bottom at z = 0, its top a
// plane through (size_x/2, size_y/2, thickness) rising along +x by tan(tilt_x) and along +y
// by tan(tilt_y). Spherical steel inclusions (rigid) sit below the surface.
//
// Contact (phantom-physics.md): a rigid sphere of radius R indenting the surface by d,
//   F_n = (4/3) E* sqrt(R) d^(3/2) * f(chi),   E* = E / (1 - nu^2)       (Hertz)
//   f(chi) = 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 + 0.0975 chi^4  (Dimitriadis 2002)
//   chi = sqrt(R d) / h, h the local layer thickness: over a ball of radius R_b whose top is
//   h0 below the surface, h(rho) = h0 + R_b - sqrt(R_b^2 - rho^2) (measured vertically),
//   else the block's local thickness. The Dimitriadis polynomial is a fit for chi <~ 1; we
//   saturate chi smoothly at chi_max: chi_eff = chi / (1 + (chi/chi_max)^4)^(1/4).
// E is the local modulus E0 (1 + g(x, y)) with g a smooth Gaussian random field (seeded sum
// of random Fourier modes: zero mean, std relative_std, correlation exp(-r^2 / (2 l^2))).
// Friction: Coulomb, mu F_n along the sliding direction, regularised
// F_t = mu F_n v_t / sqrt(|v_t|^2 + v0^2) (no stick state, so the force is a function of
// the current state only).

#include <vector>

#include <Eigen/Core>

#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

struct Inclusion {
  Eigen::Vector2d centre_K_m = Eigen::Vector2d::Zero();  // x, y in K
  double radius_m = 0.0;
  double depth_m = 0.0;  // top below the surface
};

// Result of a contact evaluation, all expressed in K (axes parallel to the stage frame S).
struct PhantomContact {
  bool in_contact = false;
  double penetration_m = 0.0;                                  // d >= 0
  Eigen::Vector3d normal_K = Eigen::Vector3d::UnitZ();         // outward unit normal of the surface
  Eigen::Vector2d point_K_m = Eigen::Vector2d::Zero();         // contact point's x, y
  double modulus_pa = 0.0;                                     // local E
  double layer_thickness_m = 0.0;                              // local h
  double chi = 0.0;                                            // sqrt(R d)/h before saturation
  double thin_layer_factor = 1.0;                              // f(chi_eff)
  double normal_force_n = 0.0;                                 // F_n >= 0
  Eigen::Vector3d friction_force_K = Eigen::Vector3d::Zero();  // on the sphere
  Eigen::Vector3d force_K = Eigen::Vector3d::Zero();           // total force on the sphere
};

class Phantom {
 public:
  explicit Phantom(const PhantomConfig& config);  // validates (ConfigError "simulator.phantom.<key>")

  // --- ground truth ----------------------------------------------------------------------
  bool inside_footprint(double x_m, double y_m) const;
  double surface_height_m(double x_m, double y_m) const;  // z of the top plane in K
  Eigen::Vector3d surface_normal_K() const;               // outward unit normal of the plane
  double modulus_pa(double x_m, double y_m) const;        // local E
  double field(double x_m, double y_m) const;             // E / E0 - 1
  double layer_thickness_m(double x_m, double y_m) const;
  const std::vector<Inclusion>& inclusions() const { return inclusions_; }
  // F_n / d for a sphere of radius R indenting by d at (x, y), in N/m (the stiffness a probe
  // of depth d reports): the normal-indentation model above with E and h taken at (x, y).
  double stiffness_n_per_m(double x_m, double y_m, double depth_m, double sphere_radius_m) const;
  double normal_force_n(double x_m, double y_m, double depth_m, double sphere_radius_m) const;

  // --- contact -------------------------------------------------------------------------
  // A rigid sphere of radius R centred at c_K (sample frame), moving relative to the
  // sample with velocity v_K (sphere minus surface; friction opposes it).
  PhantomContact contact(const Eigen::Vector3d& c_K_m, double radius_m,
                         const Eigen::Vector3d& v_K_m_per_s) const;

  // Pure functions of the model, exposed for tests.
  static double hertz_force_n(double reduced_modulus_pa, double radius_m, double depth_m);
  static double dimitriadis_factor(double chi);  // the polynomial, no saturation
  static double saturate_chi(double chi, double chi_max);

  const PhantomConfig& config() const { return config_; }

 private:
  struct Mode {
    double kx, ky, phase;
  };
  PhantomConfig config_;
  std::vector<Inclusion> inclusions_;
  std::vector<Mode> modes_;
  double slope_x_ = 0.0, slope_y_ = 0.0;
};

}  // namespace palp::devices::sim
