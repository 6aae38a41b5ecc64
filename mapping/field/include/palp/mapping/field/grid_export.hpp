#pragma once
// Map files for analysis elsewhere (all positions in stage mm, values in the field's units, N/mm
// for stiffness maps):
//
// - Field CSV (wide): the first row is `y_mm\x_mm` followed by every x position; then one row
//   per y position, ascending, starting with that y and followed by the values along x. Loads as a
//   matrix in any spreadsheet or `numpy.genfromtxt(f, delimiter=",")` ([1:, 1:] are the values).
// - Grid CSV (long): `ix,iy,x_mm,y_mm,stiffness_n_per_mm,state` per measurement grid point, state
//   `measured`, `flagged` or `missing`; a masked point's stiffness is its fill value.
// - Raw float32: the values as little-endian IEEE float32, row-major with rows along y ascending
//   (x fastest), nx * ny * 4 bytes, and a JSON sidecar `<file>.json` with nx, ny, x0_mm, y0_mm,
//   step_mm, units, dtype, byte_order and layout (e.g. `numpy.fromfile(f, "<f4").reshape(ny, nx)`).
//
// Writers and readers throw std::runtime_error naming the file (and line) on any failure. A
// writer replaces its file only once the new one is complete (a temporary file beside it, then
// a rename): a full disk never leaves a truncated file.

#include <filesystem>
#include <string>

#include "palp/mapping/field/scalar_field.hpp"
#include "palp/mapping/field/stiffness_grid.hpp"

namespace palp::field {

void write_field_csv(const std::filesystem::path& path, const ScalarField& field);
[[nodiscard]] ScalarField read_field_csv(const std::filesystem::path& path);

void write_grid_csv(const std::filesystem::path& path, const StiffnessGrid& grid);

// The sidecar of raw file `data` is `data` with ".json" appended.
[[nodiscard]] std::filesystem::path raw_sidecar_path(const std::filesystem::path& data);
void write_field_raw(const std::filesystem::path& data, const ScalarField& field,
                     const std::string& units = "N/mm");
[[nodiscard]] ScalarField read_field_raw(const std::filesystem::path& data);

}  // namespace palp::field
