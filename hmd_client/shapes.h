#pragma once
// Simple surfaces built with VTK's sources, for markers, trajectories, instruments and halos.
// All in millimetres, in the frame the arguments are given in.

#include "registration/triangle_mesh.h"

#include <Eigen/Core>

namespace ostnav::hmd {

// A UV sphere; `resolution` segments around (and half as many from pole to pole).
registration::TriangleMesh SphereMesh(const Eigen::Vector3d& center, double radius_mm,
                                      int resolution = 24);

// A capped cylinder (a tube) from `a` to `b`. Throws std::invalid_argument if a == b or the
// radius is not positive.
registration::TriangleMesh TubeMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    double radius_mm, int sides = 24);

// An axis-aligned box given by its centre and full edge lengths.
registration::TriangleMesh BoxMesh(const Eigen::Vector3d& center, const Eigen::Vector3d& size_mm);

}  // namespace ostnav::hmd
