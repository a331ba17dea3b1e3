#include "volume_sink.hpp"
#include "lamina/core/clock.hpp"

#include <time.h>

#include <fstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/volume/volume_io.hpp"
#include "volumePubSubTypes.h"

namespace lamina::tools {

namespace {

using core::monotonic_ns;

class VolumeSink : public core::Component {
 public:
  explicit VolumeSink(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().get<std::string>("topic_prefix", "lamina/volume");
    declare_input<lamina::VolumeInfoPubSubType>(
        prefix + "/info", "latched",
        [this](const lamina::VolumeInfo& info, const core::SampleMeta&) {
          if (!assembler_.on_info(info)) log().error("{}", assembler_.error());
          check();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        prefix + "/chunks", "bulk", [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
          if (first_chunk_ns_ == 0) first_chunk_ns_ = monotonic_ns();
          last_chunk_ns_ = monotonic_ns();
          if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
          check();
        });
  }

 protected:
  void on_configure() override {
    save_ = params().get<std::string>("save", "");
    summary_ = params().get<std::string>("summary", "");
    timeout_s_ = params().get_double("timeout_s", 60.0, 0.1, 86400.0);
    exit_when_done_ = params().get<bool>("exit_when_done", true);
  }

  void on_start() override {
    started_ = std::chrono::steady_clock::now();
    add_timer(std::chrono::milliseconds(100), [this] {
      if (!done_ &&
          std::chrono::steady_clock::now() - started_ > std::chrono::duration<double>(timeout_s_)) {
        finish(false, "timed out after " + std::to_string(timeout_s_) + " s with " +
                          std::to_string(assembler_.chunks_received()) + "/" +
                          std::to_string(assembler_.chunks_expected()) + " chunks");
      }
    });
  }

 private:
  void check() {
    if (done_) return;
    if (assembler_.state() == imaging::VolumeAssembler::State::Failed)
      finish(false, assembler_.error());
    if (assembler_.state() == imaging::VolumeAssembler::State::Complete) finish(true, "");
  }

  void finish(bool ok, const std::string& why) {
    done_ = true;
    nlohmann::json j = {{"ok", ok},
                        {"chunks", assembler_.chunks_received()},
                        {"first_chunk_ns", first_chunk_ns_},
                        {"last_chunk_ns", last_chunk_ns_},
                        {"verified_ns", monotonic_ns()}};
    if (!why.empty()) j["error"] = why;
    if (const auto& info = assembler_.info()) {
      j["volume_id"] = info->volume_id().to_string();
      j["checksum"] = info->checksum().to_string();
      j["dims"] = {info->dims()[0], info->dims()[1], info->dims()[2]};
      j["bytes"] = info->total_bytes();
    }
    if (ok) {
      auto volume = assembler_.take_volume();
      j["received_checksum"] = volume->checksum();
      if (!save_.empty()) {
        try {
          volume::save_volume(*volume, save_);
          j["saved"] = save_;
        } catch (const std::exception& e) {
          ok = false;
          j["ok"] = false;
          j["error"] = std::string("cannot save: ") + e.what();
        }
      }
    }
    if (!summary_.empty()) std::ofstream(summary_) << j.dump(2) << "\n";
    if (ok) {
      log().info("volume received and verified: {}", j.dump());
    } else {
      log().error("volume not received: {}", j.dump());
    }
    if (exit_when_done_) request_shutdown(ok ? 0 : 1);
  }

  imaging::VolumeAssembler assembler_;
  std::string save_;
  std::string summary_;
  double timeout_s_ = 60;
  bool exit_when_done_ = true;
  bool done_ = false;
  int64_t first_chunk_ns_ = 0;
  int64_t last_chunk_ns_ = 0;
  std::chrono::steady_clock::time_point started_;
};

}  // namespace

void register_volume_sink(core::ComponentRegistry& registry) {
  registry.add<VolumeSink>("volume_sink",
                           "receives a volume over DDS, verifies its checksum, saves it",
                           {"exit_when_done", "save", "summary", "timeout_s", "topic_prefix"});
}

}  // namespace lamina::tools
