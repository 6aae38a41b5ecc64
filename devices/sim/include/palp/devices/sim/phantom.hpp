#pragma once
// The silicone phantom fixed to the stage top (sample frame K), its contact mechanics and
// its ground truth. SI units (m, Pa, N) everywhere in this interface; K-frame coordinates.
//
// Geometry: a block [0, size_x] x [0, size_y] in K's xy, its bottom at z = 0, its top a
// height field through (size_x/2, size_y/2, thickness) rising along +x by tan(tilt_x) and
// along +y by tan(tilt_y), less the sag of a cylinder or dome (phantom_surface.hpp). K is the
// sample's own frame: the world turns it by yaw about its corner on the carriage, so the
// block's edges, balls, texture and tilt all turn with it. Spherical steel inclusions
// (rigid) sit below the surface, their tops `depth` below it along its normal (Inclusion).
//
// Contact with a curved top: the depth d is the sphere's overlap along the local normal at
// the foot nearest its centre (PhantomSurface::project), and Hertz's R is the effective
// radius of the pair, 1 / sqrt((1/R + k1)(1/R + k2)) with k1, k2 the top's principal
// curvatures (exact for a dome, sphere on sphere; the usual equivalent radius of the mildly
// elliptic contact of a sphere on a cylinder, whose shape factor is within a percent of 1 at
// R / R_cyl of a few percent). Over a ball the layer is measured along the ball's axis, so its
// thinnest point is at the ball's place on the top whatever the slope there (measured
// vertically it would sit R_b tan(slope) up the slope: a millimetre at 10 degrees); the block's
// own thickness, which only matters far from the balls, stays vertical.
//
// Contact (phantom-physics.md): a rigid sphere of radius R indenting the surface by d,
//   F_n = (4/3) E* sqrt(R) d^(3/2) * f(chi),   E* = E / (1 - nu^2)       (Hertz)
//   f(chi) = 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 + 0.0975 chi^4  (Dimitriadis 2002)
//   chi = sqrt(R d) / h, h the local layer thickness: over a ball of radius R_b whose top is
//   h0 below the surface, h(rho) = h0 + R_b - sqrt(R_b^2 - rho^2), rho and h measured across
//   and along the ball's axis (the top's normal at its place; vertical on a level top), else
//   the block's local thickness (vertical). The Dimitriadis polynomial is a fit for chi <~ 1; we
//   saturate chi smoothly at chi_max: chi_eff = chi / (1 + (chi/chi_max)^4)^(1/4).
// E is the local modulus E0 (1 + g(x, y)) with g a smooth Gaussian random field (seeded sum
// of random Fourier modes: zero mean, std relative_std, correlation exp(-r^2 / (2 l^2))).
// Friction: Coulomb, mu F_n along the sliding direction, regularised
// F_t = mu F_n v_t / sqrt(|v_t|^2 + v0^2) (no stick state, so the force is a function of
// the current state only).

#include <vector>

#include <Eigen/Core>

#include "palp/devices/sim/phantom_surface.hpp"
#include "palp/devices/sim/world_config.hpp"

namespace palp::devices::sim {

// A ball lies under the point of the top at its configured x, y (its place on the sample, what
// a map should show), its top `depth` below that point along the top's normal there; on a flat,
// level top that is straight below, as before.
struct Inclusion {
  Eigen::Vector2d centre_K_m = Eigen::Vector2d::Zero();  // x, y in K: the top's point over the ball
  double radius_m = 0.0;
  double depth_m = 0.0;                                   // top below the surface, along axis_K
  Eigen::Vector3d axis_K = Eigen::Vector3d::UnitZ();      // the top's normal at centre_K_m
  Eigen::Vector3d centre3_K_m = Eigen::Vector3d::Zero();  // (depth + radius) below it along axis_K
};

// Result of a contact evaluation, all expressed in K (the sample's frame: S turned by the yaw).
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
  double surface_height_m(double x_m, double y_m) const;           // z of the top in K
  Eigen::Vector3d surface_normal_K(double x_m, double y_m) const;  // outward unit normal there
  const PhantomSurface& surface() const { return surface_; }
  // Hertz's radius for a sphere of radius R on this top (R itself on a plane).
  double effective_radius_m(double sphere_radius_m) const;
  double modulus_pa(double x_m, double y_m) const;  // local E
  double field(double x_m, double y_m) const;       // E / E0 - 1
  double layer_thickness_m(double x_m, double y_m) const;
  const std::vector<Inclusion>& inclusions() const { return inclusions_; }
  // F_n / d for a sphere of radius R indenting by d at (x, y), in N/m (the stiffness a probe
  // of depth d reports): the normal-indentation model above with E and h taken at (x, y)
  // and the effective radius of the sphere on the top.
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
  PhantomSurface surface_;
};

}  // namespace palp::devices::sim
