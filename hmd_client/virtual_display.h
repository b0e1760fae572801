#pragma once
// A virtual X display (Xvfb) for headless rendering: tests and `ostnav-hmd --offscreen` on a
// machine without a display render through the same GLFW + OpenGL path under Xvfb and Mesa.
//
//   auto display = VirtualDisplay::StartIfNoDisplay();  // nullptr when DISPLAY is already set
//
// Xvfb picks a free display number itself (-displayfd) and reports it on a pipe; every wait is
// bounded. The destructor stops the server and restores the previous DISPLAY.

#include <memory>
#include <stdexcept>
#include <string>

namespace ostnav::hmd {

class VirtualDisplayError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class VirtualDisplay {
 public:
  // Starts Xvfb with one screen of width x height x 24 and sets DISPLAY to it. Throws
  // VirtualDisplayError if Xvfb is not installed, does not start, or does not report its display
  // within timeout_s.
  static std::unique_ptr<VirtualDisplay> Start(int width = 2560, int height = 1440,
                                               double timeout_s = 10.0);
  // Start() only when DISPLAY is unset or empty; nullptr otherwise.
  static std::unique_ptr<VirtualDisplay> StartIfNoDisplay(int width = 2560, int height = 1440);

  ~VirtualDisplay();
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

  const std::string& display() const { return display_; }  // ":N"

 private:
  VirtualDisplay(int pid, std::string display) : pid_(pid), display_(std::move(display)) {}
  int pid_;
  std::string display_;
};

}  // namespace ostnav::hmd
