// Plots as SVG 1.1 text: pure functions from data to a standalone SVG document (xmlns set,
// text escaped); no HTTP and no files here. Non-finite values are left out of a plot.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace sandpile {

// A log-log periodogram S(f) with its standard-error band and the fitted power law.
struct SpectrumPlot {
  std::vector<double> f, S, S_stderr, S_fit;  // S_fit: NaN outside the fit range
  std::optional<double> alpha, alpha_stderr;  // the fitted exponent (results alpha)
  std::optional<double> f_lo, f_hi;           // the fit range
  std::string channel = "x_top";
  std::string f_unit = "1/sqrt(d/g)", S_unit = "d^2 sqrt(d/g)";
  std::string title = "Spectrum";
  int width = 800, height = 500;              // [px]
};

// A time series y(t), downsampled to min/max per pixel column when it has more points than
// twice the plot's width, so that the SVG stays small for any length.
struct SeriesPlot {
  std::vector<double> t, y;
  std::string name = "x_top", unit, t_unit = "sqrt(d/g)";
  std::string title = "Time series";
  int width = 800, height = 400;              // [px]
};

// Points with vertical error bars, joined by lines, one line per group (e.g. alpha against T,
// one line per table width w), on a linear y axis and a log or linear x axis.
struct PointsLine {
  std::string label;                       // legend text, e.g. "w = 20"
  std::vector<double> x, y, y_err;         // y_err: NaN (or missing) for no bar
};
struct PointsPlot {
  std::vector<PointsLine> lines;
  std::string x_label, y_label;
  bool log_x = false;                      // non-positive x are left out on a log axis
  std::string title = "Sweep";
  std::string note;                        // a line under the title (e.g. "partial: 3 of 8 points")
  int width = 800, height = 500;           // [px]
};

// A heat map of values over time and x in grey scale, as the paper draws the kinetic energy
// (Fig. ts): white is 0, black the largest value; on a log scale, white is `decades` decades
// below the largest value or less. Time runs along the horizontal axis, x up the vertical one,
// one cell per time column and x row. Cells of equal grey along a row are drawn as one
// rectangle and white ones not at all, so a quiet pile makes a small document.
struct HeatMapPlot {
  std::vector<double> t_edges;   // cell boundaries in time, columns + 1, increasing
  std::vector<double> x_edges;   // cell boundaries in x, rows + 1, increasing
  std::vector<double> values;    // columns x rows, column by column: values[c * rows + r]
  bool log_scale = false;
  int decades = 4;               // log scale: the decades below the largest value shown
  std::string t_unit = "sqrt(d/g)", x_unit = "d", value_label, value_unit;
  std::string title = "Heat map";
  std::string note;              // a line under the title
  int width = 800, height = 500; // [px]
};
// The grey level of value v against the largest value vmax: 0 (white) to 1 (black), linear, or
// logarithmic over `decades` decades below vmax; NaN or non-positive values are 0.
double heatLevel(double v, double vmax, bool log_scale, int decades);

std::string spectrumSvg(const SpectrumPlot& plot);
std::string heatMapSvg(const HeatMapPlot& plot);
std::string pointsSvg(const PointsPlot& plot);
std::string seriesSvg(const SeriesPlot& plot);
// A plot that has nothing to draw: its title and, instead of an empty frame, the lines that say
// why (and what would give it points), centred.
std::string messageSvg(const std::string& title, const std::vector<std::string>& lines, int width = 800,
                       int height = 500);

// The points seriesSvg draws for n samples across `columns` pixel columns: all of them when
// n <= 2 columns, else each column's minimum and maximum (in time order). Indices into t/y.
std::vector<std::size_t> minMaxDownsample(const std::vector<double>& t, const std::vector<double>& y,
                                          int columns);

// &, <, >, " and ' as XML entities; control characters other than tab/newline dropped.
std::string escapeXml(const std::string& text);

}  // namespace sandpile
