#include "tools/wizards/wizard_terminal.h"

#include "core/clock.h"

#include <algorithm>
#include <istream>
#include <ostream>

namespace ostnav::wizards {

WizardTerminal::WizardTerminal(std::istream& in, std::ostream& out, Answer answer,
                               bool redraw_in_place)
    : in_(in), out_(out), answer_(answer), redraw_in_place_(redraw_in_place) {}

void WizardTerminal::Step(const std::string& what) {
  EndStatus();
  out_ << "\nstep " << ++step_ << ": " << what << std::endl;
}

void WizardTerminal::Say(const std::string& text) {
  EndStatus();
  out_ << text << std::endl;
}

void WizardTerminal::Status(const std::string& line, bool force) {
  if (redraw_in_place_) {
    // Pad to the previous length so a shorter line leaves no tail of the old one.
    std::string padded = line;
    if (padded.size() < last_status_.size()) padded.resize(last_status_.size(), ' ');
    out_ << "\r" << padded << std::flush;
    status_open_ = true;
    last_status_ = line;
    return;
  }
  const double now_s = NowSeconds();
  if (line == last_status_ || (!force && now_s - last_status_s_ < 0.5)) return;
  out_ << line << std::endl;
  last_status_ = line;
  last_status_s_ = now_s;
}

void WizardTerminal::EndStatus() {
  if (status_open_) out_ << std::endl;
  status_open_ = false;
  last_status_.clear();
  last_status_s_ = -1e9;
}

bool WizardTerminal::Ask(const std::string& question) {
  EndStatus();
  out_ << question << " [y/n] " << std::flush;
  if (answer_ != Answer::kAsk) {
    const bool yes = answer_ == Answer::kYes;
    out_ << (yes ? "y (--yes)" : "n (--no)") << std::endl;
    return yes;
  }
  for (std::string reply; std::getline(in_, reply);) {
    reply.erase(0, reply.find_first_not_of(" \t"));
    if (reply == "y" || reply == "yes" || reply == "Y") return true;
    if (reply == "n" || reply == "no" || reply == "N") return false;
    out_ << "please answer y or n: " << std::flush;
  }
  out_ << "(no answer: no)" << std::endl;
  return false;
}

std::string ProgressBar(int done, int wanted, int width) {
  const int shown = std::clamp(done, 0, std::max(wanted, 0));
  const int filled = wanted > 0 ? shown * width / wanted : 0;
  std::string bar = "[";
  bar.append(static_cast<std::size_t>(filled), '#');
  bar.append(static_cast<std::size_t>(width - filled), '.');
  bar += "] ";
  bar += std::to_string(done);
  bar += " of ";
  bar += std::to_string(wanted);
  return bar;
}

}  // namespace ostnav::wizards
