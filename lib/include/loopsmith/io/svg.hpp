// A small SVG chart writer: one plot area with linear or logarithmic axes, gridlines, tick
// labels, axis labels, a title, polylines (NaN breaks a line), markers with labels and a
// legend. Everything outside the plot area is clipped. Charts are static files: no script.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace loopsmith::io {

struct PlotAxis {
  double min = 0.0;
  double max = 1.0;
  bool log = false;
  std::string label;
  std::vector<double> ticks;  ///< explicit tick positions; chosen automatically when empty
};

struct LineStyle {
  std::string color = "#1f77b4";
  double width = 1.6;
  std::string dash;  ///< SVG stroke-dasharray, e.g. "4 3"; solid when empty
  double opacity = 1.0;
};

/// Ten distinguishable colours (the Tableau 10 palette), cycled by index.
const std::string& palette(std::size_t i);

class SvgPlot {
 public:
  SvgPlot(PlotAxis x, PlotAxis y, std::string title, int width = 960, int height = 640);

  void polyline(std::span<const double> x, std::span<const double> y, const LineStyle& style);
  /// A line that also gets a legend entry.
  void series(std::span<const double> x, std::span<const double> y, const LineStyle& style,
              const std::string& legend);
  void marker(double x, double y, const std::string& color, const std::string& label = "",
              const std::string& shape = "circle");
  /// Text at data coordinates (anchor: start, middle, end), small and grey unless told.
  void label(double x, double y, const std::string& text, const std::string& anchor = "start",
             const std::string& color = "#555", double size = 11);
  /// A line of text in the side panel under the legend.
  void side_note(const std::string& text, const std::string& color = "#333");
  void hline(double y, const LineStyle& style);
  void vline(double x, const LineStyle& style);

  std::string str() const;

  double px(double x) const;  ///< data x -> SVG x
  double py(double y) const;  ///< data y -> SVG y

 private:
  PlotAxis x_, y_;
  std::string title_;
  int width_, height_;
  double left_ = 70, right_ = 250, top_ = 40, bottom_ = 56;
  std::string body_;
  std::vector<std::pair<std::string, LineStyle>> legend_;
  std::vector<std::string> markers_;
  std::vector<std::pair<std::string, std::string>> notes_;
};

/// Escapes &, <, > and quotes for SVG/HTML text.
std::string xml_escape(const std::string& s);

}  // namespace loopsmith::io
