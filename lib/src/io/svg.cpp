#include "loopsmith/io/svg.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <fmt/format.h>

namespace loopsmith::io {

const std::string& palette(std::size_t i) {
  static const std::array<std::string, 10> colors = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                                     "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return colors[i % colors.size()];
}

namespace {
// The first at most n bytes of s, cut before a UTF-8 continuation byte, never inside a character.
std::string utf8_prefix(const std::string& s, std::size_t n) {
  if (n >= s.size()) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}
}  // namespace

std::string xml_escape(const std::string& s) {
  std::string r;
  r.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      default:
        // XML 1.0 allows no control character but tab, newline and return, not even as a
        // reference: one in a text (a name read from a file) is shown as U+FFFD.
        if ((static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') || c == 0x7f)
          r += "\xEF\xBF\xBD";
        else
          r += c;
    }
  }
  return r;
}

namespace {

std::vector<double> auto_ticks(const PlotAxis& a) {
  std::vector<double> t;
  if (a.log) {
    for (double e = std::floor(std::log10(a.min)); e <= std::ceil(std::log10(a.max)); e += 1.0) {
      const double v = std::pow(10.0, e);
      if (v >= a.min * (1 - 1e-9) && v <= a.max * (1 + 1e-9)) t.push_back(v);
    }
    return t;
  }
  const double span = a.max - a.min;
  const double raw = span / 8.0;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  for (double v = std::ceil(a.min / step) * step; v <= a.max + 1e-9 * span; v += step)
    t.push_back(std::abs(v) < 1e-12 * span ? 0.0 : v);
  return t;
}

std::string tick_text(double v, bool log) {
  if (log) {
    const double e = std::log10(v);
    if (std::abs(e - std::round(e)) < 1e-9) {
      const int k = static_cast<int>(std::round(e));
      if (k >= -2 && k <= 3) return fmt::format("{:g}", v);
      return fmt::format("1e{}", k);
    }
  }
  return fmt::format("{:g}", v);
}

std::string dash_attr(const LineStyle& s) {
  std::string a = fmt::format(R"( stroke="{}" stroke-width="{:.2f}" fill="none")", s.color, s.width);
  if (!s.dash.empty()) a += fmt::format(R"( stroke-dasharray="{}")", s.dash);
  if (s.opacity < 1.0) a += fmt::format(R"( stroke-opacity="{:.2f}")", s.opacity);
  return a;
}

}  // namespace

SvgPlot::SvgPlot(PlotAxis x, PlotAxis y, std::string title, int width, int height)
    : x_(std::move(x)), y_(std::move(y)), title_(std::move(title)), width_(width), height_(height) {}

double SvgPlot::px(double x) const {
  const double w = width_ - left_ - right_;
  const double f = x_.log ? (std::log10(x) - std::log10(x_.min)) / (std::log10(x_.max) - std::log10(x_.min))
                          : (x - x_.min) / (x_.max - x_.min);
  return left_ + f * w;
}

double SvgPlot::py(double y) const {
  const double h = height_ - top_ - bottom_;
  const double f = y_.log ? (std::log10(y) - std::log10(y_.min)) / (std::log10(y_.max) - std::log10(y_.min))
                          : (y - y_.min) / (y_.max - y_.min);
  return top_ + (1.0 - f) * h;
}

void SvgPlot::polyline(std::span<const double> x, std::span<const double> y, const LineStyle& style) {
  std::string pts;
  auto flush = [&] {
    if (!pts.empty()) body_ += fmt::format("<polyline points=\"{}\"{}/>\n", pts, dash_attr(style));
    pts.clear();
  };
  const double big = 10.0 * (width_ + height_);
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    const bool ok = std::isfinite(x[i]) && std::isfinite(y[i]) && (!x_.log || x[i] > 0) && (!y_.log || y[i] > 0);
    if (!ok) {
      flush();
      continue;
    }
    const double X = std::clamp(px(x[i]), -big, big);
    const double Y = std::clamp(py(y[i]), -big, big);
    pts += fmt::format("{}{:.1f},{:.1f}", pts.empty() ? "" : " ", X, Y);
  }
  flush();
}

void SvgPlot::series(std::span<const double> x, std::span<const double> y, const LineStyle& style,
                     const std::string& legend) {
  polyline(x, y, style);
  legend_.emplace_back(legend, style);
}

void SvgPlot::marker(double x, double y, const std::string& color, const std::string& label,
                     const std::string& shape) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  const double X = px(x);
  const double Y = py(y);
  if (shape == "cross") {
    markers_.push_back(fmt::format(
        R"(<path d="M{:.1f},{:.1f} l8,8 m0,-8 l-8,8" stroke="{}" stroke-width="2.2" fill="none"/>)", X - 4, Y - 4,
        color));
  } else if (shape == "diamond") {
    markers_.push_back(fmt::format(R"(<path d="M{:.1f},{:.1f} l5,5 l-5,5 l-5,-5 z" fill="{}" stroke="white"/>)", X,
                                   Y - 5, color));
  } else {
    markers_.push_back(
        fmt::format(R"(<circle cx="{:.1f}" cy="{:.1f}" r="4" fill="{}" stroke="white" stroke-width="1"/>)", X, Y, color));
  }
  if (!label.empty())
    markers_.push_back(fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="11" fill="{}">{}</text>)", X + 7, Y - 6,
                                   color, xml_escape(label)));
}

void SvgPlot::label(double x, double y, const std::string& text, const std::string& anchor, const std::string& color,
                    double size) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  markers_.push_back(fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="{:g}" fill="{}" text-anchor="{}">{}</text>)",
                                 px(x), py(y), size, color, anchor, xml_escape(text)));
}

void SvgPlot::side_note(const std::string& text, const std::string& color) { notes_.emplace_back(text, color); }

void SvgPlot::hline(double y, const LineStyle& style) {
  body_ += fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}"{}/>)", left_, py(y), width_ - right_,
                       py(y), dash_attr(style));
  body_ += "\n";
}

void SvgPlot::vline(double x, const LineStyle& style) {
  body_ += fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}"{}/>)", px(x), top_, px(x),
                       height_ - bottom_, dash_attr(style));
  body_ += "\n";
}

std::string SvgPlot::str() const {
  const double W = width_ - left_ - right_;
  const double H = height_ - top_ - bottom_;
  std::string s = fmt::format(
      R"(<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" )"
      R"(font-family="DejaVu Sans, Helvetica, Arial, sans-serif">)"
      "\n",
      width_, height_, width_, height_);
  s += fmt::format(R"(<rect x="0" y="0" width="{}" height="{}" fill="white"/>)", width_, height_);
  s += fmt::format(R"(<defs><clipPath id="plotarea"><rect x="{}" y="{}" width="{}" height="{}"/></clipPath></defs>)",
                   left_, top_, W, H);
  s += "\n";
  s += fmt::format(R"(<text x="{:.1f}" y="24" font-size="16" font-weight="bold" text-anchor="middle">{}</text>)",
                   left_ + W / 2, xml_escape(title_));
  s += "\n";
  // Grid and ticks.
  const auto xt = x_.ticks.empty() ? auto_ticks(x_) : x_.ticks;
  const auto yt = y_.ticks.empty() ? auto_ticks(y_) : y_.ticks;
  for (double v : xt) {
    const double X = px(v);
    s += fmt::format(R"(<line x1="{:.1f}" y1="{}" x2="{:.1f}" y2="{}" stroke="#e4e4e4"/>)", X, top_, X, top_ + H);
    s += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="12" text-anchor="middle">{}</text>)", X, top_ + H + 17,
                     tick_text(v, x_.log));
    s += "\n";
  }
  if (x_.log) {  // minor gridlines at 2..9 per decade
    for (double e = std::floor(std::log10(x_.min)); e < std::ceil(std::log10(x_.max)); e += 1.0)
      for (int m = 2; m <= 9; ++m) {
        const double v = m * std::pow(10.0, e);
        if (v > x_.min && v < x_.max)
          s += fmt::format(R"(<line x1="{:.1f}" y1="{}" x2="{:.1f}" y2="{}" stroke="#f3f3f3"/>)", px(v), top_, px(v),
                           top_ + H);
      }
    s += "\n";
  }
  for (double v : yt) {
    const double Y = py(v);
    s += fmt::format(R"(<line x1="{}" y1="{:.1f}" x2="{}" y2="{:.1f}" stroke="#e4e4e4"/>)", left_, Y, left_ + W, Y);
    s += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="12" text-anchor="end">{}</text>)", left_ - 6, Y + 4,
                     tick_text(v, y_.log));
    s += "\n";
  }
  s += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="13" text-anchor="middle">{}</text>)", left_ + W / 2,
                   static_cast<double>(height_) - 14, xml_escape(x_.label));
  s += fmt::format(
      R"svg(<text x="18" y="{:.1f}" font-size="13" text-anchor="middle" transform="rotate(-90 18 {:.1f})">{}</text>)svg",
      top_ + H / 2, top_ + H / 2, xml_escape(y_.label));
  s += "\n<g clip-path=\"url(#plotarea)\">\n" + body_;
  for (const auto& m : markers_) s += m + "\n";
  s += "</g>\n";
  s += fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#333"/>)", left_, top_, W, H);
  s += "\n";
  // Legend, right of the plot area.
  double ly = top_ + 8;
  const double lx = left_ + W + 14;
  for (const auto& [name, style] : legend_) {
    s += fmt::format(R"(<line x1="{:.1f}" y1="{:.1f}" x2="{:.1f}" y2="{:.1f}"{}/>)", lx, ly, lx + 24, ly,
                     dash_attr(style));
    s += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="12">{}</text>)", lx + 30, ly + 4,
                     xml_escape(name.size() > 22 ? utf8_prefix(name, 21) + "…" : name));
    s += "\n";
    ly += 18;
  }
  ly += 10;
  for (const auto& [text, color] : notes_) {
    s += fmt::format(R"(<text x="{:.1f}" y="{:.1f}" font-size="11" fill="{}">{}</text>)", lx, ly, color,
                     xml_escape(text));
    s += "\n";
    ly += 15;
  }
  s += "</svg>\n";
  return s;
}

}  // namespace loopsmith::io
