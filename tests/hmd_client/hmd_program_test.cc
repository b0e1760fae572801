// ostnav-hmd as a real process: with no server it renders offscreen, shows "no connection" in
// the banner, writes the snapshot PNGs and exits cleanly after the requested frames.

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace {

int RunHmd(const std::string& arguments) {
  // Port 1 on loopback: nothing listens there, so the client cannot connect. `timeout` bounds it.
  const std::string command = std::string("timeout 120 ") + OSTNAV_BINARY_DIR + "/bin/ostnav-hmd " +
                              arguments + " > " + OSTNAV_BINARY_DIR + "/hmd_program_test.log 2>&1";
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(HmdProgramTest, WithoutAServerShowsNoConnectionAndExitsAfterTheFrames) {
  const std::filesystem::path dir = std::filesystem::path(OSTNAV_BINARY_DIR) / "hmd_program_test";
  std::filesystem::remove_all(dir);
  const std::string config = std::string(OSTNAV_SOURCE_DIR) + "/configs/demo-scene.json";
  ASSERT_EQ(
      RunHmd("--config " + config + " --port 1 --offscreen --frames 5 --snapshot " + dir.string()),
      0);
  const cv::Mat left = cv::imread((dir / "left.png").string());
  const cv::Mat right = cv::imread((dir / "right.png").string());
  const cv::Mat both = cv::imread((dir / "side_by_side.png").string());
  ASSERT_FALSE(left.empty());
  ASSERT_FALSE(right.empty());
  ASSERT_FALSE(both.empty());
  EXPECT_EQ(left.cols, 1280);
  EXPECT_EQ(left.rows, 1024);
  EXPECT_EQ(both.cols, 2560);
  // The red banner across the top of each eye.
  for (const cv::Mat* eye : {&left, &right}) {
    int red = 0;
    for (int v = 0; v < 20; ++v) {
      for (int u = 0; u < eye->cols; ++u) {
        const cv::Vec3b p = eye->at<cv::Vec3b>(v, u);
        if (p[2] > 150 && p[1] < 60 && p[0] < 60) ++red;
      }
    }
    EXPECT_GT(red, 10000);
  }
}

TEST(HmdProgramTest, BadArgumentsAndBadConfigsAreRefusedWithAReason) {
  EXPECT_EQ(RunHmd("--frames 3"), 2);  // no --config
  EXPECT_EQ(RunHmd("--config x.json --frames zero"), 2);
  EXPECT_EQ(RunHmd("--config /nonexistent/scene.json --offscreen --frames 1"), 1);
}

}  // namespace
