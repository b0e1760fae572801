#pragma once
// A wizard's connection to ostnav-server: the OpenIGTLink client that streams the tools' poses
// (for the visibility line) and carries the commands (server/commands/command_handler.h) with the
// control secret, and the capture loop every wizard shares: StartCapture, then progress and
// visibility until the capture is complete, then StopCapture.
//
//   WizardSession session(options);          // connects (throws WizardError if it cannot)
//   CommandReply stop = session.Capture("<Command Name=\"StartCapture\" Kind=\"pivot\" .../>",
//                                       terminal);

#include "igtl/transform_client.h"
#include "server/commands/command_handler.h"
#include "tools/wizards/wizard_terminal.h"

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace ostnav::wizards {

// Something that stops the wizard with exit code 1: no server, a refused command, a timeout.
class WizardError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct WizardOptions {
  std::string host = "127.0.0.1";
  int port = 18944;
  std::string secret;                   // the control secret (from --secret-file)
  std::string tool = "Stylus";          // the tool's marker frame
  std::string reference = "Reference";  // the patient reference frame
  std::optional<int> poses;             // poses (or landmarks, points) to capture
  double capture_timeout_s = 300;       // a capture not complete by then is stopped
  double command_timeout_s = 10;        // for each command's reply
};

class WizardSession {
 public:
  // Connects (waits at most 5 s). Throws WizardError naming the address.
  explicit WizardSession(WizardOptions options);

  const WizardOptions& options() const { return options_; }

  // Waits (at most timeout_s) until the server has streamed a first transform, so the first
  // visibility line is about the tools, not about a stream not yet started.
  void WaitForStream(double timeout_s) const;

  // The streamed transform `name` once more than `after_count` have arrived under it (at most
  // timeout_s; nullopt then): for wizards that follow every pose (ostnav-verify --live).
  std::optional<igtl::LatestTransform> WaitForTransform(const std::string& name,
                                                        std::uint64_t after_count,
                                                        double timeout_s) const;

  // The scenario time the stream has reached: the latest measurement time of any transform
  // streamed (its OpenIGTLink timestamp, Unix s) less `zero_unix_s`, the Unix time of the
  // scenario's time 0. nullopt before the first transform.
  std::optional<double> StreamTimeSince(double zero_unix_s) const;
  // Waits until the stream has reached scenario time `at_s` (StreamTimeSince(zero_unix_s)), so a
  // scripted session's wizard starts its capture when the data says the phase has begun, however
  // late or early this program started; shows where the stream is meanwhile, and says so when it
  // was already more than a second past `at_s`. Throws WizardError when the stream does not get
  // there within 10 s of when it should.
  void WaitForScenarioTime(double zero_unix_s, double at_s, WizardTerminal& terminal) const;

  // Sends the command XML with the secret; returns the reply (false ones too). Throws
  // WizardError when no reply comes in time or the reply is not a command reply.
  server::CommandReply Send(const std::string& xml);
  // The same, but a false reply throws WizardError with the server's message.
  server::CommandReply SendOk(const std::string& xml);

  // "Stylus OK   Reference MISSING": each frame's latest streamed pose (<Frame>ToTracker, or
  // any <Frame>To... the server streams), MISSING when none arrived in the last 0.5 s.
  std::string Visibility(const std::vector<std::string>& frames) const;

  // Starts the capture (`start_xml`, a StartCapture), shows progress and visibility until it is
  // complete or the timeout, then stops it and returns StopCapture's reply (which may be false:
  // a refused capture). `on_progress` sees every progress reply (the points wizard names the
  // next fiducial from it). Throws WizardError if the capture cannot start.
  server::CommandReply Capture(
      const std::string& start_xml, WizardTerminal& terminal, const std::string& what,
      const std::function<void(const server::CommandReply&)>& on_progress = nullptr);

 private:
  WizardOptions options_;
  igtl::TransformClient client_;
  std::uint32_t next_id_ = 1;
};

// "host:port" -> host and port. Throws WizardError for anything else.
void ParseServerAddress(const std::string& text, std::string* host, int* port);
// The first line of the file, trimmed. Throws WizardError if it cannot be read or is empty.
std::string ReadSecretFile(const std::string& path);

// Reply fields as numbers and points ("x y z" and "x y z;x y z"). Throw WizardError naming the
// field.
double NumberField(const server::CommandReply& reply, const std::string& key);
std::vector<double> NumberListField(const server::CommandReply& reply, const std::string& key);
std::vector<Eigen::Vector3d> PointListField(const server::CommandReply& reply,
                                            const std::string& key);

// A number with `digits` decimals, for the wizards' tables.
std::string Fixed(double value, int digits = 3);

}  // namespace ostnav::wizards
