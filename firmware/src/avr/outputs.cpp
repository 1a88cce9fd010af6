// Valve, exhaust, pump, LED outputs and the e-stop input (pins from board_mega2560.h).
// Pump: Timer2 fast PWM (WGM 3, TOP 0xFF) on OC2A, prescaler 8: 16 MHz / 8 / 256 = 7.8 kHz.
#include <avr/io.h>

#include "avr/board.h"
#include "avr/board_mega2560.h"
#include "core/config.h"
#include "core/platform.h"

static constexpr uint8_t CH_MASK = (uint8_t)((1u << SG_CHANNELS) - 1u);

namespace board_detail {
// Every valve de-energised (all fingers vent), pump off, LED off, e-stop input with pull-up.
void outputs_init() {
  SG_VALVE_PORT &= (uint8_t)~CH_MASK;
  SG_VALVE_DDR |= CH_MASK;
  SG_EXHAUST_PORT &= (uint8_t)~CH_MASK;
  SG_EXHAUST_DDR |= CH_MASK;
  PORTB &= (uint8_t)~_BV(SG_PUMP_BIT);
  SG_PUMP_DDR |= _BV(SG_PUMP_BIT);
  OCR2A = 0;
  TCCR2A = _BV(WGM21) | _BV(WGM20);  // fast PWM, OC2A disconnected while the duty is 0
  TCCR2B = _BV(CS21);
  SG_LED_PORT &= (uint8_t)~_BV(SG_LED_BIT);
  SG_LED_DDR |= _BV(SG_LED_BIT);
  SG_ESTOP_DDR &= (uint8_t)~_BV(SG_ESTOP_BIT);
  SG_ESTOP_PORT |= _BV(SG_ESTOP_BIT);
}
}  // namespace board_detail

namespace platform {

// Channel ch's supply valve.
void set_valve(uint8_t ch, bool on) {
  if (ch >= SG_CHANNELS) return;
  if (on) SG_VALVE_PORT |= (uint8_t)(1u << ch); else SG_VALVE_PORT &= (uint8_t)~(1u << ch);
}

// Channel ch's exhaust valve.
void set_exhaust(uint8_t ch, bool on) {
  if (ch >= SG_CHANNELS) return;
  if (on) SG_EXHAUST_PORT |= (uint8_t)(1u << ch); else SG_EXHAUST_PORT &= (uint8_t)~(1u << ch);
}

// Every channel's supply and exhaust coils (only the main loop writes these ports: no interrupt-disable needed).
void set_coils(uint8_t supply, uint8_t exhaust) {
  SG_VALVE_PORT = (uint8_t)((SG_VALVE_PORT & (uint8_t)~CH_MASK) | (supply & CH_MASK));
  SG_EXHAUST_PORT = (uint8_t)((SG_EXHAUST_PORT & (uint8_t)~CH_MASK) | (exhaust & CH_MASK));
}

// Pump duty 0..255 (0 disconnects OC2A so fast PWM's one-count glitch at OCR2A = 0 never reaches the gate).
void set_pump(uint8_t duty) {
  if (duty == 0) {
    TCCR2A &= (uint8_t)~_BV(COM2A1);
    PORTB &= (uint8_t)~_BV(SG_PUMP_BIT);
  } else {
    OCR2A = duty;
    TCCR2A |= _BV(COM2A1);
  }
}

// Status LED.
void set_led(bool on) {
  if (on) SG_LED_PORT |= _BV(SG_LED_BIT); else SG_LED_PORT &= (uint8_t)~_BV(SG_LED_BIT);
}

// True while the active-low e-stop input is pulled low.
bool estop_input() { return !(SG_ESTOP_PIN & _BV(SG_ESTOP_BIT)); }

}  // namespace platform
