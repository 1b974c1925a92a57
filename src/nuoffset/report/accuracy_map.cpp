#include "nuoffset/report/accuracy_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace nuoffset {

namespace {

const Rgb kInk{20, 20, 20}, kPaper{255, 255, 255}, kPanel{236, 236, 236}, kEdge{170, 170, 170};

std::string number(double v, bool sign = false) {
  char buf[32];
  std::snprintf(buf, sizeof buf, sign ? "%+.4f" : "%.4f", v);
  return buf;
}

/// A horizontal colour bar with end and middle labels.
template <class Colour>
void colourBar(RgbImage& img, int x, int y, int w, double lo, double hi, Colour colour,
               const std::string& caption, bool sign) {
  const int h = 14;
  for (int i = 0; i < w; ++i) {
    const Rgb c = colour(double(i) / (w - 1));
    img.line(x + i, y, x + i, y + h - 1, c);
  }
  img.strokeRect(x - 1, y - 1, x + w, y + h, kInk);
  const double mid = 0.5 * (lo + hi);
  for (int k = 0; k < 3; ++k) {
    const int tx = x + k * (w - 1) / 2;
    img.line(tx, y + h, tx, y + h + 3, kInk);
    const std::string s = number(k == 0 ? lo : k == 1 ? mid : hi, sign && k != 1);
    const int tw = RgbImage::textWidth(s);
    img.text(std::clamp(tx - tw / 2, 0, img.width - tw), y + h + 6, s, kInk);
  }
  img.text(x, y + h + 18, caption, kInk);
}

/// The part seen from above. Inside the footprint each pixel shows the up- or down-facing
/// sample of largest |deviation| in its column; walls are drawn as a ring just outside their
/// silhouette (inside, for holes), pushed along their normal so that they can be seen.
/// Edge-zone samples only show (grey) where nothing else falls.
void topView(RgbImage& img, int x0, int y0, int size, const EvaluateResult& r,
             const std::vector<double>& dev, double scale) {
  img.fillRect(x0, y0, x0 + size - 1, y0 + size - 1, kPanel);
  Box3 b;
  for (const auto& s : r.samples) b.expand(s.position);
  const int ring = 8;
  const double span = std::max({b.max.x - b.min.x, b.max.y - b.min.y, 1e-12});
  const double px = (size - 2 * ring - 12) / span;
  const double cx = 0.5 * (b.min.x + b.max.x), cy = 0.5 * (b.min.y + b.max.y);
  std::vector<double> best(size_t(size) * size, 0);
  std::vector<char> state(size_t(size) * size, 0);  // 0 empty, 1 edge zone only, 2 value
  double meanArea = 0;
  for (const auto& s : r.samples) meanArea += s.area;
  meanArea /= double(std::max<size_t>(1, r.samples.size()));
  const int splat = std::max(1, int(std::ceil(px * std::sqrt(2 * meanArea))));
  auto put = [&](int qx, int qy, size_t i) {
    if (qx < 0 || qy < 0 || qx >= size || qy >= size) return;
    const size_t k = size_t(qy) * size + qx;
    if (r.sampleInEdgeZone[i] || std::isnan(dev[i])) {
      if (state[k] == 0) state[k] = 1;
    } else if (state[k] < 2 || std::fabs(dev[i]) > std::fabs(best[k])) {
      best[k] = dev[i];
      state[k] = 2;
    }
  };
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const Vec3& p = r.samples[i].position;
    const Vec3& n = r.samples[i].normal;
    const double fx = size / 2 + (p.x - cx) * px, fy = size / 2 - (p.y - cy) * px;
    if (std::fabs(n.z) > 0.5) {
      for (int dy = 0; dy < splat; ++dy)
        for (int dx = 0; dx < splat; ++dx)
          put(int(std::lround(fx)) + dx - splat / 2, int(std::lround(fy)) + dy - splat / 2, i);
    } else {
      const double h = std::hypot(n.x, n.y);
      for (int j = 2; j < ring; ++j)
        put(int(std::lround(fx + n.x / h * j)), int(std::lround(fy - n.y / h * j)), i);
    }
  }
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const size_t k = size_t(y) * size + x;
      if (state[k] == 2)
        img.set(x0 + x, y0 + y, divergingColour(best[k] / scale));
      else if (state[k] == 1)
        img.set(x0 + x, y0 + y, kEdge);
    }
  img.strokeRect(x0 - 1, y0 - 1, x0 + size, y0 + size, kInk);
  // A scale bar of a round length, and the x direction.
  double bar = std::pow(10.0, std::floor(std::log10(span * 0.4)));
  if (bar * 5 <= span * 0.4)
    bar *= 5;
  else if (bar * 2 <= span * 0.4)
    bar *= 2;
  const int bx = x0 + 6, by = y0 + size - 8, bl = int(bar * px);
  img.line(bx, by, bx + bl, by, kInk);
  img.line(bx, by - 3, bx, by + 3, kInk);
  img.line(bx + bl, by - 3, bx + bl, by + 3, kInk);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", bar);
  img.text(bx, by - 11, buf, kInk);
  img.text(x0 + size - 20, y0 + 4, "+X>", kInk);
}

}  // namespace

RgbImage renderAccuracyMap(const std::vector<AccuracyMapPart>& parts, const CureShape& trueShape,
                           const CureShape& uniformShape, const AccuracyMapSetting& st) {
  const int margin = 16, panel = 300, rowH = panel + 40, heatW = 380;
  const int partsW = 2 * panel + 3 * margin;
  const double heatScale = st.platformX > 0 ? heatW / st.platformX : 1;
  const int heatH = int(std::lround(st.platformY * heatScale));
  const int partsH = 40 + int(parts.size()) * rowH + 60;
  const int width = partsW + heatW + 2 * margin;
  const int height = std::max(partsH, 40 + heatH + 90);
  RgbImage img(width, height, kPaper);
  img.text(margin, 12,
           "VDB_NUOFFSET: PREDICTED PART VS TARGET, UNIFORM AND LOCATION-DEPENDENT "
           "COMPENSATION",
           kInk);

  // One colour scale for every part panel: the largest uniform face error.
  double scale = 0;
  for (const auto& p : parts)
    scale = std::max({scale, p.result->uniform.deviation.faces.maxAbs,
                      p.result->compensated.deviation.faces.maxAbs});
  if (!(scale > 0)) scale = 1e-4;
  for (size_t i = 0; i < parts.size(); ++i) {
    const EvaluateResult& r = *parts[i].result;
    const int y = 40 + int(i) * rowH;
    const std::string head = std::to_string(i + 1) + ". " + parts[i].label;
    img.text(margin, y, head, kInk);
    const ModelOutcome* m[2] = {&r.uniform, &r.compensated};
    for (int k = 0; k < 2; ++k) {
      const int x = margin + k * (panel + margin);
      topView(img, x, y + 26, panel, r, m[k]->sampleDeviation, scale);
      const std::string cap = std::string(k == 0 ? "UNIFORM" : "COMPENSATED") + ": MAX " +
                              number(m[k]->deviation.faces.maxAbs) + " " + st.unit;
      img.text(x, y + 13, cap, kInk);
    }
  }
  colourBar(
      img, margin, 40 + int(parts.size()) * rowH + 4, 2 * panel + margin, -scale, scale,
      [](double t) { return divergingColour(2 * t - 1); },
      "DEVIATION (" + st.unit +
          "), + = PART TOO BIG. SEEN FROM ABOVE: INSIDE, WORST "
          "UP/DOWN FACE; RING, WALLS; GREY, EDGE ZONE",
      true);

  // The platform heat map, +y up.
  const int hx = partsW + margin, hy = 40 + 26;
  img.text(hx, 40, "LARGEST UNIFORM ERROR ON THE PLATFORM", kInk);
  std::vector<double> heat(size_t(heatW) * std::max(heatH, 1));
  double hmax = 0;
  for (int y = 0; y < heatH; ++y)
    for (int x = 0; x < heatW; ++x) {
      const double wx = (x + 0.5) / heatScale - 0.5 * st.platformX;
      const double wy = 0.5 * st.platformY - (y + 0.5) / heatScale;
      const double e = largestUniformError(trueShape, uniformShape, wx, wy);
      heat[size_t(y) * heatW + x] = e;
      hmax = std::max(hmax, e);
    }
  if (!(hmax > 0)) hmax = 1e-4;
  for (int y = 0; y < heatH; ++y)
    for (int x = 0; x < heatW; ++x)
      img.set(hx + x, hy + y, sequentialColour(heat[size_t(y) * heatW + x] / hmax));
  img.strokeRect(hx - 1, hy - 1, hx + heatW, hy + heatH, kInk);
  auto toPx = [&](double wx, double wy, int& px, int& py) {
    px = hx + int(std::lround((wx + 0.5 * st.platformX) * heatScale));
    py = hy + int(std::lround((0.5 * st.platformY - wy) * heatScale));
  };
  for (size_t i = 0; i < parts.size(); ++i) {
    int x0, y0, x1, y1;
    toPx(parts[i].bounds.min.x, parts[i].bounds.max.y, x0, y0);
    toPx(parts[i].bounds.max.x, parts[i].bounds.min.y, x1, y1);
    img.strokeRect(x0, y0, std::max(x1, x0 + 2), std::max(y1, y0 + 2), kPaper);
    img.strokeRect(x0 - 1, y0 - 1, std::max(x1, x0 + 2) + 1, std::max(y1, y0 + 2) + 1, kInk);
    img.text(std::max(hx, x0), std::max(hy, y0 - 9), std::to_string(i + 1), kPaper);
  }
  int cx, cy;
  toPx(0, 0, cx, cy);
  img.line(cx - 4, cy, cx + 4, cy, kPaper);
  img.line(cx, cy - 4, cx, cy + 4, kPaper);
  colourBar(
      img, hx, hy + heatH + 8, heatW, 0, hmax, [](double t) { return sequentialColour(t); },
      "MAX |SIGMA_TRUE - SIGMA_CENTRE| (" + st.unit + ")", false);
  return img;
}

}  // namespace nuoffset
