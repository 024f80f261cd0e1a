#include "rgbdcal/target/annotate.h"

#include <opencv2/imgproc.hpp>
#include <string>

namespace rgbdcal {
namespace {

// Colours in RGB order (the image is RGB).
const cv::Scalar kGreen(40, 220, 40);
const cv::Scalar kRed(230, 30, 30);
const cv::Scalar kBlue(40, 90, 255);
const cv::Scalar kGrey(150, 150, 150);
const cv::Scalar kYellow(240, 220, 20);
const cv::Scalar kMagenta(230, 40, 230);

cv::Point Px(const Eigen::Vector2d& p) {
  // Sub-pixel drawing with 4 fractional bits; pixel centres at integers.
  return cv::Point(static_cast<int>(std::lround(p.x() * 16)),
                   static_cast<int>(std::lround(p.y() * 16)));
}

}  // namespace

void DrawView(const ViewResult& view, const RigSpec& rig, const Intrinsics* intrinsics,
              cv::Mat* rgb) {
  if (rgb->type() == CV_8UC1) cv::cvtColor(*rgb, *rgb, cv::COLOR_GRAY2RGB);
  constexpr int kShift = 4;
  const int thickness = std::max(1, rgb->cols / 900);
  for (const MarkerDetection& marker : view.detection.markers) {
    const cv::Scalar colour = marker.board >= 0 ? kGreen : kGrey;
    for (int j = 0; j < 4; ++j) {
      cv::line(*rgb, Px(marker.corners[j]), Px(marker.corners[(j + 1) % 4]), colour, thickness,
               cv::LINE_AA, kShift);
    }
    cv::circle(*rgb, Px(marker.corners[0]), 3 << kShift, kYellow, thickness, cv::LINE_AA, kShift);
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& c : marker.corners) centre += c / 4;
    cv::putText(*rgb, std::to_string(marker.id),
                cv::Point(static_cast<int>(centre.x()) - 6, static_cast<int>(centre.y()) + 4),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, kBlue, 1, cv::LINE_AA);
  }
  // Dropped markers (their board's layout puts them elsewhere): outlined and crossed out.
  for (const MarkerDetection& marker : view.detection.inconsistent_markers) {
    for (int j = 0; j < 4; ++j) {
      cv::line(*rgb, Px(marker.corners[j]), Px(marker.corners[(j + 1) % 4]), kMagenta, thickness,
               cv::LINE_AA, kShift);
    }
    cv::line(*rgb, Px(marker.corners[0]), Px(marker.corners[2]), kMagenta, thickness, cv::LINE_AA,
             kShift);
    cv::line(*rgb, Px(marker.corners[1]), Px(marker.corners[3]), kMagenta, thickness, cv::LINE_AA,
             kShift);
    cv::putText(*rgb, std::to_string(marker.id) + "?",
                cv::Point(static_cast<int>(marker.corners[1].x()) + 2,
                          static_cast<int>(marker.corners[1].y()) - 2),
                cv::FONT_HERSHEY_SIMPLEX, 0.35, kMagenta, 1, cv::LINE_AA);
  }
  for (const CharucoCornerDetection& corner : view.detection.charuco_corners) {
    cv::circle(*rgb, Px(corner.pixel), 2 << kShift, kRed, thickness, cv::LINE_AA, kShift);
  }
  if (intrinsics == nullptr) return;
  for (const BoardViewResult& board : view.boards) {
    if (!board.has_pnp || !board.pnp.summary.success) continue;
    const BoardSpec& spec = rig.boards[board.board];
    const double length = 2 * spec.square_length;
    const Rigid3d& cam_from_board = board.pnp.cam_from_board;
    const Eigen::Vector2d origin = intrinsics->Project(cam_from_board * Eigen::Vector3d::Zero());
    const Eigen::Vector3d axes[3] = {Eigen::Vector3d(length, 0, 0), Eigen::Vector3d(0, length, 0),
                                     Eigen::Vector3d(0, 0, length)};
    const cv::Scalar colours[3] = {kRed, kGreen, kBlue};
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector2d tip = intrinsics->Project(cam_from_board * axes[a]);
      if (!origin.allFinite() || !tip.allFinite()) continue;
      cv::line(*rgb, Px(origin), Px(tip), colours[a], 2 * thickness, cv::LINE_AA, kShift);
    }
    if (origin.allFinite()) {
      cv::putText(*rgb, board.name,
                  cv::Point(static_cast<int>(origin.x()) + 6, static_cast<int>(origin.y()) - 6),
                  cv::FONT_HERSHEY_SIMPLEX, 0.6, kYellow, 2, cv::LINE_AA);
    }
  }
}

}  // namespace rgbdcal
