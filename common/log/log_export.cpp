#include "log/log_export.h"

#include <iostream>
#include <memory>

#include "data/depth_dataset.h"
#include "dds/topics.h"
#include "depth_framePubSubTypes.h"
#include "messages/cdr.h"
#include "messages/experience_layout.h"

namespace navrl::log {

std::uint64_t export_depth_frames(const std::string& path, const std::string& output, LogFilter f) {
  const LogReader reader(path);
  f.topic_suffixes = {dds::topic_suffix(dds::TopicKind::kDepthFrame)};
  std::unique_ptr<data::DepthDatasetWriter> out;
  msg::DepthFrame frame;
  std::uint64_t n = 0;
  reader.for_each(f, [&](const LogMessage& m) {
    if (!messages::from_cdr<msg::DepthFramePubSubType>(m.data.data(), m.data.size(), frame) ||
        !messages::check_depth_frame(frame).empty()) {
      std::cerr << "log export: skipped malformed depth frame (message " << m.id << ")\n";
      return true;
    }
    if (!out) {
      data::DatasetMeta meta;
      meta.width = static_cast<int>(frame.width());
      meta.height = static_cast<int>(frame.height());
      meta.max_range_m = frame.max_range_mm() / 1000.0;
      meta.created_by = "navrl log export " + path;
      out = std::make_unique<data::DepthDatasetWriter>(output, meta);
    }
    out->append_mm(frame.depth_mm().data(), static_cast<int>(frame.curriculum_level()));
    ++n;
    return true;
  });
  if (!out) throw LogError("log export: '" + path + "' has no depth frames to export");
  out->close();
  return n;
}

}  // namespace navrl::log
