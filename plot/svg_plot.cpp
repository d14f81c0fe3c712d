#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace sandpile {
namespace {

// The plot area inside the image.
struct Frame {
  double left, top, right, bottom;
  double width() const { return right - left; }
  double height() const { return bottom - top; }
};

std::string num(double x) {  // pixel coordinates
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", x);
  return buffer;
}

std::string label(double x) {  // axis and legend numbers
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

std::string header(int width, int height, const std::string& title) {
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
         std::to_string(width) + "\" height=\"" + std::to_string(height) + "\" viewBox=\"0 0 " +
         std::to_string(width) + " " + std::to_string(height) +
         "\" font-family=\"DejaVu Sans, Arial, sans-serif\" font-size=\"13\">\n"
         "<title>" + escapeXml(title) + "</title>\n"
         "<rect x=\"0\" y=\"0\" width=\"" + std::to_string(width) + "\" height=\"" +
         std::to_string(height) + "\" fill=\"white\"/>\n";
}

std::string text(double x, double y, const std::string& content, const std::string& anchor,
                 const std::string& extra = "") {
  return "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" text-anchor=\"" + anchor + "\"" +
         extra + ">" + escapeXml(content) + "</text>\n";
}

std::string line(double x1, double y1, double x2, double y2, const std::string& style) {
  return "<line x1=\"" + num(x1) + "\" y1=\"" + num(y1) + "\" x2=\"" + num(x2) + "\" y2=\"" +
         num(y2) + "\" " + style + "/>\n";
}

std::string polyline(const std::vector<std::pair<double, double>>& points, const std::string& style) {
  if (points.empty()) return "";
  std::string out = "<polyline fill=\"none\" " + style + " points=\"";
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (i) out += ' ';
    out += num(points[i].first) + "," + num(points[i].second);
  }
  return out + "\"/>\n";
}

// "Nice" linear ticks (1, 2, 5 x 10^k) covering [lo, hi].
std::vector<double> linearTicks(double lo, double hi) {
  std::vector<double> ticks;
  const double span = hi - lo;
  if (!(span > 0)) return {lo};
  const double raw = span / 6;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw) {
      step = m * magnitude;
      break;
    }
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  return ticks;
}

// The range [lo, hi] of the finite values, widened when empty or a single value.
std::pair<double, double> rangeOf(const std::vector<double>& values, bool positive_only) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values)
    if (std::isfinite(v) && (!positive_only || v > 0)) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  if (!(lo <= hi)) return positive_only ? std::pair{1.0, 10.0} : std::pair{0.0, 1.0};
  if (lo == hi) {
    if (positive_only) return {lo / 10, hi * 10};
    const double pad = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
    return {lo - pad, hi + pad};
  }
  return {lo, hi};
}

// Axis lines, tick marks, grid, tick labels and axis labels.
std::string axes(const Frame& fr, const std::vector<std::pair<double, std::string>>& xticks,
                 const std::vector<std::pair<double, std::string>>& yticks,
                 const std::string& xlabel, const std::string& ylabel, bool superscript) {
  std::string out = "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  for (const auto& [x, _] : xticks) out += line(x, fr.top, x, fr.bottom, "");
  for (const auto& [y, _] : yticks) out += line(fr.left, y, fr.right, y, "");
  out += "</g>\n<g stroke=\"black\" stroke-width=\"1\">\n";
  for (const auto& [x, _] : xticks) out += line(x, fr.bottom, x, fr.bottom + 5, "");
  for (const auto& [y, _] : yticks) out += line(fr.left - 5, y, fr.left, y, "");
  out += "</g>\n";
  out += "<rect x=\"" + num(fr.left) + "\" y=\"" + num(fr.top) + "\" width=\"" + num(fr.width()) +
         "\" height=\"" + num(fr.height()) + "\" fill=\"none\" stroke=\"black\" stroke-width=\"1\"/>\n";
  // Tick labels: "10" with a raised exponent on log axes, plain numbers otherwise.
  const auto tickText = [&](double x, double y, const std::string& t, const std::string& anchor) {
    if (!superscript) return text(x, y, t, anchor);
    return "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" text-anchor=\"" + anchor + "\">10<tspan dy=\"-6\" font-size=\"10\">" +
           escapeXml(t) + "</tspan></text>\n";
  };
  for (const auto& [x, t] : xticks) out += tickText(x, fr.bottom + 20, t, "middle");
  for (const auto& [y, t] : yticks) out += tickText(fr.left - 8, y + 4, t, "end");
  out += text((fr.left + fr.right) / 2, fr.bottom + 42, xlabel, "middle");
  const double ly = (fr.top + fr.bottom) / 2;
  out += "<text x=\"16\" y=\"" + num(ly) + "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " +
         num(ly) + ")\">" + escapeXml(ylabel) + "</text>\n";
  return out;
}

}  // namespace

std::string escapeXml(const std::string& in) {
  std::string out;
  out.reserve(in.size());
  for (char c : in) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') break;
        out += c;
    }
  }
  return out;
}

std::string spectrumSvg(const SpectrumPlot& p) {
  const Frame fr{80, 40, p.width - 20.0, p.height - 60.0};
  const std::size_t n = p.f.size();
  const auto at = [](const std::vector<double>& v, std::size_t k) {
    return k < v.size() ? v[k] : std::numeric_limits<double>::quiet_NaN();
  };
  // Ranges over the points drawn: S, S +- stderr (where positive) and the fit.
  std::vector<double> xs, ys;
  for (std::size_t k = 0; k < n; ++k) {
    const double f = p.f[k], S = at(p.S, k), se = at(p.S_stderr, k), fit = at(p.S_fit, k);
    if (!(f > 0) || !std::isfinite(f)) continue;
    xs.push_back(f);
    for (double v : {S, S + se, S - se, fit}) ys.push_back(v);
  }
  auto [xlo, xhi] = rangeOf(xs, true);
  auto [ylo, yhi] = rangeOf(ys, true);
  const double lxlo = std::floor(std::log10(xlo) * 10) / 10, lxhi = std::ceil(std::log10(xhi) * 10) / 10;
  const double lylo = std::floor(std::log10(ylo)), lyhi = std::ceil(std::log10(yhi));
  const auto X = [&](double f) { return fr.left + (std::log10(f) - lxlo) / (lxhi - lxlo) * fr.width(); };
  const auto Y = [&](double S) { return fr.bottom - (std::log10(S) - lylo) / (lyhi - lylo) * fr.height(); };
  const auto decades = [](double lo, double hi) {
    std::vector<int> d;
    for (int k = static_cast<int>(std::ceil(lo - 1e-9)); k <= static_cast<int>(std::floor(hi + 1e-9)); ++k) d.push_back(k);
    return d;
  };
  std::vector<std::pair<double, std::string>> xticks, yticks;
  for (int k : decades(lxlo, lxhi)) xticks.emplace_back(X(std::pow(10.0, k)), std::to_string(k));
  std::vector<int> ydec = decades(lylo, lyhi);
  const std::size_t every = ydec.size() > 8 ? (ydec.size() + 7) / 8 : 1;  // at most ~8 labels
  for (std::size_t i = 0; i < ydec.size(); i += every)
    yticks.emplace_back(Y(std::pow(10.0, ydec[i])), std::to_string(ydec[i]));

  std::string out = header(p.width, p.height, p.title);
  out += text(p.width / 2.0, 24, p.title, "middle", " font-size=\"15\" font-weight=\"bold\"");
  out += axes(fr, xticks, yticks, "frequency f [" + p.f_unit + "]",
              "S(f) of " + p.channel + " [" + p.S_unit + "]", true);
  out += "<clipPath id=\"plot-area\"><rect x=\"" + num(fr.left) + "\" y=\"" + num(fr.top) +
         "\" width=\"" + num(fr.width()) + "\" height=\"" + num(fr.height()) + "\"/></clipPath>\n";
  out += "<g clip-path=\"url(#plot-area)\">\n";
  // The fit range, shaded.
  if (p.f_lo && p.f_hi && *p.f_lo > 0 && *p.f_hi > *p.f_lo) {
    const double a = std::max(fr.left, X(*p.f_lo)), b = std::min(fr.right, X(*p.f_hi));
    if (b > a)
      out += "<rect x=\"" + num(a) + "\" y=\"" + num(fr.top) + "\" width=\"" + num(b - a) +
             "\" height=\"" + num(fr.height()) + "\" fill=\"#f3eedd\"/>\n";
  }
  // The standard-error band: S + se on the way out, S - se (where positive) on the way back.
  std::vector<std::pair<double, double>> upper, lower, curve, fit;
  for (std::size_t k = 0; k < n; ++k) {
    const double f = p.f[k], S = at(p.S, k), se = at(p.S_stderr, k), sf = at(p.S_fit, k);
    if (!(f > 0) || !std::isfinite(f)) continue;
    if (S > 0 && std::isfinite(S)) {
      curve.emplace_back(X(f), Y(S));
      if (std::isfinite(se) && se >= 0) {
        upper.emplace_back(X(f), Y(S + se));
        lower.emplace_back(X(f), S - se > 0 ? Y(S - se) : fr.bottom + 1);
      }
    }
    if (sf > 0 && std::isfinite(sf)) fit.emplace_back(X(f), Y(sf));
  }
  if (!upper.empty()) {
    out += "<polygon fill=\"#9ecae1\" fill-opacity=\"0.6\" stroke=\"none\" points=\"";
    for (const auto& [x, y] : upper) out += num(x) + "," + num(y) + " ";
    for (auto it = lower.rbegin(); it != lower.rend(); ++it) out += num(it->first) + "," + num(it->second) + " ";
    out += "\"/>\n";
  }
  out += polyline(curve, "stroke=\"#1f5fa8\" stroke-width=\"1.5\"");
  out += polyline(fit, "stroke=\"#d62728\" stroke-width=\"2\" stroke-dasharray=\"6,4\"");
  out += "</g>\n";
  // Legend.
  const double lx = fr.right - 330, ly = fr.top + 12;
  out += "<g>\n<rect x=\"" + num(lx) + "\" y=\"" + num(ly) + "\" width=\"320\" height=\"84\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999999\"/>\n";
  out += line(lx + 10, ly + 16, lx + 40, ly + 16, "stroke=\"#1f5fa8\" stroke-width=\"1.5\"");
  out += text(lx + 48, ly + 20, "S(f) of " + p.channel, "start");
  out += "<rect x=\"" + num(lx + 10) + "\" y=\"" + num(ly + 28) + "\" width=\"30\" height=\"10\" fill=\"#9ecae1\" fill-opacity=\"0.6\"/>\n";
  out += text(lx + 48, ly + 38, "\xC2\xB1 1 standard error", "start");
  out += line(lx + 10, ly + 52, lx + 40, ly + 52, "stroke=\"#d62728\" stroke-width=\"2\" stroke-dasharray=\"6,4\"");
  std::string fitText = "power-law fit";
  if (p.alpha) {
    fitText += ": \xCE\xB1 = " + label(*p.alpha);
    if (p.alpha_stderr) fitText += " \xC2\xB1 " + label(*p.alpha_stderr);
  } else {
    fitText += ": none";
  }
  out += text(lx + 48, ly + 56, fitText, "start");
  if (p.f_lo && p.f_hi)
    out += text(lx + 48, ly + 74, "fit range " + label(*p.f_lo) + " < f < " + label(*p.f_hi), "start");
  out += "</g>\n</svg>\n";
  return out;
}

std::string pointsSvg(const PointsPlot& p) {
  const Frame fr{80, p.note.empty() ? 40.0 : 56.0, p.width - 170.0, p.height - 60.0};
  const auto at = [](const std::vector<double>& v, std::size_t k) {
    return k < v.size() ? v[k] : std::numeric_limits<double>::quiet_NaN();
  };
  const auto drawn = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!p.log_x || x > 0);
  };
  std::vector<double> xs, ys;
  for (const PointsLine& l : p.lines)
    for (std::size_t k = 0; k < l.x.size(); ++k) {
      const double x = l.x[k], y = at(l.y, k), e = at(l.y_err, k);
      if (!drawn(x, y)) continue;
      xs.push_back(x);
      ys.push_back(y);
      if (std::isfinite(e)) {
        ys.push_back(y - e);
        ys.push_back(y + e);
      }
    }
  auto [xlo, xhi] = rangeOf(xs, p.log_x);
  auto [ylo, yhi] = rangeOf(ys, false);
  const double ypad = (yhi - ylo) * 0.08;
  ylo -= ypad;
  yhi += ypad;
  double lxlo = xlo, lxhi = xhi;
  if (p.log_x) {
    lxlo = std::log10(xlo) - 0.1;
    lxhi = std::log10(xhi) + 0.1;
  } else {
    const double xpad = (xhi - xlo) * 0.05;
    lxlo -= xpad;
    lxhi += xpad;
  }
  const auto X = [&](double x) {
    const double v = p.log_x ? std::log10(x) : x;
    return fr.left + (v - lxlo) / (lxhi - lxlo) * fr.width();
  };
  const auto Y = [&](double y) { return fr.bottom - (y - ylo) / (yhi - ylo) * fr.height(); };
  std::vector<std::pair<double, std::string>> xticks, yticks;
  if (p.log_x) {
    // 1, 2, 5 x 10^k inside the range: readable on a sweep of a few decades.
    for (int k = static_cast<int>(std::floor(lxlo)); k <= static_cast<int>(std::ceil(lxhi)); ++k)
      for (double m : {1.0, 2.0, 5.0}) {
        const double v = m * std::pow(10.0, k);
        const double lv = std::log10(v);
        if (lv >= lxlo && lv <= lxhi) xticks.emplace_back(X(v), label(v));
      }
  } else {
    for (double v : linearTicks(lxlo, lxhi)) xticks.emplace_back(X(v), label(v));
  }
  for (double v : linearTicks(ylo, yhi)) yticks.emplace_back(Y(v), label(v));

  static const char* kColours[] = {"#1f5fa8", "#d62728", "#2ca02c", "#9467bd",
                                   "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};
  std::string out = header(p.width, p.height, p.title);
  out += text(p.width / 2.0, 24, p.title, "middle", " font-size=\"15\" font-weight=\"bold\"");
  if (!p.note.empty()) out += text(p.width / 2.0, 42, p.note, "middle", " fill=\"#a05a00\"");
  out += axes(fr, xticks, yticks, p.x_label, p.y_label, false);
  for (std::size_t i = 0; i < p.lines.size(); ++i) {
    const PointsLine& l = p.lines[i];
    const std::string colour = kColours[i % 8];
    std::vector<std::pair<double, double>> points;
    std::string marks;
    for (std::size_t k = 0; k < l.x.size(); ++k) {
      const double x = l.x[k], y = at(l.y, k), e = at(l.y_err, k);
      if (!drawn(x, y)) continue;
      points.emplace_back(X(x), Y(y));
      if (std::isfinite(e) && e > 0) {
        const std::string style = "stroke=\"" + colour + "\" stroke-width=\"1.2\"";
        marks += line(X(x), Y(y - e), X(x), Y(y + e), style);
        marks += line(X(x) - 4, Y(y - e), X(x) + 4, Y(y - e), style);
        marks += line(X(x) - 4, Y(y + e), X(x) + 4, Y(y + e), style);
      }
      marks += "<circle cx=\"" + num(X(x)) + "\" cy=\"" + num(Y(y)) + "\" r=\"3.5\" fill=\"" + colour + "\"/>\n";
    }
    out += polyline(points, "stroke=\"" + colour + "\" stroke-width=\"1.5\"");
    out += marks;
    const double ly = fr.top + 14 + 20.0 * static_cast<double>(i);
    out += line(fr.right + 12, ly - 4, fr.right + 40, ly - 4, "stroke=\"" + colour + "\" stroke-width=\"2\"");
    out += text(fr.right + 46, ly, l.label, "start");
  }
  out += "</svg>\n";
  return out;
}

std::string messageSvg(const std::string& title, const std::vector<std::string>& lines, int width, int height) {
  // Lines wrapped at spaces to about 7 px a character of the 13 px font.
  const std::size_t columns = static_cast<std::size_t>(std::max(20, (width - 40) / 7));
  std::vector<std::string> wrapped;
  for (std::string rest : lines) {
    while (rest.size() > columns) {
      std::size_t cut = rest.rfind(' ', columns);
      if (cut == std::string::npos || cut == 0) cut = columns;
      wrapped.push_back(rest.substr(0, cut));
      rest = rest.substr(std::min(rest.size(), cut + (rest[cut] == ' ' ? 1 : 0)));
    }
    wrapped.push_back(rest);
  }
  std::string out = header(width, height, title);
  out += text(width / 2.0, 24, title, "middle", " font-size=\"15\" font-weight=\"bold\"");
  double y = height / 2.0 - 10.0 * static_cast<double>(wrapped.size());
  for (const std::string& l : wrapped) {
    out += text(width / 2.0, y, l, "middle", " fill=\"#a05a00\"");
    y += 20;
  }
  return out + "</svg>\n";
}

double heatLevel(double v, double vmax, bool log_scale, int decades) {
  if (!(v > 0) || !(vmax > 0) || !std::isfinite(v) || !std::isfinite(vmax)) return 0.0;
  if (!log_scale) return std::min(1.0, v / vmax);
  const double d = std::max(1, decades);
  return std::clamp((std::log10(v) - std::log10(vmax) + d) / d, 0.0, 1.0);
}

std::string heatMapSvg(const HeatMapPlot& p) {
  const Frame fr{80, p.note.empty() ? 40.0 : 56.0, p.width - 130.0, p.height - 60.0};
  const std::size_t columns = p.t_edges.size() > 1 ? p.t_edges.size() - 1 : 0;
  const std::size_t rows = p.x_edges.size() > 1 ? p.x_edges.size() - 1 : 0;
  const bool shaped = columns > 0 && rows > 0 && p.values.size() == columns * rows;
  double vmax = 0;
  if (shaped)
    for (double v : p.values)
      if (std::isfinite(v)) vmax = std::max(vmax, v);
  const double tlo = columns ? p.t_edges.front() : 0.0, thi = columns ? p.t_edges.back() : 1.0;
  const double xlo = rows ? p.x_edges.front() : 0.0, xhi = rows ? p.x_edges.back() : 1.0;
  const double tspan = thi > tlo ? thi - tlo : 1.0, xspan = xhi > xlo ? xhi - xlo : 1.0;
  const auto X = [&](double t) { return fr.left + (t - tlo) / tspan * fr.width(); };
  const auto Y = [&](double x) { return fr.bottom - (x - xlo) / xspan * fr.height(); };
  // 64 grey levels: level 0 is white (not drawn).
  constexpr int kLevels = 63;
  const auto grey = [](int q) {
    const int g = 255 - static_cast<int>(std::lround(q * 255.0 / kLevels));
    char buffer[8];
    std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", g, g, g);
    return std::string(buffer);
  };
  const auto quantised = [&](double v) {
    return static_cast<int>(std::lround(heatLevel(v, vmax, p.log_scale, p.decades) * kLevels));
  };
  std::vector<std::pair<double, std::string>> xticks, yticks;
  for (double v : linearTicks(tlo, thi)) xticks.emplace_back(X(v), label(v));
  for (double v : linearTicks(xlo, xhi)) yticks.emplace_back(Y(v), label(v));
  std::string out = header(p.width, p.height, p.title);
  out += text(p.width / 2.0, 24, p.title, "middle", " font-size=\"15\" font-weight=\"bold\"");
  if (!p.note.empty()) out += text(p.width / 2.0, 42, p.note, "middle", " fill=\"#a05a00\"");
  // Axes first: the cells cover the grid lines, and the frame is drawn again over the cells.
  out += axes(fr, xticks, yticks, "time t [" + p.t_unit + "]", "x [" + p.x_unit + "]", false);
  out += "<g shape-rendering=\"crispEdges\" stroke=\"none\">\n";
  if (shaped && vmax > 0) {
    for (std::size_t r = 0; r < rows; ++r) {
      const double y0 = Y(p.x_edges[r + 1]), y1 = Y(p.x_edges[r]);
      for (std::size_t c = 0; c < columns;) {
        const int q = quantised(p.values[c * rows + r]);
        std::size_t end = c + 1;
        while (end < columns && quantised(p.values[end * rows + r]) == q) ++end;
        if (q > 0)
          out += "<rect x=\"" + num(X(p.t_edges[c])) + "\" y=\"" + num(y0) + "\" width=\"" +
                 num(X(p.t_edges[end]) - X(p.t_edges[c])) + "\" height=\"" + num(y1 - y0) + "\" fill=\"" +
                 grey(q) + "\"/>\n";
        c = end;
      }
    }
  }
  out += "</g>\n";
  out += "<rect x=\"" + num(fr.left) + "\" y=\"" + num(fr.top) + "\" width=\"" + num(fr.width()) +
         "\" height=\"" + num(fr.height()) + "\" fill=\"none\" stroke=\"black\" stroke-width=\"1\"/>\n";
  // The grey scale, bottom (white) to top (black).
  const double bx = fr.right + 14, bw = 16;
  for (int q = 0; q <= kLevels; ++q) {
    const double y1 = fr.bottom - fr.height() * q / (kLevels + 1.0);
    const double y0 = fr.bottom - fr.height() * (q + 1) / (kLevels + 1.0);
    out += "<rect x=\"" + num(bx) + "\" y=\"" + num(y0) + "\" width=\"" + num(bw) + "\" height=\"" +
           num(y1 - y0 + 0.5) + "\" fill=\"" + grey(q) + "\"/>\n";
  }
  out += "<rect x=\"" + num(bx) + "\" y=\"" + num(fr.top) + "\" width=\"" + num(bw) + "\" height=\"" +
         num(fr.height()) + "\" fill=\"none\" stroke=\"black\" stroke-width=\"1\"/>\n";
  const std::string top = vmax > 0 ? label(vmax) : "0";
  const std::string bottom = p.log_scale && vmax > 0 ? label(vmax * std::pow(10.0, -std::max(1, p.decades))) : "0";
  out += text(bx + bw + 4, fr.top + 10, top, "start", " font-size=\"11\"");
  out += text(bx + bw + 4, fr.bottom, (p.log_scale && vmax > 0 ? "\xE2\x89\xA4 " : "") + bottom, "start",
              " font-size=\"11\"");
  const double ly = (fr.top + fr.bottom) / 2, lx = bx + bw + 30;
  const std::string scale = p.value_label + (p.value_unit.empty() ? "" : " [" + p.value_unit + "]") +
                            (p.log_scale ? ", log scale" : "");
  out += "<text x=\"" + num(lx) + "\" y=\"" + num(ly) + "\" text-anchor=\"middle\" font-size=\"11\" transform=\"rotate(-90 " +
         num(lx) + " " + num(ly) + ")\">" + escapeXml(scale) + "</text>\n";
  out += "</svg>\n";
  return out;
}

std::vector<std::size_t> minMaxDownsample(const std::vector<double>& t, const std::vector<double>& y,
                                          int columns) {
  const std::size_t n = std::min(t.size(), y.size());
  std::vector<std::size_t> keep;
  std::vector<std::size_t> finite;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(t[i]) && std::isfinite(y[i])) finite.push_back(i);
  columns = std::max(columns, 1);
  if (finite.size() <= 2 * static_cast<std::size_t>(columns)) return finite;
  const double t0 = t[finite.front()], t1 = t[finite.back()];
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  std::size_t k = 0;
  while (k < finite.size()) {
    const int column = std::min(columns - 1, static_cast<int>((t[finite[k]] - t0) / span * columns));
    std::size_t lo = finite[k], hi = finite[k];
    for (; k < finite.size(); ++k) {
      const std::size_t i = finite[k];
      if (std::min(columns - 1, static_cast<int>((t[i] - t0) / span * columns)) != column) break;
      if (y[i] < y[lo]) lo = i;
      if (y[i] > y[hi]) hi = i;
    }
    keep.push_back(std::min(lo, hi));
    if (lo != hi) keep.push_back(std::max(lo, hi));
  }
  return keep;
}

std::string seriesSvg(const SeriesPlot& p) {
  const Frame fr{80, 40, p.width - 20.0, p.height - 60.0};
  const std::vector<std::size_t> keep = minMaxDownsample(p.t, p.y, static_cast<int>(fr.width()));
  std::vector<double> ts, ys;
  for (std::size_t i : keep) {
    ts.push_back(p.t[i]);
    ys.push_back(p.y[i]);
  }
  auto [tlo, thi] = rangeOf(ts, false);
  auto [ylo, yhi] = rangeOf(ys, false);
  const double pad = (yhi - ylo) * 0.05;
  ylo -= pad;
  yhi += pad;
  const auto X = [&](double t) { return fr.left + (t - tlo) / (thi - tlo) * fr.width(); };
  const auto Y = [&](double y) { return fr.bottom - (y - ylo) / (yhi - ylo) * fr.height(); };
  std::vector<std::pair<double, std::string>> xticks, yticks;
  for (double v : linearTicks(tlo, thi)) xticks.emplace_back(X(v), label(v));
  for (double v : linearTicks(ylo, yhi)) yticks.emplace_back(Y(v), label(v));
  std::string out = header(p.width, p.height, p.title);
  out += text(p.width / 2.0, 24, p.title, "middle", " font-size=\"15\" font-weight=\"bold\"");
  out += axes(fr, xticks, yticks, "time t [" + p.t_unit + "]",
              p.name + (p.unit.empty() ? "" : " [" + p.unit + "]"), false);
  std::vector<std::pair<double, double>> points;
  for (std::size_t k = 0; k < ts.size(); ++k) points.emplace_back(X(ts[k]), Y(ys[k]));
  out += polyline(points, "stroke=\"#1f5fa8\" stroke-width=\"1\"");
  out += "</svg>\n";
  return out;
}

}  // namespace sandpile
