#include "core/transform_repository.h"

#include "core/atomic_file.h"
#include "core/logging.h"
#include "core/pose_covariance.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <deque>
#include <iomanip>
#include <mutex>
#include <set>
#include <sstream>

namespace ostnav {
namespace {

constexpr int kFileVersion = 1;
constexpr const char* kFileFormat = "ostnav-static-transforms";

// Seconds with three decimals, for reasons and logs.
std::string Seconds(double s) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << s << " s";
  return out.str();
}

TransformName ParseName(std::string_view name) {
  try {
    return TransformName::Parse(name);
  } catch (const TransformNameError& e) {
    throw TransformRepositoryError(e.what());
  }
}

// The transform checked (finite, rigid within kOrthonormalityTolerance) and projected onto an
// exact rotation; throws TransformRepositoryError naming `name`.
Rigid3 CheckedTransform(const std::string& name, const Rigid3& transform) {
  try {
    return FromMatrix(transform.matrix());
  } catch (const GeometryError& e) {
    throw TransformRepositoryError(name + ": " + e.what());
  }
}

void CheckCovariance(const std::string& name, const std::optional<PoseCovariance>& covariance) {
  if (!covariance) return;
  if (std::string problem = CovarianceProblem(*covariance); !problem.empty()) {
    throw TransformRepositoryError(name + ": " + problem);
  }
}

std::string UtcDateNow() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

// "StylusTip -> Stylus -> Tracker".
std::string JoinFrames(const std::vector<std::string>& frames) {
  std::string text;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    if (i > 0) text += " -> ";
    text += frames[i];
  }
  return text;
}

// One transform as a part of a path, in the direction the path walks it.
struct Part {
  Rigid3 transform = Rigid3::Identity();
  PoseStatus status = PoseStatus::kOk;
  std::optional<PoseCovariance> covariance;
  bool live = false;
  double timestamp_s = 0.0;
  std::string reason;
};

// Slerp for rotation, linear for translation; `fraction` 0 gives `a`, 1 gives `b`.
Rigid3 Interpolate(const Rigid3& a, const Rigid3& b, double fraction) {
  const Eigen::Quaterniond qa(a.linear()), qb(b.linear());
  Rigid3 out = Rigid3::Identity();
  out.linear() = qa.slerp(fraction, qb).normalized().toRotationMatrix();
  out.translation() = (1 - fraction) * a.translation() + fraction * b.translation();
  return out;
}

}  // namespace

struct TransformRepository::Edge {
  explicit Edge(TransformName n) : name(std::move(n)), text(name.ToString()) {}

  TransformName name;
  std::string text;  // the name as defined, for reasons
  bool live = false;

  // Static: changed only under the exclusive structure lock.
  Rigid3 transform = Rigid3::Identity();
  std::optional<PoseCovariance> covariance;

  // Live: the history is a ring buffer of fixed capacity guarded by `mutex`.
  double validity_window_s = 0.0;
  mutable std::mutex mutex;
  std::vector<TimedPose> history;
  std::size_t newest = 0;  // index of the newest sample
  std::size_t count = 0;

  // The k-th sample from the oldest (k = 0) to the newest (k = count - 1).
  const TimedPose& Sample(std::size_t k) const {
    return history[(newest + history.size() - (count - 1 - k)) % history.size()];
  }

  Part Static() const;
  // The latest sample, judged at `now`.
  Part Latest(double now) const;
  // Interpolated at `time_s` between the bracketing samples.
  Part At(double time_s, const TransformRepositoryOptions& options) const;
};

Part TransformRepository::Edge::Static() const {
  Part part;
  part.transform = transform;
  part.covariance = covariance;
  return part;
}

Part TransformRepository::Edge::Latest(double now) const {
  Part part;
  part.live = true;
  TimedPose latest;
  {
    std::lock_guard lock(mutex);
    if (count == 0) {
      part.status = PoseStatus::kMissing;
      part.reason = text + " has no sample yet";
      part.timestamp_s = now;
      return part;
    }
    latest = Sample(count - 1);
  }
  part.transform = latest.transform;
  part.status = latest.status;
  part.covariance = latest.covariance;
  part.timestamp_s = latest.timestamp_s;
  const double age = now - latest.timestamp_s;
  if (age > validity_window_s) {
    part.status = PoseStatus::kMissing;
    part.reason = text + " is stale: last update " + Seconds(age) + " ago, validity " +
                  Seconds(validity_window_s);
  } else if (part.status != PoseStatus::kOk) {
    part.reason = text + " is " + std::string(ToString(part.status));
  }
  return part;
}

Part TransformRepository::Edge::At(double time_s, const TransformRepositoryOptions& options) const {
  Part part;
  part.live = true;
  part.timestamp_s = time_s;
  part.status = PoseStatus::kMissing;
  TimedPose before, after;
  {
    std::lock_guard lock(mutex);
    if (count == 0) {
      part.reason = text + " has no sample yet";
      return part;
    }
    const double oldest_s = Sample(0).timestamp_s, newest_s = Sample(count - 1).timestamp_s;
    if (time_s < oldest_s || time_s > newest_s) {
      part.reason = text + " has no sample at " + Seconds(time_s) + ": its history covers " +
                    Seconds(oldest_s) + " to " + Seconds(newest_s) + " (no extrapolation)";
      return part;
    }
    // The first sample at or after time_s, by bisection over the ring.
    std::size_t lo = 0, hi = count - 1;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (Sample(mid).timestamp_s < time_s) {
        lo = mid + 1;
      } else {
        hi = mid;
      }
    }
    after = Sample(lo);
    before = Sample(lo > 0 ? lo - 1 : 0);
  }

  if (after.timestamp_s == time_s) {  // a sample's own time: no interpolation
    part.transform = after.transform;
    part.status = after.status;
    part.covariance = after.covariance;
  } else {
    const double gap = after.timestamp_s - before.timestamp_s;
    if (gap > options.max_interpolation_gap_s) {
      part.reason = text + " cannot be interpolated at " + Seconds(time_s) +
                    ": the bracketing samples are " + Seconds(gap) + " apart, more than " +
                    Seconds(options.max_interpolation_gap_s);
      return part;
    }
    const double angle_deg = DegreesFromRadians(
        RotationAngleBetween(before.transform.linear(), after.transform.linear()));
    if (angle_deg > options.interpolation_warning_deg) {
      OSTNAV_LOG_WARNING(
          text << ": interpolating at " << Seconds(time_s) << " between samples that differ by "
               << angle_deg << " degrees (more than " << options.interpolation_warning_deg << ")");
    }
    const double fraction = (time_s - before.timestamp_s) / gap;
    part.transform = Interpolate(before.transform, after.transform, fraction);
    part.status = CombineStatus(before.status, after.status);
    if (before.covariance && after.covariance) {
      part.covariance = (1 - fraction) * *before.covariance + fraction * *after.covariance;
    }
  }
  if (part.status != PoseStatus::kOk) {
    part.reason = text + " is " + std::string(ToString(part.status));
  }
  return part;
}

std::string TransformResult::PathText() const {
  return JoinFrames(frames);
}

TransformRepository::TransformRepository(TransformRepositoryOptions options) : options_(options) {}
TransformRepository::~TransformRepository() = default;

TransformRepository::Edge* TransformRepository::FindEdge(const TransformName& name,
                                                         bool* same_direction) const {
  if (auto it = edges_.find(name.ToString()); it != edges_.end()) {
    *same_direction = true;
    return it->second.get();
  }
  if (auto it = edges_.find(name.Inverse().ToString()); it != edges_.end()) {
    *same_direction = false;
    return it->second.get();
  }
  return nullptr;
}

bool TransformRepository::FindPath(std::string_view from, std::string_view to,
                                   std::vector<std::string>* frames,
                                   std::vector<const Link*>* links) const {
  frames->clear();
  links->clear();
  if (!links_.contains(from) || !links_.contains(to)) return false;
  if (from == to) {
    frames->emplace_back(from);
    return true;
  }
  // Breadth-first from `from`, remembering how each frame was reached.
  std::map<std::string_view, const Link*> reached_by;
  std::deque<std::string_view> queue{from};
  reached_by[from] = nullptr;
  while (!queue.empty()) {
    const std::string_view frame = queue.front();
    queue.pop_front();
    if (frame == to) break;
    for (const Link& link : links_.find(frame)->second) {
      if (reached_by.contains(link.other_frame)) continue;
      reached_by[link.other_frame] = &link;
      queue.push_back(link.other_frame);
    }
  }
  if (!reached_by.contains(to)) return false;
  // Walk back from `to`, then reverse.
  std::string_view frame = to;
  while (const Link* link = reached_by[frame]) {
    frames->emplace_back(frame);
    links->push_back(link);
    frame = link->forward ? std::string_view(link->edge->name.from())
                          : std::string_view(link->edge->name.to());
  }
  frames->emplace_back(from);
  std::reverse(frames->begin(), frames->end());
  std::reverse(links->begin(), links->end());
  return true;
}

void TransformRepository::AddEdge(std::unique_ptr<Edge> edge) {
  const TransformName& name = edge->name;
  if (name.from() == name.to()) {
    throw TransformRepositoryError(name.ToString() + " maps a frame onto itself");
  }
  std::vector<std::string> frames;
  std::vector<const Link*> links;
  if (FindPath(name.from(), name.to(), &frames, &links)) {
    throw TransformRepositoryError("defining " + name.ToString() +
                                   " would close a cycle: the frames are already connected by " +
                                   JoinFrames(frames));
  }
  Edge* raw = edge.get();
  links_[name.from()].push_back(Link{raw, true, name.to()});
  links_[name.to()].push_back(Link{raw, false, name.from()});
  edges_.emplace(name.ToString(), std::move(edge));
}

void TransformRepository::SetStatic(std::string_view name, const Rigid3& transform,
                                    const std::optional<PoseCovariance>& covariance) {
  const TransformName parsed = ParseName(name);
  std::unique_lock lock(structure_mutex_);
  SetStaticLocked(parsed, transform, covariance);
}

void TransformRepository::SetStaticLocked(const TransformName& name, const Rigid3& transform,
                                          const std::optional<PoseCovariance>& covariance) {
  const std::string text = name.ToString();
  const Rigid3 checked = CheckedTransform(text, transform);
  CheckCovariance(text, covariance);
  bool same_direction = true;
  Edge* edge = FindEdge(name, &same_direction);
  if (edge == nullptr) {
    auto created = std::make_unique<Edge>(name);
    created->transform = checked;
    created->covariance = covariance;
    AddEdge(std::move(created));
    return;
  }
  if (edge->live) {
    throw TransformRepositoryError(text + " cannot be set static: " + edge->name.ToString() +
                                   " is a live transform");
  }
  if (same_direction) {
    edge->transform = checked;
    edge->covariance = covariance;
  } else {
    edge->transform = checked.inverse();
    edge->covariance.reset();
    if (covariance) edge->covariance = InverseCovariance(checked, *covariance);
  }
}

void TransformRepository::DeclareLive(std::string_view name, double validity_window_s,
                                      std::size_t history_samples) {
  const TransformName parsed = ParseName(name);
  const std::string text = parsed.ToString();
  if (!std::isfinite(validity_window_s) || validity_window_s <= 0) {
    throw TransformRepositoryError(text + ": validity window must be positive and finite, got " +
                                   FormatShortest(validity_window_s) + " s");
  }
  if (history_samples == 0) history_samples = options_.default_history_samples;
  if (history_samples < 2) {
    throw TransformRepositoryError(text + ": history must hold at least 2 samples, got " +
                                   std::to_string(history_samples));
  }
  std::unique_lock lock(structure_mutex_);
  bool same_direction = true;
  if (const Edge* existing = FindEdge(parsed, &same_direction)) {
    throw TransformRepositoryError(text + " cannot be declared live: " + existing->name.ToString() +
                                   " is already defined as " +
                                   (existing->live ? "live" : "static"));
  }
  auto edge = std::make_unique<Edge>(parsed);
  edge->live = true;
  edge->validity_window_s = validity_window_s;
  edge->history.resize(history_samples);
  AddEdge(std::move(edge));
}

void TransformRepository::UpdateLive(std::string_view name, const TimedPose& sample) {
  const TransformName parsed = ParseName(name);
  const std::string text = parsed.ToString();
  TimedPose stored = sample;
  stored.transform = CheckedTransform(text, sample.transform);
  CheckCovariance(text, sample.covariance);
  if (!std::isfinite(sample.timestamp_s)) {
    throw TransformRepositoryError(text + ": timestamp is not finite");
  }

  std::shared_lock lock(structure_mutex_);
  bool same_direction = true;
  Edge* edge = FindEdge(parsed, &same_direction);
  if (edge == nullptr || !edge->live) {
    throw TransformRepositoryError(text + " is not a declared live transform" +
                                   (edge ? " (it is static)" : ""));
  }
  if (!same_direction) {
    if (stored.covariance)
      stored.covariance = InverseCovariance(stored.transform, *stored.covariance);
    stored.transform = stored.transform.inverse();
  }
  std::lock_guard edge_lock(edge->mutex);
  if (edge->count > 0) {
    const double latest = edge->history[edge->newest].timestamp_s;
    if (stored.timestamp_s <= latest) {
      throw TransformRepositoryError(text + ": timestamp " + FormatShortest(stored.timestamp_s) +
                                     " s does not increase (latest " + FormatShortest(latest) +
                                     " s)");
    }
    edge->newest = (edge->newest + 1) % edge->history.size();
  }
  edge->history[edge->newest] = stored;
  edge->count = std::min(edge->count + 1, edge->history.size());
}

TransformResult TransformRepository::Get(std::string_view from, std::string_view to,
                                         double now) const {
  return Compose(from, to, Mode::kLatest, now);
}

TransformResult TransformRepository::GetAt(std::string_view from, std::string_view to,
                                           double time_s) const {
  return Compose(from, to, Mode::kAtTime, time_s);
}

TransformResult TransformRepository::Compose(std::string_view from, std::string_view to, Mode mode,
                                             double time_s) const {
  TransformResult result;
  std::vector<const Link*> links;
  std::shared_lock lock(structure_mutex_);
  if (!FindPath(from, to, &result.frames, &links)) {
    result.pose.status = PoseStatus::kInvalid;
    result.reason = "no path from " + std::string(from) + " to " + std::string(to);
    if (!links_.contains(from))
      result.reason += ": frame " + std::string(from) + " is unknown";
    else if (!links_.contains(to))
      result.reason += ": frame " + std::string(to) + " is unknown";
    return result;
  }

  TimedPose& pose = result.pose;
  pose.status = PoseStatus::kOk;
  pose.covariance = PoseCovariance::Zero();
  bool any_live = false;
  double oldest_s = 0.0;
  for (const Link* link : links) {
    const Edge& edge = *link->edge;
    Part part = !edge.live              ? edge.Static()
                : mode == Mode::kLatest ? edge.Latest(time_s)
                                        : edge.At(time_s, options_);
    if (!link->forward) {
      if (part.covariance) part.covariance = InverseCovariance(part.transform, *part.covariance);
      part.transform = part.transform.inverse();
    }

    // pose: from -> this link's start; the part: start -> end.
    if (pose.covariance && part.covariance) {
      pose.covariance = ComposeCovariance(part.transform, *part.covariance, *pose.covariance);
    } else {
      pose.covariance.reset();
    }
    pose.transform = part.transform * pose.transform;
    pose.status = CombineStatus(pose.status, part.status);
    if (!part.reason.empty()) {
      if (!result.reason.empty()) result.reason += "; ";
      result.reason += part.reason;
    }
    if (part.live) {
      oldest_s = any_live ? std::min(oldest_s, part.timestamp_s) : part.timestamp_s;
      any_live = true;
    }
  }
  pose.timestamp_s = any_live ? oldest_s : time_s;
  return result;
}

void TransformRepository::SaveStatic(const std::filesystem::path& path,
                                     std::string_view source) const {
  nlohmann::json file;
  file["format"] = kFileFormat;
  file["version"] = kFileVersion;
  file["date"] = UtcDateNow();
  file["source"] = std::string(source);
  nlohmann::json transforms = nlohmann::json::array();
  {
    std::shared_lock lock(structure_mutex_);
    for (const auto& [name, edge] : edges_) {
      if (edge->live) continue;
      nlohmann::json entry;
      entry["name"] = name;
      const RowMajor16 matrix = ToRowMajor(edge->transform);
      entry["matrix"] = std::vector<double>(matrix.begin(), matrix.end());
      if (edge->covariance) {
        std::vector<double> values;
        for (int row = 0; row < 6; ++row) {
          for (int col = 0; col < 6; ++col) values.push_back((*edge->covariance)(row, col));
        }
        entry["covariance"] = values;
      }
      transforms.push_back(entry);
    }
  }
  file["transforms"] = transforms;
  try {
    WriteFileAtomically(path, file.dump(2) + "\n");
  } catch (const std::runtime_error& e) {
    throw TransformRepositoryError(std::string("cannot save static transforms: ") + e.what());
  }
}

namespace {

struct LoadedTransform {
  TransformName name;
  Rigid3 transform;
  std::optional<PoseCovariance> covariance;
};

// Exactly `size` finite numbers from `value`, or the reason they are not.
std::vector<double> Numbers(const nlohmann::json& value, std::size_t size, const char* what) {
  if (!value.is_array()) throw std::runtime_error(std::string(what) + " is not an array");
  if (value.size() != size) {
    throw std::runtime_error(std::string(what) + " has " + std::to_string(value.size()) +
                             " numbers, expected " + std::to_string(size));
  }
  std::vector<double> numbers;
  for (std::size_t i = 0; i < size; ++i) {
    if (!value[i].is_number()) {
      throw std::runtime_error(std::string(what) + " element " + std::to_string(i) +
                               " is not a number");
    }
    numbers.push_back(value[i].get<double>());
  }
  return numbers;
}

LoadedTransform ParseEntry(const nlohmann::json& entry) {
  if (!entry.contains("name") || !entry["name"].is_string()) {
    throw std::runtime_error("has no \"name\" string");
  }
  const TransformName name = TransformName::Parse(entry["name"].get<std::string>());
  if (!entry.contains("matrix")) throw std::runtime_error("has no \"matrix\"");
  const std::vector<double> m = Numbers(entry["matrix"], 16, "matrix");
  RowMajor16 values;
  std::copy(m.begin(), m.end(), values.begin());
  LoadedTransform loaded{name, FromRowMajor(values), std::nullopt};
  if (entry.contains("covariance")) {
    const std::vector<double> c = Numbers(entry["covariance"], 36, "covariance");
    PoseCovariance covariance;
    for (int row = 0; row < 6; ++row) {
      for (int col = 0; col < 6; ++col) covariance(row, col) = c[6 * row + col];
    }
    if (std::string problem = CovarianceProblem(covariance); !problem.empty()) {
      throw std::runtime_error(problem);
    }
    loaded.covariance = covariance;
  }
  return loaded;
}

}  // namespace

void TransformRepository::LoadStatic(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::runtime_error& e) {
    throw TransformRepositoryError(e.what());
  }
  nlohmann::json file;
  try {
    file = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw TransformRepositoryError(where + ": not valid JSON: " + e.what());
  }
  if (!file.is_object() || !file.contains("version") || !file["version"].is_number_integer()) {
    throw TransformRepositoryError(where + ": no integer \"version\"");
  }
  if (file["version"].get<int>() != kFileVersion) {
    throw TransformRepositoryError(
        where + ": version " + std::to_string(file["version"].get<int>()) +
        " is not supported (expected " + std::to_string(kFileVersion) + ")");
  }
  if (!file.contains("transforms") || !file["transforms"].is_array()) {
    throw TransformRepositoryError(where + ": no \"transforms\" array");
  }
  std::vector<LoadedTransform> loaded;
  for (std::size_t i = 0; i < file["transforms"].size(); ++i) {
    const nlohmann::json& entry = file["transforms"][i];
    std::string label = "transform " + std::to_string(i);
    if (entry.is_object() && entry.contains("name") && entry["name"].is_string()) {
      label += " (" + entry["name"].get<std::string>() + ")";
    }
    try {
      if (!entry.is_object()) throw std::runtime_error("is not an object");
      loaded.push_back(ParseEntry(entry));
    } catch (const std::exception& e) {
      throw TransformRepositoryError(where + ": " + label + ": " + e.what());
    }
  }

  // All or nothing: check every definition against the current graph before changing it.
  std::unique_lock lock(structure_mutex_);
  std::map<std::string, std::string> parent;  // union-find over frames
  auto root = [&parent](std::string frame) {
    while (parent.contains(frame) && parent[frame] != frame) frame = parent[frame];
    return frame;
  };
  for (const auto& [name, edge] : edges_) parent[root(edge->name.from())] = root(edge->name.to());
  std::set<std::string> seen;
  for (const LoadedTransform& entry : loaded) {
    const std::string name = entry.name.ToString();
    if (seen.contains(name) || seen.contains(entry.name.Inverse().ToString())) {
      throw TransformRepositoryError(where + ": " + name + " is defined twice");
    }
    seen.insert(name);
    bool same_direction = true;
    if (const Edge* edge = FindEdge(entry.name, &same_direction)) {
      if (edge->live) {
        throw TransformRepositoryError(where + ": " + name + ": " + edge->name.ToString() +
                                       " is a live transform here");
      }
      continue;  // replaces a static value: no new connection
    }
    const std::string a = root(entry.name.from()), b = root(entry.name.to());
    if (a == b) {
      throw TransformRepositoryError(where + ": " + name + " would close a cycle");
    }
    parent[a] = b;
  }
  for (const LoadedTransform& entry : loaded) {
    SetStaticLocked(entry.name, entry.transform, entry.covariance);
  }
}

std::vector<std::string> TransformRepository::Frames() const {
  std::shared_lock lock(structure_mutex_);
  std::vector<std::string> frames;
  for (const auto& [frame, links] : links_) frames.push_back(frame);
  return frames;
}

std::vector<std::string> TransformRepository::Names() const {
  std::shared_lock lock(structure_mutex_);
  std::vector<std::string> names;
  for (const auto& [name, edge] : edges_) names.push_back(name);
  return names;
}

std::string TransformRepository::Describe() const {
  std::shared_lock lock(structure_mutex_);
  std::ostringstream out;
  for (const auto& [name, edge] : edges_) {
    out << name << ": ";
    if (!edge->live) {
      out << "static" << (edge->covariance ? ", with covariance" : "") << "\n";
      continue;
    }
    std::lock_guard edge_lock(edge->mutex);
    out << "live, validity " << Seconds(edge->validity_window_s) << ", " << edge->count << "/"
        << edge->history.size() << " samples";
    if (edge->count > 0) {
      const TimedPose& latest = edge->history[edge->newest];
      out << ", latest at " << Seconds(latest.timestamp_s) << " " << ToString(latest.status);
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace ostnav
