#include "server/recording/recorder.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/rigid_transform.h"

#include <chrono>
#include <ctime>
#include <system_error>
#include <utility>

namespace ostnav::server {
namespace {

constexpr std::string_view kSuffix = ".igs.mha";

// "folder/Recording_20261213_052103" without the suffix.
std::string WithoutSuffix(const std::filesystem::path& path) {
  std::string text = path.string();
  if (text.size() >= kSuffix.size() &&
      text.compare(text.size() - kSuffix.size(), kSuffix.size(), kSuffix) == 0) {
    text.resize(text.size() - kSuffix.size());
  }
  return text;
}

std::filesystem::path PartPath(const std::filesystem::path& base, std::size_t part) {
  if (part <= 1) return base;
  std::string text = WithoutSuffix(base);
  text += "_part";
  text += std::to_string(part);
  text += kSuffix;
  return text;
}

}  // namespace

std::string UtcFileStamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y%m%d_%H%M%S", &utc);
  return text;
}

Recorder::Recorder(FrameBus& bus, RecordingConfig config, std::vector<TransformName> publish,
                   RecorderOptions options)
    : bus_(bus), config_(std::move(config)), options_(options) {
  const std::vector<TransformName>& defaults =
      config_.transforms.empty() ? publish : config_.transforms;
  for (const TransformName& name : defaults) default_transforms_.push_back(name.ToString());
  if (options_.queue_frames == 0 || options_.max_frames_per_file == 0 ||
      !(options_.flush_interval_s > 0)) {
    throw std::invalid_argument(
        "recorder options: queue, part size and flush interval must be > 0");
  }
}

Recorder::~Recorder() {
  Stop();
}

std::filesystem::path Recorder::Start(const std::vector<std::string>& transforms,
                                      const std::string& prefix) {
  std::unique_lock lock(mutex_);
  if (recording_) {
    std::string message = "already recording to ";
    message += status_.file.string();
    throw RecorderError(message);
  }
  std::vector<std::string> names = transforms.empty() ? default_transforms_ : transforms;
  if (names.empty()) throw RecorderError("nothing to record: no transforms given or published");
  for (const std::string& name : names) {
    try {
      TransformName::Parse(name);
    } catch (const TransformNameError& error) {
      std::string message = "cannot record '";
      message += name;
      message += "': ";
      message += error.what();
      throw RecorderError(message);
    }
  }
  if (!FrameNameProblem(prefix).empty()) {
    std::string message = "recording prefix '";
    message += prefix;
    message += "' must be letters and digits, starting with a capital";
    throw RecorderError(message);
  }
  std::error_code error;
  std::filesystem::create_directories(config_.folder, error);
  if (error) {
    std::string message = "cannot create the recording folder ";
    message += config_.folder.string();
    message += ": ";
    message += error.message();
    throw RecorderError(message);
  }
  std::string stem = prefix;
  stem += "_";
  stem += UtcFileStamp();
  std::filesystem::path path = config_.folder / (stem + std::string(kSuffix));
  for (int n = 2; std::filesystem::exists(path); ++n) {
    path = config_.folder / (stem + "_" + std::to_string(n) + std::string(kSuffix));
  }

  status_ = RecordingStatus{};
  status_.recording = true;
  status_.file = path;
  status_.transforms = std::move(names);
  base_path_ = path;
  queue_.clear();
  recording_ = true;
  stopping_ = false;
  part_frames_ = 0;
  // The first part exists before Start returns, so a folder that cannot be written fails here.
  status_.files.push_back(path);
  try {
    writer_ = std::make_unique<SequenceWriter>(path, Sequence{});
    writer_->Flush();
  } catch (const std::exception& error) {
    recording_ = false;
    status_.recording = false;
    std::string message = "cannot write the recording: ";
    message += error.what();
    throw RecorderError(message);
  }
  writer_thread_ = std::thread([this] { RunWriter(); });
  OSTNAV_LOG_INFO("recording " << status_.transforms.size() << " transforms to " << path.string());
  // Not under mutex_: a frame being published holds the bus and waits for mutex_ in OnFrame.
  lock.unlock();
  subscription_ = bus_.Subscribe([this](const PublishedFrame& frame) { OnFrame(frame); });
  return path;
}

RecordingStatus Recorder::Stop() {
  subscription_.Reset();  // no frame arrives after this
  {
    std::lock_guard lock(mutex_);
    if (!recording_) return status_;
    stopping_ = true;
  }
  wake_.notify_all();
  if (writer_thread_.joinable()) writer_thread_.join();
  std::lock_guard lock(mutex_);
  recording_ = false;
  status_.recording = false;
  OSTNAV_LOG_INFO("recording stopped: "
                  << status_.frames_written << " frames in " << status_.files.size() << " file(s), "
                  << status_.frames_dropped << " dropped, last " << status_.file.string());
  return status_;
}

bool Recorder::recording() const {
  std::lock_guard lock(mutex_);
  return recording_;
}

RecordingStatus Recorder::Status() const {
  std::lock_guard lock(mutex_);
  return status_;
}

void Recorder::OnFrame(const PublishedFrame& frame) {
  SequenceFrame recorded;
  recorded.timestamp_s = frame.time_s;
  recorded.frame_number = static_cast<std::int64_t>(frame.sequence);
  std::lock_guard lock(mutex_);
  if (!recording_ || stopping_) return;
  if (queue_.size() >= options_.queue_frames) {
    ++status_.frames_dropped;
    return;
  }
  for (const std::string& name : status_.transforms) {
    SequenceTransform transform;
    transform.name = name;
    if (const PublishedTransform* published = frame.Find(name)) {
      transform.matrix = published->pose.transform.matrix();
      transform.status = published->pose.status;
    } else {
      transform.status = PoseStatus::kInvalid;
    }
    recorded.transforms.push_back(std::move(transform));
  }
  queue_.push_back(std::move(recorded));
  wake_.notify_one();
}

void Recorder::OpenPart() {
  std::filesystem::path path;
  {
    std::lock_guard lock(mutex_);
    path = PartPath(base_path_, status_.files.size() + 1);
    status_.files.push_back(path);
    status_.file = path;
  }
  writer_ = std::make_unique<SequenceWriter>(path, Sequence{});
  part_frames_ = 0;
}

void Recorder::RunWriter() {
  double last_flush_s = NowSeconds();
  bool unflushed = false;
  bool failing = false;
  auto flush = [&] {
    try {
      writer_->Flush();
      if (failing) OSTNAV_LOG_INFO("recording: writing " << status_.file.string() << " again");
      failing = false;
      unflushed = false;
    } catch (const std::exception& error) {
      // Keep the frames and try again at the next flush: the disk may come back.
      if (!failing) OSTNAV_LOG_ERROR("recording: cannot write: " << error.what());
      failing = true;
    }
    last_flush_s = NowSeconds();
  };

  for (;;) {
    std::deque<SequenceFrame> batch;
    bool stopping = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_for(lock, std::chrono::duration<double>(options_.flush_interval_s),
                     [&] { return stopping_ || !queue_.empty(); });
      batch.swap(queue_);
      stopping = stopping_;
    }
    for (SequenceFrame& frame : batch) {
      if (part_frames_ >= options_.max_frames_per_file) {
        flush();
        OpenPart();
      }
      writer_->Append(frame);
      ++part_frames_;
      unflushed = true;
      std::lock_guard lock(mutex_);
      ++status_.frames_written;
    }
    if (stopping) {
      flush();
      return;
    }
    if (unflushed && NowSeconds() - last_flush_s >= options_.flush_interval_s) flush();
  }
}

}  // namespace ostnav::server
