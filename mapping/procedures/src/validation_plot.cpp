#include "palp/mapping/procedures/validation_plot.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "palp/mapping/field/atomic_file.hpp"
#include "palp/mapping/field/opencv.hpp"
#include "palp/mapping/field/ticks.hpp"

namespace palp::procedures {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr int kPlotSidePx = 460;
constexpr int kMarginLeft = 80;
constexpr int kMarginTop = 60;
constexpr int kMarginBottom = 70;
constexpr int kMarginRight = 230;
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kGrid(225, 225, 225);
const cv::Scalar kWhite(255, 255, 255);
// BGR, distinguishable in print and for the common colour-vision deficiencies (Okabe-Ito).
const std::array<cv::Scalar, 6> kColours{cv::Scalar(178, 114, 0),  cv::Scalar(0, 94, 213),
                                         cv::Scalar(115, 158, 0),  cv::Scalar(167, 121, 204),
                                         cv::Scalar(233, 180, 86), cv::Scalar(66, 228, 240)};

void put_text(cv::Mat& img, const std::string& text, cv::Point origin, double scale, int thickness = 1,
              const cv::Scalar& colour = kInk) {
  cv::putText(img, text, origin, kFont, scale, colour, thickness, cv::LINE_AA);
}

cv::Size text_size(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline);
}

void draw_cross(cv::Mat& img, cv::Point p, const cv::Scalar& colour) {
  constexpr int r = 5;
  cv::line(img, {p.x - r, p.y - r}, {p.x + r, p.y + r}, colour, 2, cv::LINE_AA);
  cv::line(img, {p.x - r, p.y + r}, {p.x + r, p.y - r}, colour, 2, cv::LINE_AA);
}

}  // namespace

std::string render_validation_plot(const std::vector<ValidationRow>& rows, const ValidationSummary& summary,
                                   const std::string& title) {
  if (rows.empty()) throw std::invalid_argument("validation plot: no rows");
  // Equal scales on both axes (forces in a plane), the origin and every point inside.
  Eigen::Vector2d lo_g = Eigen::Vector2d::Zero();
  Eigen::Vector2d hi_g = Eigen::Vector2d::Zero();
  for (const auto& r : rows) {
    lo_g = lo_g.cwiseMin(r.actual_g).cwiseMin(r.sensed_g);
    hi_g = hi_g.cwiseMax(r.actual_g).cwiseMax(r.sensed_g);
  }
  const double span = std::max(1.0, (hi_g - lo_g).maxCoeff()) * 1.15;
  const Eigen::Vector2d lo = (lo_g + hi_g) / 2.0 - Eigen::Vector2d::Constant(span / 2.0);
  const field::Ticks x_ticks = field::nice_ticks(lo.x(), lo.x() + span, 8);
  const field::Ticks y_ticks = field::nice_ticks(lo.y(), lo.y() + span, 8);
  const int width = kMarginLeft + kPlotSidePx + kMarginRight;
  const int height = kMarginTop + kPlotSidePx + kMarginBottom;
  cv::Mat img(height, width, CV_8UC3, kWhite);
  auto px = [&](double x_g, double y_g) {
    const double u = (x_g - lo.x()) / span;
    const double v = (y_g - lo.y()) / span;
    return cv::Point(kMarginLeft + static_cast<int>(std::lround(u * kPlotSidePx)),
                     kMarginTop + kPlotSidePx - static_cast<int>(std::lround(v * kPlotSidePx)));
  };
  for (double t : x_ticks.values) {
    const cv::Point a = px(t, lo.y());
    cv::line(img, {a.x, kMarginTop}, {a.x, kMarginTop + kPlotSidePx}, kGrid, 1);
    const std::string label = field::format_tick(t, x_ticks.decimals);
    const cv::Size s = text_size(label, 0.45);
    put_text(img, label, {a.x - s.width / 2, kMarginTop + kPlotSidePx + 20}, 0.45);
  }
  for (double t : y_ticks.values) {
    const cv::Point b = px(lo.x(), t);
    cv::line(img, {kMarginLeft, b.y}, {kMarginLeft + kPlotSidePx, b.y}, kGrid, 1);
    const std::string label = field::format_tick(t, y_ticks.decimals);
    const cv::Size s = text_size(label, 0.45);
    put_text(img, label, {kMarginLeft - s.width - 8, b.y + s.height / 2}, 0.45);
  }
  const cv::Point origin = px(0.0, 0.0);
  cv::line(img, {origin.x, kMarginTop}, {origin.x, kMarginTop + kPlotSidePx}, cv::Scalar(160, 160, 160), 1);
  cv::line(img, {kMarginLeft, origin.y}, {kMarginLeft + kPlotSidePx, origin.y}, cv::Scalar(160, 160, 160), 1);
  cv::rectangle(img, {kMarginLeft, kMarginTop}, {kMarginLeft + kPlotSidePx, kMarginTop + kPlotSidePx}, kInk,
                1);
  put_text(img, "X (g), base frame", {kMarginLeft + kPlotSidePx / 2 - 70, height - 25}, 0.55);
  put_text(img, "Y (g)", {12, kMarginTop - 14}, 0.55);
  put_text(img, title, {kMarginLeft, 32}, 0.65, 1);

  // One colour per configuration, in plan order.
  std::vector<std::pair<double, double>> configurations;
  auto colour_of = [&](const ValidationRow& r) {
    const auto key = std::make_pair(r.theta_deg, r.delta_deg);
    auto it = std::find(configurations.begin(), configurations.end(), key);
    if (it == configurations.end()) {
      configurations.push_back(key);
      it = configurations.end() - 1;
    }
    return kColours[static_cast<std::size_t>(it - configurations.begin()) % kColours.size()];
  };
  for (const auto& r : rows) {
    const cv::Scalar c = colour_of(r);
    cv::circle(img, px(r.actual_g.x(), r.actual_g.y()), 7, c, 2, cv::LINE_AA);
    draw_cross(img, px(r.sensed_g.x(), r.sensed_g.y()), c);
  }

  const int lx = kMarginLeft + kPlotSidePx + 20;
  int ly = kMarginTop + 12;
  for (std::size_t i = 0; i < configurations.size(); ++i) {
    const cv::Scalar& c = kColours[i % kColours.size()];
    cv::circle(img, {lx + 8, ly - 5}, 7, c, 2, cv::LINE_AA);
    put_text(img, fmt::format("theta {:g}, delta {:g}", configurations[i].first, configurations[i].second),
             {lx + 24, ly}, 0.45);
    ly += 24;
  }
  ly += 10;
  cv::circle(img, {lx + 8, ly - 5}, 7, kInk, 2, cv::LINE_AA);
  put_text(img, "actual", {lx + 24, ly}, 0.45);
  ly += 24;
  draw_cross(img, {lx + 8, ly - 5}, kInk);
  put_text(img, "sensed (mean)", {lx + 24, ly}, 0.45);
  ly += 34;
  put_text(img, "error (actual - sensed)", {lx, ly}, 0.45);
  ly += 22;
  put_text(img, fmt::format("{:.2f} +- {:.2f} g", summary.error_mean_g, summary.error_std_g), {lx, ly}, 0.55);

  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png, {cv::IMWRITE_PNG_COMPRESSION, 9}))
    throw std::runtime_error("validation plot: PNG encoding failed");
  return std::string(png.begin(), png.end());
}

void write_validation_plot(const std::filesystem::path& path, const std::vector<ValidationRow>& rows,
                           const ValidationSummary& summary, const std::string& title) {
  field::detail::write_file_atomically(path, render_validation_plot(rows, summary, title), "validation plot");
}

}  // namespace palp::procedures
