// Validation of layer sets: each defect a user can have is detected and counted, and the CGAL-based
// results agree with the brute-force checker of test_validate_fixtures.hpp on small meshes.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>
#include <gtest/gtest.h>

#include <iterator>

#include "strata/validate.hpp"
#include "test_validate_fixtures.hpp"

namespace vf = validate_fixtures;

namespace {

using strata::LayerValidation;
using strata::Nesting;
using strata::Orientation;
using strata::PairValidation;
using strata::ValidateOptions;
using strata::ValidationReport;
using vf::Mesh;

LayerValidation validate_one(const Mesh& m, ValidateOptions options = {}) {
  LayerValidation out;
  const strata::Status status = strata::validate_layer(m.view(), options, out);
  EXPECT_TRUE(status.ok()) << status.message();
  return out;
}

ValidationReport validate_all(const std::vector<Mesh>& meshes) {
  std::vector<strata::MeshView> views;
  for (const Mesh& m : meshes) views.push_back(m.view());
  ValidationReport report;
  const strata::Status status = strata::validate_layers(views.data(), views.size(), {}, report);
  EXPECT_TRUE(status.ok()) << status.message();
  return report;
}

TEST(ValidateLayer, ClosedOutwardBoxIsClosedManifoldOutwardWithoutSelfIntersections) {
  const LayerValidation r = validate_one(vf::box(0, 0, 0, 1));
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_EQ(r.border_edges, 0u);
  EXPECT_EQ(r.orientation, Orientation::outward);
  EXPECT_EQ(r.self_intersections, 0u);
  EXPECT_TRUE(r.self_intersections_complete);
  EXPECT_EQ(r.components, 1u);
  EXPECT_NEAR(r.volume, 8.0, 1e-9);
  EXPECT_TRUE(r.ok());
}

TEST(ValidateLayer, BoxWithOneSideRemovedHasFourBorderEdgesAndNoOrientation) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.drop_triangles(10, 2);  // the +x side
  const LayerValidation r = validate_one(m);
  EXPECT_FALSE(r.closed);
  EXPECT_EQ(r.border_edges, 4u);
  EXPECT_EQ(r.border_edges, vf::naive_border_edges(m));
  EXPECT_EQ(r.orientation, Orientation::unknown);
  EXPECT_FALSE(r.ok());
}

TEST(ValidateLayer, InsideOutBoxIsReportedInward) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.flip();
  const LayerValidation r = validate_one(m);
  EXPECT_TRUE(r.closed);
  EXPECT_EQ(r.orientation, Orientation::inward);
  EXPECT_LT(r.volume, 0.0);
  EXPECT_FALSE(r.ok());
}

TEST(ValidateLayer, OneFlippedTriangleMakesOrientationInconsistent) {
  Mesh m = vf::box(0, 0, 0, 1);
  std::swap(m.tris[1], m.tris[2]);
  const LayerValidation r = validate_one(m);
  EXPECT_EQ(r.inconsistent_edges, 3u);
  EXPECT_EQ(r.orientation, Orientation::unknown);
}

TEST(ValidateLayer, SeamVerticesAtIdenticalPositionsAreWeldedBeforeCountingEdges) {
  // every triangle with its own three vertices, as an unwelded STL gives it
  const Mesh welded = vf::box(0, 0, 0, 1);
  Mesh split;
  for (int32_t v : welded.tris) {
    split.positions.insert(split.positions.end(), welded.positions.begin() + 3 * v,
                           welded.positions.begin() + 3 * v + 3);
    split.tris.push_back(static_cast<int32_t>(split.tris.size()));
  }
  const LayerValidation r = validate_one(split);
  EXPECT_EQ(r.vertex_count, 8u);
  EXPECT_TRUE(r.closed);
  EXPECT_EQ(r.orientation, Orientation::outward);
}

TEST(ValidateLayer, ThreeTrianglesOnOneEdgeAreANonManifoldEdge) {
  Mesh m;
  m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1};
  m.tris = {0, 1, 2, 1, 0, 3, 0, 1, 4};
  const LayerValidation r = validate_one(m);
  EXPECT_EQ(r.non_manifold_edges, 1u);
  EXPECT_FALSE(r.manifold);
}

TEST(ValidateLayer, TwoBoxesTouchingAtACornerMakeANonManifoldVertex) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.append(vf::box(2, 2, 2, 1));  // shares the corner (1, 1, 1), welded
  const LayerValidation r = validate_one(m);
  EXPECT_EQ(r.non_manifold_vertices, 1u);
  EXPECT_EQ(r.non_manifold_edges, 0u);
  EXPECT_EQ(r.components, 2u);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.manifold);
}

TEST(ValidateLayer, DegenerateTrianglesAreCountedAndSkipped) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.tris.insert(m.tris.end(), {0, 0, 1, 0, 1, 1});
  const LayerValidation r = validate_one(m);
  EXPECT_EQ(r.degenerate_triangles, 2u);
  EXPECT_TRUE(r.closed);
}

TEST(ValidateLayer, TwoInterpenetratingBoxesInOneLayerSelfIntersect) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.append(vf::box(1.0f, 0.5f, 0.25f, 1));
  const LayerValidation r = validate_one(m);
  EXPECT_GT(r.self_intersections, 0u);
  EXPECT_TRUE(r.closed);
  EXPECT_FALSE(r.ok());
}

TEST(ValidateLayer, SphereWithItsCapPushedThroughSelfIntersectsAsTheIndependentCheckSays) {
  const Mesh m = vf::sphere(0, 0, 0, 1.0, 24, 12, 2.5);
  const LayerValidation r = validate_one(m);
  const std::size_t naive = vf::naive_self_intersections(m);
  EXPECT_GT(naive, 0u);
  EXPECT_EQ(r.self_intersections, naive);
}

TEST(ValidateLayer, SoupSelfIntersectionCountMatchesCgalPolygonMeshProcessing) {
  using K = CGAL::Exact_predicates_inexact_constructions_kernel;
  const Mesh m = vf::sphere(0, 0, 0, 1.0, 32, 16, 2.4);
  CGAL::Surface_mesh<K::Point_3> sm;
  for (std::size_t i = 0; i < m.positions.size(); i += 3)
    sm.add_vertex(K::Point_3(m.positions[i], m.positions[i + 1], m.positions[i + 2]));
  for (std::size_t t = 0; t < m.tris.size(); t += 3)
    sm.add_face(CGAL::SM_Vertex_index(m.tris[t]), CGAL::SM_Vertex_index(m.tris[t + 1]),
                CGAL::SM_Vertex_index(m.tris[t + 2]));
  std::vector<std::pair<CGAL::SM_Face_index, CGAL::SM_Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(sm, std::back_inserter(pairs));
  EXPECT_GT(pairs.size(), 0u);
  EXPECT_EQ(validate_one(m).self_intersections, pairs.size());
}

TEST(ValidateLayer, ClosedSphereAgreesWithIndependentVolumeAndEdgeCount) {
  const Mesh m = vf::sphere(0, 0, 0, 1.0, 20, 10);
  const LayerValidation r = validate_one(m);
  EXPECT_EQ(r.border_edges, vf::naive_border_edges(m));
  EXPECT_NEAR(r.volume, vf::naive_volume(m), 1e-9);
  EXPECT_GT(r.volume, 0.0);
  EXPECT_EQ(r.orientation, Orientation::outward);
  EXPECT_EQ(r.self_intersections, vf::naive_self_intersections(m));
  EXPECT_EQ(r.self_intersections, 0u);
}

TEST(ValidateLayer, PairBoundStopsTheCountAndMarksItIncomplete) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.append(vf::box(1.0f, 0.5f, 0.25f, 1));
  ValidateOptions options;
  options.max_pairs = 2;
  const LayerValidation r = validate_one(m, options);
  EXPECT_EQ(r.self_intersections, 2u);
  EXPECT_FALSE(r.self_intersections_complete);
  EXPECT_FALSE(r.ok());
}

TEST(ValidateLayer, TimeBudgetStopsTheCountAndMarksItIncomplete) {
  // a crumpled sphere has many overlapping boxes; a budget of ~0 stops at the first clock check
  const Mesh m = vf::sphere(0, 0, 0, 1.0, 96, 48, 2.5);
  ValidateOptions options;
  options.time_budget_seconds = 1e-9;
  const LayerValidation r = validate_one(m, options);
  EXPECT_FALSE(r.self_intersections_complete);
  EXPECT_FALSE(r.ok());
  EXPECT_LT(r.self_intersections, validate_one(m).self_intersections);
}

TEST(ValidateLayers, NestedBoxesAreInsideAndDoNotIntersect) {
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 2), vf::box(0, 0, 0, 1)});
  ASSERT_EQ(report.pairs.size(), 1u);
  EXPECT_EQ(report.pairs[0].intersections, 0u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::inside);
  EXPECT_TRUE(report.ok());
}

TEST(ValidateLayers, OverlappingBoxesIntersectAndAreNotNested) {
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 1), vf::box(0.8f, 0.1f, 0.2f, 0.5f)});
  ASSERT_EQ(report.pairs.size(), 1u);
  EXPECT_GT(report.pairs[0].intersections, 0u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::not_inside);
  EXPECT_FALSE(report.ok());
}

TEST(ValidateLayers, OuterLayerInsideTheInnerOneIsNotNested) {
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 1), vf::box(0, 0, 0, 2)});
  EXPECT_EQ(report.pairs[0].intersections, 0u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::not_inside);
  EXPECT_EQ(report.pairs[0].components_outside, 1u);
}

TEST(ValidateLayers, SeparateBoxesAreNeitherIntersectingNorNested) {
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 1), vf::box(5, 0, 0, 1)});
  EXPECT_EQ(report.pairs[0].intersections, 0u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::not_inside);
}

TEST(ValidateLayers, NestingIsUnknownWhenTheOuterLayerHasAHole) {
  Mesh outer = vf::box(0, 0, 0, 2);
  outer.drop_triangles(0, 2);
  const ValidationReport report = validate_all({outer, vf::box(0, 0, 0, 1)});
  EXPECT_EQ(report.pairs[0].nesting, Nesting::unknown);
  EXPECT_FALSE(report.ok());
}

TEST(ValidateLayers, InnerLayerWithOnePieceOutsideIsNotNested) {
  Mesh inner = vf::box(0, 0, 0, 0.5f);
  inner.append(vf::box(4, 0, 0, 0.5f));
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 2), inner});
  EXPECT_EQ(report.pairs[0].components_outside, 1u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::not_inside);
}

TEST(ValidateLayers, NestingAgreesWithIndependentRayParityOnSpheres) {
  const Mesh outer = vf::sphere(0, 0, 0, 1.0, 24, 12);
  for (double offset : {0.0, 0.3, 0.9, 2.5}) {
    const Mesh inner = vf::sphere(offset, 0, 0, 0.5, 16, 8);
    const ValidationReport report = validate_all({outer, inner});
    bool all_inside = true;
    for (std::size_t v = 0; v < inner.positions.size() / 3; ++v)
      all_inside = all_inside && vf::naive_inside(outer, vf::vertex(inner, int32_t(v)));
    EXPECT_EQ(report.pairs[0].nesting == Nesting::inside, all_inside) << "offset " << offset;
  }
}

// the inside test casts a vertical ray from one vertex of each inner piece; where it runs through
// an edge or a vertex of the outer layer (degenerate), the answer is still exact
TEST(ValidateLayers, NestingIsFoundWhereTheVerticalRayRunsThroughAnEdgeOrAVertex) {
  // the inner box's first vertex (-1, -1, -1) lies under the diagonal edge (x == y) of the outer
  // box's -z face; the inner sphere's poles lie on the outer sphere's axis, through its pole vertices
  EXPECT_EQ(validate_all({vf::box(0, 0, 0, 2), vf::box(0, 0, 0, 1)}).pairs[0].nesting, Nesting::inside);
  EXPECT_EQ(validate_all({vf::sphere(0, 0, 0, 1.0, 24, 12), vf::sphere(0, 0, 0, 0.5, 16, 8)}).pairs[0].nesting,
            Nesting::inside);
  // and a piece beside the outer layer, under none of its faces, is outside
  Mesh inner = vf::box(0, 0, 0, 0.5f);
  inner.append(vf::box(1.5f, 1.5f, 5, 0.25f));
  const ValidationReport report = validate_all({vf::box(0, 0, 0, 2), inner});
  EXPECT_EQ(report.pairs[0].components_outside, 1u);
  EXPECT_EQ(report.pairs[0].nesting, Nesting::not_inside);
}

TEST(ValidateLayers, ParallelValidationGivesTheSameReportAsOneThread) {
  Mesh open = vf::box(0, 0, 0, 4);
  open.drop_triangles(0, 2);
  Mesh crossing = vf::box(0, 0, 0, 1);
  crossing.append(vf::box(1.0f, 0.5f, 0.25f, 1));
  const std::vector<Mesh> meshes = {open, vf::sphere(0, 0, 0, 3.0, 24, 12), crossing,
                                    vf::sphere(0.2, 0, 0, 0.4, 16, 8, 2.5)};
  std::vector<strata::MeshView> views;
  for (const Mesh& m : meshes) views.push_back(m.view());
  ValidationReport one, many;
  ValidateOptions options;
  options.threads = 1;
  ASSERT_TRUE(strata::validate_layers(views.data(), views.size(), options, one).ok());
  options.threads = 4;
  ASSERT_TRUE(strata::validate_layers(views.data(), views.size(), options, many).ok());
  ASSERT_EQ(one.layers.size(), many.layers.size());
  for (std::size_t i = 0; i < one.layers.size(); ++i) {
    EXPECT_EQ(one.layers[i].border_edges, many.layers[i].border_edges) << i;
    EXPECT_EQ(one.layers[i].self_intersections, many.layers[i].self_intersections) << i;
    EXPECT_EQ(one.layers[i].orientation, many.layers[i].orientation) << i;
  }
  ASSERT_EQ(one.pairs.size(), 3u);
  for (std::size_t i = 0; i < one.pairs.size(); ++i) {
    EXPECT_EQ(one.pairs[i].intersections, many.pairs[i].intersections) << i;
    EXPECT_EQ(one.pairs[i].nesting, many.pairs[i].nesting) << i;
  }
  EXPECT_EQ(many.pairs[0].nesting, Nesting::unknown);
  EXPECT_GT(many.layers[2].self_intersections, 0u);
}

TEST(ValidateLayers, CancelledProgressStopsWithCancelledStatus) {
  const Mesh m = vf::sphere(0, 0, 0, 1.0, 64, 32);
  strata::MeshView view = m.view();
  strata::Progress progress;
  progress.cancel = true;
  ValidationReport report;
  const strata::Status status = strata::validate_layers(&view, 1, {}, report, &progress);
  EXPECT_EQ(status.code(), strata::StatusCode::cancelled);
}

TEST(ValidateLayers, IndexOutOfRangeIsAnErrorNamingTheLayer) {
  Mesh m = vf::box(0, 0, 0, 1);
  m.tris[4] = 99;
  const Mesh outer = vf::box(0, 0, 0, 2);
  const strata::MeshView views[] = {outer.view(), m.view()};
  ValidationReport report;
  const strata::Status status = strata::validate_layers(views, 2, {}, report);
  EXPECT_EQ(status.code(), strata::StatusCode::invalid_input);
  EXPECT_NE(status.message().find("layer 1"), std::string::npos) << status.message();
}

TEST(NestingOrder, OrdersShuffledNestedSpheresOutermostFirst) {
  const Mesh a = vf::sphere(0, 0, 0, 0.5, 16, 8), b = vf::sphere(0, 0, 0, 2.0, 16, 8),
             c = vf::sphere(0, 0, 0, 1.0, 16, 8);
  const strata::MeshView views[] = {a.view(), b.view(), c.view()};
  std::vector<std::size_t> order, open;
  ASSERT_TRUE(strata::nesting_order(views, 3, order, open).ok());
  EXPECT_EQ(order, (std::vector<std::size_t>{1, 2, 0}));
  EXPECT_TRUE(open.empty());
}

TEST(NestingOrder, ContainmentDepthWinsOverBoundingVolume) {
  // by bounding volume alone the inner sphere (r 0.8) would come before the separate small one (r 0.5)
  const Mesh outer = vf::sphere(0, 0, 0, 1.0, 24, 12), inner = vf::sphere(0, 0, 0, 0.8, 24, 12),
             apart = vf::sphere(5, 0, 0, 0.5, 24, 12);
  const strata::MeshView views[] = {inner.view(), apart.view(), outer.view()};
  std::vector<std::size_t> order, open;
  ASSERT_TRUE(strata::nesting_order(views, 3, order, open).ok());
  EXPECT_EQ(order, (std::vector<std::size_t>{2, 1, 0}));
}

TEST(NestingOrder, OpenMeshesAreListedAndOrderedByBoundingVolume) {
  Mesh outer = vf::box(0, 0, 0, 2);
  outer.drop_triangles(0, 2);
  const Mesh inner = vf::box(0, 0, 0, 1);
  const strata::MeshView views[] = {inner.view(), outer.view()};
  std::vector<std::size_t> order, open;
  ASSERT_TRUE(strata::nesting_order(views, 2, order, open).ok());
  EXPECT_EQ(open, (std::vector<std::size_t>{1}));
  EXPECT_EQ(order, (std::vector<std::size_t>{1, 0}));
}

}  // namespace
