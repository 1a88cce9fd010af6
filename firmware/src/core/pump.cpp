#include "pump.h"

#include "generated/protocol.h"
#include "platform.h"
#include "sensors.h"
#include "settings.h"

namespace pump {

using namespace proto;

static bool on;
static bool ever_demanded;
static uint32_t last_demand;
static uint32_t idle_ticks;
static bool fitted;
static uint8_t duty;

// Pump off, idle timer expired.
void reset() {
  on = false;
  ever_demanded = false;
  last_demand = 0;
  platform::set_pump(0);
}

// Recomputes thresholds and the idle time.
void configure() {
  idle_ticks = (uint32_t)(settings::get(Setting::PUMP_IDLE) * 1000.0f + 0.5f);
  fitted = sensors::supply_fitted();
  duty = (uint8_t)(settings::get(Setting::PUMP_DUTY) * 255.0f + 0.5f);
}

// One tick of pump control.
void tick(uint32_t now, bool demand, bool inhibit) {
  if (demand) {
    last_demand = now;
    ever_demanded = true;
  }
  bool active = !inhibit && ever_demanded && (demand || (uint32_t)(now - last_demand) < idle_ticks);
  if (!active) {
    on = false;
  } else if (!fitted) {
    on = true;
  } else {
    float p = sensors::pressure(sensors::SUPPLY);
    if (p < settings::get(Setting::SUPPLY_ON)) on = true;
    if (p > settings::get(Setting::SUPPLY_OFF)) on = false;
  }
  platform::set_pump(on ? duty : 0);
}

// True while the pump runs.
bool running() { return on; }

}  // namespace pump
