#pragma once
/// \file
/// A small SVG builder for figures in metres: a figure of fixed pixel size holds panels, each mapping a world
/// rectangle (metres, y up) onto a pixel rectangle (y down) with a uniform scale, clipped to the panel. Shapes
/// are drawn in world coordinates; stroke widths and marker sizes are in pixels. Every shape carries a CSS
/// class so tests and style sheets can find it. Not thread safe; one figure per thread.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/types.hpp"
#include "dyngraph/util/xml.hpp"

namespace dyngraph::forecast::plot {

/// Colours of the paper's figures and of the modes (one per mode, cycling after 10).
inline constexpr const char* kHistoryColor = "#f28e2b";      // orange
inline constexpr const char* kGroundTruthColor = "#1f3a93";  // navy
inline constexpr const char* kAgentBoxColor = "#9e9e9e";     // grey
inline constexpr const char* kLaneColor = "#b0b0b0";
inline std::string_view mode_color(Index k) {
  static constexpr const char* palette[] = {"#d62728", "#2ca02c", "#9467bd", "#17becf", "#e377c2",
                                            "#8c564b", "#bcbd22", "#ff7f0e", "#1f77b4", "#7f7f7f"};
  return palette[static_cast<std::size_t>(k) % 10];
}

/// An axis-aligned rectangle in metres.
struct WorldBox {
  double min_x = std::numeric_limits<double>::infinity(), min_y = std::numeric_limits<double>::infinity();
  double max_x = -std::numeric_limits<double>::infinity(), max_y = -std::numeric_limits<double>::infinity();

  bool empty() const { return !(min_x <= max_x && min_y <= max_y); }
  void add(double x, double y) {
    if (!std::isfinite(x) || !std::isfinite(y)) return;
    min_x = std::min(min_x, x);
    min_y = std::min(min_y, y);
    max_x = std::max(max_x, x);
    max_y = std::max(max_y, y);
  }
  /// Grows by `margin` metres on every side (and to at least 1 m across).
  WorldBox padded(double margin) const {
    WorldBox b = *this;
    if (b.empty()) b = {0, 0, 0, 0};
    b.min_x -= margin;
    b.min_y -= margin;
    b.max_x += margin;
    b.max_y += margin;
    return b;
  }
  bool intersects(const WorldBox& o) const {
    return !empty() && !o.empty() && min_x <= o.max_x && o.min_x <= max_x && min_y <= o.max_y && o.min_y <= max_y;
  }
};

/// Stroke style of a line in pixels.
struct Stroke {
  std::string_view color = "#000000";
  double width = 1.0;
  std::string_view dash = {};  ///< SVG stroke-dasharray, empty for solid
  double opacity = 1.0;
};

class SvgPanel {
public:
  /// Maps `world` into the pixel rectangle (x, y, w, h), centred, uniform scale.
  SvgPanel(int id, double x, double y, double w, double h, const WorldBox& world) : id_(id), x_(x), y_(y), w_(w), h_(h) {
    const WorldBox b = world.empty() ? WorldBox{0, 0, 1, 1} : world;
    scale_ = std::min(w / std::max(b.max_x - b.min_x, 1e-9), h / std::max(b.max_y - b.min_y, 1e-9));
    cx_ = (b.min_x + b.max_x) / 2;
    cy_ = (b.min_y + b.max_y) / 2;
  }

  double px(double wx) const { return x_ + w_ / 2 + (wx - cx_) * scale_; }
  double py(double wy) const { return y_ + h_ / 2 - (wy - cy_) * scale_; }
  double scale() const { return scale_; }  ///< pixels per metre

  /// An open polyline through the finite rows of `points` (N x 2 metres); nothing if fewer than 2 remain.
  template <class Derived>
  void polyline(const Eigen::MatrixBase<Derived>& points, const Stroke& s, std::string_view css_class) {
    std::string d;
    Index n = 0;
    for (Index i = 0; i < points.rows(); ++i) {
      if (!std::isfinite(points(i, 0)) || !std::isfinite(points(i, 1))) continue;
      d += n++ == 0 ? "M" : " L";
      append_point(d, points(i, 0), points(i, 1));
    }
    if (n < 2) return;
    body_ += "<path class=\"" + std::string(css_class) + "\" d=\"" + d + "\" fill=\"none\"" + stroke_attributes(s) + "/>\n";
  }

  /// A closed polygon (N x 2 metres) filled with `fill`.
  template <class Derived>
  void polygon(const Eigen::MatrixBase<Derived>& points, std::string_view fill, const Stroke& s, std::string_view css_class,
               double fill_opacity = 1.0) {
    std::string d;
    for (Index i = 0; i < points.rows(); ++i) {
      d += i == 0 ? "M" : " L";
      append_point(d, points(i, 0), points(i, 1));
    }
    if (points.rows() < 3) return;
    body_ += "<path class=\"" + std::string(css_class) + "\" d=\"" + d + " Z\" fill=\"" + std::string(fill) +
             "\" fill-opacity=\"" + number(fill_opacity) + "\"" + stroke_attributes(s) + "/>\n";
  }

  /// A straight segment between two world points.
  void line(double x0, double y0, double x1, double y1, const Stroke& s, std::string_view css_class,
            std::string_view marker_end = {}) {
    body_ += "<line class=\"" + std::string(css_class) + "\" x1=\"" + number(px(x0)) + "\" y1=\"" + number(py(y0)) +
             "\" x2=\"" + number(px(x1)) + "\" y2=\"" + number(py(y1)) + "\"" + stroke_attributes(s);
    if (!marker_end.empty()) body_ += " marker-end=\"url(#" + std::string(marker_end) + ")\"";
    body_ += "/>\n";
  }

  /// A circle of `radius_px` pixels at a world point.
  void circle(double x, double y, double radius_px, std::string_view fill, std::string_view css_class) {
    body_ += "<circle class=\"" + std::string(css_class) + "\" cx=\"" + number(px(x)) + "\" cy=\"" + number(py(y)) +
             "\" r=\"" + number(radius_px) + "\" fill=\"" + std::string(fill) + "\"/>\n";
  }

  /// An 'x' marker (two strokes, one path) of half-size `size_px` pixels at a world point.
  void cross(double x, double y, double size_px, std::string_view color, double width_px, std::string_view css_class) {
    const double X = px(x), Y = py(y);
    body_ += "<path class=\"" + std::string(css_class) + "\" d=\"M" + number(X - size_px) + " " + number(Y - size_px) +
             " L" + number(X + size_px) + " " + number(Y + size_px) + " M" + number(X - size_px) + " " +
             number(Y + size_px) + " L" + number(X + size_px) + " " + number(Y - size_px) + "\" fill=\"none\"" +
             stroke_attributes({color, width_px}) + "/>\n";
  }

  /// Text at a pixel offset from the panel's top-left corner.
  void label(double dx_px, double dy_px, std::string_view text, double size_px = 13, std::string_view color = "#202020") {
    body_ += "<text class=\"label\" x=\"" + number(x_ + dx_px) + "\" y=\"" + number(y_ + dy_px) +
             "\" font-family=\"sans-serif\" font-size=\"" + number(size_px) + "\" fill=\"" + std::string(color) + "\">" +
             escape(text) + "</text>\n";
  }

  /// The panel as SVG: a clip path, a frame and the shapes.
  std::string str() const {
    const std::string clip = "panel-clip-" + std::to_string(id_);
    const std::string rect = "x=\"" + number(x_) + "\" y=\"" + number(y_) + "\" width=\"" + number(w_) +
                             "\" height=\"" + number(h_) + "\"";
    return "<clipPath id=\"" + clip + "\"><rect " + rect + "/></clipPath>\n<rect class=\"panel\" " + rect +
           " fill=\"#ffffff\" stroke=\"#d0d0d0\"/>\n<g clip-path=\"url(#" + clip + ")\">\n" + body_ + "</g>\n" + overlay_;
  }

  /// Text drawn above the clip (titles, legends), in pixels from the panel's top-left corner.
  void overlay_label(double dx_px, double dy_px, std::string_view text, double size_px = 13,
                     std::string_view color = "#202020") {
    std::swap(body_, overlay_);
    label(dx_px, dy_px, text, size_px, color);
    std::swap(body_, overlay_);
  }

  /// A filled rectangle above the clip (legend backgrounds), in pixels from the panel's top-left corner.
  void overlay_rect(double dx_px, double dy_px, double w_px, double h_px, std::string_view fill, double opacity = 1.0) {
    overlay_ += "<rect class=\"legend\" x=\"" + number(x_ + dx_px) + "\" y=\"" + number(y_ + dy_px) + "\" width=\"" +
                number(w_px) + "\" height=\"" + number(h_px) + "\" fill=\"" + std::string(fill) + "\" fill-opacity=\"" +
                number(opacity) + "\"/>\n";
  }

  static std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", v);
    return buf;
  }
  static std::string escape(std::string_view s) {
    std::string out;
    append_xml_escaped(out, s);
    return out;
  }

private:
  void append_point(std::string& d, double wx, double wy) const { d += number(px(wx)) + " " + number(py(wy)); }
  static std::string stroke_attributes(const Stroke& s) {
    std::string a = " stroke=\"" + std::string(s.color) + "\" stroke-width=\"" + number(s.width) + "\"";
    if (!s.dash.empty()) a += " stroke-dasharray=\"" + std::string(s.dash) + "\"";
    if (s.opacity < 1.0) a += " stroke-opacity=\"" + number(s.opacity) + "\"";
    return a + " stroke-linecap=\"round\" stroke-linejoin=\"round\"";
  }

  int id_;
  double x_, y_, w_, h_, scale_ = 1, cx_ = 0, cy_ = 0;
  std::string body_, overlay_;
};

/// A figure: pixel size, panels, optional <defs>.
class SvgFigure {
public:
  SvgFigure(double width_px, double height_px) : width_(width_px), height_(height_px) {}

  /// Adds a panel mapping `world` onto the pixel rectangle; the reference stays valid as long as the figure.
  SvgPanel& add_panel(double x, double y, double w, double h, const WorldBox& world) {
    return panels_.emplace_back(static_cast<int>(panels_.size()), x, y, w, h, world);
  }
  /// Adds raw SVG inside <defs> (markers).
  void add_def(std::string def) { defs_ += std::move(def); }

  std::string str() const {
    std::string out = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                      SvgPanel::number(width_) + "\" height=\"" + SvgPanel::number(height_) + "\" viewBox=\"0 0 " +
                      SvgPanel::number(width_) + " " + SvgPanel::number(height_) + "\">\n<defs>\n" + defs_ +
                      "</defs>\n<rect class=\"background\" width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n";
    for (const SvgPanel& p : panels_) out += p.str();
    return out + "</svg>\n";
  }

  /// Writes str() to `path` atomically.
  void write(const std::filesystem::path& path) const { write_file_atomically(path, str()); }

private:
  double width_, height_;
  std::deque<SvgPanel> panels_;
  std::string defs_;
};

}  // namespace dyngraph::forecast::plot
