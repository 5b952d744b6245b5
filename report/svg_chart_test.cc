#include "report/svg_chart.h"

#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

namespace vigil {
namespace {

TEST(SvgChartTest, NiceTicksAreRoundAndCoverTheRange) {
  std::vector<AxisTick> t = NiceTicks(0, 0.93);
  ASSERT_FALSE(t.empty());
  EXPECT_EQ(t.front().label, "0.0");
  EXPECT_EQ(t.back().label, "0.8");
  EXPECT_EQ(t.size(), 5u);  // 0, 0.2, ..., 0.8
  std::vector<AxisTick> small = NiceTicks(0, 0.034);
  EXPECT_EQ(small[1].label, "0.01");  // 0.034 / 5 rounds up to a step of 0.01
  std::vector<AxisTick> big = NiceTicks(0, 1600);
  EXPECT_EQ(big.back().label, "1500");
  EXPECT_TRUE(NiceTicks(1, 1).empty());
}

TEST(SvgChartTest, MapsDataToThePlotAreaAndEscapesText) {
  SvgChart c("a\"b", 600, 400, "idleness < TTF & more");
  c.SetX(0, 1, "x");
  c.SetY(0, 2, "y");
  // The plot area is inside the margins; y grows upwards.
  EXPECT_LT(c.PixelX(0), c.PixelX(1));
  EXPECT_GT(c.PixelY(0), c.PixelY(2));
  EXPECT_GT(c.PixelX(0), 0);
  EXPECT_LT(c.PixelX(1), 600);
  c.AddMarker(0.5, 1, Marker::kTriangleUp, "#123456", "HC-PSO <Search Skew>", "data-knee=\"k\"");
  const std::string svg = c.Svg();
  EXPECT_NE(svg.find("idleness &lt; TTF &amp; more"), std::string::npos);
  EXPECT_NE(svg.find("HC-PSO &lt;Search Skew&gt;"), std::string::npos);
  EXPECT_NE(svg.find("id=\"a&quot;b\""), std::string::npos);
  EXPECT_NE(svg.find("data-knee=\"k\""), std::string::npos);
  // Markers are drawn inside the clipped group, so a point off the axis
  // range cannot draw over the labels.
  const auto clip = svg.find("clip-path=\"url(#a&quot;b-plot)\"");
  ASSERT_NE(clip, std::string::npos);
  EXPECT_GT(svg.find("data-knee"), clip);
}

// Markup in every string a chart is given (as a table from elsewhere can
// put into a label) comes out as text: no element of its own, no attribute
// cut short.
TEST(SvgChartTest, MarkupInEveryStringStaysText) {
  const std::string evil = "<script>alert('x')</script>\"'&]]>\x1b[2J";
  const std::string escaped = "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;&quot;&#39;&amp;]]&gt;&#xFFFD;[2J";
  SvgChart c("id" + evil, 600, 400, "title" + evil);
  c.SetX(0, 1, "x" + evil, {{0.5, "tick" + evil}});
  c.SetY(0, 1, "y" + evil);
  const std::vector<double> xs = {0, 1}, ys = {0, 1};
  c.AddLine(xs, ys, "#111" + evil, false);
  c.AddMarker(0.5, 0.5, Marker::kCircle, "#222" + evil, "tip" + evil);
  c.AddMarker(0.5, 0.5, Marker::kSquare, "#333", "plain");
  c.AddRing(0.5, 0.5, "#444" + evil);
  c.AddLabel(0.5, 0.5, "label" + evil, "#555" + evil);
  c.SetCornerNote("note" + evil, "#666" + evil);
  c.SetLegend({{"legend" + evil, "#777" + evil, false, false, Marker::kDiamond},
               {"line" + evil, "#888" + evil, true, true},
               {"ring" + evil, "#999" + evil, false, false, Marker::kCircle, true}});
  const std::string svg = c.Svg();
  EXPECT_EQ(svg.find("<script"), std::string::npos) << svg;
  EXPECT_EQ(svg.find("alert('"), std::string::npos) << svg;
  EXPECT_EQ(svg.find('\x1b'), std::string::npos) << svg;
  for (const char* what : {"id", "title", "x", "tick", "y", "#111", "tip", "#222", "#444", "label", "#555",
                                 "note", "#666", "legend", "#777", "line", "#888", "ring", "#999"}) {
    EXPECT_NE(svg.find(std::string(what) + escaped), std::string::npos) << what;
  }
  // Every '<' opens one of the chart's own elements, every '"' belongs to
  // one of its attributes: an attribute value never holds a raw quote.
  for (std::size_t at = svg.find('<'); at != std::string::npos; at = svg.find('<', at + 1)) {
    const std::string tag = svg.substr(at + 1, svg.find_first_of(" >/", at + 1) - at - 1);
    static const std::set<std::string> known = {"svg", "title", "defs", "clipPath", "rect", "text", "line", "g",
                                                "polyline", "circle", "path", ""};
    EXPECT_TRUE(known.count(tag)) << "element <" << tag << "> at " << at;
  }
  // Drop every attribute value (="..." holding no quote, '<' or '>'); a
  // quote that is left stands outside any of them. (A scan, not <regex>:
  // gcc 12 warns falsely inside <regex> in the sanitized builds.)
  std::string bare;
  for (std::size_t i = 0; i < svg.size(); ++i) {
    if (svg.compare(i, 2, "=\"") == 0) {
      const std::size_t end = svg.find('"', i + 2);
      if (end != std::string::npos && svg.find_first_of("<>", i + 2) > end) {
        i = end;
        continue;
      }
    }
    bare += svg[i];
  }
  EXPECT_EQ(bare.find('"'), std::string::npos) << "a quote outside an attribute value: " << bare;
}

}  // namespace
}  // namespace vigil
