// The camera frame sources on real files and sockets: an MJPG .avi written with cv::VideoWriter,
// a folder of PNGs, a missing /dev/video9, and a loopback OpenIGTLink sender of IMAGE messages
// that goes away and comes back. And the camera device survives a source that never delivers.

#include "camera_test_support.h"
#include "server/devices/camera/igtl_image_source.h"
#include "server/devices/camera/image_folder_source.h"
#include "server/devices/camera/v4l2_source.h"
#include "server/devices/camera/video_file_source.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/tcp.h"
#include "igtl/connection.h"
#include "igtl/image_message.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include <unistd.h>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

class TempFolder {
 public:
  TempFolder() {
    static std::atomic<int> counter{0};
    path_ = fs::temp_directory_path() /
            ("ostnav_camera_source_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempFolder() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// A grey test frame whose mean level says which frame it is (survives JPEG compression).
cv::Mat NumberedFrame(int k, int width = 160, int height = 120) {
  cv::Mat frame(height, width, CV_8UC1, cv::Scalar(20 + 20 * k));
  cv::rectangle(frame, cv::Rect(10, 10, 30, 30), cv::Scalar(255), cv::FILLED);
  return frame;
}

double MeanWithoutSquare(const server::CameraImage& image) {
  double sum = 0;
  int n = 0;
  for (int y = 60; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x, ++n) sum += image.pixels[y * image.width + x];
  return sum / n;
}

TEST(CameraSource, AVideoFileDeliversItsFramesInOrderThenEnds) {
  TempFolder folder;
  const fs::path file = folder.path() / "clip.avi";
  {
    cv::VideoWriter writer(file.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 50,
                           cv::Size(160, 120), /*isColor=*/true);
    ASSERT_TRUE(writer.isOpened());
    for (int k = 0; k < 6; ++k) {
      cv::Mat colour;
      cv::cvtColor(NumberedFrame(k), colour, cv::COLOR_GRAY2BGR);
      writer.write(colour);
    }
  }
  server::VideoFileSource source({file, false, 30});
  EXPECT_NEAR(source.rate_hz(), 50, 0.01);  // the file's own rate
  std::vector<server::CameraImage> frames;
  for (int guard = 0; guard < 50 && !source.Finished(); ++guard)
    if (auto image = source.Next()) frames.push_back(*image);
  ASSERT_EQ(frames.size(), 6u);
  EXPECT_TRUE(source.Finished());
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(frames[k].width, 160);
    EXPECT_EQ(frames[k].height, 120);
    EXPECT_NEAR(MeanWithoutSquare(frames[k]), 20 + 20 * k, 3) << "frame " << k;
    if (k > 0) {
      EXPECT_GT(frames[k].timestamp_s, frames[k - 1].timestamp_s);
    }
  }
  EXPECT_NE(source.Status().find("ended"), std::string::npos) << source.Status();

  // Looping: the first frame follows the last.
  server::VideoFileSource looping({file, true, 30});
  std::vector<double> means;
  for (int guard = 0; guard < 50 && means.size() < 8; ++guard)
    if (auto image = looping.Next()) means.push_back(MeanWithoutSquare(*image));
  ASSERT_EQ(means.size(), 8u);
  EXPECT_NEAR(means[6], 20, 3);
  EXPECT_NEAR(means[7], 40, 3);
  EXPECT_FALSE(looping.Finished());
}

TEST(CameraSource, AFileThatIsNotAVideoIsAClearError) {
  SetLogLevel(LogLevel::kOff);
  TempFolder folder;
  const fs::path file = folder.path() / "notes.avi";
  std::ofstream(file) << "this is not a video";
  try {
    server::VideoFileSource source({file, false, 30});
    FAIL() << "accepted";
  } catch (const server::CameraSourceError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
  }
  EXPECT_THROW(server::VideoFileSource({folder.path() / "gone.avi", false, 30}),
               server::CameraSourceError);
  SetLogLevel(LogLevel::kInfo);
}

TEST(CameraSource, AnImageFolderIsReadInNameOrderSkippingWhatIsNotAnImage) {
  SetLogLevel(LogLevel::kError);
  TempFolder folder;
  // Written out of order; the names give the order.
  for (int k : {2, 0, 3, 1}) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    ASSERT_TRUE(cv::imwrite((folder.path() / name).string(), NumberedFrame(k)));
  }
  std::ofstream(folder.path() / "frame_001b.png") << "broken";  // an image name, not an image
  std::ofstream(folder.path() / "README.txt") << "not an image name";
  server::ImageFolderSource source({folder.path(), 200, false});
  EXPECT_EQ(source.files().size(), 5u);
  std::vector<double> means;
  for (int guard = 0; guard < 50 && !source.Finished(); ++guard)
    if (auto image = source.Next()) means.push_back(MeanWithoutSquare(*image));
  ASSERT_EQ(means.size(), 4u);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(means[k], 20 + 20 * k, 0.5) << "frame " << k;
  EXPECT_NE(source.Status().find("1 unreadable skipped"), std::string::npos) << source.Status();

  TempFolder empty;
  std::ofstream(empty.path() / "notes.txt") << "x";
  try {
    server::ImageFolderSource none({empty.path(), 10, false});
    FAIL() << "accepted";
  } catch (const server::CameraSourceError& e) {
    EXPECT_NE(std::string(e.what()).find("holds no image"), std::string::npos) << e.what();
  }
  SetLogLevel(LogLevel::kInfo);
}

server::ReconnectOptions FastRetries(int attempts) {
  server::ReconnectOptions options;
  options.first_delay_s = 0.01;
  options.max_delay_s = 0.02;
  options.max_attempts = attempts;
  return options;
}

TEST(CameraSource, AMissingV4l2CameraSaysWhyRetriesAndGivesUp) {
  SetLogLevel(LogLevel::kOff);
  ASSERT_FALSE(fs::exists("/dev/video9"));
  server::V4l2SourceOptions options;
  options.device = "/dev/video9";
  options.reconnect = FastRetries(3);
  server::V4l2Source source(options);
  EXPECT_FALSE(source.Next().has_value());
  EXPECT_NE(source.Status().find("cannot open /dev/video9: No such file or directory"),
            std::string::npos)
      << source.Status();
  EXPECT_NE(source.Status().find("attempt 2 of 3"), std::string::npos) << source.Status();
  for (int guard = 0; guard < 100 && !source.Finished(); ++guard)
    EXPECT_FALSE(source.Next().has_value());
  EXPECT_TRUE(source.Finished());
  EXPECT_NE(source.Status().find("gave up after 3 attempts"), std::string::npos) << source.Status();
  SetLogLevel(LogLevel::kInfo);
}

TEST(CameraSource, TheCameraDeviceSurvivesASourceThatNeverDelivers) {
  SetLogLevel(LogLevel::kOff);
  server::V4l2SourceOptions v4l2;
  v4l2.device = "/dev/video9";
  v4l2.reconnect = FastRetries(1000);
  server::CameraDeviceOptions options;
  options.name = "CamA";
  options.camera_frame = "CamA";
  options.intrinsics = camera_test::IntrinsicsOf(camera_test::TestCamera());
  TagLayout layout;
  layout.body = "Reference";
  layout.tags.push_back({3, 40, Rigid3::Identity()});
  options.bodies = {layout};
  server::CameraDevice device(options, std::make_unique<server::V4l2Source>(v4l2));
  std::atomic<int> frames{0};
  device.Start([&](const server::DeviceFrame&) { ++frames; });
  std::string health;
  for (int i = 0; i < 100; ++i) {
    health = device.Health();
    if (health.find("cannot open /dev/video9") != std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_NE(health.find("cannot open /dev/video9"), std::string::npos) << health;
  EXPECT_TRUE(device.Running());
  device.Stop();
  EXPECT_EQ(frames, 0);  // nothing was ever OK: no frames, no last word
  EXPECT_FALSE(device.Running());
  SetLogLevel(LogLevel::kInfo);
}

igtl::GreyImage GreyOf(const cv::Mat& frame) {
  igtl::GreyImage image;
  image.width = frame.cols;
  image.height = frame.rows;
  image.pixels.assign(frame.datastart, frame.dataend);
  return image;
}

// Pulls frames from the source until `count` arrived or the guard runs out.
std::vector<server::CameraImage> Pull(server::IgtlImageSource& source, std::size_t count) {
  std::vector<server::CameraImage> frames;
  for (int guard = 0; guard < 200 && frames.size() < count; ++guard)
    if (auto image = source.Next()) frames.push_back(*image);
  return frames;
}

TEST(CameraSource, IgtlImagesArriveWithTheirTimeAndTheSourceReconnects) {
  SetLogLevel(LogLevel::kOff);
  TcpListener listener(0);
  server::IgtlImageSourceOptions options;
  options.port = listener.port();
  options.device_name = "CamA";
  options.reconnect = FastRetries(200);
  server::IgtlImageSource source(options);

  // The sender: one connection, three frames for CamA with one for another camera between.
  const double sent_at = NowSeconds() - 0.05;  // exposure 50 ms before sending
  std::thread sender([&] {
    std::unique_ptr<FdStream> stream = listener.Accept(5.0);
    ASSERT_TRUE(stream);
    igtl::Connection connection(std::move(stream));
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t stamp =
          ToIgtlTimestamp(UnixSecondsFromProcessSeconds(sent_at + 0.01 * k));
      connection.Send(igtl::MakeImageMessage("CamB", GreyOf(NumberedFrame(9)), stamp));
      connection.Send(igtl::MakeImageMessage("CamA", GreyOf(NumberedFrame(k)), stamp));
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  });  // the connection closes: the sender has gone
  const std::vector<server::CameraImage> first = Pull(source, 3);
  sender.join();
  ASSERT_EQ(first.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(first[k].width, 160);
    EXPECT_NEAR(MeanWithoutSquare(first[k]), 20 + 20 * k, 1e-9) << "CamB's frames are skipped";
    // The IGTL Unix time, back on the process clock (32.32 resolution and the clock offset).
    EXPECT_NEAR(first[k].timestamp_s, sent_at + 0.01 * k, 1e-6);
  }
  EXPECT_EQ(source.connections(), 1u);

  // The sender went away: frames stop, the source says so and connects to the next sender.
  std::thread second_sender([&] {
    std::unique_ptr<FdStream> stream = listener.Accept(5.0);
    ASSERT_TRUE(stream);
    igtl::Connection connection(std::move(stream));
    for (int k = 3; k < 5; ++k) {
      // No timestamp: the arrival time stands in.
      connection.Send(igtl::MakeImageMessage("CamA", GreyOf(NumberedFrame(k))));
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  });
  const double before = NowSeconds();
  const std::vector<server::CameraImage> second = Pull(source, 2);
  second_sender.join();
  ASSERT_EQ(second.size(), 2u);
  EXPECT_EQ(source.connections(), 2u);
  EXPECT_NEAR(MeanWithoutSquare(second[0]), 80, 1e-9);
  EXPECT_GE(second[0].timestamp_s, before);
  EXPECT_LE(second[1].timestamp_s, NowSeconds());
  EXPECT_FALSE(source.Finished());
  SetLogLevel(LogLevel::kInfo);
}

TEST(CameraSource, AnIgtlSenderThatIsNotThereIsRetriedThenGivenUp) {
  SetLogLevel(LogLevel::kOff);
  int port = 0;
  {
    TcpListener probe(0);  // a port that was free a moment ago and has no listener now
    port = probe.port();
  }
  server::IgtlImageSourceOptions options;
  options.port = port;
  options.connect_timeout_s = 0.2;
  options.reconnect = FastRetries(3);
  server::IgtlImageSource source(options);
  for (int guard = 0; guard < 100 && !source.Finished(); ++guard)
    EXPECT_FALSE(source.Next().has_value());
  EXPECT_TRUE(source.Finished());
  EXPECT_NE(source.Status().find("cannot connect to the image sender"), std::string::npos)
      << source.Status();
  EXPECT_NE(source.Status().find("gave up after 3 attempts"), std::string::npos) << source.Status();
  SetLogLevel(LogLevel::kInfo);
}

}  // namespace
}  // namespace ostnav
