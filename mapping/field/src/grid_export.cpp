#include "palp/mapping/field/grid_export.hpp"

#include <fmt/format.h>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "palp/mapping/field/atomic_file.hpp"

namespace palp::field {

namespace {

constexpr const char* kCorner = "y_mm\\x_mm";

std::runtime_error file_error(const std::filesystem::path& path, const std::string& what) {
  return std::runtime_error(path.string() + ": " + what);
}

std::vector<double> parse_row(const std::string& line, const std::filesystem::path& path, int line_no,
                              bool skip_first) {
  std::vector<double> out;
  std::size_t pos = 0;
  bool first = true;
  while (pos <= line.size()) {
    std::size_t end = line.find(',', pos);
    if (end == std::string::npos) end = line.size();
    std::string_view cell(line.data() + pos, end - pos);
    while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ')) cell.remove_suffix(1);
    while (!cell.empty() && cell.front() == ' ') cell.remove_prefix(1);
    if (!(first && skip_first)) {
      double v = 0.0;
      const auto [p, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
      if (ec != std::errc() || p != cell.data() + cell.size()) {
        throw file_error(path, fmt::format("line {}: '{}' is not a number", line_no, cell));
      }
      out.push_back(v);
    }
    first = false;
    pos = end + 1;
  }
  return out;
}

// Origin and step of equally spaced coordinates.
void axis_from(const std::vector<double>& c, double& origin, double& step, const std::filesystem::path& path,
               const char* name) {
  origin = c.front();
  step = c.size() > 1 ? (c.back() - c.front()) / static_cast<double>(c.size() - 1) : 1.0;
  if (!(step > 0.0)) throw file_error(path, fmt::format("{} positions are not ascending", name));
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (std::abs(c[i] - (origin + static_cast<double>(i) * step)) > 1e-6 * std::max(1.0, std::abs(c[i]))) {
      throw file_error(path, fmt::format("{} positions are not equally spaced", name));
    }
  }
}

const char* state_name(PointState s) {
  switch (s) {
    case PointState::measured: return "measured";
    case PointState::flagged: return "flagged";
    case PointState::missing: return "missing";
  }
  return "missing";
}

std::uint32_t to_little(std::uint32_t v) {
  if constexpr (std::endian::native == std::endian::big) {
    v = ((v & 0xffu) << 24) | ((v & 0xff00u) << 8) | ((v >> 8) & 0xff00u) | (v >> 24);
  }
  return v;
}

}  // namespace

void write_field_csv(const std::filesystem::path& path, const ScalarField& field) {
  const FieldGeometry& g = field.geometry;
  g.validate();
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "{}", kCorner);
  for (int ix = 0; ix < g.nx; ++ix) fmt::format_to(std::back_inserter(buf), ",{:.10g}", g.x_mm(ix));
  buf.push_back('\n');
  for (int iy = 0; iy < g.ny; ++iy) {
    fmt::format_to(std::back_inserter(buf), "{:.10g}", g.y_mm(iy));
    const double* row = field.row(iy);
    for (int ix = 0; ix < g.nx; ++ix) fmt::format_to(std::back_inserter(buf), ",{:.7g}", row[ix]);
    buf.push_back('\n');
  }
  detail::write_file_atomically(path, std::string_view(buf.data(), buf.size()), "map file");
}

ScalarField read_field_csv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw file_error(path, "cannot open for reading");
  std::string line;
  if (!std::getline(in, line) || line.rfind(kCorner, 0) != 0) {
    throw file_error(path, fmt::format("line 1: expected a header starting with {}", kCorner));
  }
  const std::vector<double> xs = parse_row(line, path, 1, true);
  if (xs.empty()) throw file_error(path, "line 1: no x positions");
  std::vector<double> ys;
  std::vector<double> values;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<double> row = parse_row(line, path, line_no, false);
    if (row.size() != xs.size() + 1) {
      throw file_error(path, fmt::format("line {}: {} value{}, expected {}", line_no, row.size() - 1,
                                         row.size() == 2 ? "" : "s", xs.size()));
    }
    ys.push_back(row.front());
    values.insert(values.end(), row.begin() + 1, row.end());
  }
  if (ys.empty()) throw file_error(path, "no data rows");
  FieldGeometry g;
  g.nx = static_cast<int>(xs.size());
  g.ny = static_cast<int>(ys.size());
  double sx = 1.0, sy = 1.0;
  axis_from(xs, g.x0_mm, sx, path, "x");
  axis_from(ys, g.y0_mm, sy, path, "y");
  if (g.nx > 1 && g.ny > 1 && std::abs(sx - sy) > 1e-6 * sx) throw file_error(path, "x and y steps differ");
  g.step_mm = g.nx > 1 ? sx : sy;
  ScalarField field(g);
  field.values = std::move(values);
  return field;
}

void write_grid_csv(const std::filesystem::path& path, const StiffnessGrid& grid) {
  const FieldGeometry& g = grid.geometry();
  fmt::memory_buffer buf;
  fmt::format_to(std::back_inserter(buf), "ix,iy,x_mm,y_mm,stiffness_n_per_mm,state\n");
  for (int iy = 0; iy < g.ny; ++iy) {
    for (int ix = 0; ix < g.nx; ++ix) {
      fmt::format_to(std::back_inserter(buf), "{},{},{:.10g},{:.10g},{:.7g},{}\n", ix, iy, g.x_mm(ix),
                     g.y_mm(iy), grid.filled().at(ix, iy), state_name(grid.state(ix, iy)));
    }
  }
  detail::write_file_atomically(path, std::string_view(buf.data(), buf.size()), "grid file");
}

std::filesystem::path raw_sidecar_path(const std::filesystem::path& data) {
  std::filesystem::path p = data;
  p += ".json";
  return p;
}

void write_field_raw(const std::filesystem::path& data, const ScalarField& field, const std::string& units) {
  const FieldGeometry& g = field.geometry;
  g.validate();
  std::vector<std::uint32_t> words(field.values.size());
  for (std::size_t i = 0; i < words.size(); ++i) {
    words[i] = to_little(std::bit_cast<std::uint32_t>(static_cast<float>(field.values[i])));
  }
  detail::write_file_atomically(
      data, std::string_view(reinterpret_cast<const char*>(words.data()), words.size() * 4), "map file");

  const nlohmann::json header = {
      {"format", "palpate-field"},
      {"version", 1},
      {"data_file", data.filename().string()},
      {"dtype", "float32"},
      {"byte_order", "little"},
      {"layout", "row-major, rows along y ascending from y0_mm, x ascending within a row"},
      {"nx", g.nx},
      {"ny", g.ny},
      {"x0_mm", g.x0_mm},
      {"y0_mm", g.y0_mm},
      {"step_mm", g.step_mm},
      {"units", units},
  };
  detail::write_file_atomically(raw_sidecar_path(data), header.dump(2) + '\n', "map file");
}

ScalarField read_field_raw(const std::filesystem::path& data) {
  const std::filesystem::path side = raw_sidecar_path(data);
  std::ifstream hs(side);
  if (!hs) throw file_error(side, "cannot open for reading");
  FieldGeometry g;
  try {
    const nlohmann::json h = nlohmann::json::parse(hs);
    if (h.at("dtype") != "float32" || h.at("byte_order") != "little") {
      throw file_error(side, "only little-endian float32 data is supported");
    }
    g.nx = h.at("nx").get<int>();
    g.ny = h.at("ny").get<int>();
    g.x0_mm = h.at("x0_mm").get<double>();
    g.y0_mm = h.at("y0_mm").get<double>();
    g.step_mm = h.at("step_mm").get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw file_error(side, std::string("bad header: ") + e.what());
  }
  try {
    g.validate();
  } catch (const std::invalid_argument& e) {
    throw file_error(side, e.what());
  }
  std::ifstream in(data, std::ios::binary);
  if (!in) throw file_error(data, "cannot open for reading");
  std::vector<std::uint32_t> words(g.size());
  in.read(reinterpret_cast<char*>(words.data()), static_cast<std::streamsize>(words.size() * 4));
  if (in.gcount() != static_cast<std::streamsize>(words.size() * 4) ||
      in.peek() != std::char_traits<char>::eof()) {
    throw file_error(data,
                     fmt::format("size does not match the header's {} x {} float32 values", g.nx, g.ny));
  }
  ScalarField field(g);
  for (std::size_t i = 0; i < words.size(); ++i) field.values[i] = std::bit_cast<float>(to_little(words[i]));
  return field;
}

}  // namespace palp::field
