// svg_plot: the spectrum and time-series SVGs on synthetic data are well-formed XML (checked
// with python3's xml.dom.minidom) and render: rsvg-convert (Debian package librsvg2-bin,
// installed by scripts/install-deps.sh) turns them into PNGs of the SVG's width and height.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "svg_plot.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

using sandpile::test::onPath;
using sandpile::test::runCommand;

using sandpile::test::TempDir;

// Width and height from a PNG's IHDR chunk (bytes 16..23, big-endian); {0, 0} when not a PNG.
std::pair<unsigned, unsigned> pngSize(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::array<unsigned char, 24> head{};
  in.read(reinterpret_cast<char*>(head.data()), head.size());
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!in || !std::equal(kSignature, kSignature + 8, head.begin()) ||
      std::string(head.begin() + 12, head.begin() + 16) != "IHDR")
    return {0, 0};
  const auto be32 = [&](int at) {
    return (unsigned(head[at]) << 24) | (unsigned(head[at + 1]) << 16) | (unsigned(head[at + 2]) << 8) |
           unsigned(head[at + 3]);
  };
  return {be32(16), be32(20)};
}

// Writes the SVG, checks it parses as XML with an <svg> root in the SVG namespace, renders it
// and checks the PNG's size.
void expectValidAndRenders(const std::string& svg, const fs::path& dir, const std::string& name,
                           unsigned width, unsigned height) {
  const fs::path file = dir / (name + ".svg"), png = dir / (name + ".png");
  std::ofstream(file, std::ios::binary) << svg;
  std::string output;
  ASSERT_EQ(runCommand("python3 -c 'import sys, xml.dom.minidom as m; d = m.parse(sys.argv[1]); "
                       "r = d.documentElement; "
                       "assert r.tagName == \"svg\" and r.getAttribute(\"xmlns\") == "
                       "\"http://www.w3.org/2000/svg\", r.tagName' '" + file.string() + "'",
                       &output),
            0)
      << output;
  if (!onPath("rsvg-convert"))
    FAIL() << "rsvg-convert is not on PATH: install the Debian package librsvg2-bin "
              "(scripts/install-deps.sh does)";
  output.clear();
  ASSERT_EQ(runCommand("rsvg-convert -f png -o '" + png.string() + "' '" + file.string() + "'", &output), 0)
      << output;
  EXPECT_EQ(pngSize(png), std::make_pair(width, height));
}

sandpile::SpectrumPlot syntheticSpectrum() {
  sandpile::SpectrumPlot p;
  for (int k = 1; k <= 400; ++k) {
    const double f = 0.002 * k;
    const double S = 3.0 / f * (1 + 0.3 * std::sin(7.0 * k));
    p.f.push_back(f);
    p.S.push_back(S);
    p.S_stderr.push_back(k % 50 == 0 ? NAN : 0.4 * S);  // a missing error bar now and then
    p.S_fit.push_back(f >= 0.01 && f <= 0.2 ? 3.0 / f : NAN);
  }
  p.alpha = -1.0;
  p.alpha_stderr = 0.05;
  p.f_lo = 0.01;
  p.f_hi = 0.2;
  p.title = "Synthetic <spectrum> & \"quotes\"";  // escaped
  return p;
}

TEST(SvgPlot, SpectrumIsValidSvgAndRenders) {
  TempDir dir;
  const sandpile::SpectrumPlot plot = syntheticSpectrum();
  const std::string svg = sandpile::spectrumSvg(plot);
  EXPECT_NE(svg.find("xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(svg.find("&lt;spectrum&gt; &amp; &quot;quotes&quot;"), std::string::npos);
  EXPECT_NE(svg.find("\xCE\xB1 = -1 \xC2\xB1 0.05"), std::string::npos);  // alpha in the legend
  EXPECT_NE(svg.find("frequency f [1/sqrt(d/g)]"), std::string::npos);
  EXPECT_NE(svg.find("fit range 0.01 &lt; f &lt; 0.2"), std::string::npos);
  expectValidAndRenders(svg, dir.path, "spectrum", 800, 500);
}

TEST(SvgPlot, EmptyAndDegenerateDataStillGiveValidSvg) {
  TempDir dir;
  sandpile::SpectrumPlot empty;
  expectValidAndRenders(sandpile::spectrumSvg(empty), dir.path, "empty-spectrum", 800, 500);
  sandpile::SeriesPlot flat;
  flat.t = {0, 1, 2};
  flat.y = {5, 5, 5};
  flat.width = 300;
  flat.height = 200;
  expectValidAndRenders(sandpile::seriesSvg(flat), dir.path, "flat-series", 300, 200);
}

TEST(SvgPlot, LongSeriesIsDownsampledMinMaxPerPixel) {
  TempDir dir;
  sandpile::SeriesPlot plot;
  const std::size_t n = 1'000'000;
  for (std::size_t i = 0; i < n; ++i) {
    plot.t.push_back(0.1 * i);
    plot.y.push_back(std::sin(0.001 * i) + (i == 123457 ? 10.0 : 0.0));  // one spike
  }
  plot.unit = "d";
  const auto keep = sandpile::minMaxDownsample(plot.t, plot.y, 700);
  EXPECT_LE(keep.size(), 1400u);
  EXPECT_NE(std::find(keep.begin(), keep.end(), std::size_t{123457}), keep.end());  // the spike stays
  EXPECT_TRUE(std::is_sorted(keep.begin(), keep.end()));
  const std::string svg = sandpile::seriesSvg(plot);
  EXPECT_LT(svg.size(), 100'000u);
  EXPECT_NE(svg.find("x_top [d]"), std::string::npos);
  expectValidAndRenders(svg, dir.path, "series", 800, 400);
}

TEST(SvgPlot, ShortSeriesKeepsEveryFinitePoint) {
  const std::vector<double> t = {0, 1, 2, 3}, y = {1, NAN, 3, 4};
  EXPECT_EQ(sandpile::minMaxDownsample(t, y, 10), (std::vector<std::size_t>{0, 2, 3}));
}

// The grey level: linear from 0 (white) at 0 to 1 (black) at the largest value; on a log scale
// over `decades` decades below it, and 0 at or below that.
TEST(SvgPlot, HeatLevelIsLinearOrLogarithmic) {
  using sandpile::heatLevel;
  EXPECT_DOUBLE_EQ(heatLevel(0.25, 1.0, false, 4), 0.25);
  EXPECT_DOUBLE_EQ(heatLevel(2.0, 2.0, false, 4), 1.0);
  EXPECT_DOUBLE_EQ(heatLevel(0.0, 2.0, false, 4), 0.0);
  EXPECT_DOUBLE_EQ(heatLevel(0.01, 1.0, true, 4), 0.5);
  EXPECT_DOUBLE_EQ(heatLevel(1e-3, 10.0, true, 4), 0.0);
  EXPECT_DOUBLE_EQ(heatLevel(1e-5, 1.0, true, 4), 0.0);  // below the scale: white
  EXPECT_DOUBLE_EQ(heatLevel(0.1, 1.0, true, 1), 0.0);
  EXPECT_DOUBLE_EQ(heatLevel(NAN, 1.0, true, 4), 0.0);
  EXPECT_DOUBLE_EQ(heatLevel(-1.0, 1.0, false, 4), 0.0);
}

// Three time columns by two x rows: the upper row's first two cells (the largest value) are one
// black rectangle, the lower row's last cell (half the largest) one mid grey, white cells none.
TEST(SvgPlot, HeatMapDrawsEqualGreysAsOneRectAndWhiteNotAtAll) {
  TempDir dir;
  sandpile::HeatMapPlot plot;
  plot.t_edges = {0, 1, 2, 3};
  plot.x_edges = {-1, 0, 1};
  plot.values = {0, 1, 0, 1, 0.5, 0};  // column by column: (lower, upper) x rows
  plot.value_label = "kinetic energy";
  plot.value_unit = "m g d";
  const std::string svg = sandpile::heatMapSvg(plot);
  // The frame is x 80 .. 670, y 40 .. 440: t = 0 .. 3 across, x = -1 .. 1 up.
  EXPECT_NE(svg.find("<rect x=\"80.00\" y=\"40.00\" width=\"393.33\" height=\"200.00\" fill=\"#000000\"/>"),
            std::string::npos) << svg;
  EXPECT_NE(svg.find("<rect x=\"473.33\" y=\"240.00\" width=\"196.67\" height=\"200.00\" fill=\"#7d7d7d\"/>"),
            std::string::npos) << svg;
  const std::size_t cells = svg.find("</g>", svg.find("crispEdges"));
  const std::string group = svg.substr(svg.find("crispEdges"), cells - svg.find("crispEdges"));
  std::size_t rects = 0;
  for (std::size_t at = 0; (at = group.find("<rect", at)) != std::string::npos; ++at) ++rects;
  EXPECT_EQ(rects, 2u);
  EXPECT_NE(svg.find("kinetic energy [m g d]"), std::string::npos);
  expectValidAndRenders(svg, dir.path, "heat-map", 800, 500);
  plot.log_scale = true;
  const std::string log = sandpile::heatMapSvg(plot);
  EXPECT_NE(log.find("kinetic energy [m g d], log scale"), std::string::npos);
  EXPECT_NE(log.find("0.0001"), std::string::npos);  // the scale's white end, 4 decades down
  expectValidAndRenders(log, dir.path, "heat-map-log", 800, 500);
  sandpile::HeatMapPlot empty;  // no cells: axes only
  expectValidAndRenders(sandpile::heatMapSvg(empty), dir.path, "heat-map-empty", 800, 500);
}

}  // namespace
