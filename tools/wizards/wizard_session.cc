#include "tools/wizards/wizard_session.h"

#include "core/clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <thread>

namespace ostnav::wizards {
namespace {

// A streamed pose older than this is shown MISSING (a few frames at any tracker's rate).
constexpr double kVisibilityMaxAgeS = 0.5;
constexpr double kProgressPollS = 0.2;

std::vector<Eigen::Vector3d> ParsePoints(const std::string& key, const std::string& text) {
  std::vector<Eigen::Vector3d> points;
  std::stringstream all(text);
  for (std::string item; std::getline(all, item, ';');) {
    std::istringstream numbers(item);
    Eigen::Vector3d point;
    if (!(numbers >> point.x() >> point.y() >> point.z()) || !point.allFinite()) {
      throw WizardError(Cat("the server's ", key, " is not a list of points: '", text, "'"));
    }
    points.push_back(point);
  }
  return points;
}

}  // namespace

void ParseServerAddress(const std::string& text, std::string* host, int* port) {
  const std::size_t colon = text.rfind(':');
  bool ok = colon != std::string::npos && colon > 0 && colon + 1 < text.size();
  if (ok) {
    try {
      std::size_t used = 0;
      *port = std::stoi(text.substr(colon + 1), &used);
      ok = used == text.size() - colon - 1 && *port > 0 && *port <= 65535;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  if (!ok) throw WizardError(Cat("--server wants HOST:PORT (127.0.0.1:18944), not '", text, "'"));
  *host = text.substr(0, colon);
}

std::string ReadSecretFile(const std::string& path) {
  std::ifstream file(path);
  std::string line;
  if (!file || !std::getline(file, line)) {
    throw WizardError(Cat("--secret-file ", path, ": cannot be read"));
  }
  const std::size_t first = line.find_first_not_of(" \t\r");
  const std::size_t last = line.find_last_not_of(" \t\r");
  if (first == std::string::npos)
    throw WizardError(Cat("--secret-file ", path, ": the first line is empty"));
  return line.substr(first, last - first + 1);
}

double NumberField(const server::CommandReply& reply, const std::string& key) {
  const std::vector<double> values = NumberListField(reply, key);
  if (values.size() != 1) {
    throw WizardError(Cat("the server's ", key, " is not one number: '", reply.Field(key), "'"));
  }
  return values.front();
}

std::vector<double> NumberListField(const server::CommandReply& reply, const std::string& key) {
  const auto found = reply.fields.find(key);
  if (found == reply.fields.end()) throw WizardError(Cat("the server's reply has no ", key));
  std::istringstream numbers(found->second);
  std::vector<double> values;
  for (double value; numbers >> value;) values.push_back(value);
  if (!numbers.eof() ||
      !std::all_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); })) {
    throw WizardError(
        Cat("the server's ", key, " is not a list of numbers: '", found->second, "'"));
  }
  return values;
}

std::vector<Eigen::Vector3d> PointListField(const server::CommandReply& reply,
                                            const std::string& key) {
  const auto found = reply.fields.find(key);
  if (found == reply.fields.end()) throw WizardError(Cat("the server's reply has no ", key));
  return ParsePoints(key, found->second);
}

std::string Fixed(double value, int digits) {
  std::ostringstream text;
  text << std::fixed << std::setprecision(digits) << value;
  return text.str();
}

WizardSession::WizardSession(WizardOptions options)
    : options_(std::move(options)),
      client_(igtl::TransformClientOptions{options_.host, options_.port}) {
  if (!client_.WaitConnected(5.0)) {
    client_.Stop();
    throw WizardError(Cat("cannot connect to ostnav-server at ", options_.host, ":",
                          std::to_string(options_.port)));
  }
}

void WizardSession::WaitForStream(double timeout_s) const {
  const double until_s = NowSeconds() + timeout_s;
  while (client_.Names().empty() && NowSeconds() < until_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::optional<igtl::LatestTransform> WizardSession::WaitForTransform(const std::string& name,
                                                                     std::uint64_t after_count,
                                                                     double timeout_s) const {
  return client_.WaitForTransform(name, after_count, timeout_s);
}

std::optional<double> WizardSession::StreamTimeSince(double zero_unix_s) const {
  std::optional<double> latest_unix_s;
  for (const std::string& name : client_.Names()) {
    if (const auto latest = client_.Latest(name)) {
      const double unix_s = FromIgtlTimestamp(latest->transform.timestamp);
      if (!latest_unix_s || unix_s > *latest_unix_s) latest_unix_s = unix_s;
    }
  }
  if (!latest_unix_s) return std::nullopt;
  return *latest_unix_s - zero_unix_s;
}

void WizardSession::WaitForScenarioTime(double zero_unix_s, double at_s,
                                        WizardTerminal& terminal) const {
  // When the stream should get there by this machine's clock, and a margin for a slow server.
  constexpr double kMarginS = 10;
  const double now_unix_s = UnixSecondsFromProcessSeconds(NowSeconds());
  const double give_up_s = NowSeconds() + std::max(0.0, zero_unix_s + at_s - now_unix_s) + kMarginS;
  std::optional<double> stream_s = StreamTimeSince(zero_unix_s);
  if (stream_s && *stream_s > at_s + 1) {
    terminal.Say(Cat("(the stream is at scenario time ", Fixed(*stream_s, 2), " s, ",
                     Fixed(*stream_s - at_s, 2), " s past this step's start at ", Fixed(at_s, 2),
                     " s)"));
    return;
  }
  while (!stream_s || *stream_s < at_s) {
    if (NowSeconds() > give_up_s) {
      throw WizardError(
          Cat("the stream did not reach scenario time ", Fixed(at_s, 2), " s (it is at ",
              stream_s ? Cat(Fixed(*stream_s, 2), " s") : std::string("nothing yet"), ")"));
    }
    terminal.Status(Cat("waiting for scenario time ", Fixed(at_s, 2), " s: the stream is at ",
                        stream_s ? Cat(Fixed(*stream_s, 2), " s") : std::string("nothing yet")));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    stream_s = StreamTimeSince(zero_unix_s);
  }
  terminal.Status(Cat("scenario time ", Fixed(*stream_s, 2), " s: starting"), true);
  terminal.EndStatus();
}

server::CommandReply WizardSession::Send(const std::string& xml) {
  igtl::Command command;
  command.id = next_id_++;
  command.name = Cat("CMD_", std::to_string(command.id));
  command.text = xml;
  igtl::Metadata metadata;
  metadata.Set(server::kControlSecretKey, options_.secret);
  const std::optional<igtl::Command> reply =
      client_.SendCommand(command, options_.command_timeout_s, metadata);
  if (!reply) {
    throw WizardError(Cat("no reply from ostnav-server within ",
                          Fixed(options_.command_timeout_s, 0), " s to ", xml));
  }
  try {
    return server::ParseCommandReply(reply->text);
  } catch (const std::invalid_argument& error) {
    throw WizardError(Cat("the server's reply: ", error.what()));
  }
}

server::CommandReply WizardSession::SendOk(const std::string& xml) {
  server::CommandReply reply = Send(xml);
  if (!reply.result)
    throw WizardError(Cat("ostnav-server refused ", reply.name, ": ", reply.message));
  return reply;
}

std::string WizardSession::Visibility(const std::vector<std::string>& frames) const {
  const std::vector<std::string> names = client_.Names();
  const double now_s = NowSeconds();
  std::string line;
  for (const std::string& frame : frames) {
    // <Frame>ToTracker when streamed (the tool's own visibility), else any <Frame>To...
    std::optional<std::string> name;
    const std::string to_tracker = Cat(frame, "ToTracker");
    for (const std::string& candidate : names) {
      if (candidate == to_tracker) name = candidate;
    }
    for (const std::string& candidate : names) {
      if (!name && candidate.rfind(Cat(frame, "To"), 0) == 0) name = candidate;
    }
    PoseStatus status = PoseStatus::kMissing;
    if (name) {
      if (const auto latest = client_.Latest(*name)) {
        status = latest->StatusAt(now_s, kVisibilityMaxAgeS);
      }
    }
    if (!line.empty()) line += "  ";
    line += frame;
    line += " ";
    line += ToString(status);
  }
  return line;
}

server::CommandReply WizardSession::Capture(
    const std::string& start_xml, WizardTerminal& terminal, const std::string& what,
    const std::function<void(const server::CommandReply&)>& on_progress) {
  SendOk(start_xml);
  const double start_s = NowSeconds();
  const std::vector<std::string> frames = {options_.tool, options_.reference};
  while (true) {
    const server::CommandReply progress = SendOk(R"(<Command Name="GetCaptureProgress"/>)");
    if (on_progress) on_progress(progress);
    const int taken = static_cast<int>(NumberField(progress, "Taken"));
    const int wanted = static_cast<int>(NumberField(progress, "Wanted"));
    std::string line = Visibility(frames);
    line += "   ";
    line += what;
    line += " ";
    line += ProgressBar(taken, wanted);
    if (progress.Field("Redundant") != "0") {
      line += Cat("  (", progress.Field("Redundant"), " not new enough)");
    }
    const bool complete = progress.Field("Complete") == "true";
    terminal.Status(line, complete);
    if (complete) break;
    if (NowSeconds() - start_s > options_.capture_timeout_s) {
      terminal.Say(Cat("the capture is not complete after ", Fixed(options_.capture_timeout_s, 0),
                       " s: stopping it with what it has"));
      break;
    }
    std::this_thread::sleep_for(std::chrono::duration<double>(kProgressPollS));
  }
  terminal.EndStatus();
  return Send(R"(<Command Name="StopCapture"/>)");
}

}  // namespace ostnav::wizards
