#include "sim/camera_stream.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/tcp.h"
#include "igtl/image_message.h"
#include "sim/camera/board_renderer.h"
#include "sim/camera/sensor_noise.h"
#include "sim/camera/tag_renderer.h"
#include "sim/camera_scene.h"

#include <sys/socket.h>

#include <ctime>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>

namespace ostnav::sim {

namespace {

// CPU seconds used by the calling thread (a render's cost, apart from waiting for a core).
double ThreadCpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + t.tv_nsec * 1e-9;
}

constexpr double kAcceptPollS = 0.1;
constexpr double kMaxSleepS = 0.05;  // sleeps are cut so Stop() is prompt
constexpr double kTruthFlushS = 1.0;
}  // namespace

struct CameraStream::Listener {
  explicit Listener(int port, const std::string& host) : tcp(port, host) {}
  TcpListener tcp;
};

struct CameraStream::Truth {
  explicit Truth(const std::filesystem::path& path) : writer(path, Sequence{}) {}
  std::mutex mutex;
  SequenceWriter writer;
  double last_flush_s = 0;
};

// One connected client: its socket and a sender thread writing the latest frame handed to it.
struct CameraStream::Client {
  std::unique_ptr<FdStream> stream;
  std::mutex mutex;
  std::condition_variable wake;
  std::shared_ptr<const std::vector<std::uint8_t>> pending;  // latest frame not yet written
  bool closing = false;
  std::atomic<bool> gone{false};
  std::thread thread;

  void Send() {
    try {
      while (true) {
        std::shared_ptr<const std::vector<std::uint8_t>> frame;
        {
          std::unique_lock<std::mutex> lock(mutex);
          wake.wait(lock, [&] { return closing || pending; });
          if (closing) return;
          frame = std::move(pending);
          pending.reset();
        }
        stream->Write(
            std::string_view(reinterpret_cast<const char*>(frame->data()), frame->size()));
      }
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex);
      if (!closing) {  // a write cut short by Close() is the stream stopping, not the client
        OSTNAV_LOG_INFO("camera stream: client " << stream->Describe() << " dropped: " << e.what());
      }
    }
    gone = true;
  }

  void Close() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      closing = true;
    }
    wake.notify_all();
    ::shutdown(stream->fd(), SHUT_RDWR);  // unblocks a write to a client that stopped reading
    if (thread.joinable()) thread.join();
  }
};

CameraStream::CameraStream(std::shared_ptr<const Scenario> scenario, std::size_t camera,
                           double start_process_s, CameraStreamOptions options)
    : scenario_(std::move(scenario)),
      camera_(camera),
      start_process_s_(start_process_s),
      options_(std::move(options)) {
  const ScenarioCamera& c = scenario_->cameras.at(camera_);
  std::signal(SIGPIPE, SIG_IGN);
  listener_ =
      std::make_unique<Listener>(options_.port < 0 ? c.igtl_port : options_.port, options_.host);
  if (options_.truth_path) truth_ = std::make_unique<Truth>(*options_.truth_path);
  OSTNAV_LOG_INFO("ostnav-sim camera " << c.name << ": " << c.intrinsics.width << "x"
                                       << c.intrinsics.height << " at " << c.rate_hz
                                       << " Hz, OpenIGTLink IMAGE on " << address());
  accept_thread_ = std::thread([this] { AcceptLoop(); });
  render_thread_ = std::thread([this] { RenderLoop(); });
}

CameraStream::~CameraStream() {
  Stop();
}

void CameraStream::Stop() {
  stop_ = true;
  if (render_thread_.joinable()) render_thread_.join();
  if (accept_thread_.joinable()) accept_thread_.join();
  std::vector<std::unique_ptr<Client>> clients;
  {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    clients.swap(clients_);
  }
  for (auto& client : clients) client->Close();
  if (truth_) {
    std::lock_guard<std::mutex> lock(truth_->mutex);
    truth_->writer.Flush();
  }
}

const std::string& CameraStream::name() const {
  return scenario_->cameras.at(camera_).name;
}

int CameraStream::port() const {
  return listener_->tcp.port();
}

std::string CameraStream::address() const {
  return listener_->tcp.address() + ":" + std::to_string(listener_->tcp.port());
}

int CameraStream::clients_connected() const {
  std::lock_guard<std::mutex> lock(clients_mutex_);
  return static_cast<int>(std::count_if(clients_.begin(), clients_.end(),
                                        [](const auto& client) { return !client->gone; }));
}

double CameraStream::mean_render_ms() const {
  const std::int64_t n = rendered_;
  return n > 0 ? render_ms_total_ / static_cast<double>(n) : 0.0;
}

double CameraStream::mean_render_cpu_ms() const {
  const std::int64_t n = rendered_;
  return n > 0 ? render_cpu_ms_total_ / static_cast<double>(n) : 0.0;
}

void CameraStream::AcceptLoop() {
  while (!stop_) {
    std::unique_ptr<FdStream> stream;
    try {
      stream = listener_->tcp.Accept(kAcceptPollS);
    } catch (const std::exception& e) {
      OSTNAV_LOG_INFO("camera " << name() << ": accept failed: " << e.what());
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      continue;
    }
    if (!stream) continue;
    auto client = std::make_unique<Client>();
    client->stream = std::move(stream);
    Client* raw = client.get();
    client->thread = std::thread([raw] { raw->Send(); });
    ++accepted_;
    std::lock_guard<std::mutex> lock(clients_mutex_);
    clients_.push_back(std::move(client));
  }
}

void CameraStream::Distribute(std::shared_ptr<const std::vector<std::uint8_t>> encoded) {
  std::vector<std::unique_ptr<Client>> gone;
  {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    for (auto it = clients_.begin(); it != clients_.end();) {
      if ((*it)->gone) {
        gone.push_back(std::move(*it));
        it = clients_.erase(it);
        continue;
      }
      {
        std::lock_guard<std::mutex> client_lock((*it)->mutex);
        (*it)->pending = encoded;  // replaces a frame the client has not taken yet
      }
      (*it)->wake.notify_one();
      ++it;
    }
  }
  for (auto& client : gone) {
    client->Close();  // its thread has ended: a quick join
    ++dropped_;
  }
}

void CameraStream::RenderLoop() {
  const ScenarioCamera& camera = scenario_->cameras[camera_];
  try {
    TagRenderer renderer(camera.intrinsics, ScenarioTagFamily(*scenario_));
    // A scenario with a calibration board shows the board instead of tags (sim/scenario.h).
    std::optional<BoardRenderer> board_renderer;
    std::size_t board_points = 0;
    if (!scenario_->boards.empty()) {
      board_renderer.emplace(camera.intrinsics, scenario_->boards.front().board);
      board_points = calibration::BoardPoints(scenario_->boards.front().board).size();
    }
    std::int64_t k = CameraFrameAtOrAfter(camera, NowSeconds() - start_process_s_);
    while (!stop_) {
      const double t = CameraFrameTime(camera, k);
      const double exposure_process_s = start_process_s_ + t;
      const double wait_s = exposure_process_s - NowSeconds();
      if (wait_s > 0) {
        std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait_s, kMaxSleepS)));
        continue;
      }
      const double began_s = NowSeconds();
      const double began_cpu_s = ThreadCpuSeconds();
      // The sensor noise is added by the fast generator (sim/camera/sensor_noise.h).
      RenderOptions render_options =
          CameraRenderOptions(*scenario_, camera_, t, k, options_.supersampling);
      const double noise_grey = render_options.noise_sigma_grey;
      render_options.noise_sigma_grey = 0;
      RenderedFrame frame;
      std::size_t board_points_in_view = 0;
      if (board_renderer) {
        RenderedBoard board =
            board_renderer->Render(BoardToCamera(*scenario_, camera_, 0, t), render_options);
        frame.image = std::move(board.image);
        board_points_in_view = board.point_ids.size();
      } else {
        frame = renderer.Render(TagBodiesInCamera(*scenario_, camera_, t), render_options);
      }
      AddSensorNoise(frame.image, noise_grey, render_options.seed);
      const double exposure_unix_s = UnixSecondsFromProcessSeconds(exposure_process_s);
      igtl::GreyImage image;
      image.width = frame.image.width;
      image.height = frame.image.height;
      image.pixels = std::move(frame.image.pixels);
      auto encoded = std::make_shared<const std::vector<std::uint8_t>>(igtl::Encode(
          igtl::MakeImageMessage(camera.name, image, ToIgtlTimestamp(exposure_unix_s))));
      Distribute(std::move(encoded));
      render_ms_total_ = render_ms_total_ + (NowSeconds() - began_s) * 1000.0;
      render_cpu_ms_total_ = render_cpu_ms_total_ + (ThreadCpuSeconds() - began_cpu_s) * 1000.0;
      ++rendered_;
      if (truth_) {
        std::lock_guard<std::mutex> lock(truth_->mutex);
        SequenceFrame truth = CameraTruthFrame(*scenario_, camera_, k, t, exposure_unix_s, frame);
        AddBoardTruth(*scenario_, camera_, t, board_points_in_view, board_points, truth);
        truth_->writer.Append(std::move(truth));
        if (t - truth_->last_flush_s >= kTruthFlushS) {
          truth_->writer.Flush();
          truth_->last_flush_s = t;
        }
      }
      // The next frame whose instant has not passed yet; those passed while rendering are lost.
      const std::int64_t next =
          std::max(k + 1, CameraFrameAtOrAfter(camera, NowSeconds() - start_process_s_));
      skipped_ += next - (k + 1);
      k = next;
    }
  } catch (const std::exception& e) {
    OSTNAV_LOG_ERROR("camera " << camera.name << ": rendering stopped: " << e.what());
  }
}

}  // namespace ostnav::sim
