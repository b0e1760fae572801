// ostnav-preop: the pre-operative pipeline on files: CT volume -> label map -> surface model;
// fiducial markers; surgical plans and measurements; the phantom CT and the accuracy block.
//
// The work is done by preop/; this file reads the command line, calls it and prints. Exit codes:
// 0 success; 2 refused input, with the reason on stderr (a CT that is not a usable volume: an
// empty folder, a truncated or non-image file, mixed series, missing slices; a threshold that
// selects nothing; too few or ambiguous fiducials, which are still printed; a plan file with a
// wrong field); 1 other errors (a bad command line, which also prints the usage; a file that
// cannot be written).
#include "core/config_reader.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/split.h"
#include "preop/accuracy_block.h"
#include "preop/ct_volume.h"
#include "preop/fiducials.h"
#include "preop/phantom.h"
#include "preop/segmentation.h"
#include "preop/surface.h"
#include "preop/surgical_plan.h"
#include "preop/volume_file.h"
#include "registration/triangle_mesh.h"
#include "tools/cli/options.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace preop = ostnav::preop;
using Json = nlohmann::ordered_json;
using ostnav::FormatShortest;
using ostnav::RefusedInput;

constexpr const char* kUsage = R"(usage:
  ostnav-preop info --ct PATH [--json]
      the volume's size, spacing, origin, direction (LPS) and HU range.
  ostnav-preop segment --ct PATH --threshold LOW[:HIGH] [--seed X,Y,Z]... [--label N]
                       [--fill-holes] [--largest] [--min-voxels N] --out label.mha [--json]
      voxels with LOW <= HU <= HIGH (HIGH default: no limit) become label N (default 1); with
      seeds (LPS mm), only those connected to a seed (region growing); then optionally holes
      filled, only the largest piece kept, pieces under N voxels dropped. The label map has the
      CT's geometry.
  ostnav-preop surface (--labels label.mha [--label N] | --ct PATH --iso HU) --out model.stl
                       [--decimate FRACTION | --triangles N] [--smooth N] [--pass-band B]
                       [--blur-mm S] [--json]
      the surface (flying edges), smoothed by N windowed-sinc iterations (default 20, pass band
      0.1; 0 for none), decimated to keep FRACTION of its triangles or N triangles, normals out;
      written as .stl .ply .vtp .obj .vtk in LPS mm. Prints triangles, area, volume, closed.
  ostnav-preop fiducials --ct PATH [--threshold HU] [--min-count N] [--out F.csv] [--json]
      bright markers (default threshold 2000 HU) with sub-voxel centroids in LPS mm; too few or
      ambiguous markers exit 2 (the list is still printed). --out writes name,x,y,z rows for
      `ostnav-calibrate register-points`.
  ostnav-preop plan --out plan.json [--image CT] [--trajectory NAME:X,Y,Z:X,Y,Z:DIAMETER]...
                    [--target NAME:X,Y,Z]...
  ostnav-preop plan --show plan.json [--json]
      a plan in the image's LPS mm: trajectories from entry to target, and target points.
  ostnav-preop measure X,Y,Z X,Y,Z [X,Y,Z] [--json]
      the distance between two points; with three, both distances and the angle at the middle.
  ostnav-preop make-phantom --out DIR [--seed N] [--screws N] [--noise HU] [--json]
      a pelvis-like CT with titanium screws: DIR/phantom_ct.mha, DIR/phantom_truth.json.
  ostnav-preop make-accuracy-block --out DIR [--seed N] [--voxel-mm V] [--triangles N] [--json]
      S1's accuracy block: DIR/accuracy_block.stl (block frame, mm; voxel default 0.4 mm,
      decimated to N triangles if given), DIR/accuracy_block_holes.csv and .json.
  every subcommand: --help; --json prints one JSON object on stdout instead of text.
exit codes: 0 success; 2 refused input, the reason on stderr; 1 other errors (bad command line,
a file that cannot be written).
)";

using ostnav::Split;
using ostnav::cli::ParseNumber;
using ostnav::cli::UsageError;
// A subcommand's options (tools/cli/options.h).
using Arguments = ostnav::cli::ParsedOptions;

int ParseCount(const std::string& what, const std::string& text, int low, int high) {
  return static_cast<int>(ostnav::cli::ParseInteger(what, text, low, high));
}

Eigen::Vector3d ParsePoint(const std::string& what, const std::string& text) {
  const std::vector<double> xyz = ostnav::cli::ParseNumbers(what, text, 3);
  return {xyz[0], xyz[1], xyz[2]};
}

Json JsonPoint(const Eigen::Vector3d& p) {
  return Json::array({p.x(), p.y(), p.z()});
}

std::string TextPoint(const Eigen::Vector3d& p) {
  std::string text = "(";
  text += FormatShortest(std::round(p.x() * 1000) / 1000);
  text += ", ";
  text += FormatShortest(std::round(p.y() * 1000) / 1000);
  text += ", ";
  text += FormatShortest(std::round(p.z() * 1000) / 1000);
  text += ")";
  return text;
}

void Progress(const std::string& message) {
  std::cerr << "ostnav-preop: " << message << "\n";
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot be written");
}

void MakeFolder(const fs::path& folder) {
  std::error_code error;
  fs::create_directories(folder, error);
  if (error || !fs::is_directory(folder)) {
    throw std::runtime_error(folder.string() + ": cannot create the folder (" + error.message() +
                             ")");
  }
}

Json GeometryJson(const preop::VolumeGeometry& g) {
  Json direction = Json::array();
  for (int r = 0; r < 3; ++r) {
    direction.push_back({g.direction(r, 0), g.direction(r, 1), g.direction(r, 2)});
  }
  return {{"size", {g.size.x(), g.size.y(), g.size.z()}},
          {"spacing_mm", JsonPoint(g.spacing_mm)},
          {"origin_lps_mm", JsonPoint(g.origin_lps_mm)},
          {"direction", direction}};
}

Json MeasuresJson(const preop::SurfaceMeasures& m) {
  return {{"vertices", m.vertices},
          {"triangles", m.triangles},
          {"area_mm2", m.area_mm2},
          {"volume_mm3", m.volume_mm3},
          {"closed", m.closed()},
          {"boundary_edges", m.boundary_edges},
          {"non_manifold_edges", m.non_manifold_edges}};
}

void PrintMeasures(const preop::SurfaceMeasures& m) {
  std::cout << "triangles " << m.triangles << ", vertices " << m.vertices << "\narea "
            << FormatShortest(std::round(m.area_mm2 * 10) / 10) << " mm^2, volume "
            << FormatShortest(std::round(m.volume_mm3 * 10) / 10) << " mm^3\n"
            << (m.closed()
                    ? "closed surface\n"
                    : "NOT closed: " + std::to_string(m.boundary_edges) + " boundary edges, " +
                          std::to_string(m.non_manifold_edges) + " non-manifold edges\n");
}

// ----------------------------------------------------------------------------------------------

int Info(const Arguments& args) {
  const preop::CtVolume ct = preop::ReadCtVolume(args.Required("--ct"));
  const auto [low, high] = std::minmax_element(ct.hu.begin(), ct.hu.end());
  if (args.Flag("--json")) {
    Json json{{"geometry", GeometryJson(ct.geometry)}, {"hu_min", *low}, {"hu_max", *high}};
    std::cout << json.dump(2) << "\n";
    return 0;
  }
  const preop::VolumeGeometry& g = ct.geometry;
  std::cout << "size " << g.size.x() << " x " << g.size.y() << " x " << g.size.z()
            << " voxels\nspacing " << TextPoint(g.spacing_mm) << " mm\norigin (LPS) "
            << TextPoint(g.origin_lps_mm) << " mm\ndirection columns "
            << TextPoint(g.direction.col(0)) << " " << TextPoint(g.direction.col(1)) << " "
            << TextPoint(g.direction.col(2)) << "\nHU " << *low << " to " << *high << "\n";
  return 0;
}

int Segment(const Arguments& args) {
  const std::string threshold = args.Required("--threshold");
  const std::vector<std::string> bounds = Split(threshold, ':');
  if (bounds.size() > 2)
    throw UsageError("--threshold is LOW or LOW:HIGH, got '" + threshold + "'");
  const float low = static_cast<float>(ParseNumber("--threshold", bounds[0]));
  const float high =
      bounds.size() == 2 ? static_cast<float>(ParseNumber("--threshold", bounds[1])) : 1e30f;
  if (high < low) throw UsageError("--threshold: HIGH is below LOW");
  const int label = static_cast<int>(args.Integer("--label", 1, 1, 255));
  std::vector<Eigen::Vector3d> seeds;
  for (const std::string& seed : args.All("--seed")) seeds.push_back(ParsePoint("--seed", seed));
  const fs::path out = args.Required("--out");

  Progress("reading " + args.Required("--ct"));
  const preop::CtVolume ct = preop::ReadCtVolume(args.Required("--ct"));
  const std::uint8_t id = static_cast<std::uint8_t>(label);
  preop::LabelMap labels = seeds.empty() ? preop::Threshold(ct, low, high, id)
                                         : preop::RegionGrow(ct, seeds, low, high, id);
  std::size_t filled = 0, dropped = 0;
  if (args.Flag("--fill-holes")) filled = preop::FillHoles(labels, id);
  if (args.Flag("--largest")) preop::KeepLargestComponent(labels, id);
  if (const auto min_voxels = args.Get("--min-voxels")) {
    dropped = preop::RemoveSmallComponents(labels, id,
                                           ParseCount("--min-voxels", *min_voxels, 1, 1 << 30));
  }
  const std::size_t count = labels.Count(id);
  if (count == 0) {
    throw RefusedInput("the threshold " + threshold + " HU selects no voxel of " +
                       args.Required("--ct") + (seeds.empty() ? "" : " connected to the seeds"));
  }
  preop::WriteLabelMap(labels, out);
  const double volume = static_cast<double>(count) * ct.geometry.VoxelVolumeMm3();
  if (args.Flag("--json")) {
    std::cout << Json{{"out", out.string()},
                      {"label", label},
                      {"voxels", count},
                      {"volume_mm3", volume},
                      {"holes_filled_voxels", filled},
                      {"pieces_dropped", dropped},
                      {"geometry", GeometryJson(ct.geometry)}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "label " << label << ": " << count << " voxels, "
              << FormatShortest(std::round(volume)) << " mm^3 -> " << out.string() << "\n";
  }
  return 0;
}

int Surface(const Arguments& args) {
  preop::SurfaceOptions options;
  if (const auto smooth = args.Get("--smooth")) {
    options.smoothing_iterations = ParseCount("--smooth", *smooth, 0, 1000);
  }
  if (const auto band = args.Get("--pass-band")) {
    options.smoothing_pass_band = ParseNumber("--pass-band", *band);
    if (options.smoothing_pass_band <= 0 || options.smoothing_pass_band > 2) {
      throw UsageError("--pass-band must be in (0, 2]");
    }
  }
  if (const auto blur = args.Get("--blur-mm")) {
    options.label_blur_sigma_mm = ParseNumber("--blur-mm", *blur);
    if (options.label_blur_sigma_mm < 0) throw UsageError("--blur-mm must not be negative");
  }
  if (args.Get("--decimate") && args.Get("--triangles")) {
    throw UsageError("give --decimate or --triangles, not both");
  }
  if (const auto fraction = args.Get("--decimate")) {
    options.keep_fraction = ParseNumber("--decimate", *fraction);
    if (options.keep_fraction <= 0 || options.keep_fraction > 1) {
      throw UsageError("--decimate is the fraction of triangles kept, in (0, 1]");
    }
  }
  if (const auto triangles = args.Get("--triangles")) {
    options.target_triangles = ParseCount("--triangles", *triangles, 4, 1 << 30);
  }
  const fs::path out = args.Required("--out");
  ostnav::registration::TriangleMesh mesh;
  if (args.Get("--labels")) {
    if (args.Get("--ct") || args.Get("--iso")) throw UsageError("give --labels or --ct, not both");
    const int label = static_cast<int>(args.Integer("--label", 1, 1, 255));
    Progress("reading " + *args.Get("--labels"));
    const preop::LabelMap labels = preop::ReadLabelMap(*args.Get("--labels"));
    if (labels.Count(static_cast<std::uint8_t>(label)) == 0) {
      throw RefusedInput(*args.Get("--labels") + ": has no voxel of label " +
                         std::to_string(label));
    }
    Progress("extracting the surface");
    mesh = preop::SurfaceFromLabels(labels, static_cast<std::uint8_t>(label), options);
  } else if (args.Get("--ct")) {
    const float iso = static_cast<float>(ParseNumber("--iso", args.Required("--iso")));
    Progress("reading " + *args.Get("--ct"));
    const preop::CtVolume ct = preop::ReadCtVolume(*args.Get("--ct"));
    Progress("extracting the surface");
    mesh = preop::IsoSurface(ct, iso, options);
    if (mesh.triangles.empty()) {
      throw RefusedInput(*args.Get("--ct") + ": no surface at " + FormatShortest(iso) + " HU");
    }
  } else {
    throw UsageError("--labels or --ct is required");
  }
  ostnav::registration::SaveTriangleMesh(mesh, out);
  const preop::SurfaceMeasures measures = preop::MeasureSurface(mesh);
  if (args.Flag("--json")) {
    Json json = MeasuresJson(measures);
    json["out"] = out.string();
    json["coordinates"] = "LPS";
    std::cout << json.dump(2) << "\n";
  } else {
    PrintMeasures(measures);
    std::cout << "-> " << out.string() << " (LPS mm)\n";
  }
  return 0;
}

int Fiducials(const Arguments& args) {
  preop::FiducialOptions options;
  if (const auto threshold = args.Get("--threshold")) {
    options.threshold_hu = static_cast<float>(ParseNumber("--threshold", *threshold));
  }
  if (const auto count = args.Get("--min-count")) {
    options.min_count = ParseCount("--min-count", *count, 1, 1000);
  }
  Progress("reading " + args.Required("--ct"));
  const preop::CtVolume ct = preop::ReadCtVolume(args.Required("--ct"));
  const preop::FiducialSearch search = preop::FindFiducials(ct, options);
  if (const auto out = args.Get("--out")) {
    std::string csv;
    for (std::size_t n = 0; n < search.fiducials.size(); ++n) {
      const Eigen::Vector3d& p = search.fiducials[n].position_lps_mm;
      csv += 'F';
      csv += std::to_string(n + 1);
      for (double v : {p.x(), p.y(), p.z()}) {
        csv += ',';
        csv += FormatShortest(v);
      }
      csv += '\n';
    }
    WriteText(*out, csv);
  }
  const auto candidate_json = [](const preop::FiducialCandidate& c) {
    Json json{{"position_lps_mm", JsonPoint(c.position_lps_mm)},
              {"volume_mm3", c.volume_mm3},
              {"voxels", c.voxels},
              {"peak_hu", c.peak_hu},
              {"elongation", c.elongation}};
    if (!c.rejection.empty()) json["rejected_because"] = c.rejection;
    return json;
  };
  if (args.Flag("--json")) {
    Json json;
    json["coordinates"] = "LPS";
    json["ok"] = search.problem.empty();
    if (!search.problem.empty()) json["problem"] = search.problem;
    json["fiducials"] = Json::array();
    for (std::size_t n = 0; n < search.fiducials.size(); ++n) {
      Json f = candidate_json(search.fiducials[n]);
      std::string name = "F";
      name += std::to_string(n + 1);
      f["name"] = name;
      json["fiducials"].push_back(f);
    }
    json["rejected"] = Json::array();
    for (const auto& c : search.rejected) json["rejected"].push_back(candidate_json(c));
    std::cout << json.dump(2) << "\n";
  } else {
    std::cout << search.fiducials.size() << " fiducials (LPS mm):\n";
    for (std::size_t n = 0; n < search.fiducials.size(); ++n) {
      const preop::FiducialCandidate& c = search.fiducials[n];
      std::cout << "  F" << n + 1 << " " << TextPoint(c.position_lps_mm) << "  "
                << FormatShortest(std::round(c.volume_mm3 * 10) / 10) << " mm^3, peak " << c.peak_hu
                << " HU\n";
    }
    if (!search.rejected.empty()) std::cout << search.rejected.size() << " rejected blobs:\n";
    for (const auto& c : search.rejected) {
      std::cout << "  " << TextPoint(c.position_lps_mm) << ": " << c.rejection << "\n";
    }
  }
  if (!search.problem.empty()) throw RefusedInput(search.problem);
  return 0;
}

int Plan(const Arguments& args) {
  if (const auto show = args.Get("--show")) {
    if (args.Get("--out") || !args.All("--trajectory").empty() || !args.All("--target").empty()) {
      throw UsageError("--show only reads a plan");
    }
    const preop::SurgicalPlan plan = preop::LoadSurgicalPlan(*show);
    if (args.Flag("--json")) {
      Json json = Json::parse(preop::SurgicalPlanJson(plan));
      for (std::size_t n = 0; n < plan.trajectories.size(); ++n) {
        json["trajectories"][n]["length_mm"] = plan.trajectories[n].LengthMm();
      }
      std::cout << json.dump(2) << "\n";
    } else {
      if (!plan.image.empty()) std::cout << "image " << plan.image << "\n";
      for (const preop::Trajectory& t : plan.trajectories) {
        std::cout << "trajectory '" << t.name << "': entry " << TextPoint(t.entry_lps_mm)
                  << " target " << TextPoint(t.target_lps_mm) << ", length "
                  << FormatShortest(std::round(t.LengthMm() * 100) / 100) << " mm, diameter "
                  << FormatShortest(t.diameter_mm) << " mm\n";
      }
      for (const preop::TargetPoint& t : plan.targets) {
        std::cout << "target '" << t.name << "': " << TextPoint(t.position_lps_mm) << "\n";
      }
    }
    return 0;
  }
  const fs::path out = args.Required("--out");
  preop::SurgicalPlan plan;
  plan.image = args.Get("--image").value_or("");
  for (const std::string& text : args.All("--trajectory")) {
    const std::vector<std::string> parts = Split(text, ':');
    if (parts.size() != 4) {
      throw UsageError("--trajectory is NAME:X,Y,Z:X,Y,Z:DIAMETER, got '" + text + "'");
    }
    preop::Trajectory t;
    t.name = parts[0];
    t.entry_lps_mm = ParsePoint("--trajectory entry", parts[1]);
    t.target_lps_mm = ParsePoint("--trajectory target", parts[2]);
    t.diameter_mm = ParseNumber("--trajectory diameter", parts[3]);
    plan.trajectories.push_back(t);
  }
  for (const std::string& text : args.All("--target")) {
    const std::vector<std::string> parts = Split(text, ':');
    if (parts.size() != 2) throw UsageError("--target is NAME:X,Y,Z, got '" + text + "'");
    plan.targets.push_back({parts[0], ParsePoint("--target", parts[1])});
  }
  const std::string problem = preop::PlanProblem(plan);
  if (!problem.empty()) throw RefusedInput(problem);
  preop::SaveSurgicalPlan(plan, out);
  if (args.Flag("--json")) {
    std::cout << Json{{"out", out.string()},
                      {"trajectories", plan.trajectories.size()},
                      {"targets", plan.targets.size()}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << plan.trajectories.size() << " trajectories, " << plan.targets.size()
              << " targets -> " << out.string() << "\n";
  }
  return 0;
}

int Measure(const Arguments& args) {
  const std::vector<std::string>& texts = args.positionals();
  if (texts.size() != 2 && texts.size() != 3) throw UsageError("measure takes 2 or 3 points");
  std::vector<Eigen::Vector3d> points;
  for (const std::string& text : texts) points.push_back(ParsePoint("measure", text));
  Json json;
  json["distance_mm"] = preop::DistanceMm(points[0], points[1]);
  if (points.size() == 3) {
    json["distance_2_mm"] = preop::DistanceMm(points[1], points[2]);
    if (preop::DistanceMm(points[0], points[1]) < 1e-12 ||
        preop::DistanceMm(points[2], points[1]) < 1e-12) {
      throw UsageError("an angle needs its points apart from the middle one");
    }
    json["angle_deg"] = preop::AngleDegrees(points[0], points[1], points[2]);
  }
  if (args.Flag("--json")) {
    std::cout << json.dump(2) << "\n";
  } else {
    std::cout << "distance " << FormatShortest(json["distance_mm"].get<double>()) << " mm\n";
    if (points.size() == 3) {
      std::cout << "distance " << FormatShortest(json["distance_2_mm"].get<double>())
                << " mm\nangle " << FormatShortest(json["angle_deg"].get<double>()) << " degrees\n";
    }
  }
  return 0;
}

int MakePhantom(const Arguments& args) {
  const fs::path folder = args.Required("--out");
  preop::PhantomOptions options;
  if (const auto seed = args.Get("--seed")) {
    options.seed = static_cast<std::uint32_t>(ParseCount("--seed", *seed, 0, 1 << 30));
  }
  if (const auto screws = args.Get("--screws")) {
    options.screw_count = ParseCount("--screws", *screws, 1, 8);
  }
  if (const auto noise = args.Get("--noise")) {
    options.noise_hu = ParseNumber("--noise", *noise);
    if (options.noise_hu < 0) throw UsageError("--noise must not be negative");
  }
  MakeFolder(folder);
  Progress("generating the phantom CT (" + std::to_string(options.size.x()) + " x " +
           std::to_string(options.size.y()) + " x " + std::to_string(options.size.z()) +
           " voxels)");
  const preop::Phantom phantom = preop::MakePelvisPhantom(options);
  const fs::path ct = folder / "phantom_ct.mha";
  const fs::path truth = folder / "phantom_truth.json";
  preop::WriteCtVolume(phantom.ct, ct);
  WriteText(truth, preop::PhantomTruthJson(phantom));
  if (args.Flag("--json")) {
    std::cout << Json{{"ct", ct.string()},
                      {"truth", truth.string()},
                      {"screws", phantom.screws.size()}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << ct.string() << "\n"
              << truth.string() << " (" << phantom.screws.size() << " screws)\n";
  }
  return 0;
}

int MakeAccuracyBlock(const Arguments& args) {
  const fs::path folder = args.Required("--out");
  std::uint32_t seed = 1;
  if (const auto text = args.Get("--seed")) {
    seed = static_cast<std::uint32_t>(ParseCount("--seed", *text, 0, 1 << 30));
  }
  double voxel = 0.4;
  if (const auto text = args.Get("--voxel-mm")) {
    voxel = ParseNumber("--voxel-mm", *text);
    if (voxel < 0.1 || voxel > 2) throw UsageError("--voxel-mm must be 0.1 to 2");
  }
  MakeFolder(folder);
  const preop::AccuracyBlock block = preop::DesignAccuracyBlock(seed);
  Progress("sampling the block's surface at " + FormatShortest(voxel) + " mm");
  ostnav::registration::TriangleMesh mesh = preop::AccuracyBlockMesh(block, voxel);
  std::optional<double> hausdorff;
  if (const auto text = args.Get("--triangles")) {
    const int target = ParseCount("--triangles", *text, 1000, 1 << 30);
    Progress("decimating " + std::to_string(mesh.triangles.size()) + " triangles to " +
             std::to_string(target));
    const ostnav::registration::TriangleMesh full = mesh;
    mesh = preop::Decimate(full, target);
    Progress("measuring the decimation's Hausdorff distance");
    hausdorff = preop::HausdorffDistance(full, mesh);
  }
  const fs::path stl = folder / "accuracy_block.stl";
  const fs::path csv = folder / "accuracy_block_holes.csv";
  const fs::path json_path = folder / "accuracy_block_holes.json";
  ostnav::registration::SaveTriangleMesh(mesh, stl);
  WriteText(csv, preop::HoleTableCsv(block));
  WriteText(json_path, preop::HoleTableJson(block));
  const preop::SurfaceMeasures measures = preop::MeasureSurface(mesh);
  if (args.Flag("--json")) {
    Json json{{"mesh", stl.string()},
              {"holes_csv", csv.string()},
              {"holes_json", json_path.string()},
              {"holes", block.holes.size()},
              {"surface", MeasuresJson(measures)}};
    if (hausdorff) json["decimation_hausdorff_mm"] = *hausdorff;
    std::cout << json.dump(2) << "\n";
  } else {
    std::cout << stl.string() << "\n"
              << csv.string() << "\n"
              << json_path.string() << " (" << block.holes.size() << " holes)\n";
    PrintMeasures(measures);
    if (hausdorff) std::cout << "decimation Hausdorff distance " << *hausdorff << " mm\n";
  }
  return 0;
}

struct Command {
  int (*run)(const Arguments&);
  ostnav::cli::OptionSet options;
};

constexpr const char* kJsonHelp = "one JSON object on stdout instead of text";

const std::map<std::string, Command>& Commands() {
  using ostnav::cli::OptionSet;
  static const std::map<std::string, Command> commands = {
      {"info", {Info, OptionSet().Required("--ct", "PATH", "the CT").Flag("--json", kJsonHelp)}},
      {"segment",
       {Segment, OptionSet()
                     .Required("--ct", "PATH", "the CT")
                     .Required("--threshold", "LOW[:HIGH]", "the HU window")
                     .Repeated("--seed", "X,Y,Z", "grow from this point (LPS mm)")
                     .Value("--label", "N", "the label of the voxels (default 1)")
                     .Flag("--fill-holes", "fill the holes")
                     .Flag("--largest", "keep only the largest piece")
                     .Value("--min-voxels", "N", "drop pieces under N voxels")
                     .Required("--out", "label.mha", "the label map")
                     .Flag("--json", kJsonHelp)}},
      {"surface",
       {Surface, OptionSet()
                     .Value("--labels", "label.mha", "the label map")
                     .Value("--label", "N", "its label (default 1)")
                     .Value("--ct", "PATH", "or the CT")
                     .Value("--iso", "HU", "at this HU")
                     .Required("--out", "model.stl", "the surface")
                     .Value("--decimate", "FRACTION", "keep this fraction of the triangles")
                     .Value("--triangles", "N", "or this many triangles")
                     .Value("--smooth", "N", "windowed-sinc iterations (default 20)")
                     .Value("--pass-band", "B", "their pass band (default 0.1)")
                     .Value("--blur-mm", "S", "blur the labels first")
                     .Flag("--json", kJsonHelp)}},
      {"fiducials",
       {Fiducials, OptionSet()
                       .Required("--ct", "PATH", "the CT")
                       .Value("--threshold", "HU", "bright markers above (default 2000)")
                       .Value("--min-count", "N", "markers needed")
                       .Value("--out", "F.csv", "name,x,y,z rows")
                       .Flag("--json", kJsonHelp)}},
      {"plan",
       {Plan, OptionSet()
                  .Value("--out", "plan.json", "the plan to write")
                  .Value("--image", "CT", "the image the plan is in")
                  .Repeated("--trajectory", "NAME:X,Y,Z:X,Y,Z:DIAMETER", "entry to target")
                  .Repeated("--target", "NAME:X,Y,Z", "a target point")
                  .Value("--show", "plan.json", "print a plan")
                  .Flag("--json", kJsonHelp)}},
      {"measure",
       {Measure,
        OptionSet().Positionals("X,Y,Z X,Y,Z [X,Y,Z]", 0, 1000).Flag("--json", kJsonHelp)}},
      {"make-phantom",
       {MakePhantom, OptionSet()
                         .Required("--out", "DIR", "the folder")
                         .Value("--seed", "N", "the seed")
                         .Value("--screws", "N", "1 to 8 screws")
                         .Value("--noise", "HU", "the CT noise")
                         .Flag("--json", kJsonHelp)}},
      {"make-accuracy-block",
       {MakeAccuracyBlock, OptionSet()
                               .Required("--out", "DIR", "the folder")
                               .Value("--seed", "N", "the design seed")
                               .Value("--voxel-mm", "V", "voxel size (default 0.4)")
                               .Value("--triangles", "N", "decimate to N triangles")
                               .Flag("--json", kJsonHelp)}},
  };
  return commands;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? 1 : 0;
  }
  if (std::find(args.begin(), args.end(), "--help") != args.end()) {
    std::cout << kUsage;
    return 0;
  }
  try {
    const auto command = Commands().find(args[0]);
    if (command == Commands().end()) throw UsageError("unknown subcommand '" + args[0] + "'");
    return command->second.run(command->second.options.Parse({args.begin() + 1, args.end()}));
  } catch (const UsageError& e) {
    std::cerr << "ostnav-preop: " << e.what() << "\n\n" << kUsage;
    return 1;
  } catch (const RefusedInput& e) {
    std::cerr << "ostnav-preop: refused: " << e.what() << "\n";
    return 2;
  } catch (const ostnav::ConfigError& e) {
    std::cerr << "ostnav-preop: refused: " << e.what() << "\n";
    return 2;
  } catch (const ostnav::registration::MeshFileError& e) {
    std::cerr << "ostnav-preop: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "ostnav-preop: error: " << e.what() << "\n";
    return 1;
  }
}
