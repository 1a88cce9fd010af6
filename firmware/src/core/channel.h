// Per-channel control: the modes (VENT, DUTY, BANGBANG, PID, TRAJECTORY, POT_DUTY), the setpoint path
// (clip to p_max, rate limit) and the mapping of the controller output onto the supply and exhaust coils.
// Mutators do not check anything: commands check first (safety, ranges) and then call them.
#pragma once
#include <stdint.h>

#include "config.h"

namespace channel {

// All channels in VENT, controllers and valve drivers reset.
void reset_all();
// Recomputes cached settings (exhaust valve fitted, gains are read live).
void configure();
// Current mode of channel ch.
uint8_t mode(uint8_t ch);
// Switches mode; PID/BANGBANG keep the last setpoint (use start_trajectory() for TRAJECTORY).
void set_mode(uint8_t ch, uint8_t mode);
// PID to pressure pa (clipped to [0, p_max]; the clip is flagged).
void set_pressure(uint8_t ch, float pa);
// Open-loop duty 0..10000.
void set_duty(uint8_t ch, uint16_t duty);
// Bang-bang around setpoint pa with band pa (setpoint clipped like set_pressure).
void set_bangbang(uint8_t ch, float pa, float band);
// Starts channel ch's loaded trajectory (loops, 0 = forever) at tick now.
void start_trajectory(uint8_t ch, uint32_t now, uint16_t loops);
// Forces VENT (faults).
void force_vent(uint8_t ch);
// Runs channel ch's control law for one control period (every CONTROL_DIV ticks).
void control(uint8_t ch, uint32_t now);
// Steps both coil drivers one tick and writes the outputs.
void drive(uint8_t ch);
// Last measured pressure, Pa (updated by control()).
float pressure(uint8_t ch);
// Active setpoint, Pa (0 in open-loop modes).
float setpoint(uint8_t ch);
// Supply-valve duty demanded, 0..10000.
uint16_t duty(uint8_t ch);
// True when the last setpoint was clipped to p_max.
bool clipped(uint8_t ch);
// True when the channel wants supply air (its supply valve is open or about to open).
bool demands_air(uint8_t ch);
// True while the supply coil is energised (logically open).
bool supply_open(uint8_t ch);

}  // namespace channel
