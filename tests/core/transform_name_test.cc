// Transform names in FromToTo form: split, validation and inversion.
#include "core/transform_name.h"

#include <gtest/gtest.h>

#include <string>

namespace ostnav {
namespace {

// The message of the TransformNameError that `name` raises (fails the test if none).
std::string ParseError(const std::string& name) {
  try {
    TransformName::Parse(name);
  } catch (const TransformNameError& e) {
    return e.what();
  }
  ADD_FAILURE() << "'" << name << "' was accepted";
  return {};
}

TEST(TransformName, SplitsAtTheSingleToFollowedByUpperCase) {
  const TransformName name = TransformName::Parse("StylusToTracker");
  EXPECT_EQ(name.from(), "Stylus");
  EXPECT_EQ(name.to(), "Tracker");
  EXPECT_EQ(name.ToString(), "StylusToTracker");
}

TEST(TransformName, ToFollowedByLowerCaseIsNotASplit) {
  const TransformName tool = TransformName::Parse("ToolTipToStylus");
  EXPECT_EQ(tool.from(), "ToolTip");
  EXPECT_EQ(tool.to(), "Stylus");
  const TransformName top = TransformName::Parse("StylusTipToTop");
  EXPECT_EQ(top.from(), "StylusTip");
  EXPECT_EQ(top.to(), "Top");
  const TransformName hmd = TransformName::Parse("HMDToReference");
  EXPECT_EQ(hmd.from(), "HMD");
  EXPECT_EQ(hmd.to(), "Reference");
  const TransformName digits = TransformName::Parse("Camera2ToTracker");
  EXPECT_EQ(digits.from(), "Camera2");
}

TEST(TransformName, InverseSwapsTheFrames) {
  const TransformName inverse = TransformName::Parse("StylusTipToReference").Inverse();
  EXPECT_EQ(inverse.ToString(), "ReferenceToStylusTip");
  EXPECT_EQ(inverse.Inverse(), TransformName::Parse("StylusTipToReference"));
}

TEST(TransformName, RefusesANameWithoutSplit) {
  EXPECT_NE(ParseError("StylusTracker").find("no 'To' followed by an upper-case"),
            std::string::npos);
  EXPECT_NE(ParseError("Stylustotracker").find("no 'To'"), std::string::npos);
  EXPECT_NE(ParseError("").find("no 'To'"), std::string::npos);
}

TEST(TransformName, RefusesAnAmbiguousName) {
  const std::string message = ParseError("StylusToTrackerToReference");
  EXPECT_NE(message.find("ambiguous"), std::string::npos) << message;
  EXPECT_NE(message.find("2 places"), std::string::npos) << message;
}

TEST(TransformName, RefusesBadFrameNames) {
  EXPECT_NE(ParseError("ToTracker").find("'From' frame name is empty"), std::string::npos);
  EXPECT_NE(ParseError("stylusToTracker").find("does not start with an upper-case letter"),
            std::string::npos);
  EXPECT_NE(ParseError("Stylus_1ToTracker").find("not a letter or digit"), std::string::npos);
  EXPECT_NE(ParseError("Stylus ToTracker").find("not a letter or digit"), std::string::npos);
}

TEST(TransformName, ConstructorRefusesFramesThatWouldReadBackDifferently) {
  EXPECT_THROW(TransformName("StylusToX", "Tracker"), TransformNameError);
  EXPECT_THROW(TransformName("Stylus", "tracker"), TransformNameError);
  EXPECT_NO_THROW(TransformName("Stylus", "Tracker"));
}

}  // namespace
}  // namespace ostnav
