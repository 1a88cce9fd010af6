#include "safety.h"

#include "channel.h"
#include "generated/protocol.h"
#include "sensors.h"
#include "settings.h"

namespace safety {

using namespace proto;

// Mask of fault bit b.
static constexpr uint16_t bit(uint8_t b) { return (uint16_t)(1u << b); }
static constexpr uint16_t LATCH = bit(Fault::LINK_LOST) | bit(Fault::ESTOP_INPUT) | bit(Fault::ESTOP_COMMAND) |
                                  bit(Fault::OVERPRESSURE);
static constexpr uint8_t CH_LATCH = (1 << ChannelFault::SENSOR_LOW) | (1 << ChannelFault::SENSOR_HIGH) |
                                    (1 << ChannelFault::OVERPRESSURE);

static uint16_t fault_bits;
// What the tick checks of one channel, in one place (the tick walks it with one pointer).
struct Chan {
  uint16_t trip_c;  // trip level as a filtered reading, Q6 counts
  uint16_t over;    // ticks above it
  uint8_t faults;   // latched ChannelFault bits
};
static Chan chan[cfg::CHANNELS];
static uint16_t trip_ticks;
static uint16_t link_timeout_ticks;
static uint16_t since_rx;  // ticks since the last verified frame (saturates)
static uint8_t estop_count;
static bool session;
static bool supply_fitted;
static uint8_t boot_ticks;

// Boot state.
void reset(bool settings_defaulted, uint8_t reset_cause) {
  fault_bits = 0;
  if (settings_defaulted) fault_bits |= bit(Fault::SETTINGS_DEFAULTED);
  if (reset_cause & (1 << ResetCause::WATCHDOG)) fault_bits |= bit(Fault::WATCHDOG_RESET);
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) chan[c].faults = 0, chan[c].over = 0;
  estop_count = 0;
  session = false;
  since_rx = 0;
  boot_ticks = 0;
}

// Recomputes trip thresholds and timeouts.
void configure() {
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    chan[c].trip_c = sensors::count_for_pa(c, settings::get(Setting::P_TRIP, c));
  }
  trip_ticks = (uint16_t)(settings::get(Setting::TRIP_TIME) * cfg::TICK_HZ + 0.5f);
  link_timeout_ticks = (uint16_t)(settings::get(Setting::LINK_TIMEOUT) * cfg::TICK_HZ + 0.5f);
  supply_fitted = sensors::supply_fitted();
}

// True when channel c's filtered reading is above its trip level.
static bool over_trip(uint8_t c) { return sensors::count(c) > chan[c].trip_c; }

// Latches a fault bit.
void trip(uint8_t b) {
  fault_bits |= bit(b);
  if (bit(b) & LATCH) {
    for (uint8_t c = 0; c < cfg::CHANNELS; ++c) channel::force_vent(c);
  }
}

// One tick of supervision.
__attribute__((noinline)) void tick(bool estop_pressed) {
  if (estop_pressed) {
    if (estop_count < 255) ++estop_count;
    if (estop_count >= cfg::ESTOP_PERSIST && !(fault_bits & bit(Fault::ESTOP_INPUT))) trip(Fault::ESTOP_INPUT);
  } else {
    estop_count = 0;
  }
  if (since_rx != 0xFFFF) ++since_rx;
  if (session && since_rx > link_timeout_ticks && !(fault_bits & bit(Fault::LINK_LOST))) {
    trip(Fault::LINK_LOST);
  }
  if (boot_ticks < cfg::SETTLE_TICKS) {  // let the ADC and the filters settle before judging the sensors
    ++boot_ticks;
    return;
  }
  const sensors::detail::Hot* h = sensors::detail::hot;
  Chan* k = chan;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c, ++h, ++k) {
    uint8_t cf = k->faults;
    if (h->rail) {  // rare: the reading is at a rail (the no-fault path skips the persistence check)
      uint8_t rail = sensors::rail_faults(c);
      if (rail & ~cf) {
        cf |= rail;
        k->faults = cf;
        fault_bits |= bit(Fault::SENSOR);
        channel::force_vent(c);
      }
    }
    if (cf & ((1 << ChannelFault::SENSOR_LOW) | (1 << ChannelFault::SENSOR_HIGH))) {
      k->over = 0;  // a channel with a bad sensor is already vented; its reading means nothing
      continue;
    }
    if ((uint16_t)(h->y >> 8) > k->trip_c) {  // over_trip(c), from the pointers already at hand
      uint16_t n = k->over;
      if (n < 0xFFFF) k->over = ++n;
      if (n > trip_ticks && !(cf & (1 << ChannelFault::OVERPRESSURE))) {
        k->faults = (uint8_t)(cf | (1 << ChannelFault::OVERPRESSURE));
        trip(Fault::OVERPRESSURE);
      }
    } else {
      k->over = 0;
    }
  }
  if (supply_fitted && h->rail && sensors::rail_faults(sensors::SUPPLY)) fault_bits |= bit(Fault::SUPPLY_SENSOR);
}

// A verified frame arrived.
void feed_link(uint32_t) { since_rx = 0; }

// Opens or closes the host session.
void set_session(bool open, uint32_t) {
  session = open;
  since_rx = 0;
}

// True while a session is open.
bool session_open() { return session; }

// Global fault bits.
uint16_t faults() { return fault_bits; }

// True while a latching fault is set.
bool latched() { return (fault_bits & LATCH) != 0; }

// Channel fault bits.
uint8_t channel_faults(uint8_t ch) {
  return (uint8_t)(chan[ch].faults | (channel::clipped(ch) ? 1 << ChannelFault::SETPOINT_CLIPPED : 0));
}

// True when channel ch may not leave VENT.
bool channel_blocked(uint8_t ch) { return (chan[ch].faults & CH_LATCH) != 0; }

// Releases every fault if no cause remains.
uint8_t clear() {
  if ((fault_bits & bit(Fault::ESTOP_INPUT)) && estop_count > 0) return Status::FAULT_LATCHED;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) {
    if (sensors::rail_faults(c)) return Status::FAULT_LATCHED;
    if (over_trip(c)) return Status::FAULT_LATCHED;
  }
  if (supply_fitted && sensors::rail_faults(sensors::SUPPLY)) return Status::FAULT_LATCHED;
  fault_bits = 0;
  for (uint8_t c = 0; c < cfg::CHANNELS; ++c) chan[c].faults = 0, chan[c].over = 0;
  return Status::OK;
}

}  // namespace safety
