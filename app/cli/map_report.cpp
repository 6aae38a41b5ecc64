#include "map_report.hpp"

#include <ostream>

#include <fmt/format.h>

namespace palp::cli {

void print_map_report(const scan::MapReport& report, std::ostream& out) {
  out << "map " << report.image.string() << "\n";
  if (!report.posterior_std_image.empty())
    out << "posterior std " << report.posterior_std_image.string() << "\n";
  if (!report.friction_ratio_image.empty())
    out << "friction ratio " << report.friction_ratio_image.string() << "\n";
  if (report.contact == "surface") {
    out << "contact: the surface through the points fitted to the force-indentation curves\n";
  } else if (report.contact == "fit") {
    out << "contact: the point fitted to each force-indentation curve\n";
  } else {
    out << "contact: the threshold crossing (probe.method = \"threshold\", or a scan stored before curves)\n";
  }
  if (!report.contact_image.empty()) out << "contact height " << report.contact_image.string() << "\n";
  if (report.peaks.empty()) {
    out << "no peaks above the background\n";
  } else {
    out << fmt::format("{:>4} {:>8} {:>8} {:>12} {:>12} {:>10}\n", "peak", "x_mm", "y_mm", "k_N_per_mm",
                       "prom_N_per_mm", "diam_mm");
    int rank = 1;
    for (const field::Peak& p : report.peaks) {
      out << fmt::format("{:>4} {:>8.2f} {:>8.2f} {:>12.3f} {:>12.3f} {:>10.2f}\n", rank++, p.x_mm, p.y_mm,
                         p.stiffness_n_per_mm, p.prominence_n_per_mm, p.diameter_mm);
    }
  }
  if (!report.modulus) return;
  const scan::ModulusMap& m = *report.modulus;
  out << fmt::format("modulus {} (Young's modulus, Hertz fit: min {:.1f}, median {:.1f}, max {:.1f} kPa)\n",
                     m.image.string(), m.min_kpa, m.median_kpa, m.max_kpa);
  if (!m.peaks.empty())
    out << fmt::format("{:>4} {:>8} {:>8} {:>12} {:>12} {:>10}\n", "peak", "x_mm", "y_mm", "E_kPa",
                       "prom_kPa", "diam_mm");
  int rank = 1;
  for (const field::Peak& p : m.peaks) {
    out << fmt::format("{:>4} {:>8.2f} {:>8.2f} {:>12.1f} {:>12.1f} {:>10.2f}\n", rank++, p.x_mm, p.y_mm,
                       p.stiffness_n_per_mm, p.prominence_n_per_mm, p.diameter_mm);
  }
}

}  // namespace palp::cli
