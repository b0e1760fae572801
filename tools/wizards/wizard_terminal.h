#pragma once
// The wizards' terminal: what to do next, a live status line (tool visibility and the capture's
// progress bar), and the accept/reject question. On a terminal the status line is redrawn in
// place; into a file or a pipe (scripts, tests) a status line is printed only when it changes
// and at most twice a second, so logs stay readable.

#include <iosfwd>
#include <string>

namespace ostnav::wizards {

// Joins text pieces with +=, not operator+ (GCC 12 -O3 warns falsely on "x" + std::string).
template <typename... Parts>
std::string Cat(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

// How the accept/reject question is answered: by the user on stdin, or fixed by --yes / --no.
enum class Answer { kAsk, kYes, kNo };

class WizardTerminal {
 public:
  WizardTerminal(std::istream& in, std::ostream& out, Answer answer, bool redraw_in_place);

  // A numbered step of the wizard: "step 2: pivot the stylus ..." on its own line.
  void Step(const std::string& what);
  // A line of text (results, notes).
  void Say(const std::string& text);
  // The live status line (replaces the previous one). `force`: shown even if within the
  // half-second throttle (the last line of a capture).
  void Status(const std::string& line, bool force = false);
  // Ends the live status line, so the next text starts on a new line.
  void EndStatus();
  // Asks `question` [y/n]; --yes / --no answer without reading. End of input is a no.
  bool Ask(const std::string& question);

 private:
  std::istream& in_;
  std::ostream& out_;
  Answer answer_;
  bool redraw_in_place_;
  int step_ = 0;
  bool status_open_ = false;
  std::string last_status_;
  double last_status_s_ = -1e9;
};

// "[##########..........]  12 of 40": a bar of `width` characters.
std::string ProgressBar(int done, int wanted, int width = 30);

}  // namespace ostnav::wizards
