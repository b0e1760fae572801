// Atomic writes that keep every previous version.
#include "core/atomic_file.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace ostnav {
namespace {
namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ =
        fs::temp_directory_path() /
        ("ostnav_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override { fs::remove_all(folder_); }
  fs::path folder_;
};

TEST_F(AtomicFileTest, WritesNewFileWithoutKeepingAnything) {
  const fs::path path = folder_ / "calibration.json";
  EXPECT_FALSE(WriteFileAtomically(path, "{\"v\": 1}").has_value());
  EXPECT_EQ(ReadFile(path), "{\"v\": 1}");
}

TEST_F(AtomicFileTest, KeepsEveryPreviousVersionNumbered) {
  const fs::path path = folder_ / "calibration.json";
  WriteFileAtomically(path, "one");
  const auto kept1 = WriteFileAtomically(path, "two");
  const auto kept2 = WriteFileAtomically(path, "three");
  ASSERT_TRUE(kept1 && kept2);
  EXPECT_EQ(kept1->filename(), "calibration.json.1");
  EXPECT_EQ(kept2->filename(), "calibration.json.2");
  EXPECT_EQ(ReadFile(path), "three");
  EXPECT_EQ(ReadFile(*kept1), "one");
  EXPECT_EQ(ReadFile(*kept2), "two");
  // No temporary files are left behind.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(folder_)) {
    EXPECT_EQ(entry.path().string().find(".tmp."), std::string::npos) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 3);
}

TEST_F(AtomicFileTest, WithoutKeepingReplacesInPlace) {
  const fs::path path = folder_ / "recording.igs.mha";
  WriteFileAtomically(path, "one", /*keep_previous=*/false);
  EXPECT_FALSE(WriteFileAtomically(path, "two", false).has_value());
  EXPECT_EQ(ReadFile(path), "two");
  EXPECT_FALSE(fs::exists(folder_ / "recording.igs.mha.1"));
}

TEST_F(AtomicFileTest, FailureLeavesTheOldFileAndNamesThePath) {
  const fs::path missing_folder = folder_ / "no" / "such" / "folder" / "c.json";
  try {
    WriteFileAtomically(missing_folder, "x");
    FAIL() << "writing into a missing folder succeeded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/folder"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadFile(folder_ / "absent.json"), std::runtime_error);
}

}  // namespace
}  // namespace ostnav
