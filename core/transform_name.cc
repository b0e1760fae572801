#include "core/transform_name.h"

#include <vector>

namespace ostnav {
namespace {

bool IsUpper(char c) {
  return c >= 'A' && c <= 'Z';
}
bool IsAlnum(char c) {
  return IsUpper(c) || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

// Positions of every "To" followed by an upper-case letter.
std::vector<std::size_t> SplitPositions(std::string_view name) {
  std::vector<std::size_t> positions;
  for (std::size_t i = 0; i + 2 < name.size(); ++i) {
    if (name[i] == 'T' && name[i + 1] == 'o' && IsUpper(name[i + 2])) positions.push_back(i);
  }
  return positions;
}

}  // namespace

std::string FrameNameProblem(std::string_view frame) {
  if (frame.empty()) return "frame name is empty";
  if (!IsUpper(frame.front())) {
    return "frame name '" + std::string(frame) + "' does not start with an upper-case letter";
  }
  for (char c : frame) {
    if (!IsAlnum(c)) {
      return "frame name '" + std::string(frame) +
             "' has a character that is not a letter or digit";
    }
  }
  return {};
}

TransformName::TransformName(std::string from, std::string to)
    : from_(std::move(from)), to_(std::move(to)) {
  if (std::string problem = FrameNameProblem(from_); !problem.empty()) {
    throw TransformNameError("'From' " + problem);
  }
  if (std::string problem = FrameNameProblem(to_); !problem.empty()) {
    throw TransformNameError("'To' " + problem);
  }
  // A frame that itself contains "To" + upper case would make the joined name ambiguous.
  if (SplitPositions(ToString()).size() != 1) {
    throw TransformNameError("frames '" + from_ + "' and '" + to_ +
                             "' do not make an unambiguous name: '" + ToString() +
                             "' has more than one 'To' followed by an upper-case letter");
  }
}

TransformName TransformName::Parse(std::string_view name) {
  const std::vector<std::size_t> splits = SplitPositions(name);
  if (splits.empty()) {
    throw TransformNameError("transform name '" + std::string(name) +
                             "' has no 'To' followed by an upper-case letter (expected FromToTo)");
  }
  if (splits.size() > 1) {
    throw TransformNameError("transform name '" + std::string(name) +
                             "' is ambiguous: " + std::to_string(splits.size()) +
                             " places where 'To' is followed by an upper-case letter");
  }
  const std::size_t at = splits.front();
  try {
    return TransformName(std::string(name.substr(0, at)), std::string(name.substr(at + 2)));
  } catch (const TransformNameError& e) {
    throw TransformNameError("transform name '" + std::string(name) + "': " + e.what());
  }
}

}  // namespace ostnav
