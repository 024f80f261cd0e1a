#include "rgbdcal/target/rig_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "rgbdcal/geometry/rigid3_matchers.h"
#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

fs::path RigsDir() { return fs::path(std::getenv("RGBDCAL_SOURCE_DIR")) / "data/rigs"; }

void ExpectSameRig(const RigSpec& a, const RigSpec& b) {
  ASSERT_EQ(a.boards.size(), b.boards.size());
  for (size_t i = 0; i < a.boards.size(); ++i) {
    const BoardSpec& x = a.boards[i];
    const BoardSpec& y = b.boards[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.squares_x, y.squares_x);
    EXPECT_EQ(x.squares_y, y.squares_y);
    EXPECT_DOUBLE_EQ(x.square_length, y.square_length);
    EXPECT_DOUBLE_EQ(x.marker_length, y.marker_length);
    EXPECT_EQ(x.dictionary, y.dictionary);
    EXPECT_EQ(x.first_marker_id, y.first_marker_id);
    EXPECT_DOUBLE_EQ(x.margin, y.margin);
    EXPECT_THAT(x.rig_from_board, Rigid3dNear(y.rig_from_board, 1e-12, 1e-12)) << x.name;
  }
  EXPECT_EQ(a.views, b.views);
}

// The shipped files hold the paper's geometry (rig.h builds it from the paper's expressions).
TEST(RigIo, ShippedRigsAreThePapers) {
  ExpectSameRig(ReadRigFile(RigsDir() / "paper-cuboid.yaml"), PaperCuboidRig());
  ExpectSameRig(ReadRigFile(RigsDir() / "paper-double-sided.yaml"), PaperDoubleSidedRig());
  ExpectSameRig(ReadRigFile(RigsDir() / "handeye-board.yaml"), HandEyeBoardRig());
}

TEST(RigIo, RoundTripsThroughText) {
  RigSpec rig = PaperCuboidRig();
  rig.boards[1].first_marker_id = 63;
  rig.boards[1].square_length = 0.0223456789012345;
  rig.boards[2].dictionary = "DICT_APRILTAG_36h11";
  ExpectSameRig(ParseRigYaml(RigToYaml(rig)), rig);
}

// Fuzz-target regression (rig_yaml_fuzz's round-trip property): names that YAML reads as null
// ("null", "Null", "NULL") or as a list ("-") were written unquoted, so a valid rig written by
// RigToYaml (as the simulator's rgbdcal.yaml) did not read back.
TEST(RigIo, NamesThatLookLikeYamlRoundTrip) {
  RigSpec rig = PaperDoubleSidedRig();
  rig.boards[0].name = "null";
  rig.boards[1].name = "-";
  rig.views = {{0, "null"}, {1, "-"}};
  ExpectSameRig(ParseRigYaml(RigToYaml(rig)), rig);
  rig.boards[0].name = "NULL";
  rig.boards[1].name = "Null";
  rig.views = {{3, "Null"}};
  ExpectSameRig(ParseRigYaml(RigToYaml(rig)), rig);
}

TEST(RigIo, MinimalBoardUsesDefaults) {
  const RigSpec rig = ParseRigYaml(R"(
boards:
  - {name: b, squares_x: 5, squares_y: 7, square_length: 0.04, marker_length: 0.02,
     dictionary: DICT_6X6_250}
)");
  ASSERT_EQ(rig.boards.size(), 1u);
  EXPECT_EQ(rig.boards[0].first_marker_id, 0);
  EXPECT_DOUBLE_EQ(rig.boards[0].margin, 0.010);
  EXPECT_THAT(rig.boards[0].rig_from_board, Rigid3dNear(Rigid3d(), 0, 0));
  EXPECT_TRUE(rig.views.empty());
}

TEST(RigIo, QuaternionIsXyzwAndNormalised) {
  const RigSpec rig = ParseRigYaml(R"(
boards:
  - name: b
    squares_x: 5
    squares_y: 7
    square_length: 0.04
    marker_length: 0.02
    dictionary: DICT_6X6_250
    rig_from_board: {translation: [1, 2, 3], rotation_xyzw: [0, 0, 0.7071, 0.7071]}
)");
  const Rigid3d expected(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ())),
                         Eigen::Vector3d(1, 2, 3));
  EXPECT_THAT(rig.boards[0].rig_from_board, Rigid3dNear(expected, 1e-9, 1e-12));
  EXPECT_NEAR(rig.boards[0].rig_from_board.rotation.norm(), 1.0, 1e-15);
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseRigYaml(text, "rig.yaml");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), fs::path("rig.yaml"));
    return e.what();
  }
  return "(no error)";
}

const char* kBoard = R"(
boards:
  - name: front
    squares_x: 14
    squares_y: 9
    square_length: 0.020
    marker_length: 0.01556
    dictionary: DICT_5X5_250
)";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(RigIo, EveryBadInputNamesFileKeyAndProblem) {
  EXPECT_EQ(ErrorOf(kBoard), "(no error)");
  const std::vector<std::pair<std::string, std::string>> cases = {
      // unknown keys, at every level
      {std::string(kBoard) + "colour: red\n",
       "rig.yaml: colour: unknown key (expected boards, views)"},
      {Replace(kBoard, "    squares_y: 9", "    squares_y: 9\n    squares_z: 3"),
       "boards[0].squares_z: unknown key"},
      {std::string(kBoard) +
           "    rig_from_board: {translation: [0, 0, 0], rotation_wxyz: [1, 0, 0, 0]}\n",
       "boards[0].rig_from_board.rotation_wxyz: unknown key"},
      // impossible values
      {Replace(kBoard, "squares_x: 14", "squares_x: 0"),
       "boards[0] (front): squares_x: must be at least 2, got 0"},
      {Replace(kBoard, "marker_length: 0.01556", "marker_length: 0.020"),
       "marker_length: must be smaller than square_length"},
      {Replace(kBoard, "marker_length: 0.01556", "marker_length: 0.025"),
       "must be smaller than square_length (0.02 m), got 0.025 m"},
      {Replace(kBoard, "square_length: 0.020", "square_length: -0.02"), "square_length"},
      {Replace(kBoard, "DICT_5X5_250", "DICT_5X5_2500"),
       "dictionary: unknown dictionary 'DICT_5X5_2500'"},
      {Replace(kBoard, "DICT_5X5_250", "DICT_4X4_50"), "has only 50 markers"},
      // wrong types
      {Replace(kBoard, "squares_x: 14", "squares_x: fourteen"),
       "boards[0].squares_x: expected an integer, got 'fourteen' (line 4)"},
      {Replace(kBoard, "squares_x: 14", "squares_x: 14.5"), "squares_x: expected an integer"},
      {Replace(kBoard, "square_length: 0.020", "square_length: [0.02]"),
       "square_length: expected a number, got a list"},
      {Replace(kBoard, "square_length: 0.020", "square_length: 20mm"),
       "square_length: expected a number, got '20mm'"},
      {Replace(kBoard, "square_length: 0.020", "square_length: .nan"), "expected a finite number"},
      {Replace(kBoard, "name: front", "name: [a, b]"), "boards[0].name: expected a string"},
      {Replace(kBoard, "name: front", "name: fr ont"), "use letters, digits"},
      {"boards: {name: front}\n", "boards: expected a non-empty list of boards, got a mapping"},
      {"boards: []\n", "boards: expected a non-empty list"},
      {"boards:\n  - 3\n", "boards[0]: expected a board (a mapping), got '3'"},
      {"- 1\n- 2\n", "(top level): expected a mapping with 'boards'"},
      {"views: {0: front}\n", "boards: missing"},
      {"", "(top level): expected a mapping"},
      // missing keys
      {Replace(kBoard, "    dictionary: DICT_5X5_250\n", ""), "boards[0].dictionary: missing"},
      {Replace(kBoard, "    squares_y: 9\n", ""), "boards[0].squares_y: missing"},
      // transforms and quaternions
      {std::string(kBoard) +
           "    rig_from_board: {translation: [0, 0, 0], rotation_xyzw: [0, 0, 0, 2]}\n",
       "rotation_xyzw: not a unit quaternion (norm 2; order is x, y, z, w)"},
      {std::string(kBoard) +
           "    rig_from_board: {translation: [0, 0, 0], rotation_xyzw: [0, 0, 0, 0]}\n",
       "not a unit quaternion (norm 0"},
      {std::string(kBoard) + "    rig_from_board: {rotation_xyzw: [0, 0, 1]}\n",
       "rotation_xyzw: expected a list of 4 numbers, got a list of 3"},
      {std::string(kBoard) + "    rig_from_board: {translation: [0, 0, x]}\n",
       "translation[2]: expected a number, got 'x'"},
      {std::string(kBoard) + "    rig_from_board: [1, 2]\n",
       "rig_from_board: expected {translation"},
      {std::string(kBoard) + "    rig_from_board: {translation: [0, 1e308, 0]}\n",
       "boards[0].rig_from_board.translation: beyond 1 km; translations are in metres"},
      // the rig as a whole
      {std::string(kBoard) + "views:\n  0: top\n", "views.0: unknown board 'top'"},
      {std::string(kBoard) + "views:\n  -1: front\n", "views.-1: camera positions must be"},
      {std::string(kBoard) + "views:\n  one: front\n", "views.one: expected an integer"},
      {std::string(kBoard) + "views: [front]\n", "views: expected a mapping"},
      {std::string(kBoard) + Replace(kBoard, "boards:\n", ""),
       "boards[1] (front): name: board name 'front' is used twice"},
      // not YAML at all
      {"boards: [\n", "rig.yaml: not valid YAML"},
  };
  for (const auto& [text, expected] : cases) {
    EXPECT_THAT(ErrorOf(text), HasSubstr(expected)) << text;
  }
}

TEST(RigIo, FileErrors) {
  const fs::path dir = fs::temp_directory_path() / "rgbdcal_rig_io_test";
  fs::create_directories(dir);
  try {
    ReadRigFile(dir / "missing.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.yaml: does not exist"));
  }
  EXPECT_THROW(ReadRigFile(dir), InputError);
  std::ofstream(dir / "bad.yaml") << std::string(kBoard) << "extra: 1\n";
  try {
    ReadRigFile(dir / "bad.yaml");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir / "bad.yaml");
    EXPECT_THAT(e.what(), HasSubstr("extra: unknown key"));
    EXPECT_THAT(e.what(), HasSubstr("(line 9)"));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace rgbdcal
