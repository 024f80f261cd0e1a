// The ROS 2 messages a camera driver's recording needs, in CDR: the serialization rosbag2 stores
// (OMG XCDR version 1, plain CDR: a 4-byte encapsulation header {0x00, 0x00 big-endian | 0x01
// little-endian, options 0x00 0x00}, then the fields, each primitive aligned to its own size
// counted from the end of that header; strings as a uint32 length that includes the terminating
// NUL; sequences as a uint32 count, then the elements).
//
// They decode into the structs the ROS 1 layout decodes into (RsImage, sensor_msgs::CameraInfo,
// tf2_msgs::TFMessage), so both layouts share every check after decoding. The fields are the same
// in ROS 1 and ROS 2 but for the header: ROS 2's has no seq, its stamp is builtin_interfaces/Time
// {int32 sec, uint32 nanosec}, and CameraInfo's d, k, r, p are ROS 1's D, K, R, P.
//
// Decoding checks every length against the bytes left before it allocates, so a corrupt message
// costs an error, not memory.
#pragma once

#include <sensor_msgs/CameraInfo.h>
#include <tf2_msgs/TFMessage.h>

#include <cstdint>
#include <vector>

#include "rgbdcal/io/realsense_msgs.h"

namespace rgbdcal::internal {

// sensor_msgs/msg/Image. `header_only`: stops after the encoding (frame_id, height, width,
// encoding and stamp are set; pixels empty). Otherwise the pixels as RsImage's ROS 1 reader gives
// them (packed rows of EncodingLayout's type), with the same checks: known encoding, step * height
// = data size, step >= width * bytes per pixel, no big-endian 16-bit data. seq is 0; stamp_sec
// takes a negative sec as 0. Throws MessageFormatError naming the problem (truncated, an impossible
// length, a bad encapsulation header).
RsImage DecodeRos2Image(const uint8_t* data, size_t size, bool header_only = false);
// sensor_msgs/msg/CameraInfo (header.seq 0).
sensor_msgs::CameraInfo DecodeRos2CameraInfo(const uint8_t* data, size_t size);
// tf2_msgs/msg/TFMessage.
tf2_msgs::TFMessage DecodeRos2TfMessage(const uint8_t* data, size_t size);
// sensor_msgs/msg/CompressedImage (seq 0); its data is not decompressed (ros_compressed_image.h).
RsCompressedImage DecodeRos2CompressedImage(const uint8_t* data, size_t size);

// Little-endian CDR, as a ROS 2 node on x86 or ARM publishes. The image's pixels are written as
// packed rows (step = width * bytes per pixel; `image.step` is ignored).
std::vector<uint8_t> EncodeRos2Image(const RsImage& image);
std::vector<uint8_t> EncodeRos2CameraInfo(const sensor_msgs::CameraInfo& info);
std::vector<uint8_t> EncodeRos2TfMessage(const tf2_msgs::TFMessage& message);
std::vector<uint8_t> EncodeRos2CompressedImage(const RsCompressedImage& image);

// The types' definitions as rosbag2 stores them in MCAP schemas (encoding "ros2msg"): the type's
// .msg text, then each type it uses after a line of 80 '=' and "MSG: <package>/<Type>".
extern const char* const kRos2ImageDefinition;            // sensor_msgs/msg/Image
extern const char* const kRos2CameraInfoDefinition;       // sensor_msgs/msg/CameraInfo
extern const char* const kRos2TfMessageDefinition;        // tf2_msgs/msg/TFMessage
extern const char* const kRos2CompressedImageDefinition;  // sensor_msgs/msg/CompressedImage

}  // namespace rgbdcal::internal
