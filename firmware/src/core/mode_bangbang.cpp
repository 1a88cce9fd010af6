// BANGBANG: fill below setpoint - band/2, stop above setpoint + band/2; with exhaust valves vent above the band
// and hold inside it.
#include "channel.h"
#include "generated/protocol.h"
#include "modes.h"
#include "sensors.h"
#include "settings.h"

namespace channel {

constexpr uint8_t FILL = 1, EMPTY = 2;  // Bangbang::state

// Bang-bang around setpoint pa with band pa; the band becomes the channel's `band` setting (RAM; SAVE_SETTINGS
// persists it).
void set_bangbang(uint8_t ch, float pa, float band) {
  settings::set(proto::Setting::BAND, ch, band);
  set_mode(ch, proto::Mode::BANGBANG);
  set_target(state(ch), pa);
}

// Starts holding (no valve asked for).
static void bangbang_enter(State& s) { s.m.bb.state = 0; }

// The half band in counts from the channel's `band` setting.
static void bangbang_configure(State& s) {
  float half = 0.5f * settings::get(proto::Setting::BAND, s.ch) / sensors::pa_per_count(s.ch);
  s.m.bb.half = half >= 65535.0f ? 65535 : (uint16_t)(half + 0.5f);
}

// Fill below the band, stop (or vent) above it, with a sealed exhaust stop at the setpoint.
static void bangbang_update(State& s, uint16_t y, uint8_t) {
  const bool pairs = exhaust_fitted();
  uint16_t sp = s.target, half = s.m.bb.half;
  uint8_t b = s.m.bb.state;
  if ((int32_t)y < (int32_t)sp - half) {
    b = FILL;
  } else if ((int32_t)y > (int32_t)sp + half) {
    b = pairs ? EMPTY : 0;
  } else if (pairs && ((b == FILL && y >= sp) || (b == EMPTY && y <= sp))) {
    b = 0;  // with a sealed exhaust, stop at the setpoint and hold inside the band
  }
  s.m.bb.state = b;
  s.pid.out = b == FILL ? (int16_t)valve::DUTY_FULL : b == EMPTY ? -(int16_t)valve::DUTY_FULL : 0;
}

// The commanded setpoint.
static int32_t bangbang_setpoint(const State& s) { return s.target_pa * 256; }

// bangbang: enter, configure, update, setpoint_q8, selectable, select, flags (modes.h).
extern const ModeOps BANGBANG_MODE SG_FLASH = {
    bangbang_enter, bangbang_configure, bangbang_update, bangbang_setpoint, nullptr, nullptr, 0};

}  // namespace channel
