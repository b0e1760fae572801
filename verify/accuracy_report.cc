#include "verify/accuracy_report.h"

#include "core/atomic_file.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace ostnav::verify {
namespace {

// JSON has no NaN: a statistic of no values is null.
nlohmann::json Number(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

nlohmann::json StatisticsJson(const RegionStatistics& s) {
  return {{"mean_distance_mm", Number(s.distance_mm.mean)},
          {"sd_distance_mm", Number(s.distance_mm.sd)},
          {"max_distance_mm", Number(s.distance_mm.max)},
          {"min_distance_mm", Number(s.distance_mm.min)},
          {"distance_count", s.distance_mm.count},
          {"mean_angle_deg", Number(s.angle_deg.mean)},
          {"sd_angle_deg", Number(s.angle_deg.sd)},
          {"max_angle_deg", Number(s.angle_deg.max)},
          {"min_angle_deg", Number(s.angle_deg.min)},
          {"angle_count", s.angle_deg.count}};
}

std::string Fixed(double value, int digits = 3) {
  if (!std::isfinite(value)) return "-";
  char text[32];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// Blue (low) -> green -> yellow -> red (high), for t in [0, 1].
std::string HeatColour(double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  const double r = std::clamp(2 * t, 0.0, 1.0) * 255;
  const double g = (t < 0.5 ? 0.3 + 1.4 * t : 2 * (1 - t)) * 255;
  const double b = std::clamp(1 - 2 * t, 0.0, 1.0) * 255;
  char text[16];
  std::snprintf(text, sizeof text, "#%02x%02x%02x", static_cast<int>(r),
                static_cast<int>(std::clamp(g, 0.0, 255.0)), static_cast<int>(b));
  return text;
}

// The holes drawn where they are on the block (x, y), coloured by `error`.
std::string HeatMapSvg(const std::vector<HoleMeasurement>& holes, bool distance,
                       const std::string& unit) {
  std::vector<const HoleMeasurement*> shown;
  for (const HoleMeasurement& h : holes) {
    if (std::isfinite(distance ? h.distance_error_mm : h.angle_error_deg)) shown.push_back(&h);
  }
  if (shown.empty()) return "<p>No measurements.</p>";
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, e0 = 1e300, e1 = -1e300;
  for (const HoleMeasurement* h : shown) {
    const double e = distance ? h->distance_error_mm : h->angle_error_deg;
    x0 = std::min(x0, h->x_mm), x1 = std::max(x1, h->x_mm);
    y0 = std::min(y0, h->y_mm), y1 = std::max(y1, h->y_mm);
    e0 = std::min(e0, e), e1 = std::max(e1, e);
  }
  const double width = 640, height = 400, margin = 20;
  const double scale = std::min((width - 2 * margin) / std::max(x1 - x0, 1.0),
                                (height - 2 * margin) / std::max(y1 - y0, 1.0));
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height + 30
      << "' style='background:#111'>";
  for (const HoleMeasurement* h : shown) {
    const double e = distance ? h->distance_error_mm : h->angle_error_deg;
    const double t = e1 > e0 ? (e - e0) / (e1 - e0) : 0.0;
    // y up on the block, down in SVG.
    svg << "<circle cx='" << Fixed(margin + (h->x_mm - x0) * scale, 1) << "' cy='"
        << Fixed(height - margin - (h->y_mm - y0) * scale, 1) << "' r='6' fill='" << HeatColour(t)
        << "'><title>hole " << h->hole_id << ", region " << h->region << ": " << Fixed(e) << ' '
        << unit << "</title></circle>";
  }
  svg << "<text x='10' y='" << height + 20 << "' fill='#ddd' font-size='13'>blue " << Fixed(e0)
      << ' ' << unit << " ... red " << Fixed(e1) << ' ' << unit << "</text></svg>";
  return svg.str();
}

std::string HistogramSvg(const std::vector<double>& values, const std::string& unit) {
  std::vector<double> finite;
  for (double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  if (finite.empty()) return "<p>No measurements.</p>";
  const auto [lo_it, hi_it] = std::minmax_element(finite.begin(), finite.end());
  const double lo = *lo_it, hi = std::max(*hi_it, *lo_it + 1e-9);
  constexpr int kBins = 20;
  std::vector<int> counts(kBins, 0);
  for (double v : finite) {
    ++counts[std::min(kBins - 1, static_cast<int>((v - lo) / (hi - lo) * kBins))];
  }
  const int peak = *std::max_element(counts.begin(), counts.end());
  const double width = 640, height = 200, bar = width / kBins;
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height + 30
      << "' style='background:#111'>";
  for (int i = 0; i < kBins; ++i) {
    const double h = peak > 0 ? (height - 10) * counts[i] / peak : 0;
    svg << "<rect x='" << Fixed(i * bar + 1, 1) << "' y='" << Fixed(height - h, 1) << "' width='"
        << Fixed(bar - 2, 1) << "' height='" << Fixed(h, 1) << "' fill='#4fc3f7'><title>"
        << counts[i] << "</title></rect>";
  }
  svg << "<text x='4' y='" << height + 20 << "' fill='#ddd' font-size='13'>" << Fixed(lo) << ' '
      << unit << "</text><text x='" << width - 110 << "' y='" << height + 20
      << "' fill='#ddd' font-size='13'>" << Fixed(hi) << ' ' << unit << "</text></svg>";
  return svg.str();
}

std::string TableRow(const std::string& name, const RegionStatistics& s, const char* cell) {
  std::ostringstream row;
  row << "<tr><" << cell << ">" << name << "</" << cell << ">";
  for (double v : {s.distance_mm.max, s.distance_mm.min, s.distance_mm.mean, s.distance_mm.sd,
                   s.angle_deg.max, s.angle_deg.min, s.angle_deg.mean, s.angle_deg.sd}) {
    row << "<td>" << Fixed(v) << "</td>";
  }
  row << "</tr>\n";
  return row.str();
}

nlohmann::json BiasPrecisionJson(const BiasPrecision& b) {
  return {{"count", b.count},
          {"bias_mm", Number(b.bias_mm)},
          {"precision_mm", Number(b.precision_mm)},
          {"max_mm", Number(b.max_mm)}};
}

nlohmann::json AstmResultJson(const AstmResult& r) {
  nlohmann::json bins = nlohmann::json::array();
  for (const TiltBin& bin : r.orientation_bins) {
    bins.push_back({{"from_deg", bin.from_deg},
                    {"to_deg", bin.to_deg},
                    {"count", bin.count},
                    {"mean_offset_mm", Number(bin.mean_offset_mm)}});
  }
  return {{"placement", r.placement},
          {"single_point", BiasPrecisionJson(r.single_point)},
          {"point_distance", BiasPrecisionJson(r.point_distance)},
          {"repeatability", BiasPrecisionJson(r.repeatability)},
          {"orientation", BiasPrecisionJson(r.orientation)},
          {"orientation_max_tilt_deg", r.orientation_max_tilt_deg},
          {"orientation_bins", bins}};
}

nlohmann::json AstmJson(const AstmEvaluation& astm) {
  nlohmann::json json;
  json["placements"] = nlohmann::json::array();
  for (const AstmResult& r : astm.placements) json["placements"].push_back(AstmResultJson(r));
  json["total"] = AstmResultJson(astm.total);
  json["warnings"] = astm.warnings;
  return json;
}

// The four measurements of one placement as table cells: bias, precision, max of each.
std::vector<std::pair<const char*, const BiasPrecision*>> Measurements(const AstmResult& r) {
  return {{"single point", &r.single_point},
          {"point-to-point distance", &r.point_distance},
          {"repeatability", &r.repeatability},
          {"orientation", &r.orientation}};
}

std::string AstmHtml(const AstmEvaluation& astm) {
  std::ostringstream html;
  html << "<h2>ASTM F2554 measurements</h2>\n<p>Bias is the systematic part, precision the "
          "random part (standard deviation); the distance bias is signed. All in mm.</p>\n"
          "<table><tr><th>placement</th><th>measurement</th><th>count</th><th>bias</th>"
          "<th>precision</th><th>max</th></tr>\n";
  std::vector<const AstmResult*> rows;
  for (const AstmResult& r : astm.placements) rows.push_back(&r);
  rows.push_back(&astm.total);
  for (const AstmResult* r : rows) {
    const char* cell = r == &astm.total ? "th" : "td";
    for (const auto& [name, b] : Measurements(*r)) {
      html << "<tr><" << cell << ">" << Escape(r->placement) << "</" << cell << "><td>" << name
           << "</td><td>" << b->count << "</td><td>" << Fixed(b->bias_mm) << "</td><td>"
           << Fixed(b->precision_mm) << "</td><td>" << Fixed(b->max_mm) << "</td></tr>\n";
    }
  }
  html << "</table>\n<h3>Sensitivity to pointer orientation (all placements)</h3>\n<p>Tilt up to "
       << Fixed(astm.total.orientation_max_tilt_deg, 1)
       << " degrees from the hole's axis; the tip's mean displacement per tilt range:</p>\n"
          "<table><tr><th>tilt (deg)</th><th>frames</th><th>mean offset (mm)</th></tr>\n";
  for (const TiltBin& bin : astm.total.orientation_bins) {
    html << "<tr><td>" << Fixed(bin.from_deg, 0) << "-" << Fixed(bin.to_deg, 0) << "</td><td>"
         << bin.count << "</td><td>" << Fixed(bin.mean_offset_mm) << "</td></tr>\n";
  }
  html << "</table>\n";
  for (const std::string& warning : astm.warnings) {
    html << "<p>Warning: " << Escape(warning) << "</p>\n";
  }
  html << "<p>Every ASTM measurement: astm.csv.</p>\n";
  return html.str();
}

std::string AstmCsv(const AstmEvaluation& astm) {
  std::ostringstream csv;
  csv.precision(9);
  csv << "placement,measurement,holes,index,tilt_deg,error_mm\n";
  for (const AstmSample& s : astm.samples) {
    csv << '"' << s.placement << "\"," << s.measurement << ',' << s.holes << ',' << s.index << ','
        << (std::isfinite(s.tilt_deg) ? Fixed(s.tilt_deg, 3) : "") << ',' << s.error_mm << '\n';
  }
  return csv.str();
}

}  // namespace

std::string AstmSummaryJson(const AstmEvaluation& astm) {
  return AstmJson(astm).dump(2) + "\n";
}

std::string FormatAstmTable(const AstmEvaluation& astm) {
  std::ostringstream text;
  char line[200];
  std::snprintf(line, sizeof line, "%-12s %-24s %6s %8s %9s %8s\n", "placement", "ASTM F2554",
                "count", "bias", "precision", "max");
  text << line;
  std::vector<const AstmResult*> rows;
  for (const AstmResult& r : astm.placements) rows.push_back(&r);
  rows.push_back(&astm.total);
  for (const AstmResult* r : rows) {
    for (const auto& [name, b] : Measurements(*r)) {
      std::snprintf(line, sizeof line, "%-12s %-24s %6d %8s %9s %8s\n", r->placement.c_str(), name,
                    b->count, Fixed(b->bias_mm).c_str(), Fixed(b->precision_mm).c_str(),
                    Fixed(b->max_mm).c_str());
      text << line;
    }
  }
  text << "(mm; bias = systematic, precision = standard deviation; orientation: tilt up to "
       << Fixed(astm.total.orientation_max_tilt_deg, 1) << " deg)\n";
  return text.str();
}

std::string FormatAccuracyTable(const AccuracyTable& table) {
  std::ostringstream text;
  char line[200];
  std::snprintf(line, sizeof line, "%-7s %8s %8s %8s %8s | %8s %8s %8s %8s\n", "region", "d max",
                "d min", "d mean", "d sd", "a max", "a min", "a mean", "a sd");
  text << line;
  auto row = [&](const std::string& name, const RegionStatistics& s) {
    std::snprintf(line, sizeof line, "%-7s %8s %8s %8s %8s | %8s %8s %8s %8s\n", name.c_str(),
                  Fixed(s.distance_mm.max).c_str(), Fixed(s.distance_mm.min).c_str(),
                  Fixed(s.distance_mm.mean).c_str(), Fixed(s.distance_mm.sd).c_str(),
                  Fixed(s.angle_deg.max).c_str(), Fixed(s.angle_deg.min).c_str(),
                  Fixed(s.angle_deg.mean).c_str(), Fixed(s.angle_deg.sd).c_str());
    text << line;
  };
  for (const auto& [region, s] : table.regions) row(std::to_string(region), s);
  row("total", table.total);
  text << "(distance errors in mm, angular errors in degrees)\n";
  return text.str();
}

std::string AccuracySummaryJson(const AccuracyTable& table) {
  nlohmann::json summary = StatisticsJson(table.total);
  summary["regions"] = nlohmann::json::array();
  for (const auto& [region, s] : table.regions) {
    nlohmann::json entry = StatisticsJson(s);
    entry["region"] = region;
    summary["regions"].push_back(entry);
  }
  return summary.dump(2) + "\n";
}

ReportFiles WriteAccuracyReport(const std::filesystem::path& folder,
                                const std::vector<HoleMeasurement>& holes,
                                const ReportContext& context) {
  std::filesystem::create_directories(folder);
  const AccuracyTable table = Tabulate(holes);
  ReportFiles files{folder / "holes.csv", folder / "summary.json", folder / "report.html", {}};

  std::ostringstream csv;
  csv.precision(9);
  csv << "hole_id,region,x_mm,y_mm,z_mm,distance_error_mm,angle_error_deg\n";
  for (const HoleMeasurement& h : holes) {
    csv << h.hole_id << ',' << h.region << ',' << h.x_mm << ',' << h.y_mm << ',' << h.z_mm << ','
        << (std::isfinite(h.distance_error_mm) ? std::to_string(h.distance_error_mm) : "") << ','
        << (std::isfinite(h.angle_error_deg) ? std::to_string(h.angle_error_deg) : "") << '\n';
  }
  WriteFileAtomically(files.csv, csv.str());
  nlohmann::json summary = nlohmann::json::parse(AccuracySummaryJson(table));
  if (context.astm) {
    summary["astm"] = AstmJson(*context.astm);
    files.astm_csv = folder / "astm.csv";
    WriteFileAtomically(files.astm_csv, AstmCsv(*context.astm));
  }
  WriteFileAtomically(files.json, summary.dump(2) + "\n");
  const bool has_s1 = !holes.empty();

  std::vector<double> distances, angles;
  for (const HoleMeasurement& h : holes) {
    distances.push_back(h.distance_error_mm);
    angles.push_back(h.angle_error_deg);
  }
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset='utf-8'><title>" << Escape(context.title)
       << "</title><style>body{font-family:sans-serif;background:#1b1b1b;color:#eee;margin:2em}"
          "table{border-collapse:collapse}td,th{border:1px solid #555;padding:3px 8px;"
          "text-align:right}</style></head><body>\n<h1>"
       << Escape(context.title) << "</h1>\n<p>Protocol: " << Escape(context.protocol) << "</p>\n";
  for (const std::string& note : context.notes) html << "<p>" << Escape(note) << "</p>\n";
  if (has_s1) {
    html << "<h2>Errors per region</h2>\n<table><tr><th>region</th><th>distance max (mm)</th>"
            "<th>min</th><th>mean</th><th>sd</th><th>angle max (deg)</th><th>min</th><th>mean</th>"
            "<th>sd</th></tr>\n";
    for (const auto& [region, s] : table.regions) html << TableRow(std::to_string(region), s, "td");
    html << TableRow("total", table.total, "th") << "</table>\n";
  }
  if (!context.stage_breakdown_mm.empty() || !context.hmd_overlay.empty()) {
    html << "<h2>Where the error comes from</h2>\n<table><tr><th>stage</th><th>mean distance "
            "error (mm)</th><th>mean overlay error at the target (mm)</th><th>(pixels)</th>"
            "</tr>\n";
    for (const auto& [stage, mm] : context.stage_breakdown_mm) {
      html << "<tr><td>" << Escape(stage) << "</td><td>" << Fixed(mm)
           << "</td><td></td><td></td></tr>\n";
    }
    for (const auto& [stage, overlay] : context.hmd_overlay) {
      html << "<tr><td>" << Escape(stage) << "</td><td></td><td>" << Fixed(overlay.mm.mean)
           << " (max " << Fixed(overlay.mm.max) << ")</td><td>" << Fixed(overlay.px.mean, 2)
           << " (max " << Fixed(overlay.px.max, 2) << ")</td></tr>\n";
    }
    html << "</table>\n";
    if (!context.hmd_overlay.empty()) {
      html << "<p>Overlay errors through both eyes, targets at a mean depth of "
           << Fixed(context.hmd_overlay.front().second.mean_depth_mm, 0)
           << " mm from the eye.</p>\n";
    }
  }
  if (context.astm) html << AstmHtml(*context.astm);
  if (!has_s1) {
    html << "</body></html>\n";
    WriteFileAtomically(files.html, html.str());
    return files;
  }
  html << "<h2>Distance error per taper hole</h2>\n"
       << HeatMapSvg(holes, true, "mm") << "\n"
       << "<h2>Angular error per through hole</h2>\n"
       << HeatMapSvg(holes, false, "deg") << "\n"
       << "<h2>Distance errors</h2>\n"
       << HistogramSvg(distances, "mm") << "\n"
       << "<h2>Angular errors</h2>\n"
       << HistogramSvg(angles, "deg") << "\n"
       << "<p>Every hole: holes.csv. Totals: summary.json.</p></body></html>\n";
  WriteFileAtomically(files.html, html.str());
  return files;
}

}  // namespace ostnav::verify
