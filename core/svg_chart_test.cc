#include "core/svg_chart.h"

#include <gtest/gtest.h>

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
  EXPECT_EQ(svg.find("<script"), std::string::npos);
  // Markers are drawn inside the clipped group, so a point off the axis
  // range cannot draw over the labels.
  const auto clip = svg.find("clip-path=\"url(#a&quot;b-plot)\"");
  ASSERT_NE(clip, std::string::npos);
  EXPECT_GT(svg.find("data-knee"), clip);
}

}  // namespace
}  // namespace vigil
