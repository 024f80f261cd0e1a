#include "rgbdcal/target/rig.h"

#include <set>

#include "rgbdcal/util/error.h"

namespace rgbdcal {
namespace {

Rigid3d Translation(double x, double y, double z) {
  return Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x, y, z));
}

Rigid3d Rotation(const Eigen::Vector3d& axis, double deg) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(deg), axis)),
                 Eigen::Vector3d::Zero());
}

}  // namespace

void RigSpec::Check() const {
  if (boards.empty()) throw InputError("boards: the rig has no boards");
  std::set<std::string> names;
  for (size_t i = 0; i < boards.size(); ++i) {
    const std::string where = "boards[" + std::to_string(i) + "]" +
                              (boards[i].name.empty() ? "" : " (" + boards[i].name + ")");
    boards[i].Check(where);
    if (!names.insert(boards[i].name).second) {
      throw InputError(where + ": name: board name '" + boards[i].name + "' is used twice");
    }
  }
  for (const auto& [view, name] : views) {
    const std::string where = "views." + std::to_string(view);
    if (view < 0) throw InputError(where + ": camera positions must be non-negative");
    if (!FindBoard(name)) {
      throw InputError(where + ": unknown board '" + name + "'");
    }
  }
}

std::optional<int> RigSpec::FindBoard(const std::string& name) const {
  for (size_t i = 0; i < boards.size(); ++i) {
    if (boards[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::optional<int> RigSpec::BoardForView(int view) const {
  const auto it = views.find(view);
  if (it == views.end()) return std::nullopt;
  return FindBoard(it->second);
}

bool RigSpec::BoardsShareIds(int a, int b) const {
  const BoardSpec& x = boards.at(a);
  const BoardSpec& y = boards.at(b);
  return x.dictionary == y.dictionary && x.first_marker_id < y.EndMarkerId() &&
         y.first_marker_id < x.EndMarkerId();
}

Eigen::Vector3d RigSpec::MarkerCornerInRig(int board, int label) const {
  const BoardSpec& spec = boards.at(board);
  return spec.rig_from_board * MarkerCornerInBoard(spec, label);
}

Rigid3d RigSpec::BoardFromBoard(int a, int b) const {
  return boards.at(a).rig_from_board.Inverse() * boards.at(b).rig_from_board;
}

Rigid3d LegacyBoardFromBoard(double board_height) {
  return Translation(0, board_height, 0) * Rotation(Eigen::Vector3d::UnitX(), 180);
}

Rigid3d ConvertLegacyFaceTransform(const Rigid3d& legacy_a_from_legacy_b, double height_a,
                                   double height_b) {
  return LegacyBoardFromBoard(height_a).Inverse() * legacy_a_from_legacy_b *
         LegacyBoardFromBoard(height_b);
}

RigSpec PaperCuboidRig() {
  RigSpec rig;
  BoardSpec board;  // the defaults are the paper's board
  const double h = board.height();
  // Paper §2.4.4, eq. 12-13, in the legacy board frame (Eigen order: translate, then rotate).
  const Rigid3d legacy_front_from_top = Translation(0.280, 0.187, -0.190) *
                                        Rotation(Eigen::Vector3d::UnitY(), 180) *
                                        Rotation(Eigen::Vector3d::UnitX(), -90);
  const Rigid3d legacy_front_from_back =
      Translation(0.280, 0.000, -0.200) * Rotation(Eigen::Vector3d::UnitY(), 180);
  BoardSpec front = board, top = board, back = board;
  front.name = "front";
  top.name = "top";
  back.name = "back";
  top.rig_from_board = ConvertLegacyFaceTransform(legacy_front_from_top, h, h);
  back.rig_from_board = ConvertLegacyFaceTransform(legacy_front_from_back, h, h);
  rig.boards = {front, top, back};
  rig.views = {{0, "front"}, {1, "front"}, {2, "top"}, {3, "top"}, {4, "back"}, {5, "back"}};
  return rig;
}

RigSpec PaperDoubleSidedRig() {
  RigSpec rig;
  BoardSpec board;
  const double h = board.height();
  // Paper §2.6: 180 deg about y and 280 mm in x; the back plate is 1.2 mm behind the front one,
  // i.e. at legacy z = -1.2 mm (legacy z points out of the front face, as the cuboid's back face
  // at z = -200 mm shows).
  const Rigid3d legacy_front_from_back =
      Translation(0.280, 0.000, -0.0012) * Rotation(Eigen::Vector3d::UnitY(), 180);
  BoardSpec front = board, back = board;
  front.name = "front";
  back.name = "back";
  back.rig_from_board = ConvertLegacyFaceTransform(legacy_front_from_back, h, h);
  rig.boards = {front, back};
  rig.views = {{0, "front"}, {1, "front"}, {2, "front"}, {3, "front"}, {4, "back"}, {5, "back"}};
  return rig;
}

RigSpec HandEyeBoardRig() {
  RigSpec rig;
  rig.boards = {BoardSpec()};
  return rig;
}

}  // namespace rgbdcal
