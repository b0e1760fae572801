#include "tools/wizards/fiducial_registration.h"

#include "core/refused_input.h"
#include "registration/point_matcher.h"

#include <iomanip>
#include <sstream>

namespace ostnav::wizards {
namespace {

std::string FiducialName(const registration::NamedPoints& points, std::size_t i) {
  return points.named() ? points.names[i] : Cat("#", std::to_string(i + 1));
}

Eigen::Vector3d Centroid(const std::vector<Eigen::Vector3d>& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

}  // namespace

FiducialRegistration CollectAndRegisterFiducials(WizardSession& session, WizardTerminal& terminal,
                                                 const LiveOptions& options,
                                                 const registration::NamedPoints& fixed) {
  const WizardOptions& o = options.session;
  const bool by_order = fixed.named() && !options.auto_match;
  const std::size_t wanted = fixed.points.size();
  terminal.Step(Cat("touch each of the ", std::to_string(wanted),
                    " fiducials with the stylus tip and hold it ",
                    "still in the divot for a second while rocking the shaft (a few centimetres); ",
                    by_order ? Cat("in this order: ",
                                   [&] {
                                     std::string list;
                                     for (const std::string& name : fixed.names)
                                       list += Cat(list.empty() ? "" : ", ", name);
                                     return list;
                                   }())
                             : std::string("in any order (they are matched automatically)")));
  if (by_order) terminal.Say(Cat("first: ", fixed.names.front()));

  std::size_t announced = 0;
  const server::CommandReply stop = session.Capture(
      Cat("<Command Name=\"StartCapture\" Kind=\"landmarks\" Tool=\"", XmlEscaped(o.tool),
          "\" Reference=\"", XmlEscaped(o.reference), "\" Poses=\"", std::to_string(wanted), "\"",
          options.landmark_rule.empty()
              ? std::string()
              : Cat(" LandmarkRule=\"", XmlEscaped(options.landmark_rule), "\""),
          "/>"),
      terminal, "fiducials", [&](const server::CommandReply& progress) {
        const std::vector<Eigen::Vector3d> found = PointListField(progress, "Landmarks");
        for (; announced < found.size(); ++announced) {
          std::string line =
              Cat("fiducial ", std::to_string(announced + 1), " of ", std::to_string(wanted),
                  " taken at ", PointText(found[announced]), " mm");
          if (by_order) line += Cat(" (", fixed.names[announced], ")");
          if (announced + 1 < wanted) {
            line += by_order ? Cat("; next: ", fixed.names[announced + 1])
                             : std::string("; next: another fiducial");
          }
          terminal.Say(line);
        }
      });
  if (!stop.result) throw RefusedInput(Cat("the fiducial capture: ", stop.message));
  const std::vector<Eigen::Vector3d> landmarks = PointListField(stop, "Landmarks");

  // Every fiducial of the file, or the registration is not the one the plan was made for.
  if (landmarks.size() < wanted) {
    throw RefusedInput(Cat("only ", std::to_string(landmarks.size()), " of ",
                           std::to_string(wanted), " fiducials were touched"));
  }
  FiducialRegistration result;
  if (by_order) {
    for (std::size_t i = 0; i < wanted; ++i) {
      result.names.push_back(fixed.names[i]);
      result.moving.push_back(landmarks[i]);
      result.fixed.push_back(fixed.points[i]);
    }
  } else {
    const registration::PointMatch match = registration::MatchPoints(landmarks, fixed.points);
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      const std::size_t j = static_cast<std::size_t>(match.fixed_index[i]);
      result.names.push_back(FiducialName(fixed, j));
      result.moving.push_back(landmarks[i]);
      result.fixed.push_back(fixed.points[j]);
    }
    result.ambiguous = match.ambiguous;
    result.ambiguity = match.ambiguity;
    std::string line = Cat("automatic correspondence: ", std::to_string(match.candidates),
                           " consistent assignment(s) tried; ");
    line += match.ambiguous ? Cat("AMBIGUOUS: ", match.ambiguity) : std::string("unambiguous");
    terminal.Say(line);
  }
  result.paired = registration::RegisterPairedPoints(result.moving, result.fixed);
  const int n = static_cast<int>(result.fixed.size());
  if (options.fle_mm) {
    result.fle_mm = *options.fle_mm;
    result.fle_source = "--fle-mm";
  } else {
    result.fle_mm = registration::EstimateFleFromFre(n, result.paired.fre_mm);
    result.fle_source = "estimated from FRE";
  }
  std::vector<Eigen::Vector3d> targets;
  if (!options.targets_csv.empty()) {
    const registration::NamedPoints read = registration::ReadPointCsv(options.targets_csv);
    targets = read.points;
    for (std::size_t t = 0; t < targets.size(); ++t) {
      result.target_names.push_back(FiducialName(read, t));
    }
  } else {
    targets = {Centroid(result.fixed)};
    result.target_names = {"fiducial centroid"};
  }
  for (const Eigen::Vector3d& target : targets) {
    result.predicted_tre_mm.push_back(
        registration::PredictTreRms(result.fixed, result.fle_mm, target));
  }

  // The table: every fiducial's residual and its leave-one-out distance.
  std::ostringstream table;
  table << "  " << std::left << std::setw(18) << "fiducial" << std::right << std::setw(14)
        << "residual mm" << std::setw(18) << "leave-one-out mm\n";
  for (std::size_t i = 0; i < result.names.size(); ++i) {
    table << "  " << std::left << std::setw(18) << result.names[i] << std::right << std::setw(14)
          << Fixed(result.paired.residuals_mm[i]) << std::setw(17)
          << (result.paired.leave_one_out_mm.empty() ? std::string("-")
                                                     : Fixed(result.paired.leave_one_out_mm[i]))
          << "\n";
  }
  table << "  FRE " << Fixed(result.paired.fre_mm) << " mm RMS over " << n << " fiducials; FLE "
        << Fixed(result.fle_mm) << " mm (" << result.fle_source << ")\n";
  for (std::size_t t = 0; t < targets.size(); ++t) {
    table << "  predicted TRE at " << result.target_names[t] << ": "
          << Fixed(result.predicted_tre_mm[t]) << " mm RMS\n";
  }
  terminal.Say(table.str());
  return result;
}

}  // namespace ostnav::wizards
