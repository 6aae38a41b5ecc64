#include "palp/mapping/field/heatmap.hpp"

#include <fmt/format.h>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string_view>

#include "palp/core/config_error.hpp"
#include "palp/mapping/field/atomic_file.hpp"
#include "palp/mapping/field/contours.hpp"
#include "palp/mapping/field/ticks.hpp"

namespace palp::field {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.55;
constexpr double kLabelScale = 0.7;
constexpr double kTitleScale = 0.85;
const cv::Scalar kInk(30, 30, 30);
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);

constexpr int kMarginLeft = 95;
constexpr int kMarginTop = 62;
constexpr int kMarginBottom = 95;
constexpr int kColorbarGap = 25;
constexpr int kColorbarWidth = 26;
constexpr int kMarginRight = 190;
constexpr int kMinMapSidePx = 60;
constexpr int kSubpixelShift = 4;  // cv drawing coordinates in 1/16 px

cv::Size text_size(const std::string& text, double scale, int thickness) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, thickness, &baseline);
}

void put_text(cv::Mat& img, const std::string& text, cv::Point origin, double scale, int thickness,
              const cv::Scalar& color) {
  cv::putText(img, text, origin, kFont, scale, color, thickness, cv::LINE_AA);
}

// Text readable over any colour: a dark halo under light letters.
void put_text_outlined(cv::Mat& img, const std::string& text, cv::Point origin, double scale) {
  put_text(img, text, origin, scale, 5, kBlack);
  put_text(img, text, origin, scale, 2, kWhite);
}

// Text reading bottom-to-top, centred on `center`, over the white margin.
void put_text_vertical(cv::Mat& img, const std::string& text, cv::Point center, double scale) {
  const cv::Size s = text_size(text, scale, 1);
  cv::Mat strip(s.height + 10, s.width + 4, CV_8UC3, kWhite);
  put_text(strip, text, {2, s.height + 3}, scale, 1, kInk);
  cv::Mat rotated;
  cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Rect where(center.x - rotated.cols / 2, center.y - rotated.rows / 2, rotated.cols, rotated.rows);
  const cv::Rect clipped = where & cv::Rect(0, 0, img.cols, img.rows);
  if (clipped.empty()) return;
  rotated(cv::Rect(clipped.x - where.x, clipped.y - where.y, clipped.width, clipped.height))
      .copyTo(img(clipped));
}

// Field coordinates (mm) to image pixels (continuous, pixel centres at integers).
struct Frame {
  cv::Rect map;  // map area in the image
  double x0_mm = 0, y_top_mm = 0, px_per_mm_x = 1, px_per_mm_y = 1;

  [[nodiscard]] cv::Point2d to_px(double x_mm, double y_mm) const {
    return {map.x + (x_mm - x0_mm) * px_per_mm_x - 0.5, map.y + (y_top_mm - y_mm) * px_per_mm_y - 0.5};
  }
  [[nodiscard]] static cv::Point fixed(cv::Point2d p) {
    constexpr double k = 1 << kSubpixelShift;
    return {static_cast<int>(std::lround(p.x * k)), static_cast<int>(std::lround(p.y * k))};
  }
};

struct Range {
  double lo, hi;
  [[nodiscard]] int index(double v) const {
    const double t = (v - lo) / (hi - lo) * 255.0 + 0.5;
    return std::clamp(static_cast<int>(t), 0, 255);
  }
};

Range value_range(const ScalarField& field, const HeatmapOptions& options) {
  const auto [mn, mx] = std::minmax_element(field.values.begin(), field.values.end());
  Range r{options.value_min.value_or(*mn), options.value_max.value_or(*mx)};
  if (!(r.hi > r.lo)) {  // a flat field: a small symmetric band around its value
    const double pad = std::max(1e-9, 0.01 * std::abs(r.lo));
    r = {r.lo - pad, r.hi + pad};
  }
  return r;
}

// The field, bilinearly resampled at every map pixel centre, through the colormap.
void paint_field(cv::Mat& img, const Frame& f, const ScalarField& field, const Range& range,
                 const ColormapLut& lut) {
  const FieldGeometry& g = field.geometry;
  const int w = f.map.width;
  const int h = f.map.height;
  std::vector<int> cx0(static_cast<std::size_t>(w)), cx1(static_cast<std::size_t>(w));
  std::vector<double> tx(static_cast<std::size_t>(w));
  for (int px = 0; px < w; ++px) {
    const double s = std::clamp(((px + 0.5) / f.px_per_mm_x) / g.step_mm, 0.0, g.nx - 1.0);
    const int i0 = std::min(static_cast<int>(s), std::max(g.nx - 2, 0));
    cx0[static_cast<std::size_t>(px)] = i0;
    cx1[static_cast<std::size_t>(px)] = std::min(i0 + 1, g.nx - 1);
    tx[static_cast<std::size_t>(px)] = s - i0;
  }
  std::vector<double> line(static_cast<std::size_t>(g.nx));
  for (int py = 0; py < h; ++py) {
    const double y_mm = f.y_top_mm - (py + 0.5) / f.px_per_mm_y;
    const double s = std::clamp((y_mm - g.y0_mm) / g.step_mm, 0.0, g.ny - 1.0);
    const int j0 = std::min(static_cast<int>(s), std::max(g.ny - 2, 0));
    const int j1 = std::min(j0 + 1, g.ny - 1);
    const double ty = s - j0;
    const double* r0 = field.row(j0);
    const double* r1 = field.row(j1);
    for (int ix = 0; ix < g.nx; ++ix) line[static_cast<std::size_t>(ix)] = r0[ix] + ty * (r1[ix] - r0[ix]);
    auto* out = img.ptr<cv::Vec3b>(f.map.y + py) + f.map.x;
    for (int px = 0; px < w; ++px) {
      const auto k = static_cast<std::size_t>(px);
      const double a = line[static_cast<std::size_t>(cx0[k])];
      const double v = a + tx[k] * (line[static_cast<std::size_t>(cx1[k])] - a);
      out[px] = lut[static_cast<std::size_t>(range.index(v))];
    }
  }
}

void draw_contours(cv::Mat& img, const Frame& f, const ScalarField& field,
                   const std::vector<double>& levels) {
  cv::Mat roi = img(f.map);
  const cv::Point2d offset(f.map.x, f.map.y);
  std::vector<Segment> segments;
  for (const double level : levels) {
    segments.clear();
    iso_segments(field, level, segments);
    for (const Segment& s : segments) {
      const cv::Point a = Frame::fixed(f.to_px(s.x0_mm, s.y0_mm) - offset);
      const cv::Point b = Frame::fixed(f.to_px(s.x1_mm, s.y1_mm) - offset);
      cv::line(roi, a, b, kBlack, 1, cv::LINE_AA, kSubpixelShift);
    }
  }
}

void draw_hatch(cv::Mat& img, const cv::Rect& cell, const cv::Scalar& hatch) {
  const cv::Rect clipped = cell & cv::Rect(0, 0, img.cols, img.rows);
  if (clipped.empty()) return;
  cv::Mat roi = img(clipped);
  constexpr int kSpacing = 5;
  for (int d = -roi.rows; d < roi.cols; d += kSpacing) {
    cv::line(roi, {d, roi.rows}, {d + roi.rows, 0}, hatch, 1, cv::LINE_AA);
  }
  cv::rectangle(img, clipped, kInk, 1, cv::LINE_8);
}

void draw_masked(cv::Mat& img, const Frame& f, const HeatmapOverlay& overlay) {
  const double half = 0.5 * overlay.grid.step_mm;
  for (const GridPoint& p : overlay.masked) {
    const double x = overlay.grid.x_mm(p.ix), y = overlay.grid.y_mm(p.iy);
    const cv::Point2d a = f.to_px(x - half, y + half), b = f.to_px(x + half, y - half);
    cv::Rect cell(
        cv::Point(static_cast<int>(std::lround(a.x + 0.5)), static_cast<int>(std::lround(a.y + 0.5))),
        cv::Point(static_cast<int>(std::lround(b.x + 0.5)), static_cast<int>(std::lround(b.y + 0.5))));
    cell &= f.map;
    draw_hatch(img, cell, kWhite);
  }
}

void draw_peaks(cv::Mat& img, const Frame& f, const std::vector<Peak>& peaks) {
  for (std::size_t i = 0; i < peaks.size(); ++i) {
    const cv::Point2d c = f.to_px(peaks[i].x_mm, peaks[i].y_mm);
    const cv::Point cf = Frame::fixed(c);
    cv::circle(img, cf, 9 << kSubpixelShift, kBlack, 3, cv::LINE_AA, kSubpixelShift);
    cv::circle(img, cf, 9 << kSubpixelShift, kWhite, 1, cv::LINE_AA, kSubpixelShift);
    cv::circle(img, cf, 2 << kSubpixelShift, kWhite, cv::FILLED, cv::LINE_AA, kSubpixelShift);
    const std::string label = std::to_string(i + 1);
    const cv::Size s = text_size(label, kLabelScale, 2);
    int x = static_cast<int>(c.x) + 12;
    int y = static_cast<int>(c.y) - 10;
    if (x + s.width > f.map.x + f.map.width) x = static_cast<int>(c.x) - 12 - s.width;
    if (y - s.height < f.map.y) y = static_cast<int>(c.y) + 10 + s.height;
    put_text_outlined(img, label, {x, y}, kLabelScale);
  }
}

void draw_axes(cv::Mat& img, const Frame& f, double x_lo, double x_hi, double y_lo, double y_hi,
               const std::string& frame) {
  const cv::Rect& m = f.map;
  cv::rectangle(img, {m.x - 1, m.y - 1, m.width + 2, m.height + 2}, kInk, 1);
  const Ticks tx = nice_ticks(x_lo, x_hi, std::max(2, m.width / 110));
  for (const double v : tx.values) {
    const int px = static_cast<int>(std::lround(f.to_px(v, y_lo).x + 0.5));
    cv::line(img, {px, m.y + m.height}, {px, m.y + m.height + 6}, kInk, 1);
    const std::string label = format_tick(v, tx.decimals);
    const cv::Size s = text_size(label, kTickScale, 1);
    put_text(img, label, {px - s.width / 2, m.y + m.height + 10 + s.height}, kTickScale, 1, kInk);
  }
  const Ticks ty = nice_ticks(y_lo, y_hi, std::max(2, m.height / 70));
  for (const double v : ty.values) {
    const int py = static_cast<int>(std::lround(f.to_px(x_lo, v).y + 0.5));
    cv::line(img, {m.x - 7, py}, {m.x - 1, py}, kInk, 1);
    const std::string label = format_tick(v, ty.decimals);
    const cv::Size s = text_size(label, kTickScale, 1);
    put_text(img, label, {m.x - 11 - s.width, py + s.height / 2}, kTickScale, 1, kInk);
  }
  const std::string xl = frame.empty() ? std::string("x (mm)") : "x (mm), " + frame;
  const cv::Size s = text_size(xl, kLabelScale, 1);
  put_text(img, xl, {m.x + (m.width - s.width) / 2, m.y + m.height + 56}, kLabelScale, 1, kInk);
  put_text_vertical(img, "y (mm)", {m.x - 70, m.y + m.height / 2}, kLabelScale);
}

void draw_colorbar(cv::Mat& img, const Frame& f, const Range& range, const Ticks& ticks,
                   const ColormapLut& lut, const std::string& label) {
  const cv::Rect bar(f.map.x + f.map.width + kColorbarGap, f.map.y, kColorbarWidth,
                     f.map.height);  // = layout.colorbar
  for (int r = 0; r < bar.height; ++r) {
    const double v = range.hi - (r + 0.5) / bar.height * (range.hi - range.lo);
    img(cv::Rect(bar.x, bar.y + r, bar.width, 1))
        .setTo(cv::Scalar(lut[static_cast<std::size_t>(range.index(v))]));
  }
  cv::rectangle(img, {bar.x - 1, bar.y - 1, bar.width + 2, bar.height + 2}, kInk, 1);
  int widest = 0;
  for (const double v : ticks.values) {
    const int py = bar.y + static_cast<int>(std::lround((range.hi - v) / (range.hi - range.lo) * bar.height));
    cv::line(img, {bar.x + bar.width, py}, {bar.x + bar.width + 6, py}, kInk, 1);
    const std::string text = format_tick(v, ticks.decimals);
    const cv::Size s = text_size(text, kTickScale, 1);
    widest = std::max(widest, s.width);
    put_text(img, text, {bar.x + bar.width + 10, py + s.height / 2}, kTickScale, 1, kInk);
  }
  put_text_vertical(img, label, {bar.x + bar.width + 10 + widest + 22, bar.y + bar.height / 2}, kLabelScale);
}

void draw_legend(cv::Mat& img, const Frame& f, const HeatmapOverlay& overlay,
                 const std::vector<double>& levels, const Ticks& ticks) {
  int x = f.map.x;
  const int y = f.map.y + f.map.height + 84;
  if (!overlay.peaks.empty()) {
    const cv::Point c(x + 9, y - 6);
    cv::circle(img, c, 8, kInk, 1, cv::LINE_AA);
    cv::circle(img, c, 2, kInk, cv::FILLED, cv::LINE_AA);
    const std::string text = fmt::format("{} peak{}, numbered strongest first", overlay.peaks.size(),
                                         overlay.peaks.size() == 1 ? "" : "s");
    put_text(img, text, {x + 24, y}, kTickScale, 1, kInk);
    x += 24 + text_size(text, kTickScale, 1).width + 30;
  }
  if (!overlay.masked.empty()) {
    const std::size_t flagged = static_cast<std::size_t>(
        std::count_if(overlay.masked.begin(), overlay.masked.end(),
                      [](const GridPoint& p) { return p.state == PointState::flagged; }));
    const cv::Rect box(x, y - 14, 16, 16);
    img(box).setTo(cv::Scalar(150, 150, 150));
    draw_hatch(img, box, kWhite);
    const std::string text = fmt::format("not measured: {} flagged, {} missing (filled for the fit)", flagged,
                                         overlay.masked.size() - flagged);
    put_text(img, text, {x + 24, y}, kTickScale, 1, kInk);
    x += 24 + text_size(text, kTickScale, 1).width + 30;
  }
  if (!levels.empty()) {
    cv::line(img, {x, y - 6}, {x + 22, y - 6}, kBlack, 1, cv::LINE_AA);
    const std::string text = levels.size() == 1 ? "iso-line at " + format_tick(levels.front(), ticks.decimals)
                                                : fmt::format("iso-lines every {} from {} to {}",
                                                              format_tick(ticks.step, ticks.decimals),
                                                              format_tick(levels.front(), ticks.decimals),
                                                              format_tick(levels.back(), ticks.decimals));
    put_text(img, text, {x + 30, y}, kTickScale, 1, kInk);
  }
}

}  // namespace

void HeatmapOptions::validate() const {
  if (map_width_px < 200 || map_width_px > 4000) {
    throw core::ConfigError("map_width_px", fmt::format("must be 200..4000, got {}", map_width_px));
  }
  if (max_map_height_px < 100 || max_map_height_px > 4000) {
    throw core::ConfigError("max_map_height_px", fmt::format("must be 100..4000, got {}", max_map_height_px));
  }
  for (const auto& v : {value_min, value_max}) {
    if (v && !std::isfinite(*v)) throw core::ConfigError("value range", "must be finite");
  }
  if (value_min && value_max && !(*value_max > *value_min)) {
    throw core::ConfigError("value range", fmt::format("max {} must exceed min {}", *value_max, *value_min));
  }
}

HeatmapLayout heatmap_layout(const FieldGeometry& g, const HeatmapOptions& options) {
  options.validate();
  g.validate();
  // A one-sample-wide axis still gets a visible band of one step.
  const double extent_x = g.nx > 1 ? g.width_mm() : g.step_mm;
  const double extent_y = g.ny > 1 ? g.height_mm() : g.step_mm;
  double ppm = options.map_width_px / extent_x;
  if (extent_y * ppm > options.max_map_height_px) ppm = options.max_map_height_px / extent_y;
  const int w = std::max(kMinMapSidePx, static_cast<int>(std::lround(extent_x * ppm)));
  const int h = std::max(kMinMapSidePx, static_cast<int>(std::lround(extent_y * ppm)));
  HeatmapLayout l;
  l.map = cv::Rect(kMarginLeft, kMarginTop, w, h);
  l.colorbar = cv::Rect(kMarginLeft + w + kColorbarGap, kMarginTop, kColorbarWidth, h);
  l.image = cv::Size(kMarginLeft + w + kMarginRight, kMarginTop + h + kMarginBottom);
  l.title = cv::Rect(0, 0, l.image.width, kMarginTop - 8);
  l.px_per_mm_x = w / extent_x;
  l.px_per_mm_y = h / extent_y;
  return l;
}

HeatmapOverlay HeatmapOverlay::of(const StiffnessGrid& grid, std::vector<Peak> peaks) {
  HeatmapOverlay o;
  o.peaks = std::move(peaks);
  o.grid = grid.geometry();
  o.masked = grid.masked_points();
  return o;
}

std::string map_title(const std::string& sample, const std::string& scan_id, const std::string& date) {
  std::string title = "Stiffness map";
  std::vector<std::string> parts;
  if (!sample.empty()) parts.push_back(sample);
  if (!scan_id.empty()) parts.push_back("scan " + scan_id);
  if (!date.empty()) parts.push_back(date);
  for (std::size_t i = 0; i < parts.size(); ++i) title += (i == 0 ? ": " : " - ") + parts[i];
  return title;
}

cv::Mat render_heatmap(const ScalarField& field, const HeatmapOverlay& overlay,
                       const HeatmapOptions& options) {
  options.validate();
  field.geometry.validate();
  if (field.values.size() != field.geometry.size())
    throw std::invalid_argument("heatmap: field values do not match its geometry");
  if (!std::all_of(field.values.begin(), field.values.end(), [](double v) { return std::isfinite(v); })) {
    throw std::invalid_argument("heatmap: field has a non-finite value");
  }
  const FieldGeometry& g = field.geometry;
  const HeatmapLayout layout = heatmap_layout(g, options);
  Frame f;
  f.map = layout.map;
  f.x0_mm = g.x0_mm;
  f.y_top_mm = g.y0_mm + layout.map.height / layout.px_per_mm_y;
  f.px_per_mm_x = layout.px_per_mm_x;
  f.px_per_mm_y = layout.px_per_mm_y;
  const double extent_x = layout.map.width / layout.px_per_mm_x;
  const double extent_y = layout.map.height / layout.px_per_mm_y;

  cv::Mat img(layout.image, CV_8UC3, kWhite);
  const Range range = value_range(field, options);
  const ColormapLut& lut = colormap_lut(options.colormap);
  paint_field(img, f, field, range, lut);

  const Ticks bar_ticks = nice_ticks(range.lo, range.hi, std::clamp(layout.map.height / 55, 3, 8));
  std::vector<double> levels;
  if (options.contours) {
    for (const double v : bar_ticks.values) {
      if (v > range.lo && v < range.hi && (!options.contour_min || v >= *options.contour_min))
        levels.push_back(v);
    }
    draw_contours(img, f, field, levels);
  }
  draw_masked(img, f, overlay);
  draw_peaks(img, f, overlay.peaks);
  draw_axes(img, f, g.x0_mm, g.x0_mm + extent_x, g.y0_mm, g.y0_mm + extent_y, options.frame_label);
  draw_colorbar(img, f, range, bar_ticks, lut, options.colorbar_label);
  draw_legend(img, f, overlay, levels, bar_ticks);
  if (!options.title.empty()) put_text(img, options.title, {kMarginLeft, 38}, kTitleScale, 2, kInk);
  return img;
}

void write_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<unsigned char> bytes;
  if (image.empty() || !cv::imencode(".png", image, bytes)) {
    throw std::runtime_error("cannot encode the image for " + path.string());
  }
  detail::write_file_atomically(
      path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), "image");
}

}  // namespace palp::field
