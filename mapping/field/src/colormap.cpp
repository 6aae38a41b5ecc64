#include "palp/mapping/field/colormap.hpp"

#include <stdexcept>

namespace palp::field {

namespace {

constexpr std::array<std::string_view, 6> kNames = {"viridis", "magma",   "inferno",
                                                    "plasma",  "cividis", "gray"};

ColormapLut make_lut(Colormap map) {
  ColormapLut lut{};
  cv::Mat ramp(256, 1, CV_8UC1);
  for (int i = 0; i < 256; ++i) ramp.at<unsigned char>(i) = static_cast<unsigned char>(i);
  cv::Mat colored;
  switch (map) {
    case Colormap::viridis: cv::applyColorMap(ramp, colored, cv::COLORMAP_VIRIDIS); break;
    case Colormap::magma: cv::applyColorMap(ramp, colored, cv::COLORMAP_MAGMA); break;
    case Colormap::inferno: cv::applyColorMap(ramp, colored, cv::COLORMAP_INFERNO); break;
    case Colormap::plasma: cv::applyColorMap(ramp, colored, cv::COLORMAP_PLASMA); break;
    case Colormap::cividis: cv::applyColorMap(ramp, colored, cv::COLORMAP_CIVIDIS); break;
    case Colormap::gray: cv::cvtColor(ramp, colored, cv::COLOR_GRAY2BGR); break;
  }
  for (int i = 0; i < 256; ++i) lut[static_cast<std::size_t>(i)] = colored.at<cv::Vec3b>(i);
  return lut;
}

}  // namespace

Colormap parse_colormap(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return static_cast<Colormap>(i);
  }
  throw std::invalid_argument("unknown colormap '" + std::string(name) + "' (choose one of " +
                              colormap_choices() + ")");
}

std::string_view colormap_name(Colormap map) { return kNames[static_cast<std::size_t>(map)]; }

std::span<const std::string_view> colormap_names() { return kNames; }

std::string colormap_choices() {
  std::string out;
  for (const std::string_view n : kNames) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

const ColormapLut& colormap_lut(Colormap map) {
  static const std::array<ColormapLut, kNames.size()> tables = [] {
    std::array<ColormapLut, kNames.size()> t{};
    for (std::size_t i = 0; i < kNames.size(); ++i) t[i] = make_lut(static_cast<Colormap>(i));
    return t;
  }();
  return tables[static_cast<std::size_t>(map)];
}

}  // namespace palp::field
