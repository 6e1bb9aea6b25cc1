#include "plugin/progress_display.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "solver/errors.h"

namespace penumbra {
namespace {

std::atomic<bool> interrupted{false};

void on_signal(int) { interrupted = true; }

double seconds_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

void emit_json(const nlohmann::json& event) { std::fprintf(stderr, "%s\n", event.dump().c_str()); }

}  // namespace

void install_interrupt_handler() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

bool interrupt_requested() { return interrupted.load(); }

ProgressStyle parse_progress_style(const std::string& name) {
  if (name == "bar") return ProgressStyle::bar;
  if (name == "plain") return ProgressStyle::plain;
  if (name == "json") return ProgressStyle::json;
  if (name == "none") return ProgressStyle::none;
  if (name == "auto") return isatty(STDERR_FILENO) ? ProgressStyle::bar : ProgressStyle::plain;
  throw OptionError(fmt::format("--progress '{}': choose auto, bar, plain, json or none", name));
}

void add_progress_option(CLI::App& command, std::string& style) {
  command.add_option("--progress", style,
                     "progress on stderr: auto (bar on a terminal, plain lines otherwise), bar, plain, json (lines for "
                     "the Blender add-on) or none (warnings and errors only)")
      ->capture_default_str();
}

ProgressDisplay::ProgressDisplay(ProgressStyle style) : style_(style) {}

ProgressDisplay::~ProgressDisplay() { end_bar_line(); }

bool ProgressDisplay::cancelled() const { return interrupt_requested(); }

void ProgressDisplay::end_bar_line() {
  if (bar_drawn_) std::fputc('\n', stderr);
  bar_drawn_ = false;
}

void ProgressDisplay::update(const std::string& phase, double done, double total) {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = std::chrono::steady_clock::now();
  if (style_ == ProgressStyle::none) return;
  const bool new_phase = phase != phase_;
  if (new_phase) {
    end_bar_line();
    phase_ = phase;
    phase_start_ = now;
    last_tenth_ = -1;
    if (style_ == ProgressStyle::json) emit_json({{"event", "phase"}, {"phase", phase}});
    if (style_ == ProgressStyle::plain) std::fprintf(stderr, "%s ...\n", phase.c_str());
  }
  const double fraction = total > 0 ? std::min(1.0, done / total) : 0.0;
  const double elapsed = seconds_between(phase_start_, now);
  const double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : -1;
  const bool finished = total > 0 && done >= total;
  if (!new_phase && !finished && seconds_between(last_draw_, now) < 0.1) return;
  last_draw_ = now;
  switch (style_) {
    case ProgressStyle::json:
      emit_json({{"event", "progress"}, {"phase", phase}, {"done", done}, {"total", total},
                 {"fraction", fraction}, {"elapsed", elapsed}, {"eta", eta}});
      break;
    case ProgressStyle::plain: {
      const int tenth = static_cast<int>(fraction * 10);
      if (tenth > last_tenth_) {
        last_tenth_ = tenth;
        std::fprintf(stderr, "%s %3.0f%%  %.1fs\n", phase.c_str(), 100 * fraction, elapsed);
      }
      break;
    }
    case ProgressStyle::bar: {
      constexpr int width = 30;
      const int filled = static_cast<int>(fraction * width);
      const std::string eta_text = eta >= 0 ? fmt::format("ETA {:.0f}s", eta) : "ETA ?";
      std::fprintf(stderr, "\r%-8s [%s%s] %3.0f%%  %-10s", phase.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), 100 * fraction, eta_text.c_str());
      bar_drawn_ = true;
      break;
    }
    case ProgressStyle::none:
      break;
  }
}

void ProgressDisplay::warn(const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  end_bar_line();
  if (style_ == ProgressStyle::json)
    emit_json({{"event", "warning"}, {"message", message}});
  else
    std::fprintf(stderr, "warning: %s\n", message.c_str());
}

void ProgressDisplay::note(const std::string& message) {
  if (style_ == ProgressStyle::none) return;
  std::lock_guard<std::mutex> lock(mutex_);
  end_bar_line();
  if (style_ == ProgressStyle::json)
    emit_json({{"event", "note"}, {"message", message}});
  else
    std::fprintf(stderr, "%s\n", message.c_str());
}

void ProgressDisplay::done(const std::string& outdir, double seconds) {
  if (style_ == ProgressStyle::none) return;
  std::lock_guard<std::mutex> lock(mutex_);
  end_bar_line();
  if (style_ == ProgressStyle::json)
    emit_json({{"event", "done"}, {"outdir", outdir}, {"seconds", seconds}});
  else
    std::fprintf(stderr, "done in %.2fs: results in %s\n", seconds, outdir.c_str());
}

}  // namespace penumbra
