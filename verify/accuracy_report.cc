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

}  // namespace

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
  ReportFiles files{folder / "holes.csv", folder / "summary.json", folder / "report.html"};

  std::ostringstream csv;
  csv.precision(9);
  csv << "hole_id,region,x_mm,y_mm,z_mm,distance_error_mm,angle_error_deg\n";
  for (const HoleMeasurement& h : holes) {
    csv << h.hole_id << ',' << h.region << ',' << h.x_mm << ',' << h.y_mm << ',' << h.z_mm << ','
        << (std::isfinite(h.distance_error_mm) ? std::to_string(h.distance_error_mm) : "") << ','
        << (std::isfinite(h.angle_error_deg) ? std::to_string(h.angle_error_deg) : "") << '\n';
  }
  WriteFileAtomically(files.csv, csv.str());
  WriteFileAtomically(files.json, AccuracySummaryJson(table));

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
  html << "<h2>Errors per region</h2>\n<table><tr><th>region</th><th>distance max (mm)</th>"
          "<th>min</th><th>mean</th><th>sd</th><th>angle max (deg)</th><th>min</th><th>mean</th>"
          "<th>sd</th></tr>\n";
  for (const auto& [region, s] : table.regions) html << TableRow(std::to_string(region), s, "td");
  html << TableRow("total", table.total, "th") << "</table>\n";
  if (!context.stage_breakdown_mm.empty()) {
    html << "<h2>Where the error comes from</h2>\n<table><tr><th>stage</th><th>mean distance "
            "error (mm)</th></tr>\n";
    for (const auto& [stage, mm] : context.stage_breakdown_mm) {
      html << "<tr><td>" << Escape(stage) << "</td><td>" << Fixed(mm) << "</td></tr>\n";
    }
    html << "</table>\n";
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
