#pragma once
// `ostnav-verify --live`: the accuracy-block verification with a real tracker, through a running
// ostnav-server (issue 9). The stylus is calibrated (the server applies StylusTipToStylus) and
// the block registered (the registration file the points or surface wizard saved, holding
// ReferenceToImage or ImageToReference). The wizard tells which hole of the block to touch next,
// by id, region and position; the technician holds the tip still in it for a second while
// rocking the shaft (the server's hands-free landmark capture); each touch is paired with its
// hole (verify/live_touches.h) and its distance error shown with the progress and the running
// error. At the end: the per-region table and the same report as --simulate (holes.csv,
// summary.json, report.html; verify/accuracy_report.h) for the holes touched.
//
//   ostnav-verify --live --server H:P --secret-file F --registration REG.json --out DIR
//                 [--tool Stylus] [--reference Reference] [--image-frame Image] [--holes 20]
//                 [--tip-radius-mm 0] [--gate-mm 5] [--timeout-s 600]
//                 [--max-mean-distance-mm 0.5] [--json]
//
// Exit codes: 0 every hole touched and the mean distance error within the limit; 2 refused input
// (command line, registration file) or a verification that failed (over the limit, holes not
// touched); 1 other errors (the server unreachable or refusing a command).

#include <iosfwd>
#include <string>
#include <vector>

namespace ostnav::wizards {

extern const char* const kLiveVerifyUsage;

// `args`: everything after the program name (with --live). Errors are printed on `err`; the
// wizard's text on `out` (on `err` with --json, which prints the summary on `out`).
int RunLiveVerification(const std::vector<std::string>& args, std::istream& in, std::ostream& out,
                        std::ostream& err);

}  // namespace ostnav::wizards
