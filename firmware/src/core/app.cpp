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
static bool ack_pending;
static uint8_t ack_seq, ack_id;
static uint16_t led_count;
static bool led_on;
static uint8_t control_due;  // channels whose control law is due (bit per channel), set by the tick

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
// Remembers the frame whose ACK is sent when the EEPROM save finishes.
void defer_ack(uint8_t seq, uint8_t id) {
  ack_pending = true;
  ack_seq = seq;
  ack_id = id;
}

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
  ack_pending = false;
  led_count = 0;
  led_on = false;
  control_due = 0;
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

// The 1 kHz control tick: sampling and filters, safety, coil soft-PWM, pump, telemetry schedule. It stays
// float-free; the control laws (float PID, ~2000 cycles each) it schedules run in poll() right after it, each
// channel every CONTROL_DIV ticks, so the tick's worst case does not depend on the modes.
void tick() {
  platform::tick_marker(true);
  systick::advance();
  uint32_t now = systick::ticks();
  sensors::tick();
  safety::tick(now, platform::estop_input());
  uint8_t slot = (uint8_t)(now % cfg::CONTROL_DIV);
  bool demand = false;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    if (c % cfg::CONTROL_DIV == slot) control_due |= (uint8_t)(1u << c);
    channel::drive(c);
    demand = demand || channel::demands_air(c);
  }
  bool inhibit = safety::latched() || (safety::faults() & (1u << proto::Fault::SUPPLY_SENSOR));
  pump::tick(now, demand, inhibit);
  telemetry::tick();
  led();
  platform::watchdog_kick();
  platform::tick_marker(false);
  uint16_t cycles = platform::tick_cycles();
  if (cycles > worst_tick) worst_tick = cycles;
}

// Main-loop work: due control laws, EEPROM progress, received frames, telemetry.
void poll() {
  if (control_due) {
    uint32_t now = systick::ticks();
    for (uint8_t c = 0; c < cfg::CHANNELS; ++c)
      if (control_due & (1u << c)) channel::control(c, now);
    control_due = 0;
  }
  uint8_t st;
  if (settings::save_step(systick::ticks(), &st) && ack_pending) {
    ack_pending = false;
    if (st != proto::Status::OK) link::bump(link::counters.rx_refused);
    commands::send_ack(ack_seq, ack_id, st);
  }
  uint8_t byte;
  for (uint8_t n = 0; n < RX_BYTES_PER_POLL; ++n) {
    if (platform::uart_tx_free() < link::REPLY_RESERVE) break;  // replies must fit: leave the rest queued
    if (!platform::uart_read(byte)) break;
    if (parser.feed(byte)) commands::dispatch(parser.frame());
  }
  telemetry::poll();
}

}  // namespace app
