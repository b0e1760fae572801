#pragma once
// Streams one scenario camera over OpenIGTLink, as a networked camera would: a listener on
// HOST:PORT (127.0.0.1 and the camera's igtl_port by default) and, at the camera's rate, an IMAGE
// message (8-bit grey, DEVICE_NAME = the camera's name, header timestamp = the exposure instant
// in Unix time) to every connected client.
//
//   NdiServer ndi(scenario, ndi_options);
//   CameraStream camera(scenario, 0, ndi.StartSeconds(), {});   // the NDI's scenario clock
//
// Frame k is exposed at scenario time k / rate_hz on the same clock as the simulated tracker
// (scenario time 0 = start_process_s on the process clock, core/clock.h), so the cameras and the
// tracker see the same motion at the same instants. It is rendered when that instant has come
// (its own thread), so it arrives a render time later, as from a real camera. When a render
// takes longer than a frame period the missed frames are skipped (counted), never sent late
// with a wrong time.
//
// Each client has its own sender thread and holds at most one frame waiting: a slow client gets
// the latest frame and misses the ones in between; a client that goes away is dropped and the
// stream goes on. The ground truth of every rendered frame (sim/camera_scene.h) is written to
// truth_path when given (flushed each second and at the end).
//
// Creating a CameraStream makes the process ignore SIGPIPE (a vanished client is an error of its
// write, not the end of the program), as igtl::Connection does.

#include "sim/scenario.h"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::sim {

// 2x2 samples per pixel: a 1280x720 frame costs about 12 ms of CPU (render, noise, encoding;
// 19 ms with 4x4), so two cameras at 15 Hz take about a third of one core, leaving the server
// the rest (bench/sim_camera_bench.cc, BM_StreamFrame).
inline constexpr int kDefaultCameraSupersampling = 2;

struct CameraStreamOptions {
  std::string host = "127.0.0.1";
  int port = -1;  // -1: the camera's igtl_port; 0 picks a free port (see port())
  std::optional<std::filesystem::path> truth_path;  // camera ground truth .igs.mha
  int supersampling = kDefaultCameraSupersampling;  // samples per pixel per axis
};

class CameraStream {
 public:
  // Opens the listener and starts the threads. Throws IoError if the port cannot be bound,
  // std::out_of_range for a camera index the scenario does not have.
  CameraStream(std::shared_ptr<const Scenario> scenario, std::size_t camera, double start_process_s,
               CameraStreamOptions options = {});
  ~CameraStream();  // Stop()
  CameraStream(const CameraStream&) = delete;
  CameraStream& operator=(const CameraStream&) = delete;

  // Stops rendering, closes every client and the listener, flushes the ground truth.
  void Stop();

  const std::string& name() const;
  int port() const;             // the port actually bound
  std::string address() const;  // "127.0.0.1:18950"

  // Counters (thread-safe).
  std::int64_t frames_rendered() const { return rendered_; }
  std::int64_t frames_skipped() const { return skipped_; }  // their instant passed mid-render
  int clients_accepted() const { return accepted_; }
  int clients_dropped() const { return dropped_; }
  int clients_connected() const;
  double mean_render_ms() const;      // render + encode, wall time, over every frame so far
  double mean_render_cpu_ms() const;  // the same in CPU time of the render thread

 private:
  struct Client;
  struct Truth;
  void RenderLoop();
  void AcceptLoop();
  void Distribute(std::shared_ptr<const std::vector<std::uint8_t>> encoded);

  std::shared_ptr<const Scenario> scenario_;
  std::size_t camera_;
  double start_process_s_;
  CameraStreamOptions options_;
  struct Listener;
  std::unique_ptr<Listener> listener_;
  std::unique_ptr<Truth> truth_;
  mutable std::mutex clients_mutex_;
  std::vector<std::unique_ptr<Client>> clients_;
  std::atomic<bool> stop_{false};
  std::atomic<std::int64_t> rendered_{0};
  std::atomic<std::int64_t> skipped_{0};
  std::atomic<int> accepted_{0};
  std::atomic<int> dropped_{0};
  std::atomic<double> render_ms_total_{0};
  std::atomic<double> render_cpu_ms_total_{0};
  std::thread render_thread_;
  std::thread accept_thread_;
};

}  // namespace ostnav::sim
