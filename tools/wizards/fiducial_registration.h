#pragma once
// The fiducial step of the points and surface wizards: the technician touches each fiducial with
// the calibrated stylus and holds the tip still in its divot for a second while rocking the
// shaft (the server's hands-free landmark capture, PLUS's rule); the landmarks (reference frame)
// are paired with the fixed fiducials (image frame) by touch order when the fixed file names
// them, or automatically by the point matcher (registration/point_matcher.h), which also says
// when the layout makes the match ambiguous; then paired-point registration with FRE,
// per-fiducial and leave-one-out residuals, and the predicted TRE at the targets.

#include "registration/paired_point.h"
#include "registration/point_csv.h"
#include "tools/wizards/live_wizards.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace ostnav::wizards {

struct FiducialRegistration {
  std::vector<std::string> names;          // per pair: the fixed fiducial's name, or "#k"
  std::vector<Eigen::Vector3d> moving;     // landmarks in the reference frame, paired order
  std::vector<Eigen::Vector3d> fixed;      // their partners in the image frame
  registration::PairedPointResult paired;  // ReferenceToImage and its residuals
  bool ambiguous = false;
  std::string ambiguity;
  double fle_mm = 0;
  std::string fle_source;                // "--fle-mm" or "estimated from FRE"
  std::vector<double> predicted_tre_mm;  // at each target
  std::vector<std::string> target_names;
};

// Collects the landmarks through `session`, pairs and registers them, and prints the table.
// Throws RefusedInput when the landmarks cannot be paired or registered (too few, collinear, no
// consistent match), WizardError when the capture is refused.
FiducialRegistration CollectAndRegisterFiducials(WizardSession& session, WizardTerminal& terminal,
                                                 const LiveOptions& options,
                                                 const registration::NamedPoints& fixed);

}  // namespace ostnav::wizards
