#pragma once
// PLUS sequence metafiles (`.igs.mha`): recordings of tracked frames, readable by PLUS and 3D
// Slicer. See /work/shared/ref/sequence-metafile.md for the format.
//
// A file is a MetaImage text header of `Key = Value` lines, then the pixel block. Per-frame
// values are header lines named `Seq_Frame<index>_<Name>`:
//   Seq_Frame0003_StylusToTrackerTransform       = 16 numbers, a row-major 4x4 matrix
//   Seq_Frame0003_StylusToTrackerTransformStatus = OK | MISSING | INVALID | ...
//   Seq_Frame0003_Timestamp, _UnfilteredTimestamp (s), _FrameNumber (device counter)
//   anything else (ImageStatus, free text such as `Stylus`) is kept verbatim.
// A transform named AToB maps points from frame A to frame B (millimetres), as everywhere.
//
// Decisions a reader of recordings must know:
// - A transform field without its status field is read as INVALID, and a warning naming the
//   field is logged once per file: a pose whose validity is unknown is never presented as valid
//   (IGSIO also leaves such a status at TOOL_INVALID). The writer then writes the status INVALID.
// - Matrices are kept raw, as written: INVALID frames may hold garbage. Only OkTransform() turns
//   a matrix into a Rigid3, and only when its status is OK.
// - Status names are read by PoseStatusFromString (PLUS's OUT_OF_VIEW reads as MISSING, ...) and
//   written by ToString; an unknown status is an error.
// - Only tracking-style files are read: NDims = 3, ElementDataFile = LOCAL (the pixel bytes in
//   the same file), raw or one zlib stream. Pixel bytes are kept, not interpreted.

#include "core/pose_status.h"
#include "core/rigid_transform.h"

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav {

// A file that cannot be read or written. The message names the file, the line number where one
// applies, and the problem: "TransformInterpolationTest.igs.mha:17:
// Seq_Frame0003_ProbeToTrackerTransform: expected 16 numbers in a 4x4 matrix, found 12".
class SequenceFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A `Name = value` pair kept as text (header fields we do not interpret, per-frame free text).
struct SequenceField {
  std::string name;
  std::string value;
  bool operator==(const SequenceField&) const = default;
};

// One recorded transform of one frame: `<name>Transform` and `<name>TransformStatus`.
struct SequenceTransform {
  std::string name;  // "StylusToTracker": the field name without the "Transform" suffix
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();  // raw, as written (row-major in file)
  PoseStatus status = PoseStatus::kInvalid;
  bool operator==(const SequenceTransform&) const = default;
};

struct SequenceFrame {
  double timestamp_s = 0.0;  // `Timestamp` (filtered), required
  std::optional<double> unfiltered_timestamp_s;
  std::optional<std::int64_t> frame_number;
  std::vector<SequenceTransform> transforms;  // in file order
  std::vector<SequenceField> fields;          // every other per-frame field, in file order

  // nullptr if this frame has no transform of that name.
  const SequenceTransform* FindTransform(std::string_view name) const;
  bool operator==(const SequenceFrame&) const = default;
};

// The pixel block: `DimSize = width height <frame count>`, `ElementType`,
// `ElementNumberOfChannels`. Tracking-only files hold 0 0 N (no bytes) or 1 1 N MET_UCHAR (one
// dummy byte per frame). Bytes are stored decompressed, frame after frame.
struct SequencePixels {
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::string element_type = "MET_UCHAR";  // MET_UCHAR, MET_SHORT, MET_FLOAT, ... or MET_OTHER
  std::uint64_t channels = 1;
  bool byte_order_msb = false;  // BinaryDataByteOrderMSB; bytes are kept as they are
  std::vector<std::uint8_t> bytes;
  bool operator==(const SequencePixels&) const = default;
};

struct Sequence {
  // Header fields that are not interpreted here (AnatomicalOrientation, ElementSpacing,
  // UltrasoundImageOrientation, CustomFrameFieldNames, ...), in file order.
  std::vector<SequenceField> header_fields;
  std::vector<SequenceFrame> frames;
  SequencePixels pixels;

  // The transform `name` of frame `frame_index` as a validated rigid transform, only if its
  // status is OK; nullopt if it is not OK or the frame has no such transform. Throws
  // SequenceFileError naming the frame and field if an OK matrix is not rigid (FromMatrix), and
  // std::out_of_range if there is no such frame.
  std::optional<Rigid3> OkTransform(std::size_t frame_index, std::string_view name) const;

  bool operator==(const Sequence&) const = default;
};

// Bytes per element of a MetaIO element type (MET_UCHAR -> 1, MET_DOUBLE -> 8, MET_OTHER -> 0);
// nullopt for a type we do not know.
std::optional<std::uint64_t> MetaElementSize(std::string_view element_type);

// Parses a whole file held in memory. `source_name` is used in error messages. Throws
// SequenceFileError.
Sequence ParseSequence(std::string_view bytes, std::string_view source_name);
// Reads and parses a file. Throws SequenceFileError (also when the file cannot be read).
Sequence ReadSequenceFile(const std::filesystem::path& path);

struct SequenceWriteOptions {
  bool compress = false;  // the pixel block as one zlib stream (CompressedData = True)
};

// The per-frame lines of frame `frame_index` (`Seq_Frame0003_... = ...\n` each), as the writer
// emits them: Timestamp, UnfilteredTimestamp, FrameNumber, each transform and its status, then
// the other fields. Numbers in shortest round-trip form.
std::string FormatFrameFields(const SequenceFrame& frame, std::size_t frame_index);

// The whole file in PLUS's layout: ObjectType first, padded CompressedDataSize and DimSize,
// Kinds, ElementType, the other header fields, the frame fields, `ElementDataFile = LOCAL` last,
// then the pixel bytes. Throws SequenceFileError if the sequence cannot be written faithfully
// (a field name or value that would not read back the same, a pixel block of the wrong size).
std::string FormatSequence(const Sequence& sequence, const SequenceWriteOptions& options = {});

// Writes FormatSequence atomically (core/atomic_file.h) without keeping the previous version: a
// half-written file is never visible.
void WriteSequenceFile(const std::filesystem::path& path, const Sequence& sequence,
                       const SequenceWriteOptions& options = {});

// For recorders: frames are appended as they arrive and written to the file on Flush(). Each
// frame's lines are formatted once, when it is appended. After every flush the file is a complete
// PLUS sequence file of every frame so far; a crash between flushes loses only the frames
// appended since the last one. The first flush writes the whole file atomically
// (core/atomic_file.h); later ones depend on whether the recording has pixels:
//
// - Tracking-only recordings (no pixel bytes: 0 x 0 frames, as the server and simulator write)
//   are extended in place, at the cost of the new frames, not of the whole recording: the frame
//   lines and `ElementDataFile = LOCAL` are written from where the old `ElementDataFile` line
//   stood, then DimSize's frame count (and CompressedDataSize) are rewritten in the header, where
//   they stand in fixed-width fields (the value, then spaces to 20 characters, which PLUS and our
//   reader trim), and the file is synced. A crash within such a flush, between its writes, can
//   leave a file whose DimSize disagrees with its frames; the reader refuses it with the line,
//   and core/sequence_recovery.h (`ostnav-seq recover`) saves every complete frame. Only the new
//   frames' lines are kept in memory.
// - Recordings with pixels (images, or PLUS's one dummy byte per frame) are rewritten whole and
//   atomically at every flush, as WriteSequenceFile writes them: the pixel block follows the frame
//   lines, so an append would overwrite it in place, and an image block cut short by a crash
//   cannot be told from a whole one (recovery refuses images). Every flush costs the size of the
//   recording, and every frame's lines are kept in memory (small beside its pixels, which are
//   kept too).
class SequenceWriter {
 public:
  // `header` gives the header fields and the pixel geometry (width, height, element type,
  // channels); its frames and pixel bytes, if any, are appended first. Throws SequenceFileError
  // for a header that cannot be written.
  SequenceWriter(std::filesystem::path path, const Sequence& header,
                 SequenceWriteOptions options = {});
  ~SequenceWriter();
  SequenceWriter(SequenceWriter&& other) noexcept;
  SequenceWriter& operator=(SequenceWriter&& other) noexcept;
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;

  // `frame_pixels` must hold width * height * channels * element size bytes.
  void Append(const SequenceFrame& frame, const std::vector<std::uint8_t>& frame_pixels = {});
  std::size_t frame_count() const { return frame_count_; }

  // Brings the file up to date with every frame appended so far (nothing to do when it is).
  // Throws SequenceFileError naming the file; the next Flush tries the same writes again. Const
  // as before: it changes only the file and the writer's record of it. Like Append, one thread
  // at a time.
  void Flush() const;

 private:
  void RewriteWhole() const;   // the first flush, and every flush of a recording with pixels
  void AppendInPlace() const;  // later flushes of a tracking-only recording

  // What the file holds since the last flush, and where its growing parts stand.
  struct OnDisk {
    bool written = false;             // the first flush is done
    int fd = -1;                      // tracking only: open for appending after the first flush
    std::size_t frames = 0;           // frames in the file
    std::size_t tail = 0;             // offset of the `ElementDataFile = LOCAL` line
    std::size_t frame_count = 0;      // offset of DimSize's frame count field
    std::size_t compressed_size = 0;  // offset of CompressedDataSize's value field; 0: none
  };

  std::filesystem::path path_;
  SequenceWriteOptions options_;
  Sequence header_;                      // header fields and pixel geometry; no frames
  bool appends_in_place_ = true;         // no pixel bytes: later flushes append (see above)
  mutable std::string flushed_lines_;    // with pixels: the lines of the frames in the file
  mutable std::string unflushed_lines_;  // FormatFrameFields of the frames not yet in the file
  std::vector<std::uint8_t> pixels_;     // every frame's pixel bytes, in order
  std::size_t frame_count_ = 0;
  mutable OnDisk file_;
};

}  // namespace ostnav
