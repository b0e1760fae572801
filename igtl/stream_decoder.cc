#include "igtl/stream_decoder.h"

namespace ostnav::igtl {

StreamDecoder::StreamDecoder(std::uint64_t max_body_size) : max_body_size_(max_body_size) {}

void StreamDecoder::Feed(std::span<const std::uint8_t> bytes) {
  if (failed()) return;
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

StreamError StreamDecoder::Fail(StreamError::Kind kind, std::string message) {
  fatal_error_ = StreamError{kind, true, consumed_, std::move(message)};
  buffer_.clear();
  buffer_.shrink_to_fit();
  head_ = 0;
  return *fatal_error_;
}

void StreamDecoder::Consume(std::size_t bytes) {
  head_ += bytes;
  consumed_ += bytes;
  // Move the tail to the front only when the consumed part dominates, so a long run of small
  // messages costs amortised O(1) per byte.
  if (head_ == buffer_.size()) {
    buffer_.clear();
    head_ = 0;
  } else if (head_ > 4096 && head_ > buffer_.size() / 2) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

std::optional<StreamItem> StreamDecoder::Next() {
  if (fatal_error_) return *fatal_error_;
  const std::span<const std::uint8_t> available(buffer_.data() + head_, buffer_.size() - head_);

  if (!pending_) {
    if (available.size() < kHeaderSize) return std::nullopt;
    try {
      pending_ = DecodeHeader(available.first(kHeaderSize));
    } catch (const ProtocolError& e) {
      return Fail(StreamError::Kind::kNotAHeader,
                  std::string(e.what()) + " at stream byte " + std::to_string(consumed_));
    }
    if (pending_->body_size > max_body_size_) {
      const std::string what = Describe(pending_->type, pending_->device_name);
      const std::uint64_t size = pending_->body_size;
      pending_.reset();
      return Fail(StreamError::Kind::kBodyTooLarge,
                  what + " at stream byte " + std::to_string(consumed_) + ": BODY_SIZE " +
                      std::to_string(size) + " is over the limit of " +
                      std::to_string(max_body_size_) + " bytes");
    }
  }

  const std::size_t body_size = static_cast<std::size_t>(pending_->body_size);
  if (available.size() - kHeaderSize < body_size) return std::nullopt;

  const Header header = std::move(*pending_);
  pending_.reset();
  const std::uint64_t offset = consumed_;
  std::optional<StreamItem> item;
  try {
    item = DecodeBody(header, available.subspan(kHeaderSize, body_size));
  } catch (const CrcMismatch& e) {
    item = StreamError{StreamError::Kind::kBadCrc, false, offset,
                       std::string(e.what()) + " at stream byte " + std::to_string(offset)};
  } catch (const ProtocolError& e) {
    item = StreamError{StreamError::Kind::kBadFraming, false, offset,
                       std::string(e.what()) + " at stream byte " + std::to_string(offset)};
  }
  Consume(kHeaderSize + body_size);
  return item;
}

}  // namespace ostnav::igtl
