// Point files for the registration command line: what is read, and that every malformed row is
// reported with the file, the line and the reason.
#include "registration/point_csv.h"

#include "core/atomic_file.h"
#include "core/refused_input.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <string>

namespace ostnav::registration {
namespace {

std::string ParseError(std::string_view text) {
  try {
    ParsePointCsv(text, "points.csv");
  } catch (const PointCsvError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no PointCsvError for:\n" << text;
  return "";
}

std::string PairingRefusal(const NamedPoints& moving, const NamedPoints& fixed) {
  try {
    PairByName(moving, fixed);
  } catch (const RefusedInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "no RefusedInput";
  return "";
}

TEST(ParsePointCsv, ReadsUnnamedRows) {
  const NamedPoints p = ParsePointCsv("1,2,3\n-4.5, 5e1 ,+6\n", "points.csv");
  ASSERT_EQ(p.points.size(), 2u);
  EXPECT_EQ(p.points[0], Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(p.points[1], Eigen::Vector3d(-4.5, 50, 6));
  EXPECT_EQ(p.names, (std::vector<std::string>{"", ""}));
  EXPECT_FALSE(p.named());
}

TEST(ParsePointCsv, ReadsNamedRowsWithHeaderCommentsBlankLinesAndCrlf) {
  const std::string text =
      "\xEF\xBB\xBF# fiducials picked in CT, mm\r\n"
      "name,x,y,z\r\n"
      "\r\n"
      "nasion, 0.5, 98.25, -12\r\n"
      "   # a comment after some spaces\r\n"
      "left tragus,-70.125,10,0.001\r\n"
      "right tragus,70,10,0";  // no final newline
  const NamedPoints p = ParsePointCsv(text, "ct.csv");
  ASSERT_EQ(p.points.size(), 3u);
  EXPECT_TRUE(p.named());
  EXPECT_EQ(p.names, (std::vector<std::string>{"nasion", "left tragus", "right tragus"}));
  EXPECT_EQ(p.points[0], Eigen::Vector3d(0.5, 98.25, -12));
  EXPECT_EQ(p.points[1], Eigen::Vector3d(-70.125, 10, 0.001));
  EXPECT_EQ(p.points[2], Eigen::Vector3d(70, 10, 0));
}

TEST(ParsePointCsv, AcceptsAHeaderOnlyAsTheFirstRow) {
  EXPECT_EQ(ParsePointCsv("x,y,z\n1,2,3\n", "p.csv").points.size(), 1u);
  const std::string message = ParseError("1,2,3\nx,y,z\n");
  EXPECT_EQ(message,
            "points.csv:2: field 1 (x) is 'x', not a finite number (a header row is allowed only "
            "as the first row)");
}

TEST(ParsePointCsv, ReportsFileLineAndReason) {
  EXPECT_EQ(ParseError("1,2,3\n4,5\n"),
            "points.csv:2: expected 3 fields (x,y,z) or 4 (name,x,y,z), found 2");
  EXPECT_EQ(ParseError("1,2,3\n\n# c\n4,5,6,7,8\n"),
            "points.csv:4: expected 3 fields (x,y,z) or 4 (name,x,y,z), found 5");
  EXPECT_EQ(ParseError("a,1,2,3\n4,5,6\n"),
            "points.csv:2: found 3 fields but the first row has 4: all rows must be x,y,z or all "
            "name,x,y,z");
  EXPECT_EQ(ParseError("1,2,3\n4,5.5.5,6\n"),
            "points.csv:2: field 2 (y) is '5.5.5', not a finite number");
  EXPECT_EQ(ParseError("1,2,3\n4,5,\n"), "points.csv:2: field 3 (z) is '', not a finite number");
  EXPECT_EQ(ParseError("a,1,2,3\nb,1,nan,3\n"),
            "points.csv:2: field 3 (y) is 'nan', not a finite number");
  EXPECT_EQ(ParseError("a,1,2,inf\n"), "points.csv:1: field 4 (z) is 'inf', not a finite number");
  EXPECT_EQ(ParseError("x,2,z\n"), "points.csv:1: field 1 (x) is 'x', not a finite number");
  EXPECT_EQ(ParseError(" ,1,2,3\n"), "points.csv:1: the name (field 1) is empty");
  EXPECT_EQ(ParseError("a,1,2,3\nb,4,5,6\na,7,8,9\n"),
            "points.csv:3: name 'a' is already used on line 1");
  EXPECT_EQ(ParseError("# nothing here\n\nname,x,y,z\n"), "points.csv: no points");
  EXPECT_EQ(ParseError(""), "points.csv: no points");
}

TEST(ReadPointCsv, ReadsAFileAndNamesAMissingOne) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("ostnav_point_csv_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path path = dir / "stylus.csv";
  WriteFileAtomically(path, "a,1,2,3\nb,4,5,6\nc,7,8,10\n", false);
  const NamedPoints p = ReadPointCsv(path);
  EXPECT_EQ(p.names, (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(p.points[2], Eigen::Vector3d(7, 8, 10));

  WriteFileAtomically(path, "a,1,2,3\nb,4,x,6\n", false);
  try {
    ReadPointCsv(path);
    ADD_FAILURE() << "a bad row was accepted";
  } catch (const PointCsvError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ":2: field 3 (y) is 'x', not a finite number");
  }
  std::filesystem::remove_all(dir);
  try {
    ReadPointCsv(path);
    ADD_FAILURE() << "a missing file was read";
  } catch (const PointCsvError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

TEST(PairByName, PairsInTheOrderOfTheMovingList) {
  const NamedPoints moving = ParsePointCsv("a,1,0,0\nb,2,0,0\nc,3,0,0\n", "m.csv");
  const NamedPoints fixed = ParsePointCsv("c,30,0,0\na,10,0,0\nb,20,0,0\n", "f.csv");
  const PointPairs pairs = PairByName(moving, fixed);
  EXPECT_EQ(pairs.names, (std::vector<std::string>{"a", "b", "c"}));
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(pairs.moving[i].x(), i + 1);
    EXPECT_EQ(pairs.fixed[i].x(), 10 * (i + 1));
  }
}

TEST(PairByName, NamesThePointsFoundInOnlyOneList) {
  const NamedPoints moving = ParsePointCsv("a,1,0,0\nb,2,0,0\nd,3,0,0\ne,4,0,0\n", "m.csv");
  const NamedPoints fixed = ParsePointCsv("a,1,0,0\nb,2,0,0\nc,3,0,0\n", "f.csv");
  EXPECT_EQ(PairingRefusal(moving, fixed),
            "the point lists do not have the same names: only in the moving list: 'd', 'e'; only "
            "in the fixed list: 'c'");
  const NamedPoints fewer = ParsePointCsv("a,1,0,0\nb,2,0,0\n", "f.csv");
  EXPECT_EQ(PairingRefusal(fixed, fewer),
            "the point lists do not have the same names: only in the moving list: 'c'");
}

TEST(PairByName, RefusesUnnamedListsAndDuplicates) {
  const NamedPoints named = ParsePointCsv("a,1,0,0\nb,2,0,0\nc,3,0,0\n", "m.csv");
  const NamedPoints unnamed = ParsePointCsv("1,0,0\n2,0,0\n3,0,0\n", "f.csv");
  EXPECT_EQ(PairingRefusal(named, unnamed),
            "fixed point 1 has no name: pairing by name needs name,x,y,z rows");
  NamedPoints twice = named;
  twice.names[2] = twice.names[0];  // "a" again
  EXPECT_EQ(PairingRefusal(twice, named), "moving list has the name 'a' twice");
}

}  // namespace
}  // namespace ostnav::registration
