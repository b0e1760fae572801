#pragma once
// Synthetic surfaces and collected-point sets with known ground truth, for the registration tests
// and benchmarks (there is no CT in the repository). Built as ostnav_test_support, linked only by
// tests/ and bench/, never shipped in ostnav_registration.
//
// The head: a closed skin-like surface in the "image" frame, centred near the origin, x to the
// patient's left, y anterior (the face looks towards +y), z superior; about 150 x 210 x 230 mm,
// with a nose, brow ridge, eye sockets, chin and low-frequency bumps of a few mm everywhere. It is
// the zero level of an implicit function sampled on a grid, contoured with vtkFlyingEdges3D and
// decimated with vtkQuadricDecimation to the requested number of triangles, like a CT skin model.

#include "core/rigid_transform.h"
#include "registration/triangle_mesh.h"

#include <Eigen/Core>

#include <cstdint>
#include <random>
#include <vector>

namespace ostnav::registration {

// About 1 s for 200k triangles (a 1.2 mm grid). The result is deterministic.
TriangleMesh MakeHeadSurface(int target_triangles = 200000);

// A flat square (z = 0, side `size_mm`, centred at the origin) of 2 n^2 triangles, and an open
// cylinder along z (radius, height, `segments` around, `rings` along, centred at the origin): the
// surfaces on which ICP cannot determine every degree of freedom.
TriangleMesh MakeFlatSquare(double size_mm, int n);
TriangleMesh MakeCylinder(double radius_mm, double height_mm, int segments, int rings);

// Points as a surgeon collects them with a tracked stylus on the face (the part of the head with
// y > 40 mm and z > -90 mm): uniform by area on the triangles, each with Gaussian noise of
// `noise_sigma_mm` per axis; a random `outlier_fraction` of them (rounded) is instead placed 3 to
// 20 mm off the surface along the normal, on either side (stylus lifted, or pressed into skin).
struct CollectedPoints {
  std::vector<Eigen::Vector3d> points;  // image (surface) frame, mm
  std::vector<bool> outlier;
};
CollectedPoints SampleFacePoints(const TriangleMesh& head, int count, double noise_sigma_mm,
                                 double outlier_fraction, std::uint32_t seed);

// Uniform by area over the triangles for which `keep(centroid)` is true, without noise.
std::vector<Eigen::Vector3d> SampleSurface(const TriangleMesh& mesh, int count, std::mt19937& rng,
                                           bool (*keep)(const Eigen::Vector3d& centroid) = nullptr);

// A rigid motion by `angle_rad` about a random axis through `center` followed by a translation of
// `distance_mm` in a random direction: an initial-pose error of known size.
Rigid3 RandomMotion(double angle_rad, double distance_mm, const Eigen::Vector3d& center,
                    std::mt19937& rng);

}  // namespace ostnav::registration
