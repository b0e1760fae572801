#pragma once
// Recovery of a PLUS sequence file cut short: a recording whose writer died inside a flush (a power
// loss, a full disk) or whose header count was not rewritten. SequenceWriter (sequence_file.h)
// extends a tracking recording in place (one with pixels it rewrites atomically): the new frame
// lines, then `ElementDataFile = LOCAL`, then the header's frame count. A crash between those
// writes leaves a file ReadSequenceFile refuses (rightly: it does not say what it holds), although
// every frame flushed before is still there.
//
//   const RecoveredSequence recovered = RecoverSequenceFile("session.igs.mha");
//   WriteSequenceFile("session-recovered.igs.mha", recovered.sequence);
//
// Recovery keeps the header and every frame whose lines are all complete (a frame with fewer
// lines than the frame before it, or a partial last line, is the one the crash cut), and sets
// DimSize's frame count to the frames kept. Only tracking recordings (no pixels, as the server
// and the simulator write): an image block cut short cannot be told from one that is whole.

#include "core/sequence_file.h"

#include <cstddef>
#include <filesystem>
#include <string>

namespace ostnav {

struct RecoveredSequence {
  Sequence sequence;
  bool intact = false;             // the file read as it was: nothing to recover
  std::string problem;             // why it did not read as it was (empty when intact)
  std::size_t frames_dropped = 0;  // frames with lines in the file but incomplete (the last)
};

// Throws SequenceFileError when the header itself is damaged, when the file holds pixels, or when
// what is left still does not read (the message says which).
RecoveredSequence RecoverSequenceFile(const std::filesystem::path& path);
RecoveredSequence RecoverSequence(std::string_view bytes, std::string_view source_name);

}  // namespace ostnav
