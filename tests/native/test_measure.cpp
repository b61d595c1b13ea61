// Measuring the strata: analytic cases (nested spheres, a spherical-cap dent, coincident
// meshes, a box whose sharp edges and corners test the signed side), open surfaces, bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "strata/measure.hpp"
#include "test_validate_fixtures.hpp"

using validate_fixtures::box;
using validate_fixtures::Mesh;
using validate_fixtures::sphere;

namespace {

struct Thickness {
  std::vector<float> closest, along_normal;
  strata::ThicknessResult result;
  strata::Status status;
};

Thickness thickness(const Mesh& from, const Mesh& to, unsigned threads = 0) {
  Thickness t;
  t.closest.assign(from.positions.size() / 3, -1.0f);
  t.along_normal.assign(from.positions.size() / 3, -1.0f);
  strata::MeasureOptions options;
  options.threads = threads;
  options.from_name = "layer 'Outer'";
  options.to_name = "layer 'Inner'";
  t.status = strata::measure_thickness(from.view(), to.view(), t.closest.data(), t.along_normal.data(), t.result,
                                       options);
  return t;
}

std::vector<float> change(const Mesh& mesh, const Mesh& reference, strata::Status* status = nullptr) {
  std::vector<float> out(mesh.positions.size() / 3, -1.0f);
  strata::MeasureOptions options;
  options.from_name = "'Survey 2'";
  options.to_name = "'Survey 1'";
  const strata::Status s = strata::measure_change(mesh.view(), reference.view(), out.data(), options);
  if (status) *status = s;
  else EXPECT_TRUE(s.ok()) << s.message();
  return out;
}

// a sphere of radius r at the origin with a spherical-cap dent of depth d at its +z pole: the
// points of the sphere inside a ball of radius rho centred at (0, 0, r + rho - d) are moved
// along their ray from the centre onto that ball's surface
Mesh dented_sphere(double r, double d, double rho, int segments, int rings) {
  Mesh m = sphere(0, 0, 0, r, segments, rings);
  const double cz = r + rho - d;
  for (std::size_t v = 0; v < m.positions.size(); v += 3) {
    const double x = m.positions[v], y = m.positions[v + 1], z = m.positions[v + 2];
    if (x * x + y * y + (z - cz) * (z - cz) >= rho * rho) continue;
    const double len = std::sqrt(x * x + y * y + z * z);
    const double uz = z / len;  // ray t * u meets the ball where t^2 - 2 t uz cz + cz^2 - rho^2 = 0
    const double t = uz * cz - std::sqrt(uz * uz * cz * cz - cz * cz + rho * rho);
    m.positions[v] = float(x / len * t);
    m.positions[v + 1] = float(y / len * t);
    m.positions[v + 2] = float(z / len * t);
  }
  return m;
}

}  // namespace

TEST(Measure, NestedSpheresAreRMinusRThickEverywhereByBothMeasures) {
  const double R = 1.0, r = 0.6;
  const Mesh outer = sphere(0, 0, 0, R, 64, 32), inner = sphere(0, 0, 0, r, 64, 32);
  const Thickness t = thickness(outer, inner);
  ASSERT_TRUE(t.status.ok()) << t.status.message();
  EXPECT_EQ(t.result.no_hit, 0u);
  for (std::size_t v = 0; v < t.closest.size(); ++v) {
    EXPECT_NEAR(t.closest[v], R - r, 0.005 * (R - r)) << "vertex " << v;
    EXPECT_NEAR(t.along_normal[v], R - r, 0.005 * (R - r)) << "vertex " << v;
  }
}

TEST(Measure, NestedSpheresWithUnalignedVerticesStayWithinHalfAPercent) {
  // the inner sphere turned about two axes: no outer vertex lies over an inner one, so the
  // distances are to the inner facets' interiors, edges and corners
  const double R = 1.0, r = 0.6;
  Mesh inner = sphere(0, 0, 0, r, 64, 32);
  const double a = 0.37, b = 0.21;
  for (std::size_t v = 0; v < inner.positions.size(); v += 3) {
    double x = inner.positions[v], y = inner.positions[v + 1], z = inner.positions[v + 2];
    double y2 = y * std::cos(a) - z * std::sin(a), z2 = y * std::sin(a) + z * std::cos(a);
    double x3 = x * std::cos(b) + z2 * std::sin(b), z3 = -x * std::sin(b) + z2 * std::cos(b);
    inner.positions[v] = float(x3), inner.positions[v + 1] = float(y2), inner.positions[v + 2] = float(z3);
  }
  const Thickness t = thickness(sphere(0, 0, 0, R, 64, 32), inner);
  ASSERT_TRUE(t.status.ok()) << t.status.message();
  EXPECT_EQ(t.result.no_hit, 0u);
  double lo = 1e9, hi = -1e9;
  for (std::size_t v = 0; v < t.closest.size(); ++v) {
    EXPECT_NEAR(t.closest[v], R - r, 0.005 * (R - r)) << "vertex " << v;
    EXPECT_NEAR(t.along_normal[v], R - r, 0.005 * (R - r)) << "vertex " << v;
    lo = std::min(lo, double(t.closest[v])), hi = std::max(hi, double(t.closest[v]));
  }
  EXPECT_GT(hi - lo, 1e-5) << "the facets should show: the test would not see a wrong feature";
}

TEST(Measure, ChangeIsSignedNegativeInsideTheReference) {
  const Mesh big = sphere(0, 0, 0, 1.0, 64, 32), small = sphere(0, 0, 0, 0.6, 64, 32);
  for (float d : change(small, big)) EXPECT_NEAR(d, -0.4, 0.002);
  for (float d : change(big, small)) EXPECT_NEAR(d, 0.4, 0.002);
}

TEST(Measure, SphericalCapDentIsMinusDAtItsCentreAndZeroFarFromIt) {
  const double R = 1.0, depth = 0.1, rho = 0.5;
  const Mesh reference = sphere(0, 0, 0, R, 64, 32);
  const Mesh dented = dented_sphere(R, depth, rho, 64, 32);
  const std::vector<float> d = change(dented, reference);
  EXPECT_NEAR(d[0], -depth, 0.005 * depth) << "vertex 0 is the +z pole, the dent's centre";
  std::size_t far = 0, moved = 0;
  for (std::size_t v = 0; v < d.size(); ++v) {
    const float z = dented.positions[3 * v + 2];
    if (z < 0.5f) {  // well outside the dent (its rim is at z ~ 0.87)
      EXPECT_NEAR(d[v], 0.0f, 1e-6f) << "vertex " << v;
      ++far;
    } else if (dented.positions[3 * v + 2] != reference.positions[3 * v + 2]) {
      EXPECT_LT(d[v], 0.0f) << "vertex " << v << " was moved into the sphere";
      EXPECT_GE(d[v], -depth * 1.005);
      ++moved;
    }
  }
  EXPECT_GT(far, 1000u);
  EXPECT_GT(moved, 64u);
}

TEST(Measure, CoincidentMeshesAreZeroApart) {
  const Mesh m = sphere(0, 0, 0, 0.8, 48, 24);
  for (float d : change(m, m)) EXPECT_NEAR(d, 0.0f, 1e-6f);
  const Thickness t = thickness(m, m);
  ASSERT_TRUE(t.status.ok());
  for (float d : t.closest) EXPECT_NEAR(d, 0.0f, 1e-6f);
}

TEST(Measure, SignedSideIsExactAtABoxsSharpEdgesAndCorners) {
  // 12 triangles: almost every closest point is on an edge or a corner, where a face normal
  // alone would give the wrong side
  const Mesh cube = box(0, 0, 0, 1.0f);
  Mesh points;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.5f, 2.5f);
  for (int i = 0; i < 4000; ++i) points.positions.insert(points.positions.end(), {u(rng), u(rng), u(rng)});
  const std::vector<float> d = change(points, cube);
  for (std::size_t v = 0; v < d.size(); ++v) {
    const double p[3] = {points.positions[3 * v], points.positions[3 * v + 1], points.positions[3 * v + 2]};
    double outside = 0.0, inside = 1e9;
    for (double c : p) {
      const double excess = std::abs(c) - 1.0;
      outside += excess > 0 ? excess * excess : 0.0;
      inside = std::min(inside, -excess);
    }
    const double expected = outside > 0 ? std::sqrt(outside) : -inside;
    EXPECT_NEAR(d[v], expected, 1e-5) << "point " << p[0] << " " << p[1] << " " << p[2];
  }
}

TEST(Measure, OpenInnerSurfaceStillGetsClosestDistancesAndEscapingRaysAreNaNAndCounted) {
  // the inner layer is only the cap within 45 degrees of the +z pole: an open surface
  Mesh cap = sphere(0, 0, 0, 0.6, 64, 32);
  std::vector<int32_t> kept;
  for (std::size_t t = 0; t < cap.tris.size(); t += 3) {
    bool near_pole = true;
    for (int c = 0; c < 3; ++c) near_pole &= cap.positions[3 * cap.tris[t + c] + 2] > 0.6f * std::cos(0.785f);
    if (near_pole) kept.insert(kept.end(), cap.tris.begin() + t, cap.tris.begin() + t + 3);
  }
  cap.tris = kept;
  const Mesh outer = sphere(0, 0, 0, 1.0, 64, 32);
  const Thickness t = thickness(outer, cap);
  ASSERT_TRUE(t.status.ok()) << t.status.message();
  std::size_t nan = 0;
  for (std::size_t v = 0; v < t.closest.size(); ++v) {
    const double polar = std::acos(std::clamp(double(outer.positions[3 * v + 2]), -1.0, 1.0));
    EXPECT_TRUE(std::isfinite(t.closest[v]));
    EXPECT_GE(t.closest[v], 0.4f - 1e-4f);
    if (polar < 0.6) {
      EXPECT_NEAR(t.along_normal[v], 0.4, 0.002) << "vertex " << v;
    }
    if (polar > 1.0 && polar < 3.14159 - 1.0) {
      EXPECT_TRUE(std::isnan(t.along_normal[v])) << "vertex " << v;
    }
    if (polar > 3.14159 - 0.6) {  // the ray runs through the centre into the cap's far side
      EXPECT_NEAR(t.along_normal[v], 1.6, 0.01) << "vertex " << v;
    }
    nan += std::isnan(t.along_normal[v]);
  }
  EXPECT_EQ(t.result.no_hit, nan);
  EXPECT_GT(nan, t.closest.size() / 3);
}

TEST(Measure, ValuesDoNotDependOnTheThreadCount) {
  Mesh inner = sphere(0, 0, 0, 0.55, 96, 48, 0.3);
  const Mesh outer = sphere(0, 0, 0, 1.0, 128, 64);
  const Thickness one = thickness(outer, inner, 1), four = thickness(outer, inner, 4);
  ASSERT_TRUE(one.status.ok() && four.status.ok());
  for (std::size_t v = 0; v < one.closest.size(); ++v) {
    EXPECT_EQ(one.closest[v], four.closest[v]);
    EXPECT_TRUE(one.along_normal[v] == four.along_normal[v] ||
                (std::isnan(one.along_normal[v]) && std::isnan(four.along_normal[v])));
  }
}

// a layer stack's pairs in one call (trees built side by side, one loop over all vertices) give
// the values of one call per pair, bit for bit, whatever the thread count
TEST(Measure, SeveralPairsInOneCallGiveTheValuesOfOneCallPerPair) {
  const Mesh outer = sphere(0, 0, 0, 1.0, 128, 64), middle = sphere(0, 0, 0, 0.8, 96, 48, 0.2),
             inner = sphere(0.05, 0, 0, 0.55, 72, 36, 0.4);
  const Thickness single[2] = {thickness(outer, middle, 1), thickness(middle, inner, 1)};
  const std::vector<float> single_change[2] = {change(outer, middle), change(middle, inner)};
  for (unsigned threads : {1u, 3u}) {
    std::vector<float> closest[2], along[2], signed_distance[2];
    strata::MeasurePair pairs[2], changes[2];
    const Mesh* from[2] = {&outer, &middle};
    const Mesh* to[2] = {&middle, &inner};
    for (int p = 0; p < 2; ++p) {
      const std::size_t n = from[p]->positions.size() / 3;
      closest[p].assign(n, -1.0f);
      along[p].assign(n, -1.0f);
      signed_distance[p].assign(n, -1.0f);
      pairs[p] = {from[p]->view(), to[p]->view(), "from", "to", closest[p].data(), along[p].data()};
      changes[p] = {from[p]->view(), to[p]->view(), "from", "to", signed_distance[p].data()};
    }
    strata::MeasureOptions options;
    options.threads = threads;
    ASSERT_TRUE(strata::measure_thickness(pairs, 2, options).ok());
    ASSERT_TRUE(strata::measure_change(changes, 2, options).ok());
    for (int p = 0; p < 2; ++p) {
      EXPECT_EQ(pairs[p].no_hit, single[p].result.no_hit);
      for (std::size_t v = 0; v < closest[p].size(); ++v) {
        ASSERT_EQ(closest[p][v], single[p].closest[v]) << "pair " << p << ", vertex " << v;
        ASSERT_TRUE(along[p][v] == single[p].along_normal[v] ||
                    (std::isnan(along[p][v]) && std::isnan(single[p].along_normal[v])))
            << "pair " << p << ", vertex " << v;
        ASSERT_EQ(signed_distance[p][v], single_change[p][v]) << "pair " << p << ", vertex " << v;
      }
    }
  }
}

// a bad mesh in a later pair is named, and the call measures nothing
TEST(Measure, SeveralPairsNameTheFirstPairAtFault) {
  const Mesh good = sphere(0, 0, 0, 1.0, 16, 8), inner = sphere(0, 0, 0, 0.5, 16, 8);
  Mesh bad = inner;
  bad.positions[3 * 2] = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> a(good.positions.size() / 3, -1.0f), b(a), c(inner.positions.size() / 3, -1.0f), d(c);
  strata::MeasurePair pairs[2] = {{good.view(), inner.view(), "layer 'Paint'", "layer 'Ground'", a.data(), b.data()},
                                  {inner.view(), bad.view(), "layer 'Ground'", "layer 'Core'", c.data(), d.data()}};
  const strata::Status s = strata::measure_thickness(pairs, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("layer 'Core' has a non-finite position"), std::string::npos) << s.message();
  EXPECT_EQ(a[0], -1.0f);  // the first pair was not measured either
}

TEST(Measure, RefusesNaNPositionsEmptyMeshesAndSurfacesWithoutAreaNamingTheMesh) {
  const Mesh good = sphere(0, 0, 0, 1.0, 16, 8);
  Mesh bad = good;
  bad.positions[3 * 5 + 1] = std::numeric_limits<float>::quiet_NaN();
  Thickness t = thickness(bad, good);
  EXPECT_FALSE(t.status.ok());
  EXPECT_NE(t.status.message().find("layer 'Outer'"), std::string::npos) << t.status.message();
  EXPECT_NE(t.status.message().find("vertex 5"), std::string::npos) << t.status.message();
  t = thickness(good, bad);
  EXPECT_NE(t.status.message().find("layer 'Inner'"), std::string::npos) << t.status.message();
  t = thickness(Mesh{}, good);
  EXPECT_NE(t.status.message().find("layer 'Outer' is empty"), std::string::npos) << t.status.message();
  Mesh flat;
  flat.positions = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  flat.tris = {0, 1, 2};
  strata::Status s;
  change(good, flat, &s);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("'Survey 1' has no triangle of non-zero area"), std::string::npos) << s.message();
}

TEST(Measure, MapUvsClampToTheColourMapsEndTexelsAndSendNaNToTheNoValueRow) {
  const float values[] = {0.0f, 1.0f, 2.0f, -5.0f, std::numeric_limits<float>::quiet_NaN()};
  const int32_t loops[] = {0, 1, 2, 3, 4, 1};
  float uv[12];
  strata::measure_map_uvs(values, 5, loops, 6, 0.0f, 2.0f, 256, uv);
  EXPECT_FLOAT_EQ(uv[0], 0.5f / 256);
  EXPECT_FLOAT_EQ(uv[2], 0.5f);
  EXPECT_FLOAT_EQ(uv[4], 255.5f / 256);
  EXPECT_FLOAT_EQ(uv[6], 0.5f / 256);
  EXPECT_FLOAT_EQ(uv[1], 0.25f);
  EXPECT_FLOAT_EQ(uv[9], 0.75f);
  EXPECT_FLOAT_EQ(uv[10], 0.5f);
}
