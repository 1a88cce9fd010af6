// Per-channel control: the modes (VENT, DUTY, BANGBANG, PID, TRAJECTORY, POT_DUTY: one file each,
// mode_<name>.cpp, registered in modes.cpp), the setpoint path (clip to p_max) and the mapping of the controller
// output onto the supply and exhaust coils. The control runs in the sensor's count domain (Q6 ADC counts): setpoints are converted once when commanded
// (float, outside the tick); the pascal values are kept only to report them.
// Mutators do not check anything: commands check first (safety, ranges) and then call them.
#pragma once
#include <stdint.h>

#include "config.h"

namespace channel {

// All channels in VENT, controllers and valve drivers reset.
void reset_all();
// Recomputes the fixed-point gains, limits and the exhaust flag from the settings (outside the tick).
void configure();
// Current mode of channel ch.
uint8_t mode(uint8_t ch);
// Switches mode (modes.h: the descriptor's entry on a change, its constants every time); PID/BANGBANG keep the
// last setpoint (use start_trajectory() for TRAJECTORY).
void set_mode(uint8_t ch, uint8_t mode);
// Number of modes (proto::Mode numbers 0..mode_count() - 1).
uint8_t mode_count();
// SET_MODE's check: whether channel ch may be switched to mode m (a proto::Status).
uint8_t selectable(uint8_t ch, uint8_t m);
// SET_MODE: switches channel ch to mode m the way the mode is selected by number (TRAJECTORY: plays it once).
void select(uint8_t ch, uint8_t m);
// PID to pressure pa (clipped to [0, p_max]; the clip is flagged).
void set_pressure(uint8_t ch, float pa);
// Open-loop duty 0..10000.
void set_duty(uint8_t ch, uint16_t duty);
// Bang-bang around setpoint pa with band pa (setpoint clipped like set_pressure).
void set_bangbang(uint8_t ch, float pa, float band);
// Starts channel ch's loaded trajectory (loops, 0 = forever); its first setpoint is 1 ms into the profile.
void start_trajectory(uint8_t ch, uint16_t loops);
// True while channel ch plays a trajectory that has not finished.
bool playing(uint8_t ch);
// Main loop: prepares every playing trajectory's next segment (so the update only swaps it in at the boundary).
void prepare();
// True when channel ch's trajectory has its next segment prepared (tests).
bool next_segment_ready(uint8_t ch);
// Forces VENT (faults).
void force_vent(uint8_t ch);
// One tick (call after sensors::tick() and safety::tick()): the control update (fixed point) of the channels
// whose turn it is (each every cfg::CONTROL_TICKS ticks), then every channel's coil drivers. Returns true when any
// channel wants supply air.
bool tick();
// Active setpoint, Pa (0 in open-loop modes).
float setpoint(uint8_t ch);
// Active setpoint in Pa Q8 (0 in open-loop modes; integer, for telemetry).
int32_t setpoint_q8(uint8_t ch);
// Supply-valve duty demanded, 0..10000.
uint16_t duty(uint8_t ch);
// Valve command for telemetry: supply duty (> 0) or, with 2/2 pairs, minus the exhaust's open fraction.
int16_t command(uint8_t ch);
// True when the last setpoint was clipped to [0, p_max].
bool clipped(uint8_t ch);
// True while the supply coil is energised (logically open).
bool supply_open(uint8_t ch);

}  // namespace channel
