// libFuzzer target: every ndi/ decoder must be a total function on arbitrary bytes (no crash, no
// read past the buffer, no undefined behaviour: built with -fsanitize=fuzzer,address,undefined),
// and what BX decodes must re-encode to the same bytes.
//
//   make fuzz                      # 60 s from the seeds below
//   build-fuzz/bin/ndi_reply_fuzz -runs=200000 -dict=tests/fuzz/ndi_reply.dict
#include "ndi/bx_reply.h"
#include "ndi/command.h"
#include "ndi/port_handle_replies.h"
#include "ndi/reply.h"
#include "ndi/rom_file.h"
#include "ndi/tx_reply.h"
#include "ndi/version_replies.h"

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <string_view>

namespace {

using namespace ostnav::ndi;

void Check(bool condition) {
  if (!condition) std::abort();
}

// A decoded BX reply re-encodes to exactly the bytes it came from, except that unused bits of
// the strays' last out-of-volume byte (which the decoder ignores) come back as zero.
void CheckBxRoundTrip(std::span<const std::uint8_t> bytes, std::uint16_t option) {
  const Result<TrackingReply> reply = DecodeBxReply(bytes, option);
  if (!reply) return;
  const std::vector<std::uint8_t> again = EncodeBxReply(reply.value(), option);
  Check(again.size() == bytes.size());
  if (reply->strays.empty()) {
    Check(std::equal(again.begin(), again.end(), bytes.begin()));
    return;
  }
  const Result<TrackingReply> twice = DecodeBxReply(again, option);
  Check(twice.ok() && twice->strays.size() == reply->strays.size());
  for (std::size_t i = 0; i < reply->strays.size(); ++i) {
    Check(twice->strays[i].out_of_volume == reply->strays[i].out_of_volume);
    Check(*twice->strays[i].position_mm == *reply->strays[i].position_mm);
  }
}

// A decoded TX reply re-encodes to a frame that decodes to the same records.
void CheckTxRoundTrip(std::string_view text, std::uint16_t option) {
  const Result<TrackingReply> reply = DecodeTxReply(text, option);
  if (!reply) return;
  const Result<TrackingReply> again = DecodeTxReply(EncodeTxReply(reply.value(), option), option);
  Check(again.ok() && again->handles.size() == reply->handles.size() &&
        again->strays.size() == reply->strays.size() &&
        again->system_status == reply->system_status);
  for (std::size_t i = 0; i < reply->handles.size(); ++i) {
    Check(again->handles[i].ndi_pose == reply->handles[i].ndi_pose);
    Check(again->handles[i].frame_number == reply->handles[i].frame_number);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const std::string_view text(reinterpret_cast<const char*>(data), size);

  (void)CompleteReplyLength(bytes);
  (void)DecodeAsciiReply(text);
  (void)DecodeOkayReply(text);
  (void)ParseCommand(text);
  (void)DecodePhrqReply(text);
  (void)DecodePhsrReply(text);
  (void)DecodeApiRevReply(text);
  (void)DecodeVerReply(text);
  (void)ParsePvwrParameters(text);
  for (const std::uint16_t option : {0x0001, 0x0025, 0x007F}) (void)DecodePhinfReply(text, option);
  for (const std::uint16_t option : {0x0001, 0x0801, 0x1001, 0x1801}) {
    CheckBxRoundTrip(bytes, option);
    CheckTxRoundTrip(text, option);
  }
  // The framer's length, when complete, is a prefix the decoders accept or reject cleanly.
  const Result<std::size_t> length = CompleteReplyLength(bytes);
  if (length && length.value() > 0) {
    Check(length.value() <= size);
    (void)DecodeBxReply(bytes.first(length.value()));
  }
  try {
    (void)ParseRom(bytes, "fuzz");
  } catch (const ToolDefinitionError&) {
  }
  return 0;
}
