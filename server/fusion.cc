#include "server/fusion.h"

#include "core/transform_name.h"

#include <optional>

namespace ostnav::server {

void Fusion::AddSource(const std::string& device,
                       const std::vector<LiveTransformSpec>& transforms) {
  for (const LiveTransformSpec& spec : transforms) {
    std::optional<TransformName> name;
    try {
      name = TransformName::Parse(spec.name);
    } catch (const TransformNameError& e) {
      throw FusionError("device \"" + device + "\" feeds \"" + spec.name +
                        "\", which is not a transform name: " + e.what());
    }
    for (const std::string& key : {name->ToString(), name->Inverse().ToString()}) {
      const auto it = source_.find(key);
      if (it == source_.end()) continue;
      std::string message = "the live transform " + spec.name + " is fed by two devices, \"";
      message += it->second;
      message += "\" and \"";
      message += device;
      message +=
          "\": fusing two sources of one tool is not supported yet (server/fusion.h), so give "
          "each tool one device";
      throw FusionError(message);
    }
    source_[name->ToString()] = device;
    source_[name->Inverse().ToString()] = device;
    outputs_.push_back(spec);
  }
}

TimedPose Fusion::Fuse(const std::string& device, const LiveSample& sample) const {
  const auto it = source_.find(sample.transform_name);
  if (it == source_.end() || it->second != device) {
    throw FusionError("device \"" + device + "\" does not feed " + sample.transform_name);
  }
  return sample.pose;  // one source: the identity pass-through
}

std::string Fusion::SourceOf(const std::string& transform) const {
  const auto it = source_.find(transform);
  return it == source_.end() ? std::string() : it->second;
}

}  // namespace ostnav::server
