#include "report/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vigil {
namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

std::string MarkerElement(double px, double py, Marker shape, const std::string& color, double s) {
  const std::string fill = "fill=\"" + XmlEscape(color) + "\" stroke=\"#222\" stroke-width=\"0.8\"";
  switch (shape) {
    case Marker::kCircle:
      return "<circle cx=\"" + Num(px) + "\" cy=\"" + Num(py) + "\" r=\"" + Num(s * 0.85) + "\" " + fill;
    case Marker::kSquare:
      return "<rect x=\"" + Num(px - s * 0.8) + "\" y=\"" + Num(py - s * 0.8) + "\" width=\"" + Num(1.6 * s) +
             "\" height=\"" + Num(1.6 * s) + "\" " + fill;
    case Marker::kDiamond:
      return "<path d=\"M" + Num(px) + " " + Num(py - s * 1.1) + "L" + Num(px + s) + " " + Num(py) + "L" + Num(px) +
             " " + Num(py + s * 1.1) + "L" + Num(px - s) + " " + Num(py) + "Z\" " + fill;
    case Marker::kTriangleUp:
      return "<path d=\"M" + Num(px) + " " + Num(py - s * 1.1) + "L" + Num(px + s) + " " + Num(py + s * 0.8) + "L" +
             Num(px - s) + " " + Num(py + s * 0.8) + "Z\" " + fill;
    case Marker::kTriangleDown:
      return "<path d=\"M" + Num(px) + " " + Num(py + s * 1.1) + "L" + Num(px + s) + " " + Num(py - s * 0.8) + "L" +
             Num(px - s) + " " + Num(py - s * 0.8) + "Z\" " + fill;
  }
  return "";
}

}  // namespace

std::string XmlEscape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char ch : s) {
    const unsigned char c = static_cast<unsigned char>(ch);
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      case '\t':
      case '\n':
      case '\r': out += ch; break;
      default:
        // The other C0 controls and DEL are not characters XML allows (a
        // NUL or ESC would make the SVG unreadable to an XML parser).
        if (c < 0x20 || c == 0x7F) {
          out += "&#xFFFD;";
        } else {
          out += ch;
        }
    }
  }
  return out;
}

std::vector<AxisTick> NiceTicks(double lo, double hi, int target) {
  std::vector<AxisTick> out;
  if (!(hi > lo)) return out;
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step) + 1e-9)));
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, std::fabs(v) < step * 1e-9 ? 0.0 : v);
    out.push_back({v, buf});
  }
  return out;
}

SvgChart::SvgChart(std::string id, int width, int height, std::string title)
    : id_(std::move(id)), title_(std::move(title)), width_(width), height_(height) {}

void SvgChart::SetX(double lo, double hi, std::string label, std::vector<AxisTick> ticks) {
  x_lo_ = lo;
  x_hi_ = hi > lo ? hi : lo + 1;
  x_label_ = std::move(label);
  x_ticks_ = ticks.empty() ? NiceTicks(x_lo_, x_hi_) : std::move(ticks);
}

void SvgChart::SetY(double lo, double hi, std::string label, std::vector<AxisTick> ticks) {
  y_lo_ = lo;
  y_hi_ = hi > lo ? hi : lo + 1;
  y_label_ = std::move(label);
  y_ticks_ = ticks.empty() ? NiceTicks(y_lo_, y_hi_) : std::move(ticks);
}

double SvgChart::PixelX(double x) const {
  return left_ + (x - x_lo_) / (x_hi_ - x_lo_) * (width_ - left_ - right_);
}
double SvgChart::PixelY(double y) const {
  return height_ - bottom_ - (y - y_lo_) / (y_hi_ - y_lo_) * (height_ - top_ - bottom_);
}

void SvgChart::AddLine(std::span<const double> x, std::span<const double> y, const std::string& color, bool dashed,
                       double width) {
  if (x.size() < 2 || x.size() != y.size()) return;
  body_ += "<polyline fill=\"none\" stroke=\"" + XmlEscape(color) + "\" stroke-width=\"" + Num(width) + "\"";
  if (dashed) body_ += " stroke-dasharray=\"6 4\"";
  body_ += " points=\"";
  for (std::size_t i = 0; i < x.size(); ++i) body_ += Num(PixelX(x[i])) + "," + Num(PixelY(y[i])) + " ";
  body_ += "\"/>\n";
}

void SvgChart::AddMarker(double x, double y, Marker shape, const std::string& color, const std::string& tooltip,
                         const std::string& attrs, double size) {
  body_ += MarkerElement(PixelX(x), PixelY(y), shape, color, size);
  if (!attrs.empty()) body_ += " " + attrs;
  body_ += "><title>" + XmlEscape(tooltip) + "</title></" +
           std::string(shape == Marker::kCircle ? "circle" : shape == Marker::kSquare ? "rect" : "path") + ">\n";
}

void SvgChart::AddRing(double x, double y, const std::string& color, double radius) {
  body_ += "<circle cx=\"" + Num(PixelX(x)) + "\" cy=\"" + Num(PixelY(y)) + "\" r=\"" + Num(radius) +
           "\" fill=\"none\" stroke=\"" + XmlEscape(color) + "\" stroke-width=\"2.5\"/>\n";
}

void SvgChart::AddLabel(double x, double y, const std::string& text, const std::string& color, double dx, double dy) {
  const double px = PixelX(x) + dx;
  const bool flip = px > width_ - right_ - 150;  // keep it inside the plot: write it leftwards
  over_ += "<text x=\"" + Num(flip ? PixelX(x) - dx : px) + "\" y=\"" + Num(PixelY(y) + dy) + "\" fill=\"" + XmlEscape(color) +
           "\" font-size=\"12\" font-weight=\"bold\"" + (flip ? " text-anchor=\"end\"" : "") + ">" + XmlEscape(text) +
           "</text>\n";
}

std::string SvgChart::Svg() const {
  const int pw = width_ - left_ - right_, ph = height_ - top_ - bottom_;
  std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"" + XmlEscape(id_) + "\" width=\"" +
                  std::to_string(width_) + "\" height=\"" + std::to_string(height_) + "\" viewBox=\"0 0 " +
                  std::to_string(width_) + " " + std::to_string(height_) +
                  "\" font-family=\"sans-serif\" role=\"img\">\n";
  s += "<title>" + XmlEscape(title_) + "</title>\n";
  s += "<defs><clipPath id=\"" + XmlEscape(id_) + "-plot\"><rect x=\"" + std::to_string(left_) + "\" y=\"" +
       std::to_string(top_) + "\" width=\"" + std::to_string(pw) + "\" height=\"" + std::to_string(ph) +
       "\"/></clipPath></defs>\n";
  s += "<text x=\"" + std::to_string(left_) + "\" y=\"20\" font-size=\"14\" font-weight=\"bold\">" +
       XmlEscape(title_) + "</text>\n";
  s += "<rect x=\"" + std::to_string(left_) + "\" y=\"" + std::to_string(top_) + "\" width=\"" + std::to_string(pw) +
       "\" height=\"" + std::to_string(ph) + "\" fill=\"#fafafa\" stroke=\"#999\"/>\n";
  for (const AxisTick& t : x_ticks_) {
    if (t.at < x_lo_ - 1e-12 || t.at > x_hi_ + 1e-12) continue;
    const std::string px = Num(PixelX(t.at));
    s += "<line x1=\"" + px + "\" x2=\"" + px + "\" y1=\"" + std::to_string(top_) + "\" y2=\"" +
         std::to_string(top_ + ph) + "\" stroke=\"#e3e3e3\"/>\n";
    s += "<text x=\"" + px + "\" y=\"" + std::to_string(top_ + ph + 16) +
         "\" font-size=\"11\" text-anchor=\"middle\">" + XmlEscape(t.label) + "</text>\n";
  }
  for (const AxisTick& t : y_ticks_) {
    if (t.at < y_lo_ - 1e-12 || t.at > y_hi_ + 1e-12) continue;
    const std::string py = Num(PixelY(t.at));
    s += "<line x1=\"" + std::to_string(left_) + "\" x2=\"" + std::to_string(left_ + pw) + "\" y1=\"" + py +
         "\" y2=\"" + py + "\" stroke=\"#e3e3e3\"/>\n";
    s += "<text x=\"" + std::to_string(left_ - 6) + "\" y=\"" + Num(PixelY(t.at) + 4) +
         "\" font-size=\"11\" text-anchor=\"end\">" + XmlEscape(t.label) + "</text>\n";
  }
  s += "<text x=\"" + Num(left_ + pw / 2.0) + "\" y=\"" + std::to_string(height_ - 12) +
       "\" font-size=\"12\" text-anchor=\"middle\">" + XmlEscape(x_label_) + "</text>\n";
  s += "<text transform=\"translate(16 " + Num(top_ + ph / 2.0) +
       ") rotate(-90)\" font-size=\"12\" text-anchor=\"middle\">" + XmlEscape(y_label_) + "</text>\n";
  s += "<g clip-path=\"url(#" + XmlEscape(id_) + "-plot)\">\n" + body_ + "</g>\n" + over_;
  if (!note_.empty()) {
    s += "<text x=\"" + std::to_string(left_ + pw - 8) + "\" y=\"" + std::to_string(top_ + 18) + "\" fill=\"" +
         XmlEscape(note_color_) + "\" font-size=\"12\" font-weight=\"bold\" text-anchor=\"end\">" + XmlEscape(note_) + "</text>\n";
  }
  int y = top_ + 8;
  const int lx = left_ + pw + 14;
  for (const LegendEntry& e : legend_) {
    if (e.ring) {
      s += "<circle cx=\"" + std::to_string(lx + 11) + "\" cy=\"" + std::to_string(y) + "\" r=\"7\" fill=\"none\" stroke=\"" +
           XmlEscape(e.color) + "\" stroke-width=\"2.5\"/>\n";
    } else if (e.line) {
      s += "<line x1=\"" + std::to_string(lx) + "\" x2=\"" + std::to_string(lx + 22) + "\" y1=\"" +
           std::to_string(y) + "\" y2=\"" + std::to_string(y) + "\" stroke=\"" + XmlEscape(e.color) + "\" stroke-width=\"2\"" +
           (e.dashed ? " stroke-dasharray=\"6 4\"" : "") + "/>\n";
    } else {
      s += MarkerElement(lx + 11, y, e.marker, e.color, 5) + "/>\n";
    }
    s += "<text x=\"" + std::to_string(lx + 28) + "\" y=\"" + std::to_string(y + 4) + "\" font-size=\"12\">" +
         XmlEscape(e.label) + "</text>\n";
    y += 19;
  }
  s += "</svg>\n";
  return s;
}

}  // namespace vigil
