#include "chorus/dds/recorded_stream.hpp"

#include "chorus/dds/cdr_peek.hpp"

#include <algorithm>
#include <filesystem>

#include "chorus/dds/bus.hpp"
#include "chorus/dds/wire_codec.hpp"
#include "chorus/environment.hpp"
#include "chorus/mcap.hpp"

namespace chorus::dds {
namespace {

/// The message's bytes, as the wire codec takes them.
CdrBytes payload(const mcap::MessageView& message) {
  return CdrBytes(message.data, message.data + message.size);
}

/// "file: offset N" for the error messages of a message that does not decode.
std::string where(const std::string& file, const mcap::MessageView& message) {
  return file + ": the message in the chunk at offset " + std::to_string(message.chunk_offset);
}

/// The wire codec on a message's bytes (the batches are decoded in place by replay()).
template <typename Message>
void decode_view(const mcap::MessageView& message, Message& out) {
  decode(payload(message), out);
}

/// Runs `decode`; throws InputError naming the file and chunk of `message` when it throws.
template <typename Decode>
void decode_checked(const std::string& file, const mcap::MessageView& message, const char* what, Decode&& decode) {
  try {
    decode();
  } catch (const std::exception& e) {
    throw InputError(where(file, message) + " is not a " + what + " (" + e.what() + ")");
  }
}

/// Decodes `message` into `out`; throws InputError naming the file and chunk when it does not decode.
template <typename Message>
void decode_into(const std::string& file, const mcap::MessageView& message, const char* what, Message& out) {
  decode_checked(file, message, what, [&] { decode_view(message, out); });
}

/// decode_into() a new message.
template <typename Message>
Message decode_message(const std::string& file, const mcap::MessageView& message, const char* what) {
  Message out;
  decode_into(file, message, what, out);
  return out;
}

}  // namespace

std::vector<std::string> expand_recording_paths(const std::vector<std::string>& paths, const std::string& flag) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const std::string& path : paths) {
    if (!fs::exists(path)) throw InputError(flag + " " + path + ": no such file or directory");
    if (!fs::is_directory(path)) {
      files.push_back(path);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(path))
      if (entry.path().extension() == ".mcap") found.push_back(entry.path().string());
    if (found.empty()) throw InputError(flag + " " + path + ": a directory without *.mcap files");
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  if (files.empty()) throw InputError(flag + " names no file");
  return files;
}

RecordedStream::RecordedStream(std::vector<std::string> files) : files_(std::move(files)) {
  bool found = false;
  bool batch_first = false;
  try {
    mcap::read_file(
        files_.front(),
        [&](const mcap::Channel& channel, const mcap::MessageView& message) {
          if (found || batch_first) return;
          if (channel.topic == topics::kTransitions) batch_first = true;
          if (channel.topic != topics::kEnvSpec) return;
          spec_ = decode_message<EnvSpecMsg>(files_.front(), message, "chorus EnvSpec");
          found = true;
        },
        [&] { return found || batch_first; });
  } catch (const mcap::McapError&) {
    if (!found) throw;  // else replay() learns up to the corrupt chunk and reports it
  }
  if (!found)
    throw InputError(files_.front() + ": no EnvSpec before the first transition (not a chorus-record file?)");
}

void RecordedStream::check_spec(const std::string& file, const EnvSpecMsg& spec) const {
  if (spec.shape.name != spec_.shape.name || spec.config_text != spec_.config_text)
    throw InputError(file + ": a recording of another environment (" + spec.shape.name + ") than " +
                     files_.front() + " (" + spec_.shape.name + ")");
  if (spec.actor_id != spec_.actor_id || spec.epoch != spec_.epoch)
    throw InputError(file + ": a recording of another stream (actor " + std::to_string(spec.actor_id) + " epoch " +
                     std::to_string(spec.epoch) + ") than " + files_.front() + " (actor " +
                     std::to_string(spec_.actor_id) + " epoch " + std::to_string(spec_.epoch) + ")");
}

HistoryReport RecordedStream::replay(std::uint64_t from_seq, TransitionBatch& batch, const BatchSink& sink) {
  HistoryReport report;
  report.next_seq = from_seq;
  for (const std::string& file : files_) {
    ++report.files;
    const mcap::ReadResult read = mcap::read_file(file, [&](const mcap::Channel& channel,
                                                          const mcap::MessageView& message) {
      if (channel.topic == topics::kEnvSpec) {
        check_spec(file, decode_message<EnvSpecMsg>(file, message, "chorus EnvSpec"));
      } else if (channel.topic == topics::kEndOfStream) {
        const auto end = decode_message<EndOfStreamMsg>(file, message, "chorus EndOfStream");
        if (end.actor_id == spec_.actor_id && end.epoch == spec_.epoch) end_total_ = end.total_steps;
      } else if (channel.topic == topics::kTransitions) {
        // A batch the learner already has (a re-read of a growing file) is skipped on its header.
        const std::optional<BatchHeader> header = peek_batch(message.data, message.size);
        if (header && header->actor_id == spec_.actor_id && header->epoch == spec_.epoch &&
            header->first_seq + header->steps <= from_seq) {
          ++report.skipped_batches;
          return;
        }
        decode_checked(file, message, "chorus TransitionBatch", [&] {
          if (with_signals_) decode(message.data, message.size, batch);
          else decode_without_signals(message.data, message.size, batch);
        });
        if (batch.actor_id != spec_.actor_id || batch.epoch != spec_.epoch) {
          ++report.other_batches;
        } else if (batch.first_seq + batch.size() > from_seq) {
          ++report.batches;
          report.next_seq = std::max<std::uint64_t>(report.next_seq, batch.first_seq + batch.size());
          sink(batch);
        }
      }
    });
    if (read.truncated) report.truncations.push_back(read.truncation);
  }
  return report;
}

}  // namespace chorus::dds
