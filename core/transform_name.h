#pragma once
// Transform names in PLUS's FromToTo form: "StylusToTracker" maps points given in the Stylus frame
// into the Tracker frame. The name is split at the single "To" that is followed by an upper-case
// letter; a frame name starts with an upper-case ASCII letter and continues with letters and
// digits. "ToolTipToStylus" splits into "ToolTip" and "Stylus" ("Too" is not a split).

#include <stdexcept>
#include <string>
#include <string_view>

namespace ostnav {

class TransformNameError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class TransformName {
 public:
  // Throws TransformNameError naming the frame and the reason if either frame name is not valid,
  // or if the two would not read back unambiguously from FromToTo.
  TransformName(std::string from, std::string to);

  // Throws TransformNameError with the reason when `name` has no split, more than one split, or
  // a frame name that is not valid.
  static TransformName Parse(std::string_view name);

  const std::string& from() const { return from_; }
  const std::string& to() const { return to_; }
  std::string ToString() const { return from_ + "To" + to_; }
  // "TrackerToStylus" for "StylusToTracker".
  TransformName Inverse() const { return TransformName(to_, from_); }

  bool operator==(const TransformName&) const = default;

 private:
  std::string from_;
  std::string to_;
};

// Empty if `frame` is a valid frame name, otherwise the reason.
std::string FrameNameProblem(std::string_view frame);

}  // namespace ostnav
