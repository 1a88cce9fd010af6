#include "app.h"

#include "app_internal.h"
#include "channel.h"
#include "systick.h"
#include "commands.h"
#include "frame_parser.h"
#include "frame_writer.h"
#include "generated/protocol.h"
#include "link_counters.h"
#include "platform.h"
#include "pump.h"
#include "safety.h"
#include "sensors.h"
#include "settings.h"
#include "telemetry.h"
#include "trajectory.h"
#include "valve_pwm.h"

namespace app {

static link::FrameParser parser;
static uint16_t worst_tick;
static uint8_t cause;
static uint16_t led_count;
static bool led_on;

constexpr uint8_t RX_BYTES_PER_POLL = 64;  // bounds one poll() so the tick is never starved

// Re-derives every module's cached values after the settings changed.
void configure_all() {
  sensors::configure();
  valve::configure();
  channel::configure();
  safety::configure();
  pump::configure();
}

// Worst control-tick duration seen, in CPU cycles.
uint16_t tick_max() { return worst_tick; }
// MCUSR bits given to init().
uint8_t reset_cause() { return cause; }

// Boot: every output safe first, then settings, then the rest of the state.
void init(uint8_t reset_cause_bits) {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    platform::set_valve(c, false);
    platform::set_exhaust(c, false);
  }
  platform::set_pump(0);
  platform::set_led(false);
  cause = (uint8_t)(reset_cause_bits & 0x1F);
  worst_tick = 0;
  commands::reset();
  led_count = 0;
  led_on = false;
  systick::reset();
  link::reset();
  link::writer_reset();
  parser.reset();
  settings::init();
  bool ok = settings::load();
  configure_all();
  channel::reset_all();
  trajectory::reset_all();
  sensors::reset();
  pump::reset();
  telemetry::reset();
  safety::reset(!ok, cause);
  commands::send_identify();  // boot announcement: the host sees the reset and its cause
}

// Status LED: slow blink (1 Hz) when healthy, fast blink (5 Hz) while a fault is latched. No division in the tick.
static void led() {
  uint16_t half = safety::latched() ? 100 : 500;
  if (++led_count < half) return;
  led_count = 0;
  led_on = !led_on;
  platform::set_led(led_on);
}

// The 1 kHz tick, integer only: sampling and filters, safety, the control update of the channels whose turn it
// is (fixed point) and every channel's coil soft-PWM, then pump, telemetry schedule, LED, watchdog.
__attribute__((noinline)) void tick() {
  platform::tick_marker(true);
  systick::advance();
  sensors::tick();
  safety::tick(platform::estop_input());
  bool demand = channel::tick();
  bool inhibit = safety::latched() || (safety::faults() & (1u << proto::Fault::SUPPLY_SENSOR));
  pump::tick(demand, inhibit);
  telemetry::tick();
  led();
  platform::watchdog_kick();
  platform::tick_marker(false);
  uint16_t cycles = platform::tick_cycles();
  if (cycles > worst_tick) worst_tick = cycles;
}

// Main-loop work: EEPROM progress, received frames, the trajectories' next segments, telemetry. Yields to a
// due tick after each frame it handled (the segments are prepared first: a trajectory started just now must be
// ready before the next tick), so a burst of commands delays a tick by one frame's work at most.
void poll() {
  uint8_t st;
  if (settings::save_step(systick::ticks(), &st)) commands::deferred_done(st);
  uint8_t byte;
  for (uint8_t n = 0; n < RX_BYTES_PER_POLL; ++n) {
    if (platform::uart_tx_free() < link::REPLY_RESERVE) break;  // replies must fit: leave the rest queued
    if (!platform::uart_read(byte)) break;
    if (parser.feed(byte)) {
      commands::dispatch(parser.frame());
      if (platform::tick_due()) break;
    }
  }
  channel::prepare();
  if (platform::tick_due()) return;
  telemetry::poll();
}

// True when poll() has work that no tick brought: a due tick, or a received byte whose reply would fit. Everything
// else poll() does (EEPROM steps, segments, telemetry) follows a tick, so a wake-up that brings neither, such as
// the transmitter taking the next byte, can go back to sleep. Callable with interrupts disabled.
bool has_work() {
  return platform::tick_due() || (platform::uart_rx_pending() && platform::uart_tx_free() >= link::REPLY_RESERVE);
}

}  // namespace app
