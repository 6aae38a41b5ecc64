#include "palp/mapping/field/stiffness_grid.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <cmath>
#include <stdexcept>
#include <string>

namespace palp::field {

namespace {

std::string point_name(int ix, int iy) { return "(" + std::to_string(ix) + ", " + std::to_string(iy) + ")"; }

}  // namespace

StiffnessGrid StiffnessGrid::from_records(const FieldGeometry& geometry,
                                          std::span<const GridRecord> records) {
  StiffnessGrid grid;
  grid.filled_ = ScalarField(geometry, 0.0);
  grid.state_.assign(geometry.size(), PointState::missing);
  std::vector<bool> seen(geometry.size(), false);
  std::vector<bool> known(geometry.size(), false);
  for (const GridRecord& r : records) {
    if (!geometry.contains(r.ix, r.iy)) {
      throw std::invalid_argument("grid record " + point_name(r.ix, r.iy) + " lies outside the " +
                                  std::to_string(geometry.nx) + " x " + std::to_string(geometry.ny) +
                                  " grid");
    }
    const std::size_t i = grid.filled_.index(r.ix, r.iy);
    if (seen[i]) throw std::invalid_argument("two grid records for point " + point_name(r.ix, r.iy));
    seen[i] = true;
    if (r.flagged || !std::isfinite(r.stiffness_n_per_mm)) {
      grid.state_[i] = PointState::flagged;
      continue;
    }
    grid.state_[i] = PointState::measured;
    grid.filled_.values[i] = r.stiffness_n_per_mm;
    known[i] = true;
    ++grid.measured_;
  }
  if (grid.measured_ == 0) throw std::invalid_argument("stiffness grid has no measured (unflagged) point");
  fill_masked_harmonic(grid.filled_, known);
  return grid;
}

std::vector<GridPoint> StiffnessGrid::masked_points() const {
  std::vector<GridPoint> out;
  const FieldGeometry& g = geometry();
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      if (masked(ix, iy)) out.push_back({ix, iy, state(ix, iy)});
    }
  }
  return out;
}

void fill_masked_harmonic(ScalarField& field, const std::vector<bool>& known) {
  const FieldGeometry& g = field.geometry;
  if (known.size() != g.size()) throw std::invalid_argument("fill mask size does not match the field");
  std::vector<int> unknown_index(g.size(), -1);
  int n_unknown = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (!known[i]) unknown_index[i] = n_unknown++;
  }
  if (n_unknown == 0) return;
  if (n_unknown == static_cast<int>(g.size()))
    throw std::invalid_argument("cannot fill a field with no known point");

  // Graph Laplacian restricted to the unknowns: deg * u_i - sum(unknown neighbours) = sum(known
  // neighbours). Symmetric positive definite because every connected hole touches a known point.
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(n_unknown) * 5);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_unknown);
  constexpr int kDx[4] = {1, -1, 0, 0};
  constexpr int kDy[4] = {0, 0, 1, -1};
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      const int row = unknown_index[field.index(ix, iy)];
      if (row < 0) continue;
      int degree = 0;
      for (int k = 0; k < 4; ++k) {
        const int jx = ix + kDx[k];
        const int jy = iy + kDy[k];
        if (!g.contains(jx, jy)) continue;  // zero flux across the grid's edge
        ++degree;
        const std::size_t j = field.index(jx, jy);
        if (unknown_index[j] >= 0) {
          triplets.emplace_back(row, unknown_index[j], -1.0);
        } else {
          rhs[row] += field.values[j];
        }
      }
      triplets.emplace_back(row, row, static_cast<double>(degree));
    }
  }
  Eigen::SparseMatrix<double> laplacian(n_unknown, n_unknown);
  laplacian.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(laplacian);
  if (solver.info() != Eigen::Success)
    throw std::runtime_error("harmonic fill: Laplacian factorisation failed");
  const Eigen::VectorXd u = solver.solve(rhs);
  for (std::size_t i = 0; i < g.size(); ++i) {
    if (unknown_index[i] >= 0) field.values[i] = u[unknown_index[i]];
  }
}

}  // namespace palp::field
