#pragma once
// Perceptual colormaps as 256-entry lookup tables (BGR, OpenCV's channel order). The matplotlib
// maps are taken from OpenCV's own tables (cv::applyColorMap on a 0..255 ramp, computed once);
// gray is a linear ramp.

#include <array>
#include <span>
#include <string>
#include <string_view>

#include "palp/mapping/field/opencv.hpp"

namespace palp::field {

enum class Colormap { viridis, magma, inferno, plasma, cividis, gray };

using ColormapLut = std::array<cv::Vec3b, 256>;

// "viridis", "magma", "inferno", "plasma", "cividis", "gray" (case-sensitive). Throws
// std::invalid_argument naming the value and listing the choices.
[[nodiscard]] Colormap parse_colormap(std::string_view name);
[[nodiscard]] std::string_view colormap_name(Colormap map);
[[nodiscard]] std::span<const std::string_view> colormap_names();
// Comma-separated list of the names, for help texts and error messages.
[[nodiscard]] std::string colormap_choices();

// Entry 0 is the low end of the scale, entry 255 the high end. Thread-safe.
[[nodiscard]] const ColormapLut& colormap_lut(Colormap map);

}  // namespace palp::field
