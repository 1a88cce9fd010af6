#include "pump.h"

#include "generated/protocol.h"
#include "platform.h"
#include "sensors.h"
#include "settings.h"

namespace pump {

using namespace proto;

static bool on;
static uint32_t idle_left;   // ticks the pump may still run after the last demand
static uint32_t idle_ticks;
static bool fitted;
static uint8_t duty;
static uint16_t on_below, off_above;  // supply thresholds as filtered readings, Q6 counts
static uint8_t applied;               // duty last written to the platform (written only when it changes)

// Pump off, idle timer expired.
void reset() {
  on = false;
  idle_left = 0;
  applied = 0;
  platform::set_pump(0);
}

// Recomputes thresholds and the idle time.
void configure() {
  idle_ticks = (uint32_t)(settings::get(Setting::PUMP_IDLE) * 1000.0f + 0.5f);
  fitted = sensors::supply_fitted();
  duty = (uint8_t)(settings::get(Setting::PUMP_DUTY) * 255.0f + 0.5f);
  on_below = sensors::count_for_pa(sensors::SUPPLY, settings::get(Setting::SUPPLY_ON));
  off_above = sensors::count_for_pa(sensors::SUPPLY, settings::get(Setting::SUPPLY_OFF));
}

// One tick of pump control.
void tick(bool demand, bool inhibit) {
  if (demand) {
    idle_left = idle_ticks;
  } else if (idle_left > 0) {
    --idle_left;
  }
  bool active = !inhibit && (demand || idle_left > 0);
  if (!active) {
    on = false;
  } else if (!fitted) {
    on = true;
  } else {
    uint16_t q = sensors::count(sensors::SUPPLY);  // the transfer rises with pressure
    if (q < on_below) on = true;
    if (q > off_above) on = false;
  }
  uint8_t d = on ? duty : 0;
  if (d != applied) {
    applied = d;
    platform::set_pump(d);
  }
}

// True while the pump runs.
bool running() { return on; }

}  // namespace pump
