// SvgChart: a small x-y chart drawn as an SVG fragment, for the
// reproduction report (report/reproduction_report.h) — axes with labelled
// ticks, lines, markers, rings and a legend at the right.
//
// The report must be one self-contained HTML file that needs no script and
// no network, so its figures are inline SVG written here rather than a
// charting library in the browser. Data coordinates are mapped linearly to
// the plot area; anything outside the axis ranges is clipped (the caller
// says so in the caption). Every string it is given (titles, labels,
// tooltips, colours, the id) is XML-escaped (XmlEscape) but a marker's
// `attrs`, which come escaped: a label taken from a hostile trial table
// stays text. The output is a pure function of the calls, so a report is
// the same bytes every time.
#pragma once

#include <span>
#include <string>
#include <vector>

namespace vigil {

enum class Marker { kCircle, kSquare, kDiamond, kTriangleUp, kTriangleDown };

struct AxisTick {
  double at = 0;
  std::string label;
};

struct LegendEntry {
  std::string label;
  std::string color;
  bool line = false;  // a line sample (dashed if `dashed`) instead of a marker
  bool dashed = false;
  Marker marker = Marker::kCircle;
  bool ring = false;  // an open ring in `color` (the knee's mark)
};

class SvgChart {
 public:
  // `id` must be unique in the document (it names the clip path).
  SvgChart(std::string id, int width, int height, std::string title);

  // Axis ranges and labels; without ticks, about five round-numbered ticks.
  void SetX(double lo, double hi, std::string label, std::vector<AxisTick> ticks = {});
  void SetY(double lo, double hi, std::string label, std::vector<AxisTick> ticks = {});

  void AddLine(std::span<const double> x, std::span<const double> y, const std::string& color, bool dashed,
               double width = 2);
  // `tooltip` becomes the marker's <title>; `attrs` (already escaped, e.g.
  // data-knee="...") is copied into its element.
  void AddMarker(double x, double y, Marker shape, const std::string& color, const std::string& tooltip,
                 const std::string& attrs = "", double size = 6);
  void AddRing(double x, double y, const std::string& color, double radius = 11);
  // A label beside a data point, offset by (dx, dy) pixels.
  void AddLabel(double x, double y, const std::string& text, const std::string& color, double dx = 8,
                double dy = -8);
  void SetLegend(std::vector<LegendEntry> entries) { legend_ = std::move(entries); }
  // A line of text in the plot area's top-right corner (it is the corner a
  // Pareto plot leaves empty: high on both axes is dominated).
  void SetCornerNote(std::string text, std::string color) {
    note_ = std::move(text);
    note_color_ = std::move(color);
  }

  std::string Svg() const;

  // The pixel position of a data coordinate (for tests and labels).
  double PixelX(double x) const;
  double PixelY(double y) const;

 private:
  std::string id_, title_;
  int width_, height_;
  double x_lo_ = 0, x_hi_ = 1, y_lo_ = 0, y_hi_ = 1;
  std::string x_label_, y_label_;
  std::vector<AxisTick> x_ticks_, y_ticks_;
  std::vector<LegendEntry> legend_;
  std::string note_, note_color_;
  std::string body_;  // clipped to the plot area
  std::string over_;  // drawn over it, unclipped (labels)
  int left_ = 64, right_ = 170, top_ = 34, bottom_ = 52;
};

// Round-numbered ticks covering [lo, hi] (steps of 1, 2 or 5 x 10^n).
std::vector<AxisTick> NiceTicks(double lo, double hi, int target = 5);
// `s` as text or a quoted attribute value of HTML or XML: & < > " ' as
// entities, and the C0 controls but tab, LF and CR, and DEL, which XML
// does not allow at all, as U+FFFD.
std::string XmlEscape(const std::string& s);

}  // namespace vigil
