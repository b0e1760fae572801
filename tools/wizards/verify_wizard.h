#pragma once
// `ostnav-verify --live`: the S1 accuracy-block verification with a real tracker, through a
// running ostnav-server (issue 9). The stylus is pivot- and axis-calibrated (the server applies
// StylusTipToStylus and streams StylusTipToReference) and the block registered (the
// registration file the points or surface wizard saved, holding ReferenceToImage or
// ImageToReference). The wizard asks for one hole at a time, by id, region and position:
//  - the target (taper) holes first: the tip held still in the hole for a moment while the
//    shaft rocks (the hands-free landmark rule of calibration/landmark_detector.h) gives the
//    distance error;
//  - then the through holes: the stylus slid into the hole and held still (verify/shaft_dwell.h)
//    gives the angular error, the shaft (the tip frame's -Z) against the hole's axis.
// Each still stylus is judged against the hole asked for (verify/live_touches.h: counted, in
// another hole, far, or elsewhere), with the progress and the running errors. Holes 9 mm apart
// can be told apart: the hole asked for is the one expected. At the end: the per-region table of
// S1 and the same report as --simulate (holes.csv, summary.json, report.html;
// verify/accuracy_report.h) for the holes measured.
//
//   ostnav-verify --live --server H:P --registration REG.json --out DIR [--secret-file F]
//                 [--tool Stylus] [--reference Reference] [--image-frame Image]
//                 [--holes 100] [--through-holes 30] [--dwell-s 1] [--tip-radius-mm 0]
//                 [--gate-mm 5] [--far-gate-mm 20] [--timeout-s 1800]
//                 [--max-mean-distance-mm 0.5] [--max-mean-angle-deg 0.6] [--json]
//
// Exit codes: 0 every hole measured and the mean errors within the limits; 2 refused input
// (command line, registration file) or a verification that failed (over a limit, holes not
// measured); 1 other errors (the server unreachable, not streaming the tip).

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
