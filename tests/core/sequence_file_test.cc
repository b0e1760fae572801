// PLUS sequence metafiles: the four real PLUS test files read with the numbers they hold, write
// and read back bit-identically, and every kind of damage fails with a message that says where.
#include "core/sequence_file.h"

#include "core/atomic_file.h"
#include "core/logging.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <numeric>
#include <string>
#include <tuple>
#include <vector>

namespace ostnav {
namespace {

const std::vector<std::string> kRealFiles = {
    "Prostate10_tracker.igs.mha", "SyntheticTrackerBuffer20.igs.mha",
    "ReferenceToRASCalibration.igs.mha", "TransformInterpolationTest.igs.mha"};

std::string DataPath(const std::string& name) {
  return std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/" + name;
}

std::string ReadData(const std::string& name) {
  return ReadFile(DataPath(name));
}

// The message of the SequenceFileError that parsing `bytes` throws; fails the test if none.
std::string ParseError(const std::string& bytes, const std::string& source = "test.igs.mha") {
  try {
    ParseSequence(bytes, source);
  } catch (const SequenceFileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "parsing did not fail";
  return {};
}

// `text` with its first occurrence of `from` replaced; fails the test if there is none.
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << "'" << from << "' not in the test data";
  if (pos != std::string::npos) text.replace(pos, from.size(), to);
  return text;
}

// The 1-based line number of the first occurrence of `needle`.
std::size_t LineOf(const std::string& text, const std::string& needle) {
  const std::size_t pos = text.find(needle);
  EXPECT_NE(pos, std::string::npos) << needle;
  return 1 + static_cast<std::size_t>(std::count(text.begin(), text.begin() + pos, '\n'));
}

bool SameBits(double a, double b) {
  return std::memcmp(&a, &b, sizeof(double)) == 0;
}

// Compares every double bit for bit (operator== would call -0 and 0 equal) and everything else
// with ==.
void ExpectIdentical(const Sequence& a, const Sequence& b) {
  EXPECT_EQ(a.header_fields, b.header_fields);
  EXPECT_EQ(a.pixels, b.pixels);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t i = 0; i < a.frames.size(); ++i) {
    const SequenceFrame& fa = a.frames[i];
    const SequenceFrame& fb = b.frames[i];
    EXPECT_TRUE(SameBits(fa.timestamp_s, fb.timestamp_s)) << "frame " << i;
    ASSERT_EQ(fa.unfiltered_timestamp_s.has_value(), fb.unfiltered_timestamp_s.has_value());
    if (fa.unfiltered_timestamp_s) {
      EXPECT_TRUE(SameBits(*fa.unfiltered_timestamp_s, *fb.unfiltered_timestamp_s));
    }
    EXPECT_EQ(fa.frame_number, fb.frame_number) << "frame " << i;
    EXPECT_EQ(fa.fields, fb.fields) << "frame " << i;
    ASSERT_EQ(fa.transforms.size(), fb.transforms.size()) << "frame " << i;
    for (std::size_t t = 0; t < fa.transforms.size(); ++t) {
      EXPECT_EQ(fa.transforms[t].name, fb.transforms[t].name);
      EXPECT_EQ(fa.transforms[t].status, fb.transforms[t].status);
      for (int k = 0; k < 16; ++k) {
        EXPECT_TRUE(
            SameBits(fa.transforms[t].matrix(k / 4, k % 4), fb.transforms[t].matrix(k / 4, k % 4)))
            << "frame " << i << " transform " << fa.transforms[t].name << " element " << k;
      }
    }
  }
}

std::map<PoseStatus, int> StatusCounts(const Sequence& s, const std::string& name) {
  std::map<PoseStatus, int> counts;
  for (const SequenceFrame& frame : s.frames) {
    if (const SequenceTransform* t = frame.FindTransform(name)) ++counts[t->status];
  }
  return counts;
}

std::vector<std::string> TransformNames(const SequenceFrame& frame) {
  std::vector<std::string> names;
  for (const SequenceTransform& t : frame.transforms) names.push_back(t.name);
  return names;
}

// ---------------------------------------------------------------------------------------------
// The real files.

TEST(SequenceFileRead, Prostate10OldLayoutWithStatusBeforeTransform) {
  const Sequence s = ReadSequenceFile(DataPath("Prostate10_tracker.igs.mha"));
  ASSERT_EQ(s.frames.size(), 10u);
  EXPECT_EQ(StatusCounts(s, "ToolToTracker"), (std::map<PoseStatus, int>{{PoseStatus::kOk, 10}}));
  const SequenceFrame& first = s.frames[0];
  EXPECT_EQ(TransformNames(first), std::vector<std::string>{"ToolToTracker"});
  EXPECT_TRUE(first.fields.empty());
  EXPECT_EQ(first.timestamp_s, 1.0);
  EXPECT_EQ(first.unfiltered_timestamp_s, 1.0);
  EXPECT_EQ(first.frame_number, 1);
  const Eigen::Matrix4d& m0 = first.transforms[0].matrix;
  EXPECT_EQ(m0(0, 3), 229.828);
  EXPECT_EQ(m0(1, 3), -44.6484);
  EXPECT_EQ(m0(2, 3), -25.0031);
  EXPECT_EQ(m0(0, 1), -0.972904);
  const SequenceFrame& last = s.frames[9];
  EXPECT_EQ(last.timestamp_s, 5.5);
  EXPECT_EQ(last.frame_number, 10);
  EXPECT_EQ(last.transforms[0].matrix(2, 0), 0.905029);
  EXPECT_EQ(last.transforms[0].matrix(0, 3), 231.725);
  // Six significant digits: rigid within kOrthonormalityTolerance, translation kept exactly.
  const std::optional<Rigid3> pose = s.OkTransform(9, "ToolToTracker");
  ASSERT_TRUE(pose.has_value());
  EXPECT_EQ(pose->translation(), Eigen::Vector3d(231.725, -45.0949, -23.7923));
  EXPECT_NEAR(pose->linear()(2, 0), 0.905029, 1e-3);
  // DimSize (after the frame fields in this layout) and the ten dummy bytes.
  EXPECT_EQ(s.pixels.width, 1u);
  EXPECT_EQ(s.pixels.height, 1u);
  EXPECT_EQ(s.pixels.element_type, "MET_UCHAR");
  EXPECT_EQ(s.pixels.bytes, std::vector<std::uint8_t>(10, '0'));
  // Uninterpreted header fields in order, trailing blanks trimmed.
  ASSERT_EQ(s.header_fields.size(), 8u);
  EXPECT_EQ(s.header_fields[0], (SequenceField{"TransformMatrix", "1 0 0 0 1 0 0 0 1"}));
  EXPECT_EQ(s.header_fields[6],
            (SequenceField{"CustomFrameFieldNames",
                           "ToolToTrackerTransform Timestamp UnfilteredTimestamp FrameNumber "
                           "ToolToTrackerTransformStatus"}));
  EXPECT_EQ(s.header_fields[7],
            (SequenceField{"DefaultFrameTransformName", "ToolToTrackerTransform"}));
}

TEST(SequenceFileRead, SyntheticTrackerBuffer20) {
  const Sequence s = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  ASSERT_EQ(s.frames.size(), 20u);
  EXPECT_EQ(StatusCounts(s, "ToolToTracker"), (std::map<PoseStatus, int>{{PoseStatus::kOk, 20}}));
  // Frame 3: "0.36 0.48 -0.8 10  -0.8 0.6 0 20  0.48 0.64 0.6 33  0 0 0 1" (double spaces).
  const Eigen::Matrix4d& m3 = s.frames[3].transforms[0].matrix;
  EXPECT_EQ(m3(0, 0), 0.36);
  EXPECT_EQ(m3(0, 2), -0.8);
  EXPECT_EQ(m3(2, 1), 0.64);
  EXPECT_EQ(m3(2, 3), 33.0);
  EXPECT_EQ(s.frames[3].timestamp_s, 2.5);
  // An exactly rigid matrix comes back exactly.
  const std::optional<Rigid3> pose = s.OkTransform(3, "ToolToTracker");
  ASSERT_TRUE(pose.has_value());
  EXPECT_NEAR(pose->linear()(1, 0), -0.8, 1e-15);
  EXPECT_EQ(pose->translation(), Eigen::Vector3d(10, 20, 33));
  EXPECT_EQ(s.frames[19].frame_number, 20);
  EXPECT_EQ(s.frames[19].timestamp_s, 10.5);
  EXPECT_EQ(s.frames[19].transforms[0].matrix(2, 3), 31.0);
  EXPECT_EQ(s.pixels.bytes.size(), 20u);
  ASSERT_GE(s.header_fields.size(), 6u);
  EXPECT_EQ(s.header_fields[5], (SequenceField{"UltrasoundImageOrientation", "MFA"}));
}

TEST(SequenceFileRead, ReferenceToRASCalibrationHasNoPixelBytes) {
  const Sequence s = ReadSequenceFile(DataPath("ReferenceToRASCalibration.igs.mha"));
  ASSERT_EQ(s.frames.size(), 93u);
  EXPECT_EQ(TransformNames(s.frames[0]),
            (std::vector<std::string>{"ReferenceToTracker", "StylusToTracker"}));
  EXPECT_EQ(StatusCounts(s, "ReferenceToTracker"),
            (std::map<PoseStatus, int>{{PoseStatus::kOk, 93}}));
  EXPECT_EQ(StatusCounts(s, "StylusToTracker"), (std::map<PoseStatus, int>{{PoseStatus::kOk, 93}}));
  const SequenceFrame& first = s.frames[0];
  EXPECT_EQ(first.timestamp_s, 196.7208142857271);
  EXPECT_FALSE(first.unfiltered_timestamp_s.has_value());
  EXPECT_FALSE(first.frame_number.has_value());
  EXPECT_EQ(first.fields, (std::vector<SequenceField>{{"ImageStatus", "INVALID"}}));
  EXPECT_EQ(first.transforms[0].matrix(0, 0), 0.9999778358309198);
  EXPECT_EQ(first.transforms[0].matrix(1, 3), 137.86);
  const SequenceFrame& last = s.frames[92];
  EXPECT_EQ(last.timestamp_s, 202.8664000000073);
  const SequenceTransform* stylus = last.FindTransform("StylusToTracker");
  ASSERT_NE(stylus, nullptr);
  EXPECT_EQ(stylus->matrix(0, 3), 34.23);
  EXPECT_EQ(stylus->matrix(1, 3), 88.39);
  EXPECT_EQ(stylus->matrix(2, 3), -368.62);
  EXPECT_EQ(stylus->matrix(2, 2), 0.8319978508021122);
  EXPECT_EQ(s.pixels.width, 0u);
  EXPECT_EQ(s.pixels.height, 0u);
  EXPECT_TRUE(s.pixels.bytes.empty());
}

TEST(SequenceFileRead, TransformInterpolationTestCompressedWithMissingStatusAndFreeText) {
  std::vector<std::string> warnings;
  Sequence s;
  {
    ScopedLogObserver observer([&](LogLevel level, std::string_view message) {
      if (level == LogLevel::kWarning) warnings.emplace_back(message);
    });
    s = ReadSequenceFile(DataPath("TransformInterpolationTest.igs.mha"));
  }
  ASSERT_EQ(s.frames.size(), 500u);
  EXPECT_EQ(TransformNames(s.frames[0]),
            (std::vector<std::string>{"ProbeToTracker", "ReferenceToTracker"}));
  // One INVALID probe frame (frame 7); the reference has no status field at all: INVALID.
  EXPECT_EQ(StatusCounts(s, "ProbeToTracker"),
            (std::map<PoseStatus, int>{{PoseStatus::kOk, 499}, {PoseStatus::kInvalid, 1}}));
  EXPECT_EQ(s.frames[7].FindTransform("ProbeToTracker")->status, PoseStatus::kInvalid);
  EXPECT_EQ(StatusCounts(s, "ReferenceToTracker"),
            (std::map<PoseStatus, int>{{PoseStatus::kInvalid, 500}}));
  ASSERT_EQ(warnings.size(), 1u);  // once per file, not once per frame
  EXPECT_NE(warnings[0].find("ReferenceToTrackerTransform"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("500 frames"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("INVALID"), std::string::npos) << warnings[0];
  EXPECT_FALSE(s.OkTransform(0, "ReferenceToTracker").has_value());
  EXPECT_FALSE(s.OkTransform(7, "ProbeToTracker").has_value());
  EXPECT_TRUE(s.OkTransform(8, "ProbeToTracker").has_value());

  // `Stylus` holds 16 numbers but is not named ...Transform: free text, kept verbatim.
  EXPECT_EQ(s.frames[0].FindTransform("Stylus"), nullptr);
  EXPECT_EQ(s.frames[0].fields,
            (std::vector<SequenceField>{{"Stylus", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"},
                                        {"ImageStatus", "OK"}}));
  EXPECT_EQ(s.frames[1].fields[0].value,
            "-0.0809767 -0.986159 0.144685 108.61 0.99572 -0.07355 0.0559703 394.414 -0.0445541 "
            "0.148598 0.987894 1507.33 0 0 0 1");

  const SequenceFrame& f3 = s.frames[3];
  EXPECT_EQ(f3.frame_number, 9);
  EXPECT_EQ(f3.FindTransform("ProbeToTracker")->matrix(0, 3), -300.32);
  EXPECT_EQ(f3.FindTransform("ProbeToTracker")->matrix(2, 3), -1481.12);
  const SequenceFrame& last = s.frames[499];
  EXPECT_EQ(last.frame_number, 1010);
  EXPECT_EQ(last.timestamp_s, 1898175.172497);
  EXPECT_EQ(last.unfiltered_timestamp_s, 1898175.17);
  const Eigen::Matrix4d& probe = last.FindTransform("ProbeToTracker")->matrix;
  EXPECT_EQ(probe(0, 3), -300.179);
  EXPECT_EQ(probe(1, 3), -89.572);
  EXPECT_EQ(probe(2, 3), -1479.51);
  EXPECT_EQ(probe(1, 2), 0.0822532);
  EXPECT_EQ(s.frames[0].timestamp_s, 1898165.1);

  // The zlib block (321 bytes) inflates to one byte per frame; values from Python's zlib.
  ASSERT_EQ(s.pixels.bytes.size(), 500u);
  EXPECT_EQ(std::vector<std::uint8_t>(s.pixels.bytes.begin(), s.pixels.bytes.begin() + 8),
            (std::vector<std::uint8_t>{112, 168, 0, 232, 0, 48, 216, 96}));
  EXPECT_EQ(std::accumulate(s.pixels.bytes.begin(), s.pixels.bytes.end(), 0), 63720);
}

TEST(SequenceFileRead, NonRigidOkMatrixIsAnErrorNamingFrameAndField) {
  Sequence s = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  s.frames[2].transforms[0].matrix(0, 0) = 1.05;  // a 5 % scale error
  try {
    s.OkTransform(2, "ToolToTracker");
    FAIL() << "a non-rigid OK matrix was accepted";
  } catch (const SequenceFileError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("frame 2"), std::string::npos) << message;
    EXPECT_NE(message.find("Seq_Frame0002_ToolToTrackerTransform"), std::string::npos) << message;
    EXPECT_NE(message.find("not orthonormal"), std::string::npos) << message;
  }
  // The same garbage under a status that is not OK is simply not a pose.
  s.frames[2].transforms[0].status = PoseStatus::kMissing;
  EXPECT_FALSE(s.OkTransform(2, "ToolToTracker").has_value());
  EXPECT_FALSE(s.OkTransform(2, "NoSuchToTracker").has_value());
  EXPECT_THROW(s.OkTransform(20, "ToolToTracker"), std::out_of_range);
}

// ---------------------------------------------------------------------------------------------
// Writing.

class SequenceFileRoundTrip : public testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(SequenceFileRoundTrip, RewriteReadsBackIdenticallyAndRewritesByteIdentically) {
  const auto& [name, compress] = GetParam();
  const Sequence original = ParseSequence(ReadData(name), name);
  const std::string written = FormatSequence(original, {compress});
  const Sequence reread = ParseSequence(written, "rewritten " + name);
  ExpectIdentical(original, reread);
  EXPECT_EQ(FormatSequence(reread, {compress}), written);
  // The layout PLUS writes: ObjectType first, padded DimSize, ElementDataFile last.
  EXPECT_EQ(written.rfind("ObjectType = Image\nNDims = 3\n", 0), 0u);
  const std::string dim_size = "DimSize = " + std::to_string(original.pixels.width) + " " +
                               std::to_string(original.pixels.height) + " " +
                               std::to_string(original.frames.size()) + "              \n";
  EXPECT_NE(written.find(dim_size), std::string::npos);
  EXPECT_NE(written.find("\nCompressedData = " + std::string(compress ? "True" : "False") + "\n"),
            std::string::npos);
  const std::string tail = "\nElementDataFile = LOCAL\n";
  const std::size_t data_file = written.find(tail);
  ASSERT_NE(data_file, std::string::npos);
  if (!compress) {
    EXPECT_EQ(written.size(), data_file + tail.size() + original.pixels.bytes.size());
  }
}

INSTANTIATE_TEST_SUITE_P(RealFiles, SequenceFileRoundTrip,
                         testing::Combine(testing::ValuesIn(kRealFiles), testing::Bool()));

TEST(SequenceFileWrite, WritesAtomicallyToDiskAndReadsBack) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("ostnav_seq_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  const std::filesystem::path path = folder / "out.igs.mha";
  const Sequence original = ReadSequenceFile(DataPath("TransformInterpolationTest.igs.mha"));
  WriteSequenceFile(path, original, {true});
  WriteSequenceFile(path, original, {true});  // a rewrite keeps no numbered copies
  ExpectIdentical(original, ReadSequenceFile(path));
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".1"));
  EXPECT_THROW(WriteSequenceFile(folder / "no" / "such" / "folder.igs.mha", original),
               SequenceFileError);
  std::filesystem::remove_all(folder);
}

TEST(SequenceFileWrite, NegativeZeroAndAwkwardNumbersKeepTheirBits) {
  Sequence s;
  s.pixels.width = 0;
  s.pixels.height = 0;
  SequenceFrame frame;
  frame.timestamp_s = 0.1 + 0.2;  // 0.30000000000000004
  frame.unfiltered_timestamp_s = 1e-300;
  frame.frame_number = -5;
  SequenceTransform t;
  t.name = "StylusToTracker";
  t.matrix << -0.0, 1, 0, 1.0 / 3.0, -1, 0, 0, 2e10, 0, 0, 1, -7.25e-8, -0.0, 0, -0.0, 1;
  t.status = PoseStatus::kPartiallyOutOfVolume;
  frame.transforms.push_back(t);
  frame.fields.push_back({"Note", "free text, with = signs\tand a tab"});
  s.frames.push_back(frame);
  const std::string written = FormatSequence(s);
  EXPECT_NE(written.find("Seq_Frame0000_StylusToTrackerTransform = -0 1 0 0.3333333333333333 -1 0 "
                         "0 2e+10 0 0 1 -7.25e-08 -0 0 -0 1\n"),
            std::string::npos)
      << written;
  EXPECT_NE(written.find("Seq_Frame0000_StylusToTrackerTransformStatus = PARTIALLY_OUT_OF_VOLUME"),
            std::string::npos);
  const Sequence reread = ParseSequence(written, "awkward");
  ExpectIdentical(s, reread);
  EXPECT_TRUE(std::signbit(reread.frames[0].transforms[0].matrix(0, 0)));
}

TEST(SequenceFileWrite, RefusesWhatWouldNotReadBackTheSame) {
  Sequence s = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  Sequence bad = s;
  bad.frames[1].fields.push_back({"ProbeToTrackerTransform", "1 2 3"});  // would read as a pose
  EXPECT_THROW(FormatSequence(bad), SequenceFileError);
  bad = s;
  bad.frames[1].fields.push_back({"Note", "two\nlines"});
  EXPECT_THROW(FormatSequence(bad), SequenceFileError);
  bad = s;
  bad.header_fields.push_back({"DimSize", "1 1 1"});  // the writer writes DimSize itself
  EXPECT_THROW(FormatSequence(bad), SequenceFileError);
  bad = s;
  bad.pixels.bytes.pop_back();  // 19 bytes for 20 frames of 1 x 1 MET_UCHAR
  try {
    FormatSequence(bad);
    FAIL() << "a short pixel block was written";
  } catch (const SequenceFileError& e) {
    EXPECT_NE(std::string(e.what()).find("holds 19 bytes"), std::string::npos) << e.what();
  }
}

TEST(SequenceFileWrite, SequenceWriterAppendsAndFlushesLikeWriteSequenceFile) {
  const std::filesystem::path folder =
      std::filesystem::temp_directory_path() / ("ostnav_seqw_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(folder);
  const std::filesystem::path path = folder / "recording.igs.mha";
  const Sequence original = ReadSequenceFile(DataPath("Prostate10_tracker.igs.mha"));
  Sequence header = original;
  header.frames.clear();
  header.pixels.bytes.clear();

  SequenceWriter writer(path, header, {true});
  for (std::size_t i = 0; i < original.frames.size(); ++i) {
    writer.Append(original.frames[i], {original.pixels.bytes[i]});
    if (i == 4) {
      writer.Flush();  // a periodic flush: a complete, readable file of five frames
      const Sequence partial = ReadSequenceFile(path);
      ASSERT_EQ(partial.frames.size(), 5u);
      EXPECT_EQ(partial.frames[4], original.frames[4]);
    }
  }
  EXPECT_THROW(writer.Append(original.frames[0], {}), SequenceFileError);  // no pixel byte
  EXPECT_EQ(writer.frame_count(), 10u);
  writer.Flush();
  ExpectIdentical(original, ReadSequenceFile(path));
  std::filesystem::remove_all(folder);
}

// A temporary folder removed at the end of the test.
struct TempFolder {
  explicit TempFolder(const std::string& name)
      : path(std::filesystem::temp_directory_path() / (name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TempFolder() { std::filesystem::remove_all(path); }
  std::filesystem::path path;
};

// The first `count` frames of `sequence` (and their pixel bytes) as a sequence of their own.
Sequence FirstFrames(const Sequence& sequence, std::size_t count) {
  Sequence part = sequence;
  part.frames.resize(count);
  const std::size_t frame_bytes = sequence.pixels.bytes.size() / sequence.frames.size();
  part.pixels.bytes.resize(count * frame_bytes);
  return part;
}

ino_t InodeOf(const std::filesystem::path& path) {
  struct stat info {};
  EXPECT_EQ(::stat(path.c_str(), &info), 0) << path;
  return info.st_ino;
}

// Without pixel bytes: a tracking-only recording as the server writes it (0 x 0 frames).
Sequence WithoutPixels(Sequence sequence) {
  sequence.pixels.width = 0;
  sequence.pixels.height = 0;
  sequence.pixels.bytes.clear();
  return sequence;
}

// Compressed or not; tracking-only (no pixel bytes) or with pixels (the file's 1 x 1 MET_UCHAR
// frames: any pixel bytes make a recording one that is rewritten whole).
class SequenceWriterFlush : public testing::TestWithParam<std::tuple<bool, bool>> {};

TEST_P(SequenceWriterFlush, EveryFlushLeavesAFileOfAllFramesSoFar) {
  const auto [compress, with_pixels] = GetParam();
  const TempFolder folder("ostnav_seq_append");
  const std::filesystem::path path = folder.path / "recording.igs.mha";
  const std::filesystem::path old_file = folder.path / "old.igs.mha";  // a link to the old inode
  const Sequence read = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  const Sequence original = with_pixels ? read : WithoutPixels(read);
  auto pixels_of = [&](std::size_t i) {
    return with_pixels ? std::vector<std::uint8_t>{original.pixels.bytes[i]}
                       : std::vector<std::uint8_t>{};
  };
  auto first_frames = [&](std::size_t count) { return FirstFrames(original, count); };
  SequenceWriter writer(path, first_frames(0), {compress});
  writer.Flush();  // as the recorder does: an empty, readable file at the start
  EXPECT_EQ(ReadSequenceFile(path).frames.size(), 0u);
  const ino_t inode = InodeOf(path);
  std::string previous = ReadFile(path);
  std::size_t flushes = 0;
  for (std::size_t i = 0; i < original.frames.size(); ++i) {
    writer.Append(original.frames[i], pixels_of(i));
    if (i % 3 != 1 && i + 1 != original.frames.size()) continue;
    std::filesystem::remove(old_file);
    std::filesystem::create_hard_link(path, old_file);
    writer.Flush();
    ++flushes;
    const std::string bytes = ReadFile(path);
    ExpectIdentical(first_frames(i + 1), ParseSequence(bytes, path.string()));
    if (with_pixels) {
      // Rewritten whole into a new file renamed over the old one: the old inode was never
      // written to (a crash inside the flush leaves the old file whole), and the new file is
      // what WriteSequenceFile writes.
      EXPECT_EQ(ReadFile(old_file), previous) << "after frame " << i;
      EXPECT_NE(InodeOf(path), InodeOf(old_file));
      EXPECT_EQ(bytes, FormatSequence(first_frames(i + 1), {compress}));
    } else {
      // Appended in place: the same file, and everything before the old ElementDataFile line is
      // as it was but for the counts, which keep their width.
      EXPECT_EQ(InodeOf(path), inode);
      EXPECT_EQ(InodeOf(old_file), inode);
      const std::size_t old_tail = previous.find("\nElementDataFile = LOCAL\n") + 1;
      ASSERT_GT(bytes.size(), old_tail);
      std::size_t differing = 0;
      for (std::size_t k = 0; k < old_tail; ++k) differing += bytes[k] != previous[k];
      EXPECT_LE(differing, compress ? 8u : 4u) << "after frame " << i;
      const std::size_t dim_size = bytes.find("\nDimSize = ");
      EXPECT_EQ(bytes.find('\n', dim_size + 1) - dim_size,
                std::strlen("\nDimSize = 0 0 ") + 20)  // the frame count in 20 characters
          << bytes.substr(dim_size, 40);
    }
    previous = bytes;
  }
  EXPECT_EQ(flushes, 7u);
  ExpectIdentical(original, ReadSequenceFile(path));
  const ino_t last_inode = InodeOf(path);
  writer.Flush();  // nothing new: the file stays as it is
  EXPECT_EQ(ReadFile(path), previous);
  EXPECT_EQ(InodeOf(path), last_inode);
}

INSTANTIATE_TEST_SUITE_P(CompressedOrNotWithPixelsOrNot, SequenceWriterFlush,
                         testing::Combine(testing::Bool(), testing::Bool()));

// A tracking-only recording as the server writes it (no pixel bytes), flushed often: each flush
// reads back with every frame so far, bit for bit.
TEST(SequenceWriterAppend, TrackingOnlyRecordingReadsBackAfterEachOfManyFlushes) {
  const TempFolder folder("ostnav_seq_tracking");
  const std::filesystem::path path = folder.path / "tracking.igs.mha";
  SequenceWriter writer(path, Sequence{});
  Sequence expected;
  for (int i = 0; i < 300; ++i) {
    SequenceFrame frame;
    frame.timestamp_s = 0.01 * i + 1.0 / 3.0;
    frame.frame_number = i;
    SequenceTransform stylus;
    stylus.name = "StylusToTracker";
    stylus.matrix(0, 3) = 0.1 * i;
    stylus.matrix(2, 3) = -1500.0 + i / 7.0;
    stylus.status = i % 11 == 0 ? PoseStatus::kMissing : PoseStatus::kOk;
    frame.transforms.push_back(stylus);
    writer.Append(frame);
    expected.frames.push_back(frame);
    if (i % 25 == 24) {
      writer.Flush();
      ExpectIdentical(expected, ReadSequenceFile(path));
    }
  }
  EXPECT_EQ(ReadSequenceFile(path).frames.size(), 300u);
}

// A crash between flushes: the writer's process is killed with frames appended but not flushed.
// The file holds exactly the flushed frames and reads back.
TEST(SequenceWriterAppend, AKilledWriterLosesOnlyTheUnflushedFrames) {
  const TempFolder folder("ostnav_seq_killed");
  const std::filesystem::path path = folder.path / "killed.igs.mha";
  const Sequence original = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {  // the recording process: 12 frames flushed, 5 more appended, then killed
    SequenceWriter writer(path, FirstFrames(original, 0), {true});
    for (std::size_t i = 0; i < 17; ++i) {
      writer.Append(original.frames[i], {original.pixels.bytes[i]});
      if (i == 7 || i == 11) writer.Flush();
    }
    ::kill(::getpid(), SIGKILL);
    ::_exit(3);  // not reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);
  ExpectIdentical(FirstFrames(original, 12), ReadSequenceFile(path));
}

// A file cut short (a disk that filled, a copy taken mid-write) fails with a message that says
// so, as for files written whole.
TEST(SequenceWriterAppend, ATruncatedTailOfAnAppendedFileFailsCleanly) {
  const TempFolder folder("ostnav_seq_cut");
  const std::filesystem::path path = folder.path / "cut.igs.mha";
  const Sequence original = ReadSequenceFile(DataPath("Prostate10_tracker.igs.mha"));
  SequenceWriter writer(path, FirstFrames(original, 0));
  for (std::size_t i = 0; i < original.frames.size(); ++i) {
    writer.Append(original.frames[i], {original.pixels.bytes[i]});
    if (i % 4 == 3) writer.Flush();
  }
  writer.Flush();
  const std::string bytes = ReadFile(path);
  const std::string tail = "\nElementDataFile = LOCAL\n";
  const std::size_t data_start = bytes.find(tail) + tail.size();
  for (std::size_t cut = 0; cut < bytes.size(); cut += 97) {
    const std::string message = ParseError(bytes.substr(0, cut), "cut.igs.mha");
    EXPECT_NE(message.find(cut < data_start ? "ElementDataFile" : "truncated"), std::string::npos)
        << "cut at " << cut << ": " << message;
  }
  EXPECT_NE(ParseError(bytes.substr(0, bytes.size() - 1), "cut.igs.mha").find("truncated"),
            std::string::npos);
}

TEST(SequenceWriterAppend, AMovedWriterKeepsAppendingToItsFile) {
  const TempFolder folder("ostnav_seq_moved");
  const std::filesystem::path path = folder.path / "moved.igs.mha";
  const Sequence original = ReadSequenceFile(DataPath("SyntheticTrackerBuffer20.igs.mha"));
  SequenceWriter first(path, FirstFrames(original, 3));
  first.Flush();
  SequenceWriter moved = std::move(first);
  moved.Append(original.frames[3], {original.pixels.bytes[3]});
  moved.Flush();
  ExpectIdentical(FirstFrames(original, 4), ReadSequenceFile(path));
  EXPECT_THROW(SequenceWriter(folder.path / "no" / "such.igs.mha", Sequence{}).Flush(),
               SequenceFileError);
}

// ---------------------------------------------------------------------------------------------
// Damaged files.

TEST(SequenceFileErrors, TruncationAtEvery97thByteFailsCleanly) {
  for (const std::string& name : kRealFiles) {
    const std::string bytes = ReadData(name);
    const std::size_t data_start =
        bytes.find("\nElementDataFile = LOCAL\n") + std::strlen("\nElementDataFile = LOCAL\n");
    for (std::size_t cut = 0; cut < bytes.size(); cut += 97) {
      const std::string message = ParseError(bytes.substr(0, cut), name);
      if (cut < data_start) {
        EXPECT_NE(message.find("ElementDataFile"), std::string::npos)
            << name << " cut at " << cut << ": " << message;
      } else {
        EXPECT_NE(message.find("truncated"), std::string::npos)
            << name << " cut at " << cut << ": " << message;
      }
      EXPECT_EQ(message.rfind(name + ":", 0), 0u) << message;
    }
  }
}

TEST(SequenceFileErrors, MatrixWithFifteenNumbersNamesFileLineAndField) {
  const std::string name = "SyntheticTrackerBuffer20.igs.mha";
  const std::string key = "Seq_Frame0003_ToolToTrackerTransform = ";
  const std::string bytes = Replace(ReadData(name), key + "0.36 ", key);
  const std::string expected = name + ":" + std::to_string(LineOf(bytes, key)) + ": " +
                               "Seq_Frame0003_ToolToTrackerTransform: expected 16 numbers";
  EXPECT_NE(ParseError(bytes, name).find(expected), std::string::npos) << ParseError(bytes, name);
}

TEST(SequenceFileErrors, BadNumbers) {
  const std::string name = "Prostate10_tracker.igs.mha";
  const std::string real = ReadData(name);
  std::string bytes =
      Replace(real, "Seq_Frame0002_Timestamp = 2.0", "Seq_Frame0002_Timestamp = 2.0x");
  EXPECT_NE(ParseError(bytes, name)
                .find(name + ":" + std::to_string(LineOf(bytes, "Seq_Frame0002_Timestamp")) +
                      ": Seq_Frame0002_Timestamp: '2.0x' is not a number"),
            std::string::npos)
      << ParseError(bytes, name);
  bytes = Replace(real, "229.828", "229,828");
  EXPECT_NE(ParseError(bytes, name)
                .find("Seq_Frame0000_ToolToTrackerTransform: matrix element 3 "
                      "is not a number: '229,828'"),
            std::string::npos)
      << ParseError(bytes, name);
  bytes = Replace(real, "Seq_Frame0004_FrameNumber = 5", "Seq_Frame0004_FrameNumber = 5.5");
  EXPECT_NE(ParseError(bytes, name).find("'5.5' is not an integer"), std::string::npos);
  bytes = Replace(real, "DimSize = 1 1 10", "DimSize = 1 one 10");
  EXPECT_NE(ParseError(bytes, name).find("DimSize: 'one' is not a non-negative integer"),
            std::string::npos)
      << ParseError(bytes, name);
}

TEST(SequenceFileErrors, WrongDimSize) {
  const std::string name = "SyntheticTrackerBuffer20.igs.mha";
  const std::string bytes = Replace(ReadData(name), "DimSize = 1 1 20", "DimSize = 1 1 21");
  EXPECT_NE(ParseError(bytes, name)
                .find(name + ":115: DimSize gives 21 frames, but the header holds fields for 20"),
            std::string::npos)
      << ParseError(bytes, name);
  // A huge lying image size is refused from the file length, not allocated.
  const std::string huge =
      Replace(ReadData(name), "DimSize = 1 1 20", "DimSize = 100000 100000 20");
  EXPECT_NE(ParseError(huge, name).find("truncated pixel data"), std::string::npos);
  const std::string overflow =
      Replace(ReadData(name), "DimSize = 1 1 20", "DimSize = 18446744073709551615 2 20");
  EXPECT_NE(ParseError(overflow, name).find("impossibly large"), std::string::npos);
  const std::string two = Replace(ReadData(name), "DimSize = 1 1 20", "DimSize = 1 20");
  EXPECT_NE(ParseError(two, name).find("expected 3 sizes"), std::string::npos);
}

TEST(SequenceFileErrors, CompressedDataSizeLying) {
  const std::string name = "TransformInterpolationTest.igs.mha";
  const std::string real = ReadData(name);
  EXPECT_NE(ParseError(Replace(real, "CompressedDataSize = 321", "CompressedDataSize = 320"), name)
                .find("1 unexpected bytes after the compressed pixel data"),
            std::string::npos);
  EXPECT_NE(
      ParseError(Replace(real, "CompressedDataSize = 321", "CompressedDataSize = 4000000000"), name)
          .find("truncated compressed pixel data: CompressedDataSize is 4000000000 bytes, "
                "found 321"),
      std::string::npos);
  // A DimSize far beyond what 321 compressed bytes can hold is refused before allocating.
  EXPECT_NE(ParseError(Replace(real, "DimSize = 1 1 500", "DimSize = 100000 100000 500"), name)
                .find(name + ":8: CompressedDataSize 321 cannot hold"),
            std::string::npos)
      << ParseError(Replace(real, "DimSize = 1 1 500", "DimSize = 100000 100000 500"), name);
  // A DimSize a little larger than the stream: it inflates to fewer bytes than claimed.
  EXPECT_NE(ParseError(Replace(real, "DimSize = 1 1 500", "DimSize = 2 1 500"), name)
                .find("inflates to 500 bytes; DimSize and ElementType give 1000"),
            std::string::npos);
  EXPECT_NE(ParseError(Replace(real, "CompressedDataSize = 321              \n", ""), name)
                .find("CompressedData = True but no CompressedDataSize"),
            std::string::npos);
}

TEST(SequenceFileErrors, GarbageInTheCompressedBlock) {
  const std::string name = "TransformInterpolationTest.igs.mha";
  const std::string real = ReadData(name);
  const std::size_t block = real.size() - 321;
  // Every single damaged byte, and a run of garbage, is caught (zlib's Adler-32 check included).
  for (std::size_t offset = 0; offset < 321; ++offset) {
    std::string bytes = real;
    bytes[block + offset] = static_cast<char>(bytes[block + offset] ^ 0x5a);
    const std::string message = ParseError(bytes, name);
    EXPECT_NE(message.find("compressed pixel data"), std::string::npos)
        << "offset " << offset << ": " << message;
    EXPECT_EQ(message.rfind(name + ":4016: ", 0), 0u) << message;
  }
  std::string bytes = real;
  for (std::size_t i = 100; i < 200; ++i) bytes[block + i] = static_cast<char>(i * 37);
  EXPECT_NE(ParseError(bytes, name).find("compressed pixel data"), std::string::npos);
}

TEST(SequenceFileErrors, MissingElementDataFileLine) {
  // Text after the header: the last line has no newline.
  const std::string prostate = "Prostate10_tracker.igs.mha";
  std::string bytes = Replace(ReadData(prostate), "ElementDataFile = LOCAL\n", "");
  EXPECT_NE(ParseError(bytes, prostate).find("ElementDataFile = LOCAL"), std::string::npos);
  // Binary data after the header.
  const std::string compressed = "TransformInterpolationTest.igs.mha";
  bytes = Replace(ReadData(compressed), "ElementDataFile = LOCAL\n", "");
  EXPECT_NE(ParseError(bytes, compressed).find("'ElementDataFile = LOCAL' line is missing"),
            std::string::npos)
      << ParseError(bytes, compressed);
  // No pixel data at all.
  const std::string empty = "ReferenceToRASCalibration.igs.mha";
  bytes = Replace(ReadData(empty), "ElementDataFile = LOCAL\n", "");
  EXPECT_NE(ParseError(bytes, empty).find(empty + ":575: file ends without an 'ElementDataFile"),
            std::string::npos)
      << ParseError(bytes, empty);
  // An external data file is not read.
  bytes = Replace(ReadData(empty), "ElementDataFile = LOCAL", "ElementDataFile = frames.raw");
  EXPECT_NE(ParseError(bytes, empty).find("only LOCAL"), std::string::npos);
}

TEST(SequenceFileErrors, UnknownStatus) {
  const std::string name = "Prostate10_tracker.igs.mha";
  const std::string key = "Seq_Frame0006_ToolToTrackerTransformStatus = ";
  const std::string bytes = Replace(ReadData(name), key + "OK", key + "MAYBE");
  EXPECT_NE(ParseError(bytes, name)
                .find(name + ":" + std::to_string(LineOf(bytes, key)) +
                      ": Seq_Frame0006_ToolToTrackerTransformStatus: unknown status 'MAYBE'"),
            std::string::npos)
      << ParseError(bytes, name);
}

TEST(SequenceFileErrors, FrameStructure) {
  const std::string name = "SyntheticTrackerBuffer20.igs.mha";
  const std::string real = ReadData(name);
  // Frame 5 renumbered as 25: still 20 frames, but with a gap.
  std::string bytes = real;
  for (std::size_t pos; (pos = bytes.find("Seq_Frame0005_")) != std::string::npos;) {
    bytes.replace(pos, 14, "Seq_Frame0025_");
  }
  EXPECT_NE(ParseError(bytes, name).find("frame 6 found but frame 5 is missing"), std::string::npos)
      << ParseError(bytes, name);
  // A repeated field.
  bytes = Replace(real, "Seq_Frame0001_Timestamp = 1.5\n",
                  "Seq_Frame0001_Timestamp = 1.5\nSeq_Frame0001_Timestamp = 1.6\n");
  EXPECT_NE(ParseError(bytes, name).find("Seq_Frame0001_Timestamp appears twice"),
            std::string::npos);
  // A frame without its timestamp.
  bytes = Replace(real, "Seq_Frame0002_Timestamp = 2.0\n", "");
  EXPECT_NE(ParseError(bytes, name).find("frame 2 has no Seq_Frame0002_Timestamp"),
            std::string::npos)
      << ParseError(bytes, name);
  // A status whose transform is missing.
  bytes = Replace(real, "Seq_Frame0004_ToolToTrackerTransform = ", "Seq_Frame0004_Tool = ");
  EXPECT_NE(ParseError(bytes, name).find("a status without its transform"), std::string::npos);
  // A malformed frame key and a garbled line.
  bytes = Replace(real, "Seq_Frame0004_FrameNumber", "Seq_FrameX4_FrameNumber");
  EXPECT_NE(ParseError(bytes, name).find("not a frame field name"), std::string::npos);
  bytes = Replace(real, "Seq_Frame0004_FrameNumber = 5", "Seq_Frame0004_FrameNumber 5");
  EXPECT_NE(ParseError(bytes, name).find("not a 'Key = Value' line"), std::string::npos);
  bytes = Replace(real, "NDims = 3", "NDims = 4");
  EXPECT_NE(ParseError(bytes, name).find(name + ":2: NDims = 4"), std::string::npos);
}

TEST(SequenceFileErrors, UnreadableFileIsASequenceFileError) {
  EXPECT_THROW(ReadSequenceFile("/nonexistent/recording.igs.mha"), SequenceFileError);
}

}  // namespace
}  // namespace ostnav
