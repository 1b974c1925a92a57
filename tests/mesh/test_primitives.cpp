// The generated plate with holes (make-demo, the 24 x 20 in plate bench): closed, manifold
// and outward by the independent STL reader, with the analytic triangle count and a volume
// between the plate with round holes and the bound of the inscribed polygons.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "helpers/mesh_checks.h"
#include "nuoffset/mesh/primitives.h"
#include "nuoffset/mesh/write_stl.h"

using namespace nuoffset;

TEST(MakePlateWithHoles, IsClosedOutwardWithTheAnalyticCountAndVolume) {
  const std::string d = checks::scratchDir("primitives_plate");
  struct Case {
    Vec3 size;
    int cols, rows, perSide;
    double radius;
  };
  for (const Case& k : {Case{{24, 20, 0.5}, 8, 5, 16, 0.5}, Case{{3, 1, 0.25}, 3, 1, 1, 0.2},
                        Case{{2, 3, 1}, 1, 2, 5, 0.7}}) {
    const TriangleMesh m =
        makePlateWithHoles({1.5, -2, 0.25}, k.size, k.cols, k.rows, k.radius, k.perSide);
    const int holes = k.cols * k.rows, n = k.perSide;
    EXPECT_EQ(m.triangles.size(), size_t(24 * n * holes + 4 * n * (k.cols + k.rows)));
    EXPECT_EQ(checks::watertightOutward(m, 1), "");
    const std::string path = d + "/plate.stl";
    writeStl(m, path, 1.0, "plate");
    EXPECT_EQ(checks::stlSlicerDefects(path), "");
    // Inscribed hole polygons: each chord's sector angle is at most the widest angle a cell
    // side piece subtends from the hole's centre, so the polygon misses at most
    // pi r^2 delta^2 / 6 of the disc.
    const double w = k.size.x / k.cols, h = k.size.y / k.rows;
    const double delta = 2 * std::atan(0.5 * std::max(w, h) / n / (0.5 * std::min(w, h)));
    const double disc = M_PI * k.radius * k.radius;
    const double round = (k.size.x * k.size.y - holes * disc) * k.size.z;
    const double v = m.signedVolume();
    EXPECT_GT(v, round);
    EXPECT_LT(v, round + holes * disc * delta * delta / 6 * k.size.z);
  }
}

TEST(MakePlateWithHoles, RefusesHolesThatDoNotFitTheirCells) {
  EXPECT_THROW(makePlateWithHoles({0, 0, 0}, {4, 2, 1}, 2, 1, 1.0, 4), std::invalid_argument);
  EXPECT_THROW(makePlateWithHoles({0, 0, 0}, {4, 2, 1}, 2, 1, 0, 4), std::invalid_argument);
  EXPECT_THROW(makePlateWithHoles({0, 0, 0}, {4, 2, 1}, 0, 1, 0.5, 4), std::invalid_argument);
}
