#include "sim/ndi_server.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/tcp.h"
#include "ndi/device_error.h"
#include "ndi/reply.h"
#include "sim/ground_truth.h"
#include "sim/pty.h"

#include <chrono>

namespace ostnav::sim {

namespace {
// A line longer than this without CR is garbage: answered ERROR02 and dropped.
constexpr std::size_t kMaxLine = 1024;
constexpr double kPollS = 0.01;
constexpr double kTruthFlushS = 1.0;
}  // namespace

struct NdiServer::Transport {
  std::unique_ptr<PseudoTerminal> pty;
  std::unique_ptr<TcpListener> listener;
};

struct NdiServer::Truth {
  explicit Truth(const std::filesystem::path& path) : writer(path) {}
  GroundTruthWriter writer;
  double last_flush_s = 0;
};

NdiServer::NdiServer(Scenario scenario, const NdiServerOptions& options)
    : scenario_(std::move(scenario)), options_(options) {
  device_ = std::make_unique<NdiDevice>(scenario_);
  transport_ = std::make_unique<Transport>();
  if (options_.transport == NdiTransport::kPty) {
    transport_->pty = std::make_unique<PseudoTerminal>();
  } else {
    transport_->listener = std::make_unique<TcpListener>(options_.port, options_.host);
  }
  if (options_.truth_path) truth_ = std::make_unique<Truth>(*options_.truth_path);
  start_s_ = NowSeconds();
  OSTNAV_LOG_INFO("ostnav-sim ndi: " << scenario_.tracker.name << " with " << scenario_.tools.size()
                                     << " tools, serving on " << address());
  thread_ = std::thread([this] { Serve(); });
}

NdiServer::~NdiServer() {
  Stop();
}

void NdiServer::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  if (truth_) {
    truth_->writer.RecordUpTo(*device_, ScenarioTime());
    truth_->writer.Flush();
  }
}

std::string NdiServer::address() const {
  if (transport_->pty) return transport_->pty->slave_path();
  return transport_->listener->address() + ":" + std::to_string(transport_->listener->port());
}

int NdiServer::port() const {
  return transport_->listener ? transport_->listener->port() : 0;
}

int NdiServer::SlaveBaud() const {
  return transport_->pty ? transport_->pty->SlaveBaud() : -1;
}

double NdiServer::ScenarioTime() const {
  return NowSeconds() - start_s_;
}

CommSettings NdiServer::comm() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return device_->comm();
}

NdiMode NdiServer::mode() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return device_->mode();
}

int NdiServer::selected_volume() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return device_->selected_volume();
}

int NdiServer::volumes_selected() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return device_->volumes_selected();
}

bool NdiServer::InClosedInterval(double t) const {
  return scenario_.faults.close && scenario_.faults.close->Contains(t);
}

void NdiServer::RecordTruth(double t) {
  if (!truth_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  truth_->writer.RecordUpTo(*device_, t);
  if (t - truth_->last_flush_s >= kTruthFlushS) {
    truth_->writer.Flush();
    truth_->last_flush_s = t;
  }
}

void NdiServer::Serve() {
  try {
    if (transport_->pty) {
      ServeClient(transport_->pty->master());
      return;
    }
    while (!stop_) {
      RecordTruth(ScenarioTime());
      std::unique_ptr<FdStream> client = transport_->listener->Accept(0.05);
      if (!client) continue;
      if (InClosedInterval(ScenarioTime())) continue;  // the device is away: drop at once
      ++clients_;
      OSTNAV_LOG_INFO("ostnav-sim ndi: client connected on " << address());
      ServeClient(*client);
      OSTNAV_LOG_INFO("ostnav-sim ndi: client gone at t = " << ScenarioTime() << " s");
    }
  } catch (const std::exception& e) {
    OSTNAV_LOG_ERROR("ostnav-sim ndi: server stopped: " << e.what());
  }
}

void NdiServer::ServeClient(ByteStream& stream) {
  const bool tcp = transport_->listener != nullptr;
  if (!tcp) ++clients_;
  std::string buffer;
  while (!stop_) {
    const double t = ScenarioTime();
    RecordTruth(t);
    if (scenario_.faults.stall && scenario_.faults.stall->Contains(t)) {
      if (!stalled_) OSTNAV_LOG_INFO("ostnav-sim ndi: stalling at t = " << t << " s");
      stalled_ = true;
      std::this_thread::sleep_for(std::chrono::duration<double>(kPollS));
      continue;  // read nothing: commands queue up and are answered after the stall
    }
    stalled_ = false;
    if (InClosedInterval(t)) {
      if (tcp) {
        OSTNAV_LOG_INFO("ostnav-sim ndi: closing the connection at t = " << t << " s");
        return;
      }
      std::string dropped;
      stream.Read(dropped, 4096, kPollS);  // a pulled cable: bytes go nowhere
      buffer.clear();
      continue;
    }
    std::size_t received = 0;
    try {
      received = stream.Read(buffer, 4096, kPollS);
    } catch (const IoError&) {
      return;  // the client went away
    }
    if (received == 0) continue;
    std::size_t cr;
    while ((cr = buffer.find('\r')) != std::string::npos) {
      std::string line = buffer.substr(0, cr);
      buffer.erase(0, cr + 1);
      // A LF or NUL left from a CR LF line ending or line noise is not part of a command.
      const std::size_t start = line.find_first_not_of(std::string("\n\0", 2));
      if (start == std::string::npos) continue;  // an empty line gets no reply
      line.erase(0, start);
      std::string reply;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        const int corrupted_before = device_->corrupted_replies();
        reply = device_->Handle(line, ScenarioTime());
        corrupted_ += device_->corrupted_replies() - corrupted_before;
      }
      ++commands_;
      try {
        stream.Write(reply);  // the whole reply in one write
      } catch (const IoError&) {
        return;
      }
    }
    if (buffer.size() > kMaxLine) {
      buffer.clear();
      try {
        stream.Write(ndi::FormatErrorReply(ndi::DeviceError::kCommandTooLong));
      } catch (const IoError&) {
        return;
      }
    }
  }
}

}  // namespace ostnav::sim
