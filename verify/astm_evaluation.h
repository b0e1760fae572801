#pragma once
// The ASTM F2554 measurements computed from what the tracker reported (verify/astm_plan.h):
// each as bias (the systematic part) and precision (the random part), per placement of the
// phantom in the measurement volume and over all of them.
//
// Frames as in verify/s1_evaluation.h: StylusToReference per frame (a frame where either tool is
// not OK is not used); the tip in the reference frame is StylusToReference * tip_in_stylus; the
// truth of a hole in the reference frame is inverse(ReferenceToImage) * its planned position.
// Definitions (m: a measured tip position, t: the truth, groups: one per point):
//  - single-point accuracy (relative to the reference frame): a measurement is a touch's mean
//    tip; bias = mean over the points of |mean(m) - t|; precision = the pooled standard
//    deviation of the touches about each point's mean, sqrt(sum |m - mean|^2 / sum (n - 1));
//    max = the largest |m - t|;
//  - point-to-point distance: in each round, for every pair of points, |m_a - m_b| - |t_a - t_b|
//    (signed, mm): bias = its mean, precision = its standard deviation, max = largest |error|.
//    It needs no registration: what the tracker and the stylus alone get wrong;
//  - repeatability of one point: the touches of one hole (lifted between), bias and precision as
//    for a single point;
//  - sensitivity to pointer orientation: the mean tip of each hold of the stylus in one hole at
//    one orientation, through its visible range; bias and precision as for a single point, and
//    per tilt bin (10 degrees wide, centred on multiples of 10; the tilt is the mean shaft's
//    angle from the hole's axis) the displacement of those holds' mean tip from the mean tip of
//    all holds of the placement.

#include "core/rigid_transform.h"
#include "preop/accuracy_block.h"
#include "verify/astm_plan.h"
#include "verify/s1_evaluation.h"

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace ostnav::verify {

// What a session recorded at one placement, in the order of the plan.
struct AstmPlacementRecording {
  std::vector<std::vector<Capture>> rounds;  // [round][point]: one dwell per touch
  std::vector<Capture> repeatability;        // one dwell per touch
  std::vector<Capture> orientation;          // one dwell per orientation held
};
using AstmRecording = std::vector<AstmPlacementRecording>;  // one per AstmPlan::placements

struct BiasPrecision {
  int count = 0;  // measurements used
  double bias_mm = std::numeric_limits<double>::quiet_NaN();
  double precision_mm = std::numeric_limits<double>::quiet_NaN();
  double max_mm = std::numeric_limits<double>::quiet_NaN();
};

// |mean tip of the holds whose tilt is in [from, to) - mean tip of all holds|.
struct TiltBin {
  double from_deg = 0, to_deg = 0;
  int count = 0;  // holds
  double mean_offset_mm = std::numeric_limits<double>::quiet_NaN();
};

// One measurement of the session, for the CSV.
struct AstmSample {
  std::string placement;
  std::string measurement;  // "point", "distance", "repeatability", "orientation"
  std::string holes;        // "17", or "17-42" for a distance
  int index = 0;            // round, touch or hold
  double tilt_deg = std::numeric_limits<double>::quiet_NaN();  // orientation holds
  double error_mm = 0;  // |m - t|, or the signed distance error
};

struct AstmResult {
  std::string placement;  // "all" for the pooled result
  BiasPrecision single_point;
  BiasPrecision point_distance;
  BiasPrecision repeatability;
  BiasPrecision orientation;
  double orientation_max_tilt_deg = 0;
  std::vector<TiltBin> orientation_bins;
};

struct AstmEvaluation {
  std::vector<AstmResult> placements;
  AstmResult total;  // every placement's measurements pooled
  std::vector<AstmSample> samples;
  std::vector<std::string> warnings;  // touches without usable frames
};

// `tip_in_stylus_mm`, `shaft_in_stylus` (from the tip towards the markers) and
// `reference_to_image` come from the session's calibration and registration (S1Evaluation).
// Throws RefusedInput when the recording does not match the plan (placements, rounds, touches).
AstmEvaluation EvaluateAstm(const AstmRecording& recording, const AstmPlan& plan,
                            const preop::AccuracyBlock& block,
                            const Eigen::Vector3d& tip_in_stylus_mm,
                            const Eigen::Vector3d& shaft_in_stylus,
                            const Rigid3& reference_to_image);

}  // namespace ostnav::verify
