#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "strata/clip.hpp"
#include "strata/edge_check.hpp"
#include "test_clip_fixtures.hpp"

namespace {

using fixtures::box_matrix;

std::vector<strata::ClipWindow> windows_of(const std::vector<std::array<float, 16>>& matrices) {
  std::vector<float> flat;
  for (const auto& m : matrices) flat.insert(flat.end(), m.begin(), m.end());
  std::vector<strata::ClipWindow> out;
  EXPECT_TRUE(strata::make_windows(flat.data(), matrices.size(), {}, out).ok());
  return out;
}

strata::ClippedMesh clip(const fixtures::Mesh& mesh, const std::vector<strata::ClipWindow>& windows,
                         strata::ClipStats* stats_out = nullptr) {
  strata::ClippedMesh out;
  strata::ClipStats stats;
  const strata::Status s = strata::clip_mesh(mesh.view(), windows, out, stats);
  EXPECT_TRUE(s.ok()) << s.message();
  if (stats_out) *stats_out = stats;
  return out;
}

// signed distance (local units) of a world point to plane p of the window
double plane_value(const strata::ClipWindow& w, const float* p, int plane) {
  double l[3];
  for (int r = 0; r < 3; ++r)
    l[r] = w.to_local[r][0] * p[0] + w.to_local[r][1] * p[1] + w.to_local[r][2] * p[2] + w.to_local[r][3];
  const double x = l[plane / 2];
  return (plane % 2) ? -1.0 - x : x - 1.0;
}

// asserts the Rule: inside-flagged triangles have all corners inside every plane; the others
// have all corners on the outer side of one plane (both with a tolerance)
void expect_each_triangle_inside_or_outside(const strata::ClippedMesh& out,
                                            const std::vector<strata::ClipWindow>& windows, double tol = 1e-4) {
  std::size_t bad = 0;
  for (std::size_t t = 0; t < out.triangle_count(); ++t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &out.positions[std::size_t(out.tri_vertices[t * 3 + k]) * 3];
    for (std::size_t w = 0; w < windows.size(); ++w) {
      const bool inside = (out.tri_windows[t] >> w) & 1;
      if (inside) {
        for (int k = 0; k < 3; ++k)
          for (int plane = 0; plane < 6; ++plane)
            if (plane_value(windows[w], p[k], plane) > tol) ++bad;
      } else {
        bool some_plane = false;
        for (int plane = 0; plane < 6 && !some_plane; ++plane) {
          some_plane = true;
          for (int k = 0; k < 3; ++k) some_plane &= plane_value(windows[w], p[k], plane) >= -tol;
        }
        if (!some_plane) ++bad;
      }
    }
  }
  EXPECT_EQ(bad, 0u) << "triangles that straddle a window";
}

void expect_watertight(const strata::ClippedMesh& out) {
  const strata::EdgeCheck e =
      strata::check_edges(out.positions.data(), out.vertex_count(), out.tri_vertices.data(), out.triangle_count());
  EXPECT_EQ(e.open_edges, 0u);
  EXPECT_EQ(e.non_manifold_edges, 0u);
  EXPECT_EQ(e.misoriented_edges, 0u);
}

double area_of(const strata::ClippedMesh& out) {
  return fixtures::mesh_area(out.positions.data(), out.tri_vertices.data(), out.triangle_count());
}

TEST(Clip, ARotatedScaledWindowKeepsAClosedSphereClosedAndConservesArea) {
  const auto sphere = fixtures::uv_sphere(48, 24, 1.0f);
  const auto windows = windows_of({box_matrix({0.8f, 0.1f, 0.2f}, {0.5f, 0.3f, 0.7f}, 0.6f, 0.4f)});
  strata::ClipStats stats;
  const auto out = clip(sphere, windows, &stats);
  EXPECT_GT(stats.split_triangles, 10u);
  EXPECT_GT(stats.inside_triangles, 10u);
  EXPECT_GT(out.triangle_count(), sphere.tris.size() / 3);
  expect_watertight(out);
  expect_each_triangle_inside_or_outside(out, windows);
  const double area_in = fixtures::mesh_area(sphere.positions.data(), sphere.tris.data(), sphere.tris.size() / 3);
  EXPECT_NEAR(area_of(out), area_in, 1e-5 * area_in);
}

TEST(Clip, TheInputSphereIsItselfClosed) {
  const auto sphere = fixtures::uv_sphere(16, 8, 1.0f);
  const auto e = strata::check_edges(sphere.positions.data(), sphere.positions.size() / 3, sphere.tris.data(),
                                     sphere.tris.size() / 3);
  EXPECT_TRUE(e.watertight());
  EXPECT_EQ(e.misoriented_edges, 0u);
  EXPECT_EQ(e.edges, 3u * 16u * 7u);  // Euler: E = V + F - 2 = 3 * segments * (rings - 1)
}

TEST(Clip, OverlappingWindowsFlagTrianglesOfBothAndStayWatertight) {
  const auto sphere = fixtures::uv_sphere(64, 32, 1.0f);
  const auto windows = windows_of({box_matrix({0.9f, 0, 0}, {0.4f, 0.4f, 0.4f}, 0.3f),
                                   box_matrix({0.8f, 0.3f, 0.1f}, {0.3f, 0.5f, 0.2f}, -0.5f, 0.7f)});
  const auto out = clip(sphere, windows);
  std::size_t both = 0, first = 0, second = 0;
  for (uint64_t m : out.tri_windows) {
    both += m == 3;
    first += m == 1;
    second += m == 2;
  }
  EXPECT_GT(both, 0u);
  EXPECT_GT(first, 0u);
  EXPECT_GT(second, 0u);
  expect_watertight(out);
  expect_each_triangle_inside_or_outside(out, windows);
  const double area_in = fixtures::mesh_area(sphere.positions.data(), sphere.tris.data(), sphere.tris.size() / 3);
  EXPECT_NEAR(area_of(out), area_in, 1e-5 * area_in);
}

TEST(Clip, AWindowLargerThanTheLayerOnTwoAxesCutsItIntoASlab) {
  const auto sphere = fixtures::uv_sphere(32, 16, 1.0f);
  const auto windows = windows_of({box_matrix({0, 0, 0}, {5.0f, 5.0f, 0.25f}, 0.2f)});
  const auto out = clip(sphere, windows);
  expect_watertight(out);
  expect_each_triangle_inside_or_outside(out, windows);
  std::size_t inside = 0;
  for (std::size_t t = 0; t < out.triangle_count(); ++t) inside += out.inside(t);
  EXPECT_GT(inside, 0u);
  EXPECT_LT(inside, out.triangle_count());
}

TEST(Clip, AWindowThatCutsNoTriangleLeavesTheMeshUnchanged) {
  const auto sphere = fixtures::uv_sphere(32, 16, 1.0f);
  const auto out = clip(sphere, windows_of({box_matrix({5, 5, 5}, {1, 1, 1}, 0.3f)}));
  ASSERT_EQ(out.triangle_count(), sphere.tris.size() / 3);
  EXPECT_EQ(out.tri_vertices, sphere.tris);
  EXPECT_EQ(out.vertex_count(), sphere.positions.size() / 3);
  for (uint64_t m : out.tri_windows) EXPECT_EQ(m, 0u);
  EXPECT_EQ(out.corner_uvs, sphere.uvs);
}

TEST(Clip, AWindowContainingTheWholeLayerMarksEveryTriangleInside) {
  const auto sphere = fixtures::uv_sphere(32, 16, 1.0f);
  const auto out = clip(sphere, windows_of({box_matrix({0, 0, 0}, {2, 3, 4}, 0.7f, 0.2f)}));
  ASSERT_EQ(out.triangle_count(), sphere.tris.size() / 3);
  for (uint64_t m : out.tri_windows) EXPECT_EQ(m, 1u);
}

TEST(Clip, TrianglesExactlyOnTheWindowPlanesAreNotSplit) {
  // a 4x4 grid cube [-1,1]^3; the window's faces lie on grid lines and on the cube's +x face
  const auto cube = fixtures::grid_cube(4, -1.0f, 1.0f);
  const auto windows = windows_of({box_matrix({0.5f, 0.5f, 0.0f}, {0.5f, 0.5f, 0.5f})});
  strata::ClipStats stats;
  const auto out = clip(cube, windows, &stats);
  EXPECT_EQ(stats.split_vertices, 0u);
  EXPECT_EQ(out.triangle_count(), cube.tris.size() / 3);
  expect_watertight(out);
  expect_each_triangle_inside_or_outside(out, windows);
  // on +x (x = 1): the 2x2 grid cells with y in [0,1], z in [-0.5,0.5] lie in the window's face: 8 triangles
  // on +y (y = 1): x in [0,1], z in [-0.5,0.5]: 8 triangles
  std::size_t inside = 0;
  for (uint64_t m : out.tri_windows) inside += m != 0;
  EXPECT_EQ(inside, 16u);
}

TEST(Clip, AWindowFaceOnGridEdgesWithTiltedSidesLeavesNoTJunction) {
  // x faces of the window lie on the grid plane x = 0.5 and on the cube face x = 1; the other
  // four planes are tilted about x and cut the cells, also along edges that lie in x = 0.5
  const auto cube = fixtures::grid_cube(4, -1.0f, 1.0f);
  const auto windows = windows_of({box_matrix({0.75f, 0.1f, 0.2f}, {0.25f, 0.37f, 0.41f}, 0.0f, 0.5f)});
  strata::ClipStats stats;
  const auto out = clip(cube, windows, &stats);
  EXPECT_GT(stats.split_vertices, 0u);
  expect_watertight(out);
  expect_each_triangle_inside_or_outside(out, windows);
  const double area_in = fixtures::mesh_area(cube.positions.data(), cube.tris.data(), cube.tris.size() / 3);
  EXPECT_NEAR(area_of(out), area_in, 1e-5 * area_in);
}

TEST(Clip, ATriangleSoupWithDuplicatedVerticesStaysClosedAfterWelding) {
  const auto sphere = fixtures::uv_sphere(24, 12, 1.0f);
  fixtures::Mesh soup = sphere;
  soup.positions.clear();
  for (std::size_t i = 0; i < sphere.tris.size(); ++i) {
    const float* p = &sphere.positions[std::size_t(sphere.tris[i]) * 3];
    soup.positions.insert(soup.positions.end(), p, p + 3);
    soup.tris[i] = int32_t(i);
  }
  const auto windows = windows_of({box_matrix({0.7f, 0.2f, 0.3f}, {0.4f, 0.6f, 0.3f}, 0.9f, 0.3f)});
  const auto out = clip(soup, windows);
  expect_watertight(out);
}

TEST(Clip, InterpolatesUVsAlongTheCutAndCarriesMaterials) {
  auto cube = fixtures::grid_cube(1, -1.0f, 1.0f);
  for (std::size_t t = 0; t < cube.materials.size(); ++t) cube.materials[t] = int32_t(t % 3);
  const auto out = clip(cube, windows_of({box_matrix({1.0f, 0.0f, 0.0f}, {0.5f, 0.37f, 0.21f}, 0.1f)}));
  expect_watertight(out);
  // on the +x face (x = 1), u = (0 + y') / 6 with y' = (y + 1) / 2, v = (z + 1) / 2: check every corner
  std::size_t checked = 0;
  for (std::size_t t = 0; t < out.triangle_count(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const float* p = &out.positions[std::size_t(out.tri_vertices[t * 3 + k]) * 3];
      if (std::fabs(p[0] - 1.0f) > 1e-6f) continue;
      bool all_on_face = true;
      for (int j = 0; j < 3; ++j)
        all_on_face &= std::fabs(out.positions[std::size_t(out.tri_vertices[t * 3 + j]) * 3] - 1.0f) < 1e-6f;
      if (!all_on_face) continue;
      EXPECT_NEAR(out.corner_uvs[t * 6 + k * 2], (p[1] + 1.0f) / 2.0f / 6.0f, 1e-5);
      EXPECT_NEAR(out.corner_uvs[t * 6 + k * 2 + 1], (p[2] + 1.0f) / 2.0f, 1e-5);
      ++checked;
    }
  }
  EXPECT_GT(checked, 12u);
  std::vector<int> seen(3, 0);
  for (int32_t m : out.tri_materials) seen.at(std::size_t(m)) = 1;
  EXPECT_EQ(seen, (std::vector<int>{1, 1, 1}));
}

TEST(Clip, InsetShrinksEachHalfExtentInWorldUnitsForInnerLayers) {
  const auto windows = windows_of({box_matrix({1, 2, 3}, {2.0f, 1.0f, 0.5f}, 0.8f, 0.3f)});
  strata::ClipWindow w1, w2;
  ASSERT_TRUE(strata::inset_window(windows[0], 1, 0.2, w1));
  EXPECT_NEAR(w1.half_extent[0], 1.8, 1e-6);
  EXPECT_NEAR(w1.half_extent[1], 0.8, 1e-6);
  EXPECT_NEAR(w1.half_extent[2], 0.3, 1e-6);
  // the centre stays, and a point 0.29 units inside the z face is inside the inset window
  const float centre[3] = {1, 2, 3};
  EXPECT_NEAR(strata::window_outside_measure(w1, centre), -1.0, 1e-9);
  ASSERT_TRUE(strata::inset_window(windows[0], 2, 0.2, w2));
  EXPECT_NEAR(w2.half_extent[2], 0.1, 1e-6);
}

TEST(Clip, AWindowThatShrinksToNothingForAnInnerLayerIsSkipped) {
  const auto windows = windows_of({box_matrix({0, 0, 0}, {1.0f, 1.0f, 0.3f})});
  strata::ClipWindow w;
  EXPECT_TRUE(strata::inset_window(windows[0], 1, 0.2, w));
  EXPECT_FALSE(strata::inset_window(windows[0], 2, 0.2, w));
  EXPECT_FALSE(strata::inset_window(windows[0], 4, 0.1, w));
}

TEST(Clip, RefusesANaNMatrixAndAFlatBoxNamingTheWindow) {
  std::vector<strata::ClipWindow> out;
  auto m = box_matrix({0, 0, 0}, {1, 1, 1});
  m[5] = std::numeric_limits<float>::quiet_NaN();
  strata::Status s = strata::make_windows(m.data(), 1, {"Opening"}, out);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("window 'Opening'"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("non-finite"), std::string::npos);
  const auto flat = box_matrix({0, 0, 0}, {1, 0, 1});
  s = strata::make_windows(flat.data(), 1, {}, out);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("window 0"), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("zero scale"), std::string::npos) << s.message();
}

TEST(Clip, RefusesNaNCoordinates) {
  auto sphere = fixtures::uv_sphere(8, 4, 1.0f);
  sphere.positions[7] = std::numeric_limits<float>::quiet_NaN();
  strata::ClippedMesh out;
  strata::ClipStats stats;
  const auto s = strata::clip_mesh(sphere.view(), windows_of({box_matrix({0, 0, 0}, {0.5f, 0.5f, 0.5f})}), out, stats);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("vertex 2"), std::string::npos) << s.message();
}

TEST(Clip, CancelStopsTheClip) {
  const auto sphere = fixtures::uv_sphere(16, 8, 1.0f);
  strata::Progress progress;
  progress.cancel = true;
  strata::ClippedMesh out;
  strata::ClipStats stats;
  const auto s = strata::clip_mesh(sphere.view(), windows_of({box_matrix({0, 0, 0}, {0.5f, 0.5f, 0.5f})}), out,
                                   stats, &progress);
  EXPECT_EQ(s.code(), strata::StatusCode::cancelled);
}

TEST(Clip, ManyRandomWindowsKeepTheSphereWatertight) {
  const auto sphere = fixtures::uv_sphere(40, 20, 1.0f);
  uint32_t seed = 12345;
  auto rnd = [&]() {
    seed = seed * 1664525u + 1013904223u;
    return float(seed >> 8) / float(1 << 24);
  };
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<std::array<float, 16>> ms;
    const int n = 1 + trial % 3;
    for (int i = 0; i < n; ++i)
      ms.push_back(box_matrix({rnd() * 2 - 1, rnd() * 2 - 1, rnd() * 2 - 1},
                              {0.1f + rnd(), 0.1f + rnd(), 0.1f + rnd()}, rnd() * 6.28f, rnd() * 3.14f));
    const auto windows = windows_of(ms);
    const auto out = clip(sphere, windows);
    expect_watertight(out);
    expect_each_triangle_inside_or_outside(out, windows);
  }
}

}  // namespace
